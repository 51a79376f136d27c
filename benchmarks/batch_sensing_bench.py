"""Batched perception vs per-ego perception: µs per ego for N egos in one lot snapshot.

    python benchmarks/batch_sensing_bench.py [--n 1 10 50 500] [--vehicles 2000]

A snapshot like the 10 × 10 generated lot (rows of parked cars on a 2.5 m / 8 m grid over
≈ 600 m × 300 m plus moving cars); N egos are vehicles of it. Prints per N the per-ego cost of
``SensorModel.perceive(ego, world.without(id))`` in a loop and of one ``perceive_batch`` call,
and checks they found the same objects.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.behaviour.batch_sensing import perceive_batch  # noqa: E402
from avp_sumo.behaviour.config import SensorConfig  # noqa: E402
from avp_sumo.behaviour.sensing import SensorModel  # noqa: E402
from avp_sumo.config import VehicleConfig  # noqa: E402
from avp_sumo.control.interface import VehicleState  # noqa: E402
from avp_sumo.spatial import SnapshotGrid  # noqa: E402
from avp_sumo.world import WorldSnapshot  # noqa: E402


def lot(n: int, seed: int = 0) -> WorldSnapshot:
    rng = np.random.default_rng(seed)
    n_moving = n // 10
    n_parked = n - n_moving
    x = np.concatenate([np.round(rng.uniform(0, 600, n_parked) / 2.5) * 2.5, rng.uniform(0, 600, n_moving)])
    y = np.concatenate([np.round(rng.uniform(0, 300, n_parked) / 8.0) * 8.0, rng.uniform(0, 300, n_moving)])
    h = np.concatenate([np.where(rng.random(n_parked) < 0.5, math.pi / 2, -math.pi / 2),
                        rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2], n_moving)])
    return WorldSnapshot(0.0, tuple(f"v{i:05d}" for i in range(n)), x, y, h, np.full(n, 4.5), np.full(n, 1.8),
                         np.zeros(n), np.arange(n) < n_parked)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[1, 10, 50, 500])
    ap.add_argument("--vehicles", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    veh, cfg = VehicleConfig(), SensorConfig()
    world = lot(args.vehicles)
    for n in args.n:
        rows = list(range(args.vehicles - n, args.vehicles))  # the moving cars are the egos
        c = veh.rear_to_centre
        egos = [VehicleState(float(world.x[i] - c * math.cos(world.heading[i])),
                             float(world.y[i] - c * math.sin(world.heading[i])), float(world.heading[i]), 2.0)
                for i in rows]
        models = [SensorModel(cfg, veh) for _ in rows]
        ts, tb = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            a = [m.perceive(e, world.without(world.ids[i])) for m, e, i in zip(models, egos, rows, strict=True)]
            t1 = time.perf_counter()
            b = perceive_batch(models, egos, world, rows, SnapshotGrid(world.x, world.y))
            t2 = time.perf_counter()
            ts.append(t1 - t0)
            tb.append(t2 - t1)
            assert [p.ids for p in a] == [p.ids for p in b]
        k = sum(len(p) for p in b) / n
        print(f"N = {n}: per ego {1e6 * np.median(ts) / n:.1f} us per-ego loop (incl. world.without), "
              f"{1e6 * np.median(tb) / n:.1f} us batched ({np.median(ts) / np.median(tb):.1f}x); "
              f"{k:.1f} objects seen per ego; {args.vehicles} vehicles in the snapshot")
    return 0


if __name__ == "__main__":
    sys.exit(main())
