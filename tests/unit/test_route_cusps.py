"""A route with a U-turn arc's multi-point turn, followed by the behavioural logic and the MPC (no SUMO).

The path: 20 m straight, then the multi-point turn of :func:`avp_sumo.planning.uturn.multi_point_turn`
on a 9 m two-lane road, then 15 m on the return lane. Before, the FSM knew cusps only inside a
connection manoeuvre: in Nominal it drove on past the first cusp (localisation jumped onto the next
run where the runs touch) and the MPC, projecting onto a run of the other direction, stood still.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode, route_stops
from avp_sumo.behaviour.testworld import MpcDriver, TestWorld, make_plan, run, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import Pose
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.graph import TRACKING_MARGIN
from avp_sumo.planning.path import Path
from avp_sumo.planning.uturn import multi_point_turn

VEH = VehicleConfig()
W = 9.0


def _route() -> tuple[Path, DrivableArea]:
    road = DrivableArea(shapely.box(-40.0, -0.5 * W, 40.0, 0.5 * W))
    area = road.eroded(TRACKING_MARGIN)
    ok = lambda x, y, h: area.contains_each_fast(x, y, h, VEH)  # noqa: E731
    y0 = -0.25 * W
    turn = multi_point_turn(Pose(0.0, y0, 0.0), Pose(0.0, -y0, math.pi), VEH.r_min, ok, 0.25)
    assert turn is not None
    tp = turn.sample(0.25)
    end = tp.end
    lead = straight(-20.0, y0, 0.0, 20.0)
    tail = straight(end.x, end.y, math.pi, 15.0)
    return Path.concatenate([lead, tp, tail]), road


def test_route_stops_are_the_cusps_and_the_first_arc() -> None:
    path, _ = _route()
    stops, zones = route_stops(path, 0.0)
    cusps = path.cusps().tolist()
    assert stops[1:] == cusps and len(cusps) >= 2
    assert len(zones) == 1 and zones[0][1] == cusps[-1]
    first_arc = int(np.nonzero(np.abs(path.curvature) > 0)[0][0])
    assert first_arc <= stops[0] < cusps[0]
    assert route_stops(path, float(path.s[cusps[-1]]) + 1.0) == ([], [])  # all inside a connection: none


@pytest.fixture(scope="module")
def driver():
    pytest.importorskip("casadi")
    return MpcDriver(VEH)


def test_closed_loop_drives_through_every_cusp(driver) -> None:
    path, road = _route()
    plan = make_plan(path)
    bl = BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, WeightTable(), lane_width=0.5 * W)
    tr = run(bl, TestWorld([]), plan, VehicleState(-20.0, -0.25 * W, 0.0, 0.0), 150.0, driver=driver,
             until=lambda d, s: math.hypot(s.x - path.x[-1], s.y - path.y[-1]) < 0.3 and abs(s.v) < 0.05)
    st = tr.states
    end = st[-1]
    assert math.hypot(end.x - path.x[-1], end.y - path.y[-1]) < 0.3
    assert set(tr.modes) == {Mode.NOMINAL}
    v = tr.speeds()
    assert v.min() == pytest.approx(BehaviourConfig().v_reverse, abs=0.1)  # reverses at the paper's -1 m/s
    # it stood at every cusp (within 0.5 m of the cusp pose, v < 0.1 m/s: it stops CUSP_TOL short, tracking)
    x, y = np.array([s.x for s in st]), np.array([s.y for s in st])
    for c in path.cusps():
        d = np.hypot(x - path.x[c], y - path.y[c])
        assert np.any((d < 0.5) & (np.abs(v) < 0.1)), c
    # and the whole footprint stayed on the road
    h = np.array([s.theta for s in st])
    assert float(np.max(road.off_road(x, y, h, VEH))) == 0.0
    assert sum(r.fallback for r in driver.results) == 0
