"""The behavioural logic with pedestrians: it stops for a person crossing or stepping out between
parked cars, follows one walking ahead, and never takes a person for a jam (scripted ego motion)."""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.behaviour.testworld import LANE, Mover, Parked, TestWorld, make_plan, run, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.metrics import footprint
from avp_sumo.pedestrians import PedestrianMetrics

VEH = VehicleConfig()
W = WeightTable()
LANE_Y = -0.5 * LANE
P_LEN, P_WID = 0.215, 0.478
WALK = 1.3  # m/s


def logic(**kw: object) -> BehaviourLogic:
    return BehaviourLogic(BehaviourConfig(**kw), SensorConfig(), VEH, W)  # type: ignore[arg-type]


def person(pid: str, pts: list[tuple[float, float]], speed: float = WALK, t_start: float = 0.0,
           vanish: bool = True) -> Mover:
    return Mover(pid, np.array(pts, dtype=float), speed, t_start=t_start, vanish=vanish, length=P_LEN,
                 width=P_WID, person=True)


def clearance_trace(tr, world: TestWorld) -> PedestrianMetrics:
    pm = PedestrianMetrics()
    for t, st in zip(tr.t, tr.states, strict=True):
        pm.update(footprint(st.x, st.y, st.theta, VEH), world.snapshot(t))
    return pm


def numbers(bl: BehaviourLogic) -> list[int]:
    return [r.number for r in bl.transitions]


def test_person_crossing_in_front_stops_the_ego_then_it_drives_on() -> None:
    bl = logic()
    walker = person("ped", [(22.0, -7.0), (22.0, 9.0)], t_start=3.0)
    world = TestWorld([walker])
    tr = run(bl, world, make_plan(straight(0.0, LANE_Y, 0.0, 120.0)), VehicleState(0.0, LANE_Y, 0.0, 2.5), 30.0)
    assert numbers(bl)[:2] == [5, 6], bl.transitions
    assert bl.transitions[0].reason == "close-range obstacle on the path"
    assert 7 not in numbers(bl)  # never a jam / re-plan for a person
    pm = clearance_trace(tr, world)
    assert pm.collisions == 0 and pm.min_clearance > 1.0, pm.summary()
    assert tr.states[-1].x > 40.0  # it went on after the person had crossed


def test_person_stepping_out_between_parked_cars_is_seen_late_and_the_ego_stops() -> None:
    bl = logic()
    # cars parked nose-in north of the two-lane aisle (fronts 0.25 m beyond the far lane's edge,
    # y = 3.45 m), a person walks out of the gap between two of them across the aisle
    front = LANE + 0.25
    row = [Parked(f"c{i}", x, front + 2.25, math.pi / 2) for i, x in enumerate(np.arange(10.0, 60.0, 2.5))]
    gap_x = 10.0 + 2.5 * 8 + 1.25
    walker = person("ped", [(gap_x, front + 4.0), (gap_x, -8.0)], speed=1.0, t_start=4.0)
    world = TestWorld([*row, walker])
    tr = run(bl, world, make_plan(straight(0.0, LANE_Y, 0.0, 120.0)), VehicleState(0.0, LANE_Y, 0.0, 2.5), 40.0)
    seen = [d.t for d in tr.decisions if d.detections is not None and d.detections.perception is not None
            and d.detections.perception.find("ped") is not None]
    assert seen
    t_seen = seen[0]
    # hidden by the parked cars until the person is (nearly) out of the row (the first time it is
    # seen it stands at most 0.6 m inside it), though in full view of the ego's sensors otherwise
    assert walker.state(t_seen)[1] < front + 0.6, walker.state(t_seen)
    open_tr = run(logic(), TestWorld([walker]), make_plan(straight(0.0, LANE_Y, 0.0, 120.0)),
                  VehicleState(0.0, LANE_Y, 0.0, 2.5), 5.0)
    assert open_tr.decisions[0].detections.perception.find("ped") is not None
    # it stops (yields) before the person reaches the ego's lane (y < 0)
    assert numbers(bl)[:2] == [5, 6]
    assert walker.state(bl.transitions[0].t)[1] > 0.0
    assert 7 not in numbers(bl)
    pm = clearance_trace(tr, world)
    assert pm.collisions == 0 and pm.min_clearance > 0.5, pm.summary()


def test_person_walking_ahead_along_the_aisle_is_followed_not_overtaken() -> None:
    bl = logic()
    walker = person("ped", [(15.0, LANE_Y), (200.0, LANE_Y)], speed=1.2, vanish=False)
    world = TestWorld([walker])
    tr = run(bl, world, make_plan(straight(0.0, LANE_Y, 0.0, 150.0)), VehicleState(0.0, LANE_Y, 0.0, 2.5), 40.0)
    modes = set(tr.modes)
    assert Mode.ACC in modes and Mode.PATH_RECOMPUTATION not in modes
    assert 7 not in numbers(bl)
    pm = clearance_trace(tr, world)
    assert pm.collisions == 0 and pm.min_clearance > 1.5, pm.summary()
    # at walking pace behind the person at the end
    assert abs(tr.states[-1].v - 1.2) < 0.3


def test_person_standing_on_the_path_stops_the_ego_but_never_becomes_a_jam() -> None:
    bl = logic(jam_time=3.0)
    world = TestWorld([Parked("ped", 20.0, LANE_Y, math.pi / 2, parked=False, length=P_LEN, width=P_WID,
                              person=True)])
    tr = run(bl, world, make_plan(straight(0.0, LANE_Y, 0.0, 120.0)), VehicleState(0.0, LANE_Y, 0.0, 2.5), 30.0)
    assert numbers(bl) == [5]
    assert all(d.replan_request is None for d in tr.decisions)
    pm = clearance_trace(tr, world)
    assert pm.collisions == 0 and pm.min_clearance > 1.0
