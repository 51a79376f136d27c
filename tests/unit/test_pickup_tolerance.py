"""The pick-up point's arrival tolerance (AvpAgent._at_proximity)."""

from __future__ import annotations

from dataclasses import replace

from avp_sumo.agent import AvpAgent
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.config import AvpConfig
from avp_sumo.testing.lots import grid_message

MSG, _ = grid_message(2, 3, bays=[((0, 1), (0, 2), 0.6, "pa:1")], drop=((0, 0), (0, 1), 0.05))


def test_the_pick_up_is_reached_a_few_degrees_off_a_bay_is_not() -> None:
    """A car braked at the end of a turn (a minimal-risk stop just before its goal) stood 0.00 m from the
    pick-up point, 6.0° off, until the watchdog gave up (tests/integration/test_parking_sumo.py, paper lot
    with summon, seed 1, once the connection-in-a-junction corridor had moved that run): the pick-up is a
    handover, its heading tolerance is PICKUP_ANGLE_TOL; the proximity pose of a bay keeps PARK_ANGLE_TOL."""
    import math

    from avp_sumo.agent import PARK_ANGLE_TOL, PICKUP_ANGLE_TOL
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.mission import Phase

    ag = AvpAgent(MSG, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)))
    end = ag.plan.path.end
    off = 0.5 * (PARK_ANGLE_TOL + PICKUP_ANGLE_TOL)
    ag.state = VehicleState(end.x, end.y, end.theta + off, 0.0)
    assert not ag._at_proximity(), "a bay's proximity pose: too far off"
    ag.mission.go(Phase.TO_PICKUP, 0.0, "test")
    assert ag._at_proximity()
    ag.state = VehicleState(end.x, end.y, end.theta + PICKUP_ANGLE_TOL + math.radians(1.0), 0.0)
    assert not ag._at_proximity()
