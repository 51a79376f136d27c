"""Drivable area (shapely), the wide turn, Hermite paths, successor-mode graphs and the map window (no SUMO)."""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.infrastructure.v2i import Bay, V2IMessage, Waypoint
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.drivable import DrivableArea, off_road_each
from avp_sumo.planning.graph import WaypointGraph, hermite_path, wide_turn
from avp_sumo.plotting import map_window

VEH = VehicleConfig()
# an L of two 6.4 m roads: x in [0, 60], y in [-3.2, 3.2], and x in [53.6, 60], y up to 60
ROADS = ((((0.0, -3.2), (60.0, -3.2), (60.0, 60.0), (53.6, 60.0), (53.6, 3.2), (0.0, 3.2)),),)


def test_footprint_inside_and_off_road_distance() -> None:
    area = DrivableArea.from_polygons(ROADS)
    assert area is not None
    x, y, h = np.array([10.0, 10.0]), np.array([-1.6, -3.0]), np.array([0.0, 0.0])
    assert area.contains_each(x, y, h, VEH).tolist() == [True, False]
    assert area.contains_each_fast(x, y, h, VEH).tolist() == [True, False]
    off = area.off_road(x, y, h, VEH)
    assert off[0] == 0.0
    assert abs(off[1] - (3.0 + 0.9 - 3.2)) < 1e-9  # the right side 0.7 m below the road edge


def test_off_road_of_many_poses_and_areas_in_one_pass_equals_one_call_each() -> None:
    # the orchestrator's batched off-road check: pose k against areas[k], bit for bit
    rng = np.random.default_rng(4)
    base = DrivableArea.from_polygons(ROADS)
    assert base is not None
    areas = [base, base.with_bay(Bay("pa:0", 20.0, -8.0, -math.pi / 2, 2.5, 5.0, 0), (20.0, -1.6), 3.2),
             base.with_bay(Bay("pa:1", 40.0, 8.0, math.pi / 2, 2.5, 5.0, 0), (40.0, 1.6), 3.2)]
    n = 300
    pick = [areas[i] for i in rng.integers(0, 3, n).tolist()]
    x, y = rng.uniform(-5, 65, n), rng.uniform(-12, 65, n)
    h = rng.uniform(-math.pi, math.pi, n)
    got = off_road_each(pick, x, y, h, VEH)
    want = np.array([a.off_road(x[k:k + 1], y[k:k + 1], h[k:k + 1], VEH)[0] for k, a in enumerate(pick)])
    assert got.tobytes() == want.tobytes()
    assert (got == 0.0).sum() > 10 and (got > 0.0).sum() > 10  # inside and outside both exercised
    assert off_road_each([], np.zeros(0), np.zeros(0), np.zeros(0), VEH).shape == (0,)


def test_bay_and_access_strip_are_added() -> None:
    area = DrivableArea.from_polygons(ROADS)
    assert area is not None
    bay = Bay("pa:0", 20.0, -8.0, -math.pi / 2, 2.5, 5.0, 0)  # a bay south of the road, 1.6 m gap (kerb)
    inside = (np.array([20.0]), np.array([-6.8]), np.array([-math.pi / 2]))  # rear -5.9, front -10.4
    assert not area.contains(*inside, VEH)
    big = area.with_bay(bay, (20.0, -1.6), 3.2)
    assert big.contains(*inside, VEH)
    # the strip bridges the gap between the bay's mouth (y = -5.5) and the road edge (y = -3.2)
    assert big.contains(np.array([20.0]), np.array([-4.5]), np.array([-math.pi / 2]), VEH)


def test_hermite_is_the_segment_on_one_line_and_smooth_otherwise() -> None:
    p = hermite_path([Pose(0.0, 0.0, 0.0), Pose(10.0, 0.0, 0.0)], 0.25)
    assert np.allclose(p.y, 0.0) and np.allclose(p.heading, 0.0) and abs(p.length - 10.0) < 1e-9
    q = hermite_path([Pose(0.0, 0.0, 0.0), Pose(12.0, 3.2, 0.0)], 0.25)  # a lane change
    assert abs(q.heading[0]) < 1e-9 and abs(q.heading[-1]) < 1e-9
    assert float(np.max(np.abs(q.curvature))) < 6 * 3.2 / 12.0 ** 2 + 1e-6


def test_wide_turn_swings_out_and_keeps_r_min() -> None:
    a, b = Pose(40.0, -1.6, 0.0), Pose(55.2, 20.0, math.pi / 2)  # a left turn at the L's corner
    p = wide_turn(a, b, VEH.r_min, 0.8, 0.1)
    assert p is not None
    assert float(np.max(np.abs(p.curvature))) <= 1.0 / VEH.r_min * 1.03
    assert math.hypot(p.x[-1] - b.x, p.y[-1] - b.y) < 1e-3
    assert float(np.min(p.y[:5])) < -1.6 + 1e-9 or float(np.max(p.x)) > b.x  # swung to the outside
    assert wide_turn(a, Pose(30.0, 20.0, math.pi / 2), VEH.r_min, 0.8, 0.1) is None  # the exit lies behind


def _succ_msg(lefthand: bool = False) -> V2IMessage:
    # west-east lane, then a left turn north (S-arc-S has room) and a right turn south
    wps = (Waypoint(0, 0.0, -1.6, 0.0, successors=(1,)),
           Waypoint(1, 40.0, -1.6, 0.0, successors=(2, 4)),
           Waypoint(2, 55.2, 15.0, math.pi / 2, successors=(3,)),
           Waypoint(3, 55.2, 40.0, math.pi / 2),
           Waypoint(4, 48.8, -15.0, -math.pi / 2))
    return V2IMessage("ego", 3.2, 2.5, 5.0, wps, (), (Bay("b", 58.0, 30.0, 0.0, 2.5, 5.0, 3),), 0,
                      lefthand=lefthand)


def test_successor_graph_takes_sumo_arcs_only_and_penalises_the_crossing_turn() -> None:
    g = WaypointGraph(_succ_msg(), VEH, PlannerConfig())
    assert {(a.j, a.k, a.kind) for a in g.arcs} == {(0, 1, "straight"), (1, 2, "left"), (1, 4, "right"),
                                                   (2, 3, "straight")}
    k2 = PlannerConfig().k2
    w = {(a.j, a.k): a.weight - a.length for a in g.arcs}
    assert abs(w[(1, 2)] - k2) < 1e-9 and abs(w[(1, 4)]) < 1e-9
    gl = WaypointGraph(_succ_msg(lefthand=True), VEH, PlannerConfig())
    wl = {(a.j, a.k): a.weight - a.length for a in gl.arcs}
    assert abs(wl[(1, 4)] - k2) < 1e-9 and abs(wl[(1, 2)]) < 1e-9


def test_successor_message_round_trips_in_json() -> None:
    m = _succ_msg(lefthand=True)
    m2 = V2IMessage(**{**m.__dict__, "drivable": ROADS})
    back = V2IMessage.from_json(m2.to_json())
    assert back == m2 and back.waypoints[1].successors == (2, 4) and back.lefthand


def test_map_window_zooms_only_on_large_lots() -> None:
    small = np.array([[0.0, 0.0], [150.0, 100.0]])
    big = np.array([[0.0, 0.0], [2000.0, 1500.0]])
    drove = np.array([[100.0, 100.0], [160.0, 120.0]])
    assert map_window(small, drove) is None
    assert map_window(big, drove) == (85.0, 175.0, 85.0, 135.0)
    assert map_window(big, np.zeros((0, 2))) is None
