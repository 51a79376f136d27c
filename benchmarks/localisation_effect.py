"""Effect of the DGPS + IMU/odometry EKF (issue 15) on the paper scenario and on parking accuracy.

Runs the paper scenario with localisation off (exact state) and on (EKF), at the proximity pose
(the paper's method) and with in-bay parking (``[parking] enabled = true``), for a few seeds
(the seed drives SUMO's background traffic and the sensors' noise), and prints per setting:
AVPs parked, collisions, time to park, the true distance from the proximity pose when the car
declared itself there, the in-bay pose error, the largest localisation error along the way.

    python benchmarks/localisation_effect.py [--seeds 3] [--end 500]
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import replace
from pathlib import Path

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.sumo.runner import run_isolated

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"


def config(seed: int, end: float, loc: bool, in_bay: bool, outage: tuple[float, float] | None) -> AvpConfig:
    c = AvpConfig()
    lc = replace(c.localisation, enabled=loc, gps_outages=() if outage is None else (outage,))
    return replace(c, sim=SimConfig(seed=seed, end_time=end), sensors=replace(c.sensors, seed=seed),
                   localisation=lc, parking=replace(c.parking, enabled=in_bay))


def fmt(xs: list[float], digits: int = 3) -> str:
    if not xs:
        return "-"
    return f"{statistics.mean(xs):.{digits}f} / {max(xs):.{digits}f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--end", type=float, default=500.0)
    args = ap.parse_args()
    settings = [("exact", False, False, None), ("EKF", True, False, None), ("EKF, DGPS out 10-70 s", True, False,
                (10.0, 70.0)), ("exact, in bay", False, True, None), ("EKF, in bay", True, True, None)]
    print(f"paper scenario, seeds 1..{args.seeds}, --end {args.end:g}; figures mean / max over AVPs and seeds")
    print(f"{'setting':24s} {'parked':>7s} {'coll':>5s} {'MRS':>4s} {'t_park s':>15s} {'proximity err m':>15s} "
          f"{'bay lat m':>13s} {'bay long m':>13s} {'bay head deg':>13s} {'loc err max m':>13s}")
    for name, loc, in_bay, outage in settings:
        rows = []
        for seed in range(1, args.seeds + 1):
            s = run_isolated(PAPER, None, config(seed, args.end, loc, in_bay, outage), plots=False)
            rows += s["avp"]  # type: ignore[arg-type]
        parked = sum(1 for a in rows if a.get("parked"))
        coll = sum(int(a.get("collisions", 0)) for a in rows)
        mrs = sum(int(a.get("minimal_risk_stops", 0)) for a in rows)
        tp = [a["time_to_park_s"] for a in rows if a.get("time_to_park_s") is not None]
        pe = [a["proximity_error_m"] for a in rows if a.get("proximity_error_m") is not None]
        pose = [a["parking"]["pose_error"] for a in rows if a.get("parking") and a["parking"].get("pose_error")]
        le = [a["localisation_error_max_m"] for a in rows if a.get("localisation_error_max_m") is not None]
        print(f"{name:24s} {parked:>3d}/{len(rows):<3d} {coll:>5d} {mrs:>4d} {fmt(tp, 1):>15s} {fmt(pe):>15s} "
              f"{fmt([abs(p['lateral_m']) for p in pose]):>13s} {fmt([abs(p['longitudinal_m']) for p in pose]):>13s} "
              f"{fmt([abs(p['heading_deg']) for p in pose], 2):>13s} {fmt(le):>13s}")


if __name__ == "__main__":
    main()
