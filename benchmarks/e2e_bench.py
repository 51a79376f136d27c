"""End-to-end co-simulation benchmark: real-time factor and per-step cost split.

    python benchmarks/e2e_bench.py [--quick] [--json]

1. The paper lot (networks/paper_lot, 3 AVPs).
2. Scaling: N = 1, 10, 50 AVP vehicles entering one after another on a generated
   6 × 6-road lot with 200 parked background cars and arriving traffic.

Each simulation runs in a fresh process (libsumo: one simulation per process).
``real_time_factor`` divides simulated time by the whole wall time of the run
(from SUMO's start, including building each AVP's stack when it departs);
``rtf_steady`` leaves out the one-off set-up (agent construction, the MPC's
compile on the first vehicle of a process). The split is the wall time per
tick spent in each part of the orchestrator's tick.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.config import AvpConfig, SimConfig  # noqa: E402
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot  # noqa: E402
from avp_sumo.sumo.runner import run_isolated  # noqa: E402


def figures(s: dict) -> dict:
    cost = s.get("tick_cost_s", {})
    ticks = max(1, int(s["sim_time_s"] / 0.5))
    setup = cost.get("membership", 0.0)
    wall = s["wall_time_s"]
    avp = s["avp"]
    return {
        "sim_time_s": s["sim_time_s"],
        "wall_time_s": wall,
        "real_time_factor": s["real_time_factor"],
        "rtf_steady": round(s["sim_time_s"] / max(wall - setup, 1e-9), 1),
        "avp": len(avp),
        "parked": sum(1 for a in avp if a.get("parked")),
        "collisions": sum(a.get("collisions", 0) for a in avp),
        "constraint_violations": sum(a.get("constraint_violations", 0) for a in avp),
        "ms_per_tick": {k: round(1e3 * v / ticks, 4) for k, v in cost.items()},
    }


def scaling_lot(tmp: Path, n_avp: int) -> Path:
    p = LotParams(aisles=6, cross_aisles=6, occupancy=0.5, seed=11, arrivals_per_hour=120.0, duration=600.0)
    avp = [AvpSpec(f"avp{i:02d}", 2.0 + 4.0 * i) for i in range(n_avp)]
    return make_lot(p, tmp / f"scale{n_avp}", "lot", avp=avp).sumocfg


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="N = 1 and 10 only")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    out: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=600.0))
        out["paper_lot"] = figures(run_isolated(ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg", None, cfg,
                                                plots=False))
        for n in (1, 10) if args.quick else (1, 10, 50):
            cfg_n = replace(cfg, sim=SimConfig(seed=1, end_time=300.0 + 4.0 * n))
            out[f"scaling_N{n}"] = figures(run_isolated(scaling_lot(tmp, n), None, cfg_n, plots=False))
    if args.json:
        print(json.dumps(out))
        return 0
    for name, f in out.items():
        assert isinstance(f, dict)
        print(f"{name}: sim {f['sim_time_s']} s, wall {f['wall_time_s']} s, RTF {f['real_time_factor']}x "
              f"(steady {f['rtf_steady']}x), parked {f['parked']}/{f['avp']}, collisions {f['collisions']}, "
              f"violations {f['constraint_violations']}")
        print("   ms per tick: " + ", ".join(f"{k} {v}" for k, v in f["ms_per_tick"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
