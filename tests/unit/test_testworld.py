"""The small world simulator, and closed-loop runs of the behavioural logic with the MPC."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.behaviour.testworld import (
    LANE,
    Mover,
    MpcDriver,
    Parked,
    ScriptedDriver,
    TestWorld,
    Trace,
    arc,
    chain,
    junction_scenario,
    make_plan,
    run,
    straight,
)
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import rectangle_corners, rectangles_overlap

VEH = VehicleConfig()
LANE_Y = -0.5 * LANE


def test_mover_follows_its_polyline_with_stops_and_vanishes() -> None:
    m = Mover("m", np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]]), 2.0, t_start=1.0, stops=((3.0, 5.0),),
              vanish=True)
    assert m.state(0.0) == (0.0, 0.0, 0.0, 0.0)
    x, y, h, v = m.state(2.0)
    assert (x, y, h, v) == pytest.approx((2.0, 0.0, 0.0, 2.0))
    x, y, h, v = m.state(4.0)  # standing since t = 3 at x = 4
    assert (x, v) == pytest.approx((4.0, 0.0))
    x, y, h, v = m.state(9.0)  # moved 2 + 4 s -> 12 m: 2 m up the second leg
    assert (x, y, h, v) == pytest.approx((10.0, 2.0, math.pi / 2, 2.0))
    assert m.state(20.0) is None


def test_snapshot_contains_every_actor() -> None:
    w = TestWorld([Parked("p", 1.0, 2.0, 0.5), Mover("m", np.array([[0.0, 0.0], [5.0, 0.0]]), 1.0)])
    s = w.snapshot(1.0)
    assert s.ids == ("p", "m")
    assert s.parked.tolist() == [True, False]
    assert s.x.tolist() == pytest.approx([1.0, 1.0]) and s.speed.tolist() == pytest.approx([0.0, 1.0])
    assert len(TestWorld([]).snapshot(0.0)) == 0


def test_hand_built_paths_are_continuous() -> None:
    p = chain([straight(0.0, 0.0, 0.0, 10.0), arc(10.0, 0.0, 0.0, 6.0, math.pi / 2),
               straight(16.0, 6.0, math.pi / 2, 10.0)])
    steps = np.hypot(np.diff(p.x), np.diff(p.y))
    assert steps.max() < 0.3
    assert p.end.x == pytest.approx(16.0) and p.end.y == pytest.approx(16.0)
    assert np.abs(np.diff(p.heading)).max() < 0.05
    for turn in ("left", "right", "straight"):
        sc = junction_scenario(turn)
        jc = sc.plan.junctions[0]
        assert 0.0 < jc.s_entry < jc.s_exit < sc.plan.path.length


def test_scripted_driver_stays_on_the_path() -> None:
    plan = make_plan(chain([straight(0.0, 0.0, 0.0, 20.0), arc(20.0, 0.0, 0.0, 8.0, math.pi / 2)]))
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, WeightTable())
    tr = run(bl, TestWorld([]), plan, VehicleState(0.0, 0.0, 0.0, 1.0), 20.0, driver=ScriptedDriver(VEH))
    for s in tr.states:
        i = plan.path.project(s.x, s.y)
        assert math.hypot(s.x - plan.path.x[i], s.y - plan.path.y[i]) < 0.2


# -- closed loop with the MPC ------------------------------------------------------------------------


def _collisions(tr: Trace, world: TestWorld) -> list[float]:
    bad = []
    for t, s in zip(tr.t, tr.states, strict=True):
        cx = s.x + VEH.rear_to_centre * math.cos(s.theta)
        cy = s.y + VEH.rear_to_centre * math.sin(s.theta)
        ego = rectangle_corners(cx, cy, s.theta, VEH.length, VEH.width)
        snap = world.snapshot(t)
        for k in range(len(snap)):
            other = rectangle_corners(snap.x[k], snap.y[k], snap.heading[k], snap.length[k], snap.width[k])
            if rectangles_overlap(ego, other):
                bad.append(t)
    return bad


@pytest.fixture(scope="module")
def mpc_driver_factory():
    pytest.importorskip("casadi")
    try:
        MpcDriver(VEH)
    except ImportError as exc:  # the MPC is not available in this checkout
        pytest.skip(f"MPC not available: {exc}")
    return lambda: MpcDriver(VEH)


def test_closed_loop_mandatory_stop_waits_for_the_crossing_vehicle(mpc_driver_factory) -> None:
    sc = junction_scenario("straight", stop=True)
    cross = Mover("C", np.array([[-0.5 * LANE, 45.0], [-0.5 * LANE, -60.0]]), 2.5)
    world = TestWorld([cross])
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, WeightTable())
    drv = mpc_driver_factory()
    tr = run(bl, world, sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 45.0, driver=drv)
    assert [r.number for r in bl.transitions] == [2, 1]
    t = np.array(tr.t)
    t1 = bl.transitions[1].t
    front = np.array([s.x for s in tr.states]) + VEH.rear_to_front_bumper
    v = np.abs(tr.speeds())
    cy_t = np.array([cross.state(tt)[1] for tt in t])
    in_box = np.abs(cy_t) < sc.half + 2.25  # ground truth: the crossing car's footprint overlaps the box
    assert np.all(front[t < t1] < -sc.half), "never entered the box before release"
    assert np.any((v < 0.1) & (t < t1)), "came to a stop (v < 0.1 m/s)"
    assert in_box.any() and np.all(v[in_box] < 0.1), "stood still while the crossing car was inside"
    assert any(d.detections.crossing for d in tr.decisions)
    # released after the crossing vehicle had left the box
    cy = cross.state(t1)[1]
    assert cy + 2.25 < -sc.half
    assert not _collisions(tr, world)
    assert front[-1] > sc.half
    assert sum(r.fallback for r in drv.results) <= 2


def test_closed_loop_left_turn_yields_to_oncoming_then_proceeds(mpc_driver_factory) -> None:
    sc = junction_scenario("left")
    oncoming = Mover("O", np.array([[50.0, 0.5 * LANE], [-80.0, 0.5 * LANE]]), 2.5)
    world = TestWorld([oncoming])
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, WeightTable())
    drv = mpc_driver_factory()
    tr = run(bl, world, sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 50.0, driver=drv)
    assert [r.number for r in bl.transitions][:2] == [2, 1]
    t1 = bl.transitions[1].t
    t = np.array(tr.t)
    v = np.abs(tr.speeds())
    front = np.array([s.x for s in tr.states]) + VEH.rear_to_front_bumper
    assert np.any(v[t < t1] < 0.1), "yielded"
    assert np.all(front[t < t1] < -sc.half + 0.2), "waited without invading the intersection"
    assert oncoming.state(t1)[0] < -sc.half, "released after the oncoming car had passed"
    assert not _collisions(tr, world)
    assert tr.states[-1].y > 20.0, "turned left and went on"


def test_closed_loop_leader_is_followed_not_taken_for_a_jam(mpc_driver_factory) -> None:
    plan = make_plan(straight(0.0, LANE_Y, 0.0, 200.0))
    lead = Mover("L", np.array([[18.0, LANE_Y], [400.0, LANE_Y]]), 2.0, stops=((8.0, 11.0), (20.0, 23.0)))
    world = TestWorld([lead])
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, WeightTable())
    drv = mpc_driver_factory()
    tr = run(bl, world, plan, VehicleState(0.0, LANE_Y, 0.0, 2.0), 35.0, driver=drv)
    assert [r.number for r in bl.transitions] == [3]
    assert all(d.mode is Mode.ACC and d.replan_request is None for d in tr.decisions)
    gaps = np.array([d.leader[0] for d in tr.decisions if d.leader is not None])
    assert gaps.min() > 1.0
    assert not _collisions(tr, world)
    assert tr.states[-1].x > 40.0


def test_closed_loop_jam_backward_connection_then_new_path(mpc_driver_factory) -> None:
    """5 → 7 → (global-in-the-loop stand-in) → backward connection at −1 m/s → 8 → on along the new path."""
    world = TestWorld([Parked("J1", 40.0, LANE_Y, 0.0, parked=False),
                       Parked("J2", 40.0, -LANE_Y, math.pi, parked=False)])
    bl = BehaviourLogic(BehaviourConfig(jam_time=1.0), SensorConfig(), VEH, WeightTable())

    def replanner(d, ego):
        back = straight(ego.x, ego.y, 0.0, 8.0, direction=-1)
        e = back.end
        turn = arc(e.x, e.y, 0.0, 8.0, math.pi / 2)
        return make_plan(chain([back, turn, straight(e.x + 8.0, e.y + 8.0, math.pi / 2, 30.0)]),
                         connection_s=back.length)

    drv = mpc_driver_factory()
    tr = run(bl, world, make_plan(straight(0.0, LANE_Y, 0.0, 150.0)), VehicleState(0.0, LANE_Y, 0.0, 2.5), 40.0,
             driver=drv, replanner=replanner)
    assert [r.number for r in bl.transitions] == [5, 7, 8]
    conn = [(d, s) for d, s in zip(tr.decisions, tr.states, strict=True)
            if d.mode is Mode.PATH_RECOMPUTATION and d.replan_request is None]
    assert any(d.v_des == -1.0 for d, _ in conn) and min(s.v for _, s in conn) < -0.8
    assert not _collisions(tr, world)
    assert tr.states[-1].y > 20.0, "left along the new path after the connection"
