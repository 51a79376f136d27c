"""Time per call of dubins_shortest, reeds_shepp_shortest and CurvePath.sample(0.25).

Random queries: start and goal uniform in a 60 m × 60 m square with uniform
headings, turning radius 5.93 m (the default VehicleConfig.r_min). Prints
median / p99 / mean in µs per call; ``--json`` prints one JSON object.

    python benchmarks/curves_bench.py [--n 3000] [--seed 1] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import sys
import time
from collections.abc import Callable

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.planning.dubins import dubins_shortest
from avp_sumo.planning.reeds_shepp import reeds_shepp_shortest


def _stats(times: list[float]) -> dict[str, float]:
    s = sorted(times)
    p99 = s[min(len(s) - 1, math.ceil(0.99 * len(s)) - 1)]
    return {"median_us": statistics.median(s) * 1e6, "p99_us": p99 * 1e6, "mean_us": statistics.fmean(s) * 1e6}


def _time_each(fn: Callable[[int], object], n: int) -> list[float]:
    out = []
    clock = time.perf_counter
    for i in range(n):
        t0 = clock()
        fn(i)
        out.append(clock() - t0)
    return out


def run(n: int, seed: int) -> dict[str, object]:
    rng = random.Random(seed)
    r = VehicleConfig().r_min

    def pose() -> Pose:
        return Pose(rng.uniform(-30.0, 30.0), rng.uniform(-30.0, 30.0), rng.uniform(-math.pi, math.pi))

    queries = [(pose(), pose()) for _ in range(n)]
    for s, g in queries[:50]:  # warm-up
        dubins_shortest(s, g, r)
        reeds_shepp_shortest(s, g, r).sample(0.25)
    d_t = _time_each(lambda i: dubins_shortest(*queries[i], r), n)
    rs_t = _time_each(lambda i: reeds_shepp_shortest(*queries[i], r), n)
    rs_paths = [reeds_shepp_shortest(s, g, r) for s, g in queries]
    samples = [0]

    def sample(i: int) -> None:
        samples[0] += len(rs_paths[i].sample(0.25))

    s_t = _time_each(sample, n)
    return {
        "n": n,
        "seed": seed,
        "radius_m": r,
        "python": sys.version.split()[0],
        "dubins_shortest": _stats(d_t),
        "reeds_shepp_shortest": _stats(rs_t),
        "sample_0.25": _stats(s_t),
        "mean_samples_per_path": samples[0] / n,
        "mean_rs_length_m": statistics.fmean(p.length for p in rs_paths),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=3000, help="number of random queries")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    res = run(args.n, args.seed)
    if args.json:
        print(json.dumps(res))
        return
    print(f"{res['n']} random queries, R = {res['radius_m']:.3f} m, Python {res['python']}")
    for key in ("dubins_shortest", "reeds_shepp_shortest", "sample_0.25"):
        st = res[key]
        assert isinstance(st, dict)
        print(f"  {key:22s} median {st['median_us']:8.1f} µs   p99 {st['p99_us']:8.1f} µs   "
              f"mean {st['mean_us']:8.1f} µs")
    print(f"  samples per RS path (0.25 m): {res['mean_samples_per_path']:.1f}, "
          f"mean RS length {res['mean_rs_length_m']:.1f} m")


if __name__ == "__main__":
    main()
