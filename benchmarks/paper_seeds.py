"""The paper scenario over many background seeds, one table row per seed (issue 16).

    PYTHONPATH=. python benchmarks/paper_seeds.py [--seeds 1-20] [--workers 2] [--end 500]
        [--sumocfg networks/paper_lot/paper_lot.sumocfg] [--config PARAMS.toml] [--out DIR]

Each seed runs the committed scenario (or ``--sumocfg``) with the default configuration (or
``--config``) in a fresh process (libsumo holds one simulation per process). A row says what
the run's summary and events say: ego1's final bay and re-plans, whether it went through Stop,
Path re-computation, Precedence and ACC, how many AVPs parked, collisions (ours and SUMO's,
summed over the AVPs), constraint violations, the most negative speed of any AVP (m/s), how
many SUMO cars were held for a manoeuvre (``traffic_held`` events) and the AVPs not parked
with their status. ``ok`` is the issue's target for the seed: every AVP parked, 0 collisions,
0 violations and no speed below −1 m/s − the MPC's ``reverse_speed_margin``. The exit status
is 0 when every seed is ``ok``. Wall-clock time is printed only as a hint (a shared machine).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import multiprocessing
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
EGO1_BAY3 = "pa_n3_1_n3_2:5"
PAPER_MODES = {"stop", "path_recomputation", "precedence", "acc"}


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def run_seed(sumocfg: str, config: str | None, seed: int, end: float, out: str) -> dict[str, object]:
    """One run in this (fresh) process; the row's figures."""
    from dataclasses import replace

    from avp_sumo.config import load_config
    from avp_sumo.sumo.runner import run_scenario

    c = load_config(config)
    c = replace(c, sim=replace(c.sim, seed=seed, end_time=end))
    t0 = time.perf_counter()
    s = run_scenario(sumocfg, out, c, plots=False)
    wall = time.perf_counter() - t0
    ev = [json.loads(line) for line in Path(out, "events.jsonl").read_text(encoding="utf-8").splitlines()]
    avp = {a["id"]: a for a in s["avp"]}  # type: ignore[union-attr]
    e1 = avp.get("ego1", {})
    stuck = {v: a.get("status") for v, a in avp.items() if not a["parked"]}
    return {
        "seed": seed,
        "ego1_bay": e1.get("bay"),
        "ego1_replans": e1.get("replans"),
        "ego1_modes": PAPER_MODES <= set(e1.get("modes_visited", ())),
        "parked": sum(bool(a["parked"]) for a in avp.values()),
        "avps": len(avp),
        "collisions": sum(int(a["collisions"]) + int(a.get("sumo_collisions") or 0) for a in avp.values()),
        "violations": sum(int(a["constraint_violations"]) for a in avp.values()),
        "min_speed_ms": min(float(a["min_speed_kmh"]) for a in avp.values()) / 3.6,
        "held": sum(e["event"] == "traffic_held" for e in ev),
        "stuck": stuck,
        "complete": bool(s["complete"]),
        "margin": c.mpc.reverse_speed_margin,
        "wall_s": wall,
    }


def _ok(r: dict[str, object]) -> bool:
    floor = -1.0 - max(0.0, float(r["margin"])) - 1e-3 / 3.6  # the summary rounds to 1e-3 km/h
    return (r["parked"] == r["avps"] and r["collisions"] == 0 and r["violations"] == 0
            and float(r["min_speed_ms"]) >= floor)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="1-20", help="e.g. 1-20 or 1,3,5-8")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--end", type=float, default=500.0, help="s of simulated time per run")
    ap.add_argument("--sumocfg", default=str(PAPER))
    ap.add_argument("--config", default=None, help="PARAMS.toml (default: the defaults)")
    ap.add_argument("--out", default=None, help="keep each run's output in DIR/seed_N")
    args = ap.parse_args()
    seeds = _seeds(args.seeds)
    tmp = tempfile.TemporaryDirectory() if args.out is None else None
    base = Path(args.out or tmp.name)  # type: ignore[union-attr]
    ctx = multiprocessing.get_context("spawn")
    t0 = time.perf_counter()
    with concurrent.futures.ProcessPoolExecutor(args.workers, mp_context=ctx, max_tasks_per_child=1) as ex:
        futs = {s: ex.submit(run_seed, args.sumocfg, args.config, s, args.end, str(base / f"seed_{s}"))
                for s in seeds}
        rows = []
        for s in seeds:
            try:
                rows.append(futs[s].result())
            except Exception as exc:  # noqa: BLE001 - a crashed run is a row, the others go on
                rows.append({"seed": s, "error": f"{type(exc).__name__}: {exc}"})
    print(f"{'seed':>4} {'ego1 bay':<16} {'rp':>2} {'modes':>5} {'parked':>6} {'coll':>4} {'viol':>4} "
          f"{'v_min m/s':>9} {'held':>4} {'ok':>3} {'wall s':>6}  not parked")
    n_ok = 0
    for r in rows:
        if "error" in r:
            print(f"{r['seed']:>4} error: {r['error']}")
            continue
        ok = _ok(r)
        n_ok += ok
        stuck = ", ".join(f"{v} ({st})" for v, st in r["stuck"].items()) or "-"  # type: ignore[union-attr]
        print(f"{r['seed']:>4} {str(r['ego1_bay']):<16} {r['ego1_replans']:>2} {'yes' if r['ego1_modes'] else 'no':>5} "
              f"{r['parked']}/{r['avps']:<4} {r['collisions']:>4} {r['violations']:>4} {r['min_speed_ms']:>9.3f} "
              f"{r['held']:>4} {'yes' if ok else 'NO':>3} {r['wall_s']:>6.0f}  {stuck}")
    print(f"{n_ok}/{len(seeds)} seeds ok (every AVP parked, 0 collisions, 0 violations, "
          f"v >= -1 m/s - reverse_speed_margin); {time.perf_counter() - t0:.0f} s wall with {args.workers} workers")
    if tmp is not None:
        tmp.cleanup()
    return 0 if n_ok == len(seeds) else 1


if __name__ == "__main__":
    sys.exit(main())
