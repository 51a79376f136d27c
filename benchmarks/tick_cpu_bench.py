"""CPU time of the co-simulation tick, per AVP-tick and per part, for before/after comparisons.

    python benchmarks/tick_cpu_bench.py [--cases paper 10 50] [--rounds 3] [--root DIR ...] [--json]

Each run is a fresh process (libsumo runs one simulation per process) with every stage timer of
the stack (``time.perf_counter``) switched to the process's CPU time (``time.process_time``), so
that the per-part split of :func:`benchmarks.e2e_bench.figures` (µs per AVP-tick) and the real-time
factor are in CPU time: on a shared machine wall-clock splits move with the other jobs, CPU time
much less. Cases: ``paper`` (networks/paper_lot, 4 AVPs) and ``N`` (the 6 × 6 scaling lot of
``e2e_bench.py`` with N AVPs, the same lot and end time). ``--root``: source trees to run (default:
this one); with several, the rounds interleave them (a, b, a, b, …), so that a change is measured
against the code before it under the same machine load. The load average is printed with each run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_CHILD = r"""
import json, sys, tempfile, time, importlib.util
from dataclasses import replace
from pathlib import Path
wall = time.perf_counter
time.perf_counter = time.process_time  # every stage timer of the stack in CPU time
root, case = Path(sys.argv[1]), sys.argv[2]
sys.path.insert(0, str(root))
from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.sumo.runner import run_scenario
spec = importlib.util.spec_from_file_location("e2e_bench", root / "benchmarks" / "e2e_bench.py")
e2e = importlib.util.module_from_spec(spec)
spec.loader.exec_module(e2e)
with tempfile.TemporaryDirectory() as td:
    base = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=600.0))
    if case == "paper":
        cfgf, cfg = root / "networks" / "paper_lot" / "paper_lot.sumocfg", base
    else:
        n = int(case)
        cfgf = e2e.scaling_lot(Path(td), n)
        cfg = replace(base, sim=SimConfig(seed=1, end_time=300.0 + 4.0 * n))
    c0, w0 = time.process_time(), wall()
    s = run_scenario(cfgf, None, cfg, plots=False)
    cpu, w = time.process_time() - c0, wall() - w0
f = e2e.figures(s)
print(json.dumps({"cpu_s": cpu, "wall_s": w, "rtf_cpu": f["real_time_factor"], "parked": f["parked"],
                  "avp": f["avp"], "collisions": f["collisions"], "violations": f["constraint_violations"],
                  "us_per_avp_tick": f["us_per_avp_tick"], "us_steady": f["us_per_avp_tick_steady"],
                  "parts": f["us_per_avp_tick_parts"]}))
"""


def run_one(root: Path, case: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(root), "MPLBACKEND": "Agg"}
    load = os.getloadavg()[0]
    out = subprocess.run([sys.executable, "-c", _CHILD, str(root), case], env=env, capture_output=True, text=True,
                         check=False)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        raise SystemExit(f"tick_cpu_bench: run of {case} in {root} failed: {out.stderr.strip().splitlines()[-1:]}")
    return {"root": str(root), "case": case, "load": round(load, 2), **json.loads(lines[-1])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", nargs="+", default=["paper", "10", "50"], help="paper and/or AVP counts N")
    ap.add_argument("--rounds", type=int, default=3, help="runs per case and root")
    ap.add_argument("--root", nargs="+", type=Path, default=[ROOT], help="source trees to run, interleaved")
    ap.add_argument("--json", action="store_true", help="one JSON line per run")
    args = ap.parse_args()
    for c in args.cases:
        if c != "paper" and not c.isdigit():
            raise SystemExit(f"tick_cpu_bench: --cases: {c!r} is neither 'paper' nor a number of AVPs")
    for r in args.root:
        if not (r / "avp_sumo").is_dir():
            raise SystemExit(f"tick_cpu_bench: --root: {r} has no avp_sumo package")
    for case in args.cases:
        runs: dict[str, list[dict]] = {str(r): [] for r in args.root}
        for _ in range(args.rounds):
            for r in args.root:
                f = run_one(r, case)
                runs[str(r)].append(f)
                if args.json:
                    print(json.dumps(f), flush=True)
                else:
                    print(f"{case} {r}: CPU {f['cpu_s']:.2f} s, RTF (CPU) {f['rtf_cpu']}x, "
                          f"{f['us_per_avp_tick']} us per AVP-tick ({f['us_steady']} without set-up), "
                          f"parked {f['parked']}/{f['avp']}, collisions {f['collisions']}, load {f['load']}",
                          flush=True)
        if args.json:
            continue
        for r, fs in runs.items():
            med = {k: statistics.median(f["parts"][k] for f in fs) for k in fs[0]["parts"]}
            print(f"{case} {r} median of {len(fs)}: CPU {statistics.median(f['cpu_s'] for f in fs):.2f} s, "
                  f"{statistics.median(f['us_per_avp_tick'] for f in fs):.0f} us per AVP-tick; parts: "
                  + ", ".join(f"{k} {v:.0f}" for k, v in med.items()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
