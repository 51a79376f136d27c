"""In-bay parking in traffic: several AVPs entering one after another on a generated lot.

    python benchmarks/parking_traffic_bench.py [--avp 10] [--seeds 11 12 13] [--end 500] [--json]

For each seed a 6 x 6-road lot is generated (50 % occupied, 120 background arrivals per hour,
AVPs every 4 s) and run twice: with the Parking Planner (``[parking] enabled = true``: into the
bay) and without (stopped at the proximity pose and placed in the bay, as SUMO parks). Printed per
run: AVPs parked (and how), collisions, constraint violations, median time to park, background cars
rerouted away from AVP bays, and the real-time factor. Each simulation runs in a fresh process.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.config import AvpConfig  # noqa: E402
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot  # noqa: E402
from avp_sumo.sumo.runner import run_isolated  # noqa: E402


def run(tmp: Path, n: int, seed: int, parking: bool, end: float) -> dict:
    p = LotParams(aisles=6, cross_aisles=6, occupancy=0.5, seed=seed, arrivals_per_hour=120.0, duration=600.0)
    lot = make_lot(p, tmp / f"lot{seed}", "lot", avp=[AvpSpec(f"avp{i:02d}", 2.0 + 4.0 * i) for i in range(n)])
    cfg = AvpConfig()
    cfg = replace(cfg, parking=replace(cfg.parking, enabled=parking), sim=replace(cfg.sim, end_time=end))
    out = tmp / f"run{seed}_{'bay' if parking else 'proximity'}"
    s = run_isolated(lot.sumocfg, out, cfg, plots=False)
    avp = s["avp"]
    times = [a["time_to_park_s"] for a in avp if a.get("parked") and a.get("time_to_park_s") is not None]
    evf = out / "events.jsonl"
    ev = [json.loads(x) for x in evf.read_text().splitlines()] if evf.exists() else []
    return {
        "seed": seed, "mode": "bay" if parking else "proximity", "avp": len(avp),
        "in_bay": sum(1 for a in avp if a.get("parked_in") == "bay"),
        "parked": sum(1 for a in avp if a.get("parked")),
        "collisions": sum(a.get("collisions", 0) for a in avp),
        "violations": sum(a.get("constraint_violations", 0) for a in avp),
        "time_to_park_median_s": round(statistics.median(times), 1) if times else None,
        "rerouted": sum(e["event"] == "background_rerouted" for e in ev),
        "real_time_factor": s.get("real_time_factor"),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--avp", type=int, default=10)
    ap.add_argument("--seeds", type=int, nargs="+", default=[11, 12, 13])
    ap.add_argument("--end", type=float, default=500.0)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for seed in a.seeds:
            for parking in (True, False):
                r = run(Path(d), a.avp, seed, parking, a.end)
                rows.append(r)
                if not a.json:
                    print(" ".join(f"{k}={v}" for k, v in r.items()), flush=True)
    if a.json:
        print(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
