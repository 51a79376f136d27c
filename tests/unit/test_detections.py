"""Detections: on-path objects, leader, close-range, parking leader, jam, crossing area, oncoming."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.detections import Detector, PathFrame, path_pose_at, points_in_polygon
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.behaviour.sensing import SensorModel
from avp_sumo.behaviour.testworld import (
    LANE,
    Mover,
    Parked,
    TestWorld,
    arc,
    chain,
    junction_scenario,
    run,
    straight,
)
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState

VEH = VehicleConfig()
LANE_Y = -0.5 * LANE
FRONT = VEH.rear_to_front_bumper


def detect_once(world: TestWorld, path, ego: VehicleState, t: float = 0.0, cfg: BehaviourConfig | None = None,
                det: Detector | None = None, **kw):
    cfg = cfg or BehaviourConfig()
    det = det or Detector(cfg, VEH)
    p = SensorModel(SensorConfig(), VEH).perceive(ego, world.snapshot(t))
    i = path.project(ego.x, ego.y)
    return det.detect(t, ego, p, path, float(path.s[i]), i, **kw)


def test_path_frame_frenet_on_an_arc() -> None:
    path = chain([straight(0.0, 0.0, 0.0, 10.0), arc(10.0, 0.0, 0.0, 8.0, math.pi / 2)])
    f = PathFrame(path)
    # a point 1 m left of the arc midpoint (left = towards the centre (10, 8))
    h = math.pi / 4
    mx, my = 10.0 + 8.0 * math.sin(h), 8.0 - 8.0 * math.cos(h)
    px, py = mx + 1.0 * (10.0 - mx) / 8.0, my + 1.0 * (8.0 - my) / 8.0
    s, d, tx, ty = f.frenet(np.array([px, 5.0]), np.array([py, -2.0]), 0.0, 30.0)
    assert s[0] == pytest.approx(10.0 + 8.0 * h, abs=0.05)
    assert d[0] == pytest.approx(1.0, abs=0.03)
    assert s[1] == pytest.approx(5.0) and d[1] == pytest.approx(-2.0)
    assert math.atan2(ty[0], tx[0]) == pytest.approx(h, abs=0.08)
    x, y, hh = path_pose_at(path, 10.0 + 8.0 * h)
    assert (x, y) == pytest.approx((mx, my), abs=0.02) and hh == pytest.approx(h, abs=0.02)


def test_reverse_path_lateral_sign_follows_the_travel_direction() -> None:
    path = straight(0.0, 0.0, 0.0, 20.0, direction=-1)  # facing east, travelling west
    s, d, _, _ = PathFrame(path).frenet(np.array([-5.0]), np.array([-1.0]), 0.0, 20.0)
    assert s[0] == pytest.approx(5.0) and d[0] == pytest.approx(1.0)  # south is left when heading west


def test_points_in_polygon_with_margin() -> None:
    sq = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    got = points_in_polygon(np.array([1.0, 2.5, 2.5, -0.2]), np.array([1.0, 1.0, 3.0, 1.0]), sq, 0.6)
    assert got.tolist() == [True, True, False, True]
    assert points_in_polygon(np.array([2.5]), np.array([1.0]), sq).tolist() == [False]


def test_on_path_uses_the_footprint_not_only_the_centre() -> None:
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    ego = VehicleState(0.0, LANE_Y, 0.0, 2.0)
    # a car in the opposite lane sticking 0.5 m into ours, and a car in a bay whose nose touches the lane edge
    world = TestWorld([Parked("intrude", 20.0, 0.9 - 0.5, 0.0, parked=False),
                       Parked("bay", 30.0, -LANE - 2.25 - 0.05, -math.pi / 2)])
    d = detect_once(world, path, ego)
    assert [o.id for o in d.on_path] == ["intrude"]
    assert d.on_path[0].gap == pytest.approx(20.0 - 2.25 - FRONT, abs=0.1)


def test_leader_needs_motion_and_alignment() -> None:
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    ego = VehicleState(0.0, LANE_Y, 0.0, 2.0)
    cfg = BehaviourConfig()
    det = Detector(cfg, VEH)
    mover = TestWorld([Mover("L", np.array([[20.0, LANE_Y], [90.0, LANE_Y]]), 2.0)])
    d = detect_once(mover, path, ego, det=det)
    assert d.leader is not None and d.leader.id == "L" and d.leader.v_along == pytest.approx(2.0)
    assert d.close_obstacle is None and d.long_range_obstacle is None
    # a car standing on the path since first sight is an obstacle, not a leader
    still = TestWorld([Parked("S", 20.0, LANE_Y, 0.0, parked=False)])
    d = detect_once(still, path, ego)
    assert d.leader is None and d.long_range_obstacle is not None
    assert d.close_obstacle is None  # gap 14 m > close_range
    d = detect_once(TestWorld([Parked("S", 10.0, LANE_Y, 0.0, parked=False)]), path, ego)
    assert d.close_obstacle is not None and d.stop_cause == "close-range obstacle on the path"
    # a leader beyond the next precedence junction's entry does not count
    d = detect_once(mover, path, ego, det=Detector(cfg, VEH), leader_limit_s=15.0)
    assert d.leader is None


def test_parking_leader_is_a_slow_misaligned_former_leader() -> None:
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    ego = VehicleState(5.0, LANE_Y, 0.0, 1.0)
    cfg = BehaviourConfig()
    det = Detector(cfg, VEH)
    pts = np.array([[14.0, LANE_Y], [20.0, LANE_Y], [23.0, -4.0], [23.0, -9.0]])
    lead = TestWorld([Mover("L", pts, 1.0)])
    d0 = detect_once(lead, path, ego, 0.0, det=det)
    assert d0.leader is not None and d0.parking_leader is None
    d1 = detect_once(lead, path, ego, 7.5, det=det)  # turning into the bay
    assert d1.parking_leader is not None and d1.leader is None
    assert d1.stop_cause == "parking leading vehicle"


def test_a_slow_car_facing_the_ego_is_no_parking_leader() -> None:
    """A car on the path that faces the ego (more than parking_heading_max_deg off the path) is not
    turning into a bay ahead of it: never a parking leader, which the ego would wait behind for good.
    Throughput bench 240/h seed 1: avp017 waited 150 s to the horizon behind avp019, which shuttled
    back and forth across its path (a connection re-planned round avp017 as a jam every 1-2 s)."""
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    ego = VehicleState(5.0, LANE_Y, 0.0, 0.0)
    for heading_deg, parking in ((160.0, False), (-150.0, False), (60.0, True), (120.0, True)):
        h = math.radians(heading_deg)
        det = Detector(BehaviourConfig(), VEH)
        x0, y0 = 20.0, LANE_Y
        pts = np.array([[x0, y0], [x0 + 20.0 * math.cos(h), y0 + 20.0 * math.sin(h)]])
        car = TestWorld([Mover("C", pts, 1.0)])  # slow (< v_parking), seen moving, misaligned
        d0 = detect_once(car, path, ego, 0.0, det=det)
        d = detect_once(car, path, ego, 0.5, det=det)
        assert d0.on_path and d.on_path and d.on_path[0].id == "C", heading_deg
        assert (d.parking_leader is not None) is parking, heading_deg
        if not parking:
            assert d.stop_cause != "parking leading vehicle"


def test_jam_needs_standing_time_and_reports_both_lanes() -> None:
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    ego = VehicleState(0.0, LANE_Y, 0.0, 2.0)
    world = TestWorld([Parked("A", 25.0, LANE_Y, 0.0, parked=False), Parked("B", 27.0, -LANE_Y, math.pi,
                                                                            parked=False)])
    cfg = BehaviourConfig(jam_time=3.0)
    det = Detector(cfg, VEH)
    for t in (0.0, 1.0, 2.0):
        assert detect_once(world, path, ego, t, cfg, det).jam is None
    jam = detect_once(world, path, ego, 3.0, cfg, det).jam
    assert jam is not None and jam.both_lanes and set(jam.ids) == {"A", "B"}
    assert (jam.x, jam.y) == pytest.approx((26.0, 0.0))
    # one lane only: a jam by default, not when both lanes are required
    one = TestWorld([Parked("A", 25.0, LANE_Y, 0.0, parked=False)])
    det = Detector(cfg, VEH)
    for t in (0.0, 1.0, 2.0, 3.0):
        d = detect_once(one, path, ego, t, cfg, det)
    assert d.jam is not None and not d.jam.both_lanes
    cfg2 = BehaviourConfig(jam_time=3.0, jam_both_lanes=True)
    det = Detector(cfg2, VEH)
    for t in (0.0, 1.0, 2.0, 3.0):
        d = detect_once(one, path, ego, t, cfg2, det)
    assert d.jam is None


def test_a_queue_the_infrastructure_holds_is_no_jam() -> None:
    """Cars held before another AVP's manoeuvre (the V2I notice gives their centres) and the
    standing queue behind them never make a jam; a standing car that is no part of it still does."""
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    ego = VehicleState(0.0, LANE_Y, 0.0, 0.0)
    queue = [Parked("held", 28.0, LANE_Y, 0.0, parked=False), Parked("behind", 22.0, LANE_Y, 0.0, parked=False)]
    cfg = BehaviourConfig(jam_time=3.0)
    held = np.array([[28.0, LANE_Y]])
    det = Detector(cfg, VEH)
    for t in (0.0, 1.0, 2.0, 3.0, 20.0):
        d = detect_once(TestWorld(queue), path, ego, t, cfg, det, held=held)
        assert d.jam is None, t
    # "behind" hides the held car; it is still an obstacle (the ego waits behind it), only no jam
    assert [o.id for o in d.on_path] == ["behind"] and d.close_obstacle is None and d.long_range_obstacle
    # without the notice the same queue is a jam
    det = Detector(cfg, VEH)
    for t in (0.0, 1.0, 2.0, 3.0):
        d = detect_once(TestWorld(queue), path, ego, t, cfg, det)
    assert d.jam is not None and d.jam.ids == ("behind",)
    # a notice about a car in the other lane (off the corridor) leaves a standing car in ours a jam
    det = Detector(cfg, VEH)
    for t in (0.0, 1.0, 2.0, 3.0):
        d = detect_once(TestWorld(queue[1:]), path, ego, t, cfg, det, held=np.array([[22.0, -LANE_Y]]))
    assert d.jam is not None and d.jam.ids == ("behind",)


def test_crossing_area_and_oncoming() -> None:
    sc = junction_scenario("left")
    path = sc.plan.path
    ego = VehicleState(-20.0, LANE_Y, 0.0, 1.0)
    world = TestWorld([
        Mover("in_box", np.array([[-1.6, 10.0], [-1.6, -10.0]]), 2.0, t_start=-4.0),  # inside the box at t = 0
        Mover("oncoming", np.array([[25.0, 0.5 * LANE], [-60.0, 0.5 * LANE]]), 2.5),
        Mover("leaving", np.array([[-10.0, 0.5 * LANE], [-60.0, 0.5 * LANE]]), 2.5),  # already past the junction
        Parked("bay", 15.0, LANE + 2.3, math.pi / 2),
    ])
    d = detect_once(world, path, ego, 0.0, junctions=sc.plan.junctions, junction=0)
    assert d.crossing == ("in_box",)
    assert d.oncoming == ("oncoming",)
    assert not d.crossing_clear
    far = TestWorld([Mover("far", np.array([[39.0, 0.5 * LANE], [-60.0, 0.5 * LANE]]), 1.0)])  # ETA 39 s
    d = detect_once(far, path, ego, 0.0, junctions=sc.plan.junctions, junction=0)
    assert d.oncoming == () and d.crossing_clear


def test_jam_hidden_behind_parked_cars_is_detected_only_once_in_line_of_sight() -> None:
    """Fig. 5: after a right turn the ego meets two standing cars hidden by parked cars in the corner."""
    sc = junction_scenario("right", approach=45.0)
    # nose-in bays south of the eastbound aisle in the corner before the right turn, two rows deep
    parked = [Parked(f"p{r}{i}", -18.5 + 2.5 * i, -LANE - 2.55 - 4.8 * r, -math.pi / 2)
              for i in range(5) for r in range(2)]
    jam = [Parked("J1", -0.5 * LANE, -15.0, -math.pi / 2, parked=False),
           Parked("J2", 0.5 * LANE, -15.0, math.pi / 2, parked=False)]
    cfg = dict(jam_time=2.0, jam_range=30.0)

    def first_times(actors):
        bl = BehaviourLogic(BehaviourConfig(**cfg), SensorConfig(), VEH, WeightTable())
        tr = run(bl, TestWorld(actors), sc.plan, VehicleState(-45.0, LANE_Y, 0.0, 2.5), 60.0,
                 until=lambda d, e: d.mode is Mode.PATH_RECOMPUTATION)
        seen = [d.t for d in tr.decisions if d.detections.perception.find("J1") is not None
                or d.detections.perception.find("J2") is not None]
        jam_t = [d.t for d in tr.decisions if d.detections.jam is not None]
        return tr, seen, jam_t

    tr_occ, seen_occ, jam_occ = first_times(parked + jam)
    tr_clr, seen_clr, jam_clr = first_times(jam)
    assert seen_clr and seen_occ and jam_occ and jam_clr
    assert seen_occ[0] > seen_clr[0] + 1.0, "the parked cars hid the jam for a while"
    assert jam_occ[0] >= seen_occ[0] + 2.0 - 1e-9, "no jam before it was seen standing for jam_time"
    # before first sight, nothing of the jam was perceived and no jam was reported
    for d in tr_occ.decisions:
        if d.t < seen_occ[0]:
            assert d.detections.jam is None
    # it is eventually confirmed and reported with both lanes blocked
    req = [d.replan_request for d in tr_occ.decisions if d.replan_request is not None]
    assert req and req[0].jam.both_lanes
    assert (req[0].x_jam, req[0].y_jam) == pytest.approx((0.0, -15.0))


def test_a_standing_leader_too_close_is_a_close_range_obstacle() -> None:
    path = straight(0.0, LANE_Y, 0.0, 100.0)
    cfg = BehaviourConfig(leader_min_gap=1.5)
    det = Detector(cfg, VEH)
    lead = TestWorld([Mover("L", np.array([[10.0, LANE_Y], [100.0, LANE_Y]]), 1.0, stops=((0.5, 100.0),))])
    ego = VehicleState(10.5 - 2.25 - 1.0 - FRONT, LANE_Y, 0.0, 1.0)
    d0 = detect_once(lead, path, ego, 0.0, cfg, det)
    assert d0.leader is not None and d0.close_obstacle is None
    d1 = detect_once(lead, path, ego, 1.0, cfg, det)
    assert d1.leader is not None and d1.leader.gap == pytest.approx(1.0, abs=0.1)
    assert d1.close_obstacle is d1.leader and d1.stop_cause == "close-range obstacle on the path"
    # the same car driving away at close range is no obstacle
    away = TestWorld([Mover("A", np.array([[10.0, LANE_Y], [100.0, LANE_Y]]), 2.0)])
    d = detect_once(away, path, ego, 0.0, cfg, Detector(cfg, VEH), leader_limit_s=0.0)
    assert d.leader is None and d.close_obstacle is None


def test_lefthand_opposite_lane_and_oncoming_are_mirrored() -> None:
    """The crossing-area test mirrored about the x axis (left-hand traffic): the ego in the north
    lane, its right turn crossing the westbound south lane; a right-hand detector sees no oncoming."""
    from dataclasses import replace

    from avp_sumo.planning.path import Path

    sc = junction_scenario("left")
    p = sc.plan.path
    path = Path(p.x, -p.y, -p.heading, -p.curvature, p.direction, p.s)
    jcs = tuple(replace(jc, turn="right", area=(jc.area * [1.0, -1.0])[::-1]) for jc in sc.plan.junctions)
    ego = VehicleState(-20.0, -LANE_Y, 0.0, 1.0)
    world = TestWorld([Mover("oncoming", np.array([[25.0, -0.5 * LANE], [-60.0, -0.5 * LANE]]), 2.5),
                       Parked("beside", -5.0, -0.5 * LANE, math.pi, parked=False)])
    left = Detector(BehaviourConfig(), VEH, lefthand=True)
    d = detect_once(world, path, ego, 0.0, det=left, junctions=jcs, junction=0)
    assert d.oncoming == ("oncoming",)
    assert [o.id for o in d.opposite_lane] == ["beside"]  # (the oncoming car is beyond the turn)
    d = detect_once(world, path, ego, 0.0, junctions=jcs, junction=0)  # right-hand rules
    assert d.oncoming == () and d.opposite_lane == ()


def test_the_held_notice_travels_with_the_snapshot() -> None:
    from avp_sumo.world import WorldSnapshot

    z = np.zeros(3)
    w = WorldSnapshot(0.0, ("a", "b", "c"), np.array([1.0, 2.0, 3.0]), np.array([4.0, 5.0, 6.0]), z, z + 4.5,
                      z + 1.8, z, np.zeros(3, dtype=bool))
    assert w.held == frozenset() and w.held_positions().shape == (0, 2)
    h = w.with_held(frozenset({"c", "gone"}))
    assert h.held_positions().tolist() == [[3.0, 6.0]]  # ids not in the snapshot are skipped
    assert h.without("a").held == h.held and h.select(np.array([True, False, True])).held == h.held
    assert h.without("c").held_positions().shape == (0, 2)
    assert h.merged(WorldSnapshot.empty()).held == h.held and WorldSnapshot.empty().merged(h).held == h.held
