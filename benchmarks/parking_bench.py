"""Parking Planner: planning time per manoeuvre (plan_parking), median and p99.

Scenes: a 2.5 x 5.0 m perpendicular bay between two parked cars (4.5 x 1.8 m), aisle widths
6.0 / 6.4 / 7.0 / 8.0 m, the lot rotated at random, bay on the right or the left, the start pose
disturbed around the proximity pose (±0.3 m lateral, ±1.5 m along the aisle, ±5°). Modes
forward, reverse and auto are timed separately and together. Prints median / p99 / max in ms, the
share of direct Reeds–Shepp solutions and failures; ``--json`` prints one JSON object.

    python benchmarks/parking_bench.py [--n 200] [--seed 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import sys
import time

from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import Obstacle
from avp_sumo.geometry import Pose, wrap_angle
from avp_sumo.infrastructure.v2i import Bay
from avp_sumo.planning.parking import ParkingFailure, ParkingScene, plan_parking, proximity_pose
from avp_sumo.planning.parking_config import ParkingConfig

VEH = VehicleConfig()


def scene(rng: random.Random) -> tuple[ParkingScene, Pose]:
    aisle = rng.choice((6.0, 6.4, 7.0, 8.0))
    rot = rng.uniform(-math.pi, math.pi)
    left = rng.random() < 0.5
    c, s = math.cos(rot), math.sin(rot)

    def w(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y, s * x + c * y

    bay = Bay("pa:1", *w(0.0, -2.5), wrap_angle(rot - 0.5 * math.pi), 2.5, 5.0, 0)
    obs = tuple(Obstacle(*w(dx, -2.5), wrap_angle(rot - 0.5 * math.pi), VEH.length, VEH.width)
                for dx in (-2.5, 2.5))
    st = proximity_pose(bay, 0.25 * aisle, wrap_angle(rot + (math.pi if left else 0.0)))
    dl, dx, dh = rng.uniform(-0.3, 0.3), rng.uniform(-1.5, 1.5), math.radians(rng.uniform(-5, 5))
    ch, sh = math.cos(st.theta), math.sin(st.theta)
    return ParkingScene(bay, aisle, obs), Pose(st.x + dx * ch - dl * sh, st.y + dx * sh + dl * ch, st.theta + dh)


def _stats(ms: list[float]) -> dict[str, float]:
    s = sorted(ms)
    return {"median_ms": statistics.median(s), "p99_ms": s[min(len(s) - 1, math.ceil(0.99 * len(s)) - 1)],
            "max_ms": s[-1]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="scenes per mode")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    cfg = ParkingConfig()
    rng = random.Random(a.seed)
    scenes = [scene(rng) for _ in range(a.n)]
    plan_parking(scenes[0][1], scenes[0][0], VEH, cfg, "auto")  # warm-up (imports, caches)
    out: dict[str, object] = {"n": a.n}
    all_ms: list[float] = []
    for mode in ("forward", "reverse", "auto"):
        ms, direct, fails = [], 0, 0
        for sc, st in scenes:
            t0 = time.perf_counter()
            m = plan_parking(st, sc, VEH, cfg, mode)
            ms.append((time.perf_counter() - t0) * 1e3)
            if isinstance(m, ParkingFailure):
                fails += 1
            elif m.method == "reeds_shepp":
                direct += 1
        all_ms += ms
        out[mode] = {**_stats(ms), "direct_share": direct / a.n, "failures": fails}
    out["all"] = _stats(all_ms)
    if a.json:
        print(json.dumps(out))
    else:
        for k in ("forward", "reverse", "auto", "all"):
            v = out[k]
            assert isinstance(v, dict)
            extra = (f"  direct RS {100 * v['direct_share']:.0f}%  failures {v['failures']}"
                     if "failures" in v else "")
            print(f"{k:8s} median {v['median_ms']:6.1f} ms  p99 {v['p99_ms']:6.1f} ms  "
                  f"max {v['max_ms']:6.1f} ms{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
