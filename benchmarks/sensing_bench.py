"""Per-step cost of the sensor model and the detections (and a whole BehaviourLogic.step).

A parking lot of horizontal two-lane aisles (lane 3.2 m) every 16 m with nose-in bays
(2.5 m) on both sides; N vehicles: 85 % parked in random bays, 15 % driving along
the aisles. The ego drives along the middle aisle. Prints median and p99 per step (ms)
for N = 50 and 200.

    /work/venv/bin/python benchmarks/sensing_bench.py [--steps 400]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.detections import Detector
from avp_sumo.behaviour.fsm import BehaviourLogic
from avp_sumo.behaviour.sensing import SensorModel
from avp_sumo.behaviour.testworld import LANE, make_plan, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.world import WorldSnapshot

LOT_X = 120.0
AISLES_Y = (-32.0, -16.0, 0.0, 16.0, 32.0)


def lot_snapshot(n: int, rng: np.random.Generator, t: float = 0.0) -> WorldSnapshot:
    bays = []
    for ay in AISLES_Y:
        for side in (-1, 1):
            cy = ay + side * (LANE + 2.5)
            for x in np.arange(2.0, LOT_X, 2.5):
                bays.append((x, cy, side * math.pi / 2))
    bays_a = np.array(bays)
    n_park = int(round(0.85 * n))
    pick = rng.choice(len(bays_a), n_park, replace=False)
    park = bays_a[pick]
    n_move = n - n_park
    ay = rng.choice(AISLES_Y, n_move)
    east = rng.random(n_move) < 0.5
    mx = rng.uniform(0.0, LOT_X, n_move)
    my = ay + np.where(east, -0.5 * LANE, 0.5 * LANE)
    mh = np.where(east, 0.0, math.pi)
    x = np.concatenate([park[:, 0], mx])
    y = np.concatenate([park[:, 1], my])
    h = np.concatenate([park[:, 2], mh])
    v = np.concatenate([np.zeros(n_park), rng.uniform(0.5, 3.0, n_move)])
    parked = np.concatenate([np.ones(n_park, dtype=bool), np.zeros(n_move, dtype=bool)])
    return WorldSnapshot(t, tuple(f"v{i}" for i in range(n)), x, y, h, np.full(n, 4.5), np.full(n, 1.8), v, parked)


def stats(ts: list[float]) -> str:
    a = np.array(ts) * 1e3
    return f"median {np.median(a):.3f} ms  p99 {np.percentile(a, 99):.3f} ms"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=400)
    args = ap.parse_args()
    veh = VehicleConfig()
    bcfg = BehaviourConfig()
    rng = np.random.default_rng(1)
    plan = make_plan(straight(0.0, -0.5 * LANE, 0.0, LOT_X))
    for n in (50, 200):
        worlds = [lot_snapshot(n, rng, 0.5 * k) for k in range(20)]
        sensors = SensorModel(SensorConfig(), veh)
        det = Detector(bcfg, veh)
        logic = BehaviourLogic(bcfg, SensorConfig(), veh, WeightTable())
        logic.set_plan(plan, 0.0)
        t_sense, t_both, t_logic, seen = [], [], [], []
        for k in range(args.steps):
            w = worlds[k % len(worlds)]
            ego_x = 5.0 + (k % 160) * 0.5
            ego = VehicleState(ego_x, -0.5 * LANE, 0.0, 2.0)
            i = plan.path.project(ego.x, ego.y)
            t0 = time.perf_counter()
            p = sensors.perceive(ego, w)
            t1 = time.perf_counter()
            det.detect(0.5 * k, ego, p, plan.path, float(plan.path.s[i]), i)
            t2 = time.perf_counter()
            logic._need_global_projection = True  # the ego jumps around in this benchmark
            logic.step(0.5 * k, ego, w)
            t3 = time.perf_counter()
            t_sense.append(t1 - t0)
            t_both.append(t2 - t0)
            t_logic.append(t3 - t2)
            seen.append(len(p))
        print(f"N = {n:3d} vehicles (visible: median {int(np.median(seen))}, max {max(seen)})")
        print(f"  sensing               {stats(t_sense)}")
        print(f"  sensing + detections  {stats(t_both)}")
        print(f"  BehaviourLogic.step   {stats(t_logic)}")


if __name__ == "__main__":
    main()
