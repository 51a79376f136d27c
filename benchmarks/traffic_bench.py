"""Per-step cost of the traffic-yielding and pedestrian reads of the SUMO bridge (headless libsumo).

On a generated 4 × 4 lot with background arrivals and pedestrians, after a warm-up of
``--warmup`` s: a 35 m reverse corridor across the middle junction (like ego1's backward-turn
connection in the paper scenario). Prints median and p99 (ms) of ``SumoBridge.corridor_lanes``
(corridor → covered lane intervals), ``SumoBridge.hold_traffic`` (the whole per-step call: lane
mapping, driving distances of the nearby SUMO cars, speed caps), ``SumoBridge.persons`` and
``WorldSnapshot.merged`` of vehicles and persons, each over ``--steps`` simulation steps.

    PYTHONPATH=. python benchmarks/traffic_bench.py [--steps 200] [--warmup 120]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from avp_sumo.config import VehicleConfig
from avp_sumo.corridor import corridor_half_width, corridor_points
from avp_sumo.infrastructure.lotgen import LotParams, make_lot
from avp_sumo.planning.path import Path


def _ms(xs: list[float]) -> str:
    a = np.array(xs) * 1e3
    return f"median {np.median(a):.3f} ms, p99 {np.percentile(a, 99):.3f} ms"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--warmup", type=float, default=120.0)
    args = ap.parse_args()
    import libsumo as conn

    from avp_sumo.sumo.bridge import SumoBridge

    veh = VehicleConfig()
    with tempfile.TemporaryDirectory() as d:
        files = make_lot(LotParams(occupancy=0.6, seed=3, arrivals_per_hour=600.0, pedestrians_per_hour=600.0,
                                   duration=args.warmup + args.steps), d, "lot")
        conn.start(["sumo", "-c", str(files.sumocfg), "--step-length", "0.5", "--no-step-log", "true",
                    "--collision.action", "warn", "--time-to-teleport", "-1", "--no-warnings", "true"])
        try:
            br = SumoBridge(conn, veh.rear_to_front_bumper)
            while br.time() < args.warmup:
                conn.simulationStep()
                br.update_membership()
            nx, ny = conn.junction.getPosition("n1_1")
            # 35 m backwards from 15 m east of the junction, through it, westwards
            s = np.linspace(0.0, 35.0, 141)
            path = Path(nx + 15.0 - s, np.full_like(s, ny - 1.6), np.zeros_like(s), np.zeros_like(s),
                        -np.ones_like(s), s)
            pts = corridor_points(path, 0.0, 35.0, veh)
            hw = corridor_half_width(veh)
            t_lanes, t_hold, t_pers, t_merge, held, persons, cars = [], [], [], [], [], [], []
            for _ in range(args.steps):
                conn.simulationStep()
                br.update_membership()
                t0 = time.perf_counter()
                br.corridor_lanes(pts, hw)
                t1 = time.perf_counter()
                h = br.hold_traffic({"avp": (pts, hw)})
                t2 = time.perf_counter()
                ps = br.persons()
                t3 = time.perf_counter()
                snap = br.snapshot()
                t4 = time.perf_counter()
                snap.merged(ps)
                t5 = time.perf_counter()
                t_lanes.append(t1 - t0)
                t_hold.append(t2 - t1)
                t_pers.append(t3 - t2)
                t_merge.append(t5 - t4)
                held.append(len(h))
                persons.append(len(ps))
                cars.append(len(snap))
            br.hold_traffic({})
        finally:
            conn.close()
    print(f"lot: 4 x 4, {int(np.mean(cars))} vehicles (parked included), {np.mean(persons):.1f} persons on average; "
          f"corridor {len(pts)} points, cars held per step: mean {np.mean(held):.1f}, max {max(held)}")
    print(f"corridor_lanes          {_ms(t_lanes)}")
    print(f"hold_traffic (per step) {_ms(t_hold)}")
    print(f"persons()               {_ms(t_pers)}")
    print(f"merged(vehicles, persons) {_ms(t_merge)}")


if __name__ == "__main__":
    main()
