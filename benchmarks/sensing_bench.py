"""Per-step cost of the sensor model, the detections, the safety clearances (and a BehaviourLogic.step).

A parking lot of horizontal two-lane aisles (lane 3.2 m) every 16 m with nose-in bays
(2.5 m) on both sides; N vehicles: 85 % parked in random bays, 15 % driving along
the aisles. The ego drives along the middle aisle. Prints median and p99 per step (ms)
for N = 50 and 200 of: ``SensorModel.perceive``; perceive + ``Detector.detect``;
``metrics.clearances`` of the ego footprint against the vehicles in a ±15 m box (the
orchestrator's per-tick safety check); ``BehaviourLogic.step``. Each call is repeated
``--repeat`` times per step and the fastest run counts, which keeps the figures
stable on a busy machine (the calls are deterministic; sensing uses no noise here).

    /work/venv/bin/python benchmarks/sensing_bench.py [--steps 400] [--repeat 3]

Run it with ``PYTHONPATH`` pointing at another checkout to compare versions.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.detections import Detector
from avp_sumo.behaviour.fsm import BehaviourLogic
from avp_sumo.behaviour.sensing import SensorModel
from avp_sumo.behaviour.testworld import LANE, make_plan, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.metrics import clearances, footprint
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


def fastest(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    """Smallest wall time (s) of ``repeat`` calls of ``fn``, and its (last) result."""
    best, out = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--repeat", type=int, default=3, help="calls per step; the fastest counts")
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
        t_sense, t_det, t_both, t_clear, t_logic, seen, near_n = [], [], [], [], [], [], []
        for k in range(args.steps):
            w = worlds[k % len(worlds)]
            ego_x = 5.0 + (k % 160) * 0.5
            ego = VehicleState(ego_x, -0.5 * LANE, 0.0, 2.0)
            i = plan.path.project(ego.x, ego.y)
            s_i = float(plan.path.s[i])
            dt_s, p = fastest(lambda w=w, ego=ego, m=sensors: m.perceive(ego, w), args.repeat)
            dt_d, _ = fastest(lambda p=p, ego=ego, k=k, i=i, s_i=s_i, d=det:
                              d.detect(0.5 * k, ego, p, plan.path, s_i, i), args.repeat)
            near = np.nonzero((np.abs(w.x - ego.x) < 15.0) & (np.abs(w.y - ego.y) < 15.0))[0]
            dt_c, _ = fastest(lambda w=w, ego=ego, near=near: clearances(
                footprint(ego.x, ego.y, ego.theta, veh), w.x[near], w.y[near], w.heading[near], w.length[near],
                w.width[near]), args.repeat)
            logic._need_global_projection = True  # the ego jumps around in this benchmark
            t2 = time.perf_counter()
            logic.step(0.5 * k, ego, w)
            t3 = time.perf_counter()
            t_sense.append(dt_s)
            t_det.append(dt_d)
            t_both.append(dt_s + dt_d)
            t_clear.append(dt_c)
            t_logic.append(t3 - t2)
            seen.append(len(p))
            near_n.append(near.size)
        print(f"N = {n:3d} vehicles (visible: median {int(np.median(seen))}, max {max(seen)}; "
              f"in the ±15 m box: median {int(np.median(near_n))})")
        print(f"  sensing               {stats(t_sense)}")
        print(f"  detections            {stats(t_det)}")
        print(f"  sensing + detections  {stats(t_both)}")
        print(f"  clearances            {stats(t_clear)}")
        print(f"  BehaviourLogic.step   {stats(t_logic)}")


if __name__ == "__main__":
    main()
