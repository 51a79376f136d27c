"""SUMO persons in the world snapshot (headless libsumo): make-lot --pedestrians walkers, and a person
placed between SUMO's parked cars that the AVP's sensors see only once it steps out.

One libsumo simulation per process: each case runs in a fresh spawned process.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
import xml.etree.ElementTree as ET
from pathlib import Path

from avp_sumo.infrastructure.lotgen import LotParams, lot_layout, make_lot


def _walkers(sumocfg: str, steps: int) -> dict[str, object]:
    import libsumo as conn
    import numpy as np

    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action", "warn"])
    try:
        br = SumoBridge(conn, 3.6)
        seen: set[str] = set()
        arrived = 0
        max_lane_offset = 0.0
        sizes: set[tuple[float, float]] = set()
        merged_ok = True
        for _ in range(steps):
            conn.simulationStep()
            br.update_membership()
            arrived += conn.simulation.getArrivedPersonNumber()
            ps = br.persons()
            if not len(ps):
                continue
            assert ps.person.all() and not ps.parked.any()
            seen.update(ps.ids)
            sizes.update((round(float(a), 3), round(float(b), 3)) for a, b in zip(ps.length, ps.width, strict=True))
            for i, pid in enumerate(ps.ids):
                lane = conn.person.getLaneID(pid)
                if not lane:
                    continue
                d = _dist_to_polyline(np.array(conn.lane.getShape(lane)), float(ps.x[i]), float(ps.y[i]))
                max_lane_offset = max(max_lane_offset, d)
            m = br.snapshot().merged(ps)
            merged_ok &= m.n_persons == len(ps) and len(m) == len(ps) + len(br.snapshot())
        return {"seen": sorted(seen), "arrived": arrived, "sizes": sorted(sizes), "max_lane_offset": max_lane_offset,
                "merged_ok": merged_ok}
    finally:
        conn.close()


def _dist_to_polyline(shp, x: float, y: float) -> float:
    import numpy as np

    a, b = shp[:-1], shp[1:]
    ab = b - a
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / np.maximum((ab ** 2).sum(1), 1e-12), 0, 1)
    q = a + t[:, None] * ab
    return float(np.min(np.hypot(q[:, 0] - x, q[:, 1] - y)))


def _step_out(sumocfg: str, gap_x: float, front_y: float, lane_y: float) -> dict[str, object]:
    import libsumo as conn

    from avp_sumo.behaviour.config import SensorConfig
    from avp_sumo.behaviour.sensing import SensorModel
    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action", "warn"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        conn.person.add("walker", "n1_0_n1_1", 5.0)
        conn.person.appendWaitingStage("walker", 1000.0)
        for _ in range(4):  # the parked cars are inserted at t = 0
            conn.simulationStep()
            br.update_membership()
        sensors = SensorModel(SensorConfig(), veh)
        ego = VehicleState(gap_x - 14.0, lane_y, 0.0, 2.0)  # 14 m before the gap, in the eastbound lane
        first_seen_y = None
        # the person walks out of the gap between two parked cars (towards the road), 0.25 m a step
        for k in range(40):
            y = front_y - 5.0 + 0.25 * k if front_y < lane_y else front_y + 5.0 - 0.25 * k
            br.place_person("walker", gap_x, y, math.pi / 2 if front_y < lane_y else -math.pi / 2)
            conn.simulationStep()
            br.update_membership()
            world = br.snapshot().merged(br.persons())
            p = sensors.perceive(ego, world)
            k_seen = p.find("walker")
            if k_seen is not None:
                assert bool(p.person[k_seen])
                first_seen_y = float(world.y[world.index("walker")])
                break
        parked = int(br.snapshot().parked.sum())
        return {"first_seen_y": first_seen_y, "parked": parked}
    finally:
        conn.close()


def _run(fn, *args):
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        return ex.submit(fn, *args).result(timeout=180)


def test_make_lot_pedestrians_walk_on_the_lot_and_reach_their_ends(tmp_path: Path) -> None:
    files = make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.3, seed=5, pedestrians_per_hour=600.0,
                               duration=120.0), tmp_path, "lot")
    persons = ET.parse(files.rou).getroot().findall("person")
    assert len(persons) >= 5
    r = _run(_walkers, str(files.sumocfg), 700)
    assert set(r["seen"]) == {p.get("id") for p in persons}
    assert r["arrived"] == len(persons)  # every walker got where it was going
    assert r["sizes"] == [(0.215, 0.478)]  # SUMO's default pedestrian
    assert r["max_lane_offset"] < 2.0  # they walk on the lot's lanes (lateral spread on a 3.2 m lane)
    assert r["merged_ok"]


def test_person_stepping_out_between_sumo_parked_cars_is_seen_late(tmp_path: Path) -> None:
    p = LotParams(aisles=3, cross_aisles=3, occupancy=1.0, seed=2)
    files = make_lot(p, tmp_path, "lot")
    area = lot_layout(p).area("pa_n1_0_n1_1")  # the bays beside the eastbound lane of the middle row
    sp = sorted(area.spaces, key=lambda s: s.x)
    gap_x = 0.5 * (sp[2].x + sp[3].x)  # between the third and the fourth bay
    lane_y = p.entry * p.spacing - 0.5 * p.lane_width
    # the bays' edge next to the road: the parked cars' noses/tails are within the bay length beyond it
    front_y = lane_y - 0.5 * p.lane_width if area.south else lane_y + 0.5 * p.lane_width
    r = _run(_step_out, str(files.sumocfg), gap_x, front_y, lane_y)
    assert r["parked"] > 10
    assert r["first_seen_y"] is not None
    # hidden among the parked cars until it is at most 0.8 m from the bays' edge
    assert abs(r["first_seen_y"] - front_y) < 0.8 + 0.25, r
