"""The multi-point U-turn generator (planning/uturn.py) on a straight two-lane road polygon.

The road: a box W m wide along x, the car on the right lane (y = −W/4) heading east, the return
lane line y = +W/4 heading west. Footprint checks: the road shrunk by the graph's tracking margin
(as the graph does), verified afterwards against the road itself with the exact polygon test.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.graph import TRACKING_MARGIN
from avp_sumo.planning.uturn import cusp_count, multi_point_turn

VEH = VehicleConfig()
R = VEH.r_min


def _road(width: float, x0: float = -60.0, x1: float = 60.0) -> DrivableArea:
    return DrivableArea(shapely.box(x0, -0.5 * width, x1, 0.5 * width))


def _turn(width: float, x: float = 0.0, sense: int = 1, road: DrivableArea | None = None):
    road = road or _road(width)
    area = road.eroded(TRACKING_MARGIN)
    ok = lambda xs, ys, hs: area.contains_each_fast(xs, ys, hs, VEH)  # noqa: E731
    side = -sense * 0.25 * width  # the car's lane: right of the centre line for a left U-turn
    start = Pose(x, side, 0.0)
    line = Pose(0.0, -side, math.pi)
    return road, start, line, multi_point_turn(start, line, R, ok, 0.25, sense)


def _check(road: DrivableArea, start: Pose, line: Pose, curve, sense: int) -> None:
    p = curve.sample(0.25)
    assert math.hypot(p.x[0] - start.x, p.y[0] - start.y) < 1e-9 and abs(p.heading[0] - start.theta) < 1e-9
    # the end lies on the return lane line with its heading (the heading turned by π in the turn's sense)
    u, v = line.to_local(p.x[-1], p.y[-1])
    assert abs(v) < 1e-6
    assert abs(math.remainder(p.heading[-1] - line.theta, 2 * math.pi)) < 1e-6
    assert sense * (p.heading[-1] - p.heading[0]) > 0
    assert float(np.max(np.abs(p.curvature))) <= 1.0 / R + 1e-9
    assert bool(np.all(road.contains_each(p.x, p.y, p.heading, VEH)))  # exact polygon test, whole footprint
    assert len(p.cusps()) == cusp_count(curve)


def test_a_wide_road_takes_one_sweep() -> None:
    road, a, line, c = _turn(24.0)
    assert c is not None and cusp_count(c) == 0 and c.word == "U"
    _check(road, a, line, c, 1)


def test_a_two_lane_road_takes_a_multi_point_turn_and_narrower_needs_more_cusps() -> None:
    cusps = []
    for w in (12.0, 9.0, 8.0, 7.2):
        road, a, line, c = _turn(w)
        assert c is not None, w
        _check(road, a, line, c, 1)
        cusps.append(cusp_count(c))
    assert cusps[0] >= 2 and cusps == sorted(cusps) and cusps[-1] > cusps[0]


def test_too_narrow_a_road_has_no_manoeuvre() -> None:
    # 6.4 m (two 3.2 m lanes): with r_min 5.9 m the runs get shorter than MIN_RUN before the car has turned
    assert _turn(6.4)[3] is None


def test_a_right_u_turn_mirrors_the_left_one() -> None:
    road, a, line, c = _turn(9.0, sense=-1)
    assert c is not None
    _check(road, a, line, c, -1)
    _, _, _, left = _turn(9.0, sense=1)
    assert left is not None and cusp_count(left) == cusp_count(c)
    assert math.isclose(left.length, c.length, rel_tol=1e-9)


def test_a_dead_end_bounds_the_turn() -> None:
    # the road ends 2 m in front of the car's front bumper: the first forward run is cut short there,
    # the manoeuvre still never leaves the road
    x_end = VEH.rear_to_front_bumper + 2.0
    road = _road(9.0, -60.0, x_end)
    road2, a, line, c = _turn(9.0, road=road)
    assert c is not None
    _check(road2, a, line, c, 1)
    p = c.sample(0.25)
    assert float(np.max(p.x)) < x_end


def test_a_start_outside_the_area_has_no_manoeuvre() -> None:
    road = _road(9.0, -60.0, 2.0)  # the front bumper (3.6 m ahead of the rear axle) sticks out
    assert _turn(9.0, road=road)[3] is None


@settings(max_examples=40, deadline=None)
@given(st.floats(7.0, 20.0), st.floats(-20.0, 20.0), st.sampled_from([1, -1]))
def test_any_u_turn_found_keeps_its_invariants(width: float, x: float, sense: int) -> None:
    road, a, line, c = _turn(width, x, sense)
    if width >= 8.0:
        assert c is not None  # from 8 m on this car always finds one
    if c is not None:
        _check(road, a, line, c, sense)
