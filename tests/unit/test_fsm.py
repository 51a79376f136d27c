"""The FSM of Fig. 3: one test per Table I transition (1-8), with scripted ego motion."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.fsm import TRANSITIONS, BehaviourLogic, Decision, Mode, junction_stop_s
from avp_sumo.behaviour.testworld import (
    LANE,
    Mover,
    Parked,
    TestWorld,
    chain,
    junction_scenario,
    make_plan,
    run,
    straight,
)
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import MpcReference, VehicleState

VEH = VehicleConfig()
W = WeightTable()
LANE_Y = -0.5 * LANE


def logic(**kw: object) -> BehaviourLogic:
    return BehaviourLogic(BehaviourConfig(**kw), SensorConfig(), VEH, W)  # type: ignore[arg-type]


def aisle(length: float = 150.0):
    return make_plan(straight(0.0, LANE_Y, 0.0, length))


def numbers(bl: BehaviourLogic) -> list[int]:
    return [r.number for r in bl.transitions]


def test_transition_table_is_exactly_fig3() -> None:
    rows = {(t.src, t.dst, t.number) for t in TRANSITIONS if t.number <= 8}
    n, a, s, p, r = Mode.NOMINAL, Mode.ACC, Mode.STOP, Mode.PRECEDENCE, Mode.PATH_RECOMPUTATION
    assert rows == {(p, n, 1), (n, p, 2), (n, a, 3), (a, n, 4), (n, s, 5), (a, s, 5), (s, n, 6), (s, r, 7),
                    (r, n, 8)}
    # the addition (issue 15): the minimal-risk stop from every mode (9) and back to it (10), tried first
    m = Mode.MINIMAL_RISK
    extra = {(t.src, t.dst, t.number) for t in TRANSITIONS if t.number > 8}
    assert extra == {(x, m, 9) for x in (n, a, s, p, r)} | {(m, x, 10) for x in (n, a, s, p, r)}
    for x in (n, a, s, p, r):
        assert next(t for t in TRANSITIONS if t.src is x).number == 9


# -- 3 and 4 ---------------------------------------------------------------------------------------


def test_3_leader_detection_engages_acc_and_stop_and_go_is_not_a_jam() -> None:
    bl = logic()
    lead = Mover("L", np.array([[20.0, LANE_Y], [400.0, LANE_Y]]), 2.0, stops=((10.0, 12.0), (25.0, 27.5)))
    tr = run(bl, TestWorld([lead]), aisle(200.0), VehicleState(0.0, LANE_Y, 0.0, 0.0), 40.0)
    assert numbers(bl) == [3]
    assert bl.transitions[0].src is Mode.NOMINAL and bl.transitions[0].dst is Mode.ACC
    assert all(d.mode is Mode.ACC for d in tr.decisions)
    assert all(d.weights == W.acc for d in tr.decisions)
    assert all(d.replan_request is None and d.detections.jam is None for d in tr.decisions)
    gaps = [d.leader[0] for d in tr.decisions if d.leader is not None]
    assert len(gaps) == len(tr.decisions) and min(gaps) > 1.0
    assert any(abs(s.v) < 0.1 for s in tr.states[25:]), "stop-and-go: the ego stood behind the stopped leader"


def test_4_absence_of_leader_returns_to_nominal() -> None:
    bl = logic(leader_lost_time=1.0)
    lead = Mover("L", np.array([[20.0, LANE_Y], [45.0, LANE_Y]]), 2.5, vanish=True)  # leaves the world at t = 10
    tr = run(bl, TestWorld([lead]), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.0), 20.0)
    assert numbers(bl) == [3, 4]
    t4 = bl.transitions[1].t
    assert 10.0 + 1.0 <= t4 <= 12.0
    assert tr.mode_sequence() == [Mode.ACC, Mode.NOMINAL]
    assert tr.decisions[-1].weights == W.nominal and tr.decisions[-1].leader is None


# -- 5 and 6 ---------------------------------------------------------------------------------------


def test_5_close_range_obstacle_stops_and_6_resumes_when_it_has_left() -> None:
    bl = logic(stop_clear_time=1.0)
    # a car pulls out of a bay across the aisle just ahead of the ego, then leaves to the north
    cross = Mover("C", np.array([[20.0, -8.0], [20.0, 30.0]]), 1.5, t_start=2.0)
    tr = run(bl, TestWorld([cross]), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 30.0)
    assert numbers(bl)[:2] == [5, 6]
    assert bl.transitions[0].reason == "close-range obstacle on the path"
    assert bl.transitions[1].reason == "no further on-path detection"
    stop = [d for d in tr.decisions if d.mode is Mode.STOP]
    assert stop and all(d.weights == W.stop and d.v_des == 0.0 and d.target is not None for d in stop)
    after = [d for d in tr.decisions if d.t >= bl.transitions[1].t]
    assert after[0].mode is Mode.NOMINAL and after[0].weights == W.nominal and after[0].v_des > 0
    # the ego never reached the crossing car's lane
    xs = np.array([s.x for s in tr.states])
    t = np.array(tr.t)
    inside = (t > 2.0) & (t < bl.transitions[1].t)
    assert np.all(xs[inside] + VEH.rear_to_front_bumper < 20.0 - 0.9)


def test_5_parking_leader_from_acc() -> None:
    bl = logic()
    # the leader drives ahead, then turns right into a bay south of the aisle and parks
    pts = np.array([[15.0, LANE_Y], [30.0, LANE_Y], [33.0, -3.5], [33.0, -8.0]])
    lead = Mover("L", pts, 1.0)  # slow enough (< v_parking) to count as parking while it turns in
    tr = run(bl, TestWorld([lead]), aisle(), VehicleState(0.0, LANE_Y, 0.0, 1.0), 40.0)
    assert numbers(bl)[:2] == [3, 5]
    assert bl.transitions[1].src is Mode.ACC and bl.transitions[1].reason == "parking leading vehicle"
    assert 6 in numbers(bl), "once parked in the bay the leader is off the path"
    assert Mode.PATH_RECOMPUTATION not in tr.modes


def test_5_jam_then_7_path_recomputation_with_request() -> None:
    bl = logic(jam_time=3.0)
    jam = [Parked("J1", 60.0, LANE_Y, 0.0, parked=False), Parked("J2", 61.0, -LANE_Y, math.pi, parked=False)]
    tr = run(bl, TestWorld(jam), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 60.0,
             until=lambda d, e: d.mode is Mode.PATH_RECOMPUTATION)
    assert numbers(bl) == [5, 7]
    assert bl.transitions[0].reason == "jam detection"
    last = tr.decisions[-1]
    assert tr.mode_sequence() == [Mode.NOMINAL, Mode.STOP, Mode.PATH_RECOMPUTATION]
    assert abs(tr.states[-1].v) < BehaviourConfig().v_stopped
    req = last.replan_request
    assert req is not None and req.jam.both_lanes
    assert req.x_jam == pytest.approx(60.5) and req.y_jam == pytest.approx(0.0)
    assert req.last_node == 0
    assert last.weights == W.jam_retro
    # the ego saw the obstacles standing for jam_time before calling it a jam
    first_seen = min(d.t for d in tr.decisions if d.detections.on_path)
    assert bl.transitions[0].t - first_seen >= 3.0 - 1e-9


def test_7_needs_the_ego_stopped() -> None:
    bl = logic(jam_time=0.5)
    jam = [Parked("J1", 30.0, LANE_Y, 0.0, parked=False)]
    tr = run(bl, TestWorld(jam), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 30.0,
             until=lambda d, e: d.mode is Mode.PATH_RECOMPUTATION)
    k = [i for i, d in enumerate(tr.decisions) if d.mode is Mode.STOP]
    assert k, "went through Stop"
    moving = [i for i in k if abs(tr.states[i].v) >= 0.1]
    assert moving, "the ego was still braking in Stop"
    assert numbers(bl) == [5, 7]
    assert abs(tr.states[-1].v) < 0.1


# -- 8 ---------------------------------------------------------------------------------------------


def _jam_world() -> TestWorld:
    return TestWorld([Parked("J1", 40.0, LANE_Y, 0.0, parked=False), Parked("J2", 40.0, -LANE_Y, math.pi,
                                                                            parked=False)])


def test_8_backward_connection_is_tracked_then_nominal() -> None:
    bl = logic(jam_time=1.0)
    seen: list[Decision] = []

    def replanner(d: Decision, ego: VehicleState):
        seen.append(d)
        back = straight(ego.x, ego.y, 0.0, 8.0, direction=-1)  # reverse 8 m, then a new path (west)
        e = back.end
        fwd = straight(e.x, e.y, 0.0, 30.0)
        return make_plan(chain([back, fwd]), connection_s=back.length)

    tr = run(bl, _jam_world(), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 80.0, replanner=replanner,
             until=lambda d, e: bl.transitions and bl.transitions[-1].number == 8)
    assert numbers(bl) == [5, 7, 8]
    assert bl.transitions[-1].reason == "connection manoeuvre tracked"
    assert len(seen) == 1
    conn = [d for d in tr.decisions if d.mode is Mode.PATH_RECOMPUTATION and d.replan_request is None]
    # Table II's Jam retro column (forward runs: with the connection speed-tracking weight)
    q4 = BehaviourConfig().connection_q4
    assert conn and all(d.weights == (W.jam_retro if d.v_des <= 0 else replace(W.jam_retro, Q4=max(W.jam_retro.Q4, q4)))
                        for d in conn)
    assert any(d.v_des == -1.0 for d in conn)
    assert conn[-1].v_des == 0.0
    assert min(s.v for s in tr.states) < -0.5, "the ego really reversed"
    assert tr.decisions[-1].mode is Mode.NOMINAL and tr.decisions[-1].weights == W.nominal


def test_8_without_connection_returns_at_once() -> None:
    bl = logic(jam_time=1.0)

    def replanner(d: Decision, ego: VehicleState):
        return make_plan(straight(ego.x, ego.y, math.pi / 2, 30.0))

    tr = run(bl, _jam_world(), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 60.0, replanner=replanner,
             until=lambda d, e: bl.transitions and bl.transitions[-1].number == 8)
    assert numbers(bl) == [5, 7, 8]
    t7, t8 = bl.transitions[1].t, bl.transitions[2].t
    assert t8 - t7 <= 0.5 + 1e-9
    assert bl.transitions[-1].reason == "no connection manoeuvre"
    assert tr.decisions[-1].mode is Mode.NOMINAL


def test_failed_replan_repeats_the_request() -> None:
    bl = logic(jam_time=1.0, replan_retry_time=2.0)
    calls: list[float] = []

    def replanner(d: Decision, ego: VehicleState):
        calls.append(d.t)
        return None

    run(bl, _jam_world(), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 50.0, replanner=replanner)
    # no route: the current one is kept (8), the jam stops the car again (5, 7) and the planner is
    # asked again once replan_retry_time has passed, not before
    assert len(calls) >= 2 and all(b - a >= 2.0 for a, b in zip(calls[:-1], calls[1:], strict=True)), calls
    assert numbers(bl)[:5] == [5, 7, 8, 5, 7]


# -- 2 and 1 ---------------------------------------------------------------------------------------


def _stop_front_x(sc, bl: BehaviourLogic) -> float:
    s = junction_stop_s(sc.plan.path, sc.plan.junctions[0], VEH, bl.cfg.stop_line_margin)
    return float(np.interp(s, sc.plan.path.s, sc.plan.path.x)) + VEH.rear_to_front_bumper


def test_2_and_1_mandatory_stop_waits_for_the_crossing_vehicle() -> None:
    sc = junction_scenario("straight", stop=True)
    bl = logic()
    cross = Mover("C", np.array([[-0.5 * LANE, 45.0], [-0.5 * LANE, -60.0]]), 2.5)  # southbound through the box
    tr = run(bl, TestWorld([cross]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 45.0)
    assert numbers(bl) == [2, 1]
    assert bl.transitions[0].reason == "next route node is a precedence node"
    prec = [d for d in tr.decisions if d.mode is Mode.PRECEDENCE]
    assert all(d.precedence_type == 1 and d.weights == W.precedence and d.target is not None for d in prec)
    xs = np.array([s.x for s in tr.states]) + VEH.rear_to_front_bumper
    t = np.array(tr.t)
    t1 = bl.transitions[1].t
    # stood still before the box while the crossing vehicle was inside it
    in_area = np.array([bool(d.detections.crossing) for d in tr.decisions])
    assert in_area.any()
    v = np.abs(tr.speeds())
    assert np.all(xs[t < t1] < -sc.half)
    assert np.any((v < 0.1) & in_area)
    assert np.all(v[in_area & (t > 16.0) & (t < t1)] < 0.1)
    assert not in_area[(t >= t1 - 1.0) & (t <= t1)].any()
    # stopped close to the visibility pose: front bumper within 1 m of the margin line
    assert np.min(np.abs(xs[v < 0.1] - _stop_front_x(sc, bl))) < 1.0
    assert tr.decisions[-1].mode is Mode.NOMINAL and xs[-1] > sc.half


def test_2_mandatory_stop_even_when_the_junction_is_empty() -> None:
    sc = junction_scenario("straight", stop=True)
    bl = logic()
    tr = run(bl, TestWorld([]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 40.0)
    assert numbers(bl) == [2, 1]
    t1 = bl.transitions[1].t
    v = np.abs(tr.speeds())
    t = np.array(tr.t)
    assert np.any(v[t <= t1] < 0.1), "the ego came to a full stop before release"


def test_2_and_1_left_turn_yields_to_oncoming_then_proceeds() -> None:
    sc = junction_scenario("left")
    bl = logic()
    oncoming = Mover("O", np.array([[50.0, 0.5 * LANE], [-80.0, 0.5 * LANE]]), 2.5)  # westbound, opposite lane
    tr = run(bl, TestWorld([oncoming]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 60.0)
    assert numbers(bl)[:2] == [2, 1]
    assert bl.transitions[0].reason == "LH turn must be performed"
    prec = [d for d in tr.decisions if d.mode is Mode.PRECEDENCE]
    assert all(d.precedence_type == 2 and d.weights == W.precedence for d in prec)
    assert max(d.v_des for d in prec) <= BehaviourConfig().v_scan + 1e-9
    assert any(d.detections.oncoming for d in prec)
    v = np.abs(tr.speeds())
    t = np.array(tr.t)
    t1 = bl.transitions[1].t
    assert np.any(v[t < t1] < 0.1), "yielded: stopped before turning"
    xs = np.array([s.x for s in tr.states]) + VEH.rear_to_front_bumper
    assert np.all(xs[t < t1] < -sc.half + 0.05), "did not invade the intersection while yielding"
    # released only after the oncoming car passed the junction
    ox = oncoming.state(t1)[0]
    assert ox < 0.0
    assert 5 not in numbers(bl), "no conflict afterwards"
    assert tr.states[-1].y > 10.0


def test_2_left_turn_without_traffic_does_not_stop() -> None:
    sc = junction_scenario("left")
    bl = logic()
    tr = run(bl, TestWorld([]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 50.0)
    assert numbers(bl) == [2, 1]
    t = np.array(tr.t)
    assert np.all(np.abs(tr.speeds())[t <= bl.transitions[1].t + 5.0] > 0.5)


def test_right_turn_without_stop_flag_is_not_a_precedence_node() -> None:
    sc = junction_scenario("right")
    bl = logic()
    run(bl, TestWorld([]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 40.0)
    assert numbers(bl) == []


# -- outputs ----------------------------------------------------------------------------------------


def test_near_the_bay_nominal_sets_the_target_pose() -> None:
    plan = aisle(30.0)
    bl = logic(near_bay_distance=8.0)
    tr = run(bl, TestWorld([]), plan, VehicleState(0.0, LANE_Y, 0.0, 2.5), 25.0)
    far = [d for d, s in zip(tr.decisions, tr.states, strict=True) if 30.0 - s.x > 8.5]
    near = [d for d, s in zip(tr.decisions, tr.states, strict=True) if 30.0 - s.x < 7.5]
    assert far and near
    assert all(d.target is None and d.weights == W.nominal and d.v_des > 0 for d in far)
    for d, s in zip(tr.decisions, tr.states, strict=True):
        rem = 30.0 - s.x
        if rem < 7.5:  # braking profile to 0 at the proximity pose
            assert d.v_des <= math.sqrt(2.0 * bl.cfg.b_comf * max(rem, 0.0)) + 0.05
    assert near[-1].v_des == pytest.approx(0.0, abs=0.3)
    for d in near:
        assert d.target == pytest.approx((30.0, LANE_Y, 0.0))
        assert (d.weights.Q1, d.weights.Q2, d.weights.Q3) == (W.stop.Q1, W.stop.Q2, W.stop.Q3)
        assert d.weights.W_L == W.nominal.W_L
    assert abs(tr.states[-1].v) < 0.1 and tr.states[-1].x == pytest.approx(30.0, abs=0.3)


def test_long_range_standing_obstacle_lowers_v_des() -> None:
    bl = logic()
    obstacle = Parked("X", 50.0, LANE_Y, 0.0, parked=False)
    bl.set_plan(aisle(), 0.0)
    d = bl.step(0.0, VehicleState(0.0, LANE_Y, 0.0, 2.5), TestWorld([obstacle]).snapshot(0.0))
    assert d.mode is Mode.NOMINAL
    assert d.detections.long_range_obstacle is not None
    assert d.v_des == pytest.approx(BehaviourConfig().v_obstacle)


def test_decision_to_mpc_reference() -> None:
    bl = logic()
    bl.set_plan(aisle(), 0.0)
    world = TestWorld([Mover("L", np.array([[15.0, LANE_Y], [100.0, LANE_Y]]), 2.0), Parked("P", 10.0, -6.0, 0.0)])
    d = bl.step(0.0, VehicleState(0.0, LANE_Y, 0.0, 2.0), world.snapshot(0.0))
    ref = d.to_mpc_reference()
    assert isinstance(ref, MpcReference)
    assert d.mode is Mode.ACC and ref.weights == W.acc and ref.leader is not None
    assert ref.leader[0] == pytest.approx(15.0 - 2.25 - VEH.rear_to_front_bumper, abs=0.2)
    assert ref.leader[1] == pytest.approx(2.0)
    assert len(ref.obstacles) == 2 and ref.lane_width == pytest.approx(3.2)
    assert ref.path is d.path and ref.path_index == d.path_index


def test_step_before_set_plan_is_an_error() -> None:
    from avp_sumo.errors import AvpError

    with pytest.raises(AvpError, match="set_plan"):
        logic().step(0.0, VehicleState(0.0, 0.0, 0.0), TestWorld([]).snapshot(0.0))


def test_following_a_leader_through_a_stop_junction_still_stops() -> None:
    """The leader drives through the stop node: 4 (it no longer counts), 2, stop, 1, then ACC again."""
    sc = junction_scenario("straight", stop=True, approach=50.0)
    bl = logic()
    lead = Mover("L", np.array([[-40.0, LANE_Y], [200.0, LANE_Y]]), 2.5)
    tr = run(bl, TestWorld([lead]), sc.plan, VehicleState(-50.0, LANE_Y, 0.0, 2.5), 50.0)
    assert numbers(bl)[:4] == [3, 4, 2, 1]
    front = np.array([s.x for s in tr.states]) + VEH.rear_to_front_bumper
    t = np.array(tr.t)
    v = np.abs(tr.speeds())
    t1 = bl.transitions[3].t
    assert np.all(front[t < t1] < -sc.half)
    assert np.any(v[t < t1] < 0.1)
    assert 3 in numbers(bl)[4:], "picked the leader up again after the junction"


def test_t_junction_left_turn_with_stop_flag_is_type_1() -> None:
    sc = junction_scenario("left", stop=True, kind="t")
    assert not sc.plan.junctions[0].four_way
    bl = logic()
    tr = run(bl, TestWorld([]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 45.0)
    assert numbers(bl) == [2, 1]
    assert bl.transitions[0].reason == "next route node is a precedence node"
    assert {d.precedence_type for d in tr.decisions if d.mode is Mode.PRECEDENCE} == {1}
    t1 = bl.transitions[1].t
    assert np.any(np.abs(tr.speeds())[np.array(tr.t) < t1] < 0.1)


def test_parking_leader_that_stays_on_the_path_becomes_a_jam() -> None:
    bl = logic(jam_time_leader=6.0)
    # the leader starts turning into a bay, then stops half way, blocking the aisle
    lead = Mover("L", np.array([[15.0, LANE_Y], [30.0, LANE_Y], [32.0, -3.0]]), 1.0, stops=((16.0, 1e9),))
    tr = run(bl, TestWorld([lead]), aisle(), VehicleState(0.0, LANE_Y, 0.0, 1.0), 60.0,
             until=lambda d, e: d.mode is Mode.PATH_RECOMPUTATION)
    assert numbers(bl) == [3, 5, 7]
    assert tr.decisions[-1].replan_request is not None
    assert bl.transitions[1].reason == "parking leading vehicle"
    assert bl.transitions[2].t - 15.5 >= 6.0 - 1e-9  # last seen moving at t = 15.5


def test_config_validation_and_toml_keys() -> None:
    from avp_sumo.configtools import from_mapping
    from avp_sumo.errors import ConfigError

    cfg = from_mapping(BehaviourConfig, {"jam_time": 5, "jam_both_lanes": True, "mpc_max_obstacles": 4})
    assert cfg.jam_time == 5.0 and cfg.jam_both_lanes and cfg.mpc_max_obstacles == 4
    with pytest.raises(ConfigError, match="close_range"):
        BehaviourConfig(close_range=-1.0)
    with pytest.raises(ConfigError, match="v_stopped"):
        BehaviourConfig(v_stopped=0.5, v_still=0.3)
    with pytest.raises(ConfigError, match="unknown configuration key 'jam_tim'"):
        from_mapping(BehaviourConfig, {"jam_tim": 1.0})


def test_left_turn_yield_survives_sensor_noise_and_dropout() -> None:
    sc = junction_scenario("left")
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(noise_std=0.15, speed_noise_std=0.1, dropout=0.2, seed=11),
                        VEH, W)
    oncoming = Mover("O", np.array([[50.0, 0.5 * LANE], [-80.0, 0.5 * LANE]]), 2.5)
    tr = run(bl, TestWorld([oncoming]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 60.0)
    assert numbers(bl)[:2] == [2, 1]
    t1 = bl.transitions[1].t
    assert oncoming.state(t1)[0] < -sc.half, "not released while the oncoming car had yet to pass"
    assert 5 not in numbers(bl)
    assert tr.states[-1].y > 10.0


def test_nominal_speed_is_bounded_by_the_free_distance_to_what_stands_ahead() -> None:
    """v_des in Nominal/ACC/connection runs lets the car stop stop_standoff m short of what is on its
    path (after transition 8 it once drove off at cruise speed towards a queue 2 m ahead and through it)."""
    from avp_sumo.behaviour.detections import Detections, PathObject

    cfg = BehaviourConfig()
    bl = BehaviourLogic(cfg, SensorConfig(), VEH, W)

    def obj(gap: float, v: float) -> PathObject:
        return PathObject(0, "o", gap, gap, gap + 4.5, 0.0, v, abs(v), 0.0, 0.0, True, 0.0, 0.0)

    assert bl._free_speed(Detections(0.0, 0.0, 0)) == math.inf
    standing = bl._free_speed(Detections(0.0, 0.0, 0, on_path=(obj(2.3, 0.0),)))
    assert standing == pytest.approx(math.sqrt(2.0 * cfg.b_comf * 0.3))
    assert bl._free_speed(Detections(0.0, 0.0, 0, on_path=(obj(1.0, 0.0),))) == 0.0
    # a leader driving away allows its own speed; an oncoming one counts as standing
    assert bl._free_speed(Detections(0.0, 0.0, 0, on_path=(obj(2.0, 3.0),))) == pytest.approx(3.0)
    assert bl._free_speed(Detections(0.0, 0.0, 0, on_path=(obj(2.0, -3.0),))) == 0.0
    # the tightest object decides
    two = (obj(30.0, 0.0), obj(2.3, 0.0))
    assert bl._free_speed(Detections(0.0, 0.0, 0, on_path=two)) == pytest.approx(standing)


class _StuckInConnection:
    """Drives like the scripted driver, but does not move on a received connection (an MPC stall)."""

    def __init__(self, bl: BehaviourLogic) -> None:
        from avp_sumo.behaviour.testworld import ScriptedDriver

        self.bl = bl
        self.inner = ScriptedDriver(VEH)

    def reset(self, path, state) -> None:
        self.inner.reset(path, state)

    def advance(self, state: VehicleState, decision: Decision, dt: float) -> VehicleState:
        if decision.mode is Mode.PATH_RECOMPUTATION and decision.replan_request is None:
            return VehicleState(state.x, state.y, state.theta, 0.0)
        return self.inner.advance(state, decision, dt)


def _back_and_on(d: Decision, ego: VehicleState):
    back = straight(ego.x, ego.y, 0.0, 8.0, direction=-1)
    e = back.end
    return make_plan(chain([back, straight(e.x, e.y, 0.0, 30.0)]), connection_s=back.length)


def test_a_stalled_connection_is_planned_again_from_where_the_car_stands() -> None:
    cfg = BehaviourConfig(jam_time=1.0, stall_time=4.0)
    bl = BehaviourLogic(cfg, SensorConfig(), VEH, W)
    asked: list[float] = []
    stalled: list[bool] = []

    def replanner(d: Decision, ego: VehicleState):
        asked.append(d.t)
        assert d.replan_request is not None
        stalled.append(d.replan_request.stalled)
        return _back_and_on(d, ego)

    run(bl, _jam_world(), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 40.0, driver=_StuckInConnection(bl),
        replanner=replanner)
    assert len(asked) >= 3
    gaps = np.diff(asked)
    assert np.all(gaps >= cfg.stall_time - 1e-9) and np.all(gaps <= cfg.stall_time + 1.0 + 1e-9), gaps
    assert bl.mode is Mode.PATH_RECOMPUTATION
    # the jam's request first; then the stall's, marked (the agent may find that jam gone by then)
    assert stalled[0] is False and all(stalled[1:]), stalled


def test_precedence_never_targets_beyond_a_car_queued_before_the_stop_line() -> None:
    """A car stands in the junction box on the ego's lane, just past the stop line: the precedence
    target keeps the ego stop_standoff behind it (the stop pose itself pulled a car into it)."""
    sc = junction_scenario("straight", stop=True)
    bl = logic()
    # the ego follows it (ACC); it stops with its rear bumper 0.5 m into the box, the ego enters Precedence
    x_end = -sc.half + 0.5 + 2.25
    queued = Mover("Q", np.array([[-28.0, LANE_Y], [x_end, LANE_Y]]), 2.0)
    tr = run(bl, TestWorld([queued]), sc.plan, VehicleState(-40.0, LANE_Y, 0.0, 2.5), 30.0)
    assert any(d.mode is Mode.PRECEDENCE for d in tr.decisions)
    rear_q = x_end - 0.5 * queued.length
    for d, st in zip(tr.decisions, tr.states, strict=True):
        if d.mode is Mode.PRECEDENCE and d.target is not None:
            # target is a rear-axle pose: its front bumper stays stop_standoff behind the queued car
            # (or where the car is, when it is already closer)
            lim = max(rear_q - bl.cfg.stop_standoff, st.x + VEH.rear_to_front_bumper)
            assert d.target[0] + VEH.rear_to_front_bumper <= lim + 0.15, (d.t, d.target, st.x)  # sampling
        assert st.x + VEH.rear_to_front_bumper < rear_q  # never touches it


class _Stuck:
    """Does not move at all (an MPC that stays put)."""

    def reset(self, path, state) -> None:
        pass

    def advance(self, state: VehicleState, decision: Decision, dt: float) -> VehicleState:
        return VehicleState(state.x, state.y, state.theta, 0.0)


def test_nominal_standstill_with_nothing_ahead_raises_the_speed_weight() -> None:
    cfg = BehaviourConfig(restart_time=2.0)
    bl = BehaviourLogic(cfg, SensorConfig(), VEH, W)
    tr = run(bl, TestWorld([]), aisle(), VehicleState(0.0, LANE_Y, 0.0, 0.0), 6.0, driver=_Stuck())
    assert all(d.mode is Mode.NOMINAL and d.v_des > 0.3 for d in tr.decisions)
    boosted = [d.t for d in tr.decisions if d.weights.Q4 == cfg.connection_q4]
    assert boosted and min(boosted) >= cfg.restart_time - 1e-9
    assert all(d.weights == W.nominal for d in tr.decisions if d.t < cfg.restart_time)


def test_waiting_behind_a_standing_leader_keeps_table_ii_weights() -> None:
    cfg = BehaviourConfig(restart_time=2.0, jam_time=100.0, jam_time_leader=100.0)
    bl = BehaviourLogic(cfg, SensorConfig(), VEH, W)
    lead = Parked("L", 10.0, LANE_Y, 0.0, parked=False)  # 4.1 m ahead of the ego's front bumper
    tr = run(bl, TestWorld([lead]), aisle(), VehicleState(0.0, LANE_Y, 0.0, 0.0), 8.0, driver=_Stuck())
    assert not [d for d in tr.decisions if d.weights.Q4 == cfg.connection_q4 and d.mode is Mode.NOMINAL]


def test_a_connection_run_never_targets_beyond_what_stands_on_it() -> None:
    """Path re-computation with a forward connection: a car stands on the connection (here the jam
    itself, a connection straight on through it). The run's target (its end, 30 m on) was not bounded
    by the free distance, so the target-pose terms pulled the car into the standing one (issue 15:
    paper, noise 2 m / 30 deg, ego4 into ego3 standing in precedence); it stays stop_standoff behind."""
    bl = logic(jam_time=1.0)

    def replanner(d: Decision, ego: VehicleState):
        return make_plan(straight(ego.x, ego.y, 0.0, 60.0), connection_s=30.0)

    tr = run(bl, _jam_world(), aisle(), VehicleState(0.0, LANE_Y, 0.0, 2.5), 45.0, replanner=replanner)
    runs = [(d, st) for d, st in zip(tr.decisions, tr.states, strict=True)
            if d.mode is Mode.PATH_RECOMPUTATION and d.replan_request is None and d.target is not None]
    assert runs, "no connection run"
    rear_j = 40.0 - 2.25
    for d, st in runs:
        lim = max(rear_j - bl.cfg.stop_standoff, st.x + VEH.rear_to_front_bumper)
        assert d.target[0] + VEH.rear_to_front_bumper <= lim + 0.15, (d.t, d.target, st.x)
    # standing there, told to stand, with no room ahead: the decision holds the car (forward)
    held = [d for d, _ in runs if d.hold]
    assert held and all(d.hold == 1 and d.v_des == 0.0 for d in held)
    assert all(d.hold == 0 for d in tr.decisions if d.v_des != 0.0)
    # every decision with v_des = 0 forbids accelerating the car in its direction of travel (forward)
    assert all(d.brake == (1 if d.v_des == 0.0 else 0) for d in tr.decisions)


def test_a_held_car_is_not_set_in_motion_by_the_controller() -> None:
    """Decision.hold: the agent clips the controller's acceleration so that a car that stood rolls at
    most HOLD_SLACK on in the held direction (the potential terms pushed one at 1.2 m/s into the car
    standing ahead with v_des = 0), within the jerk bounds of (3); other directions pass."""
    from types import SimpleNamespace

    from avp_sumo.agent import HOLD_SLACK, AvpAgent
    from avp_sumo.config import AvpConfig
    from avp_sumo.control.interface import ControlResult

    cfg = AvpConfig()
    ts = cfg.mpc.ts

    def res(a: float) -> ControlResult:
        return ControlResult(a=a, w_delta=0.1, predicted=np.zeros((1, 5)), solve_time_s=0.0)

    me = SimpleNamespace(cfg=cfg, sensed=VehicleState(0.0, 0.0, 0.0, 0.0))
    clip = AvpAgent._hold_clip
    anchor = (0.0, 0.0, 1)
    small = res(0.1)  # 0.5 * 0.1 * 0.25 = 1.25 cm in one step: within the slack, unchanged
    assert clip(me, small, 1, anchor) is small  # type: ignore[arg-type]
    out = clip(me, res(0.8), 1, anchor)  # type: ignore[arg-type]
    assert 0.5 * out.a * ts * ts <= HOLD_SLACK + 1e-9 and out.w_delta == 0.1
    assert clip(me, res(0.8), -1, (0.0, 0.0, -1)).a == 0.8  # type: ignore[arg-type]  # forward is not held
    # rolled to the slack already: no more speed forward
    me.sensed = VehicleState(HOLD_SLACK, 0.0, 0.0, 0.0)
    assert clip(me, res(0.8), 1, anchor).a <= 0.0  # type: ignore[arg-type]
    # jerk bound: from a = +1 m/s² the acceleration can fall only by jerk_min * Ts in one step
    me.sensed = VehicleState(HOLD_SLACK, 0.0, 0.0, 0.0, 0.0, 1.0)
    lo = max(cfg.vehicle.a_min, 1.0 + cfg.vehicle.jerk_min * ts)
    assert clip(me, res(0.8), 1, anchor).a == pytest.approx(min(0.8, max(0.0, lo)))  # type: ignore[arg-type]


def test_a_car_told_to_stop_is_not_accelerated_towards_its_stop() -> None:
    """Decision.brake: with v_des = 0 the agent clips the controller's acceleration along the direction
    of travel to max(0, the least the jerk bound allows). In the soak (paper, dropout 0.5) the MPC kept
    accelerating in Stop (a = 1.13, 1.33, 1.08 m/s² after a = 1.0) into the car it had stopped for."""
    from types import SimpleNamespace

    from avp_sumo.agent import AvpAgent
    from avp_sumo.config import AvpConfig
    from avp_sumo.control.interface import ControlResult

    cfg = AvpConfig()
    veh, ts = cfg.vehicle, cfg.mpc.ts

    def res(a: float) -> ControlResult:
        return ControlResult(a=a, w_delta=0.1, predicted=np.zeros((1, 5)), solve_time_s=0.0)

    clip = AvpAgent._brake_clip
    me = SimpleNamespace(cfg=cfg, sensed=VehicleState(0.0, 0.0, 0.0, 0.5, 0.0, 1.0))
    out = clip(me, res(1.13), 1)  # type: ignore[arg-type]
    assert out.a == pytest.approx(max(0.0, 1.0 + veh.jerk_min * ts)) and out.w_delta == 0.1
    braking = res(-0.5)
    assert clip(me, braking, 1) is braking  # type: ignore[arg-type]  # braking or coasting passes
    # from a hard acceleration the jerk bound forces a positive one for a step: no more than that
    me.sensed = VehicleState(0.0, 0.0, 0.0, 0.5, 0.0, veh.a_max)
    assert clip(me, res(veh.a_max), 1).a == pytest.approx(max(0.0, veh.a_max + veh.jerk_min * ts))  # type: ignore[arg-type]
    # reverse: no acceleration backwards (a < 0) beyond the jerk bound's least
    me.sensed = VehicleState(0.0, 0.0, 0.0, -0.5, 0.0, -1.0)
    assert clip(me, res(-1.2), -1).a == pytest.approx(min(0.0, -1.0 + veh.jerk_max * ts))  # type: ignore[arg-type]
    assert clip(me, res(0.4), -1).a == 0.4  # type: ignore[arg-type]
    # still rolling forward on a reverse run (a cusp): braking that motion passes, the car is not held at its speed
    me.sensed = VehicleState(0.0, 0.0, 0.0, 0.04, 0.0, -0.05)
    braking = res(-0.096)
    assert clip(me, braking, -1) is braking  # type: ignore[arg-type]
    # moving at 2 m/s, the MPC asks for more: braked (at most b_comf) within the jerk bound
    me.sensed = VehicleState(0.0, 0.0, 0.0, 2.0, 0.0, 0.0)
    a = clip(me, res(0.5), 1).a  # type: ignore[arg-type]
    assert max(veh.a_min, veh.jerk_min * ts, -cfg.behaviour.b_comf) - 1e-12 <= a < 0.0


# -- left-hand nets: precedence type 2 is the right turn, the opposite lane lies right ------------
def _mirrored(sc):
    """The junction scenario mirrored about the x axis: a left-hand world (the ego in the north
    lane, y = +LANE/2, eastbound; its right turn crosses the westbound lane at y = −LANE/2)."""
    from avp_sumo.planning.path import Path

    p = sc.plan.path
    path = Path(p.x, -p.y, -p.heading, -p.curvature, p.direction, p.s)
    flip = {"left": "right", "right": "left", "straight": "straight"}
    jcs = tuple(replace(jc, turn=flip[jc.turn], area=(jc.area * [1.0, -1.0])[::-1]) for jc in sc.plan.junctions)
    return replace(sc.plan, path=path, junctions=jcs)


def test_lefthand_right_turn_yields_to_oncoming_as_type_2() -> None:
    plan = _mirrored(junction_scenario("left"))
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, W, lefthand=True)
    oncoming = Mover("O", np.array([[50.0, -0.5 * LANE], [-80.0, -0.5 * LANE]]), 2.5)  # westbound, the south lane
    tr = run(bl, TestWorld([oncoming]), plan, VehicleState(-40.0, -LANE_Y, 0.0, 2.5), 60.0)
    assert numbers(bl)[:2] == [2, 1]
    prec = [d for d in tr.decisions if d.mode is Mode.PRECEDENCE]
    assert all(d.precedence_type == 2 for d in prec)
    assert any(d.detections.oncoming for d in prec)
    t = np.array(tr.t)
    t1 = bl.transitions[1].t
    assert np.any(np.abs(tr.speeds())[t < t1] < 0.1), "yielded: stopped before turning"
    assert oncoming.state(t1)[0] < 0.0, "released only after the oncoming car passed the junction"
    assert tr.states[-1].y < -10.0


def test_lefthand_mirror_is_what_makes_the_right_turn_a_precedence_node() -> None:
    # the same mirrored right turn under right-hand rules is no precedence node; a left turn in a
    # left-hand net (the mirror of a right-hand right turn) is none either
    plan = _mirrored(junction_scenario("left"))
    bl = logic()
    run(bl, TestWorld([]), plan, VehicleState(-40.0, -LANE_Y, 0.0, 2.5), 40.0)
    assert numbers(bl) == []
    left = _mirrored(junction_scenario("right"))
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, W, lefthand=True)
    run(bl, TestWorld([]), left, VehicleState(-40.0, -LANE_Y, 0.0, 2.5), 40.0)
    assert numbers(bl) == []
