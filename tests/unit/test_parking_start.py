"""An AVP stopped at its path's end off the proximity pose's heading begins its manoeuvre (AvpAgent._arrived).

Seen in benchmarks/throughput_bench.py at 240 AVPs/h, seed 2 (on 4b02ab0): after a tight turn just
before its bay, avp022 stopped 0.07 m from the proximity pose but 7.4° off its heading. The arrival
test wanted 5°, the FSM asked nothing more of a car at its path's end, and it stood there from 441 s
to the horizon (the watchdog's re-plans gave the same path). At the path's end the manoeuvre is now
planned from the pose the car stands in; elsewhere on the path the heading test stays.
"""

from __future__ import annotations

import math
from dataclasses import replace

from avp_sumo import events as E
from avp_sumo.agent import AvpAgent
from avp_sumo.basetypes import VehicleState
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.config import AvpConfig
from avp_sumo.mission import Phase
from avp_sumo.planning.parking import bay_pose_error
from avp_sumo.testing.lots import grid_message
from avp_sumo.world import WorldSnapshot

MSG, _ = grid_message(3, 3, bays=[((0, 1), (0, 2), 0.5, "pa:1")], drop=((0, 0), (0, 1), 0.05))
OFF = math.radians(7.4)


def _agent(parking: str = "") -> AvpAgent:
    msg = replace(MSG, parking=parking)
    return AvpAgent(msg, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)), t0=0.0)


def _stand(ag: AvpAgent, left_m: float, dh: float) -> None:
    """Stop the car on its path with ``left_m`` of it left, its heading ``dh`` off the path's end heading,
    within the arrival's position tolerance of the end point."""
    p = ag.plan.path
    end = p.end
    ag._place(VehicleState(end.x - 0.05 * math.cos(end.theta), end.y - 0.05 * math.sin(end.theta),
                           end.theta + dh))
    ag.behaviour.s_ego = float(p.s[-1]) - left_m


def test_stopped_at_the_path_end_off_heading_the_manoeuvre_begins_from_there() -> None:
    for sign in (1.0, -1.0):
        ag = _agent()
        _stand(ag, 0.07, sign * OFF)
        ag._arrived(10.0, WorldSnapshot.empty(10.0))
        assert ag.phase is Phase.PARKING, ag.parking_failures
        ev = [e for e in ag._events if isinstance(e, E.ParkingManoeuvre)]
        assert len(ev) == 1 and ev[0].heading_off_deg is not None
        assert abs(ev[0].heading_off_deg - sign * 7.4) < 0.05
        # the manoeuvre starts where the car stands and ends in the bay
        m = ag.manoeuvre
        assert m is not None
        assert math.hypot(m.path.x[0] - ag.state.x, m.path.y[0] - ag.state.y) < 1e-6
        assert abs(m.path.heading[0] - ag.state.theta) < 1e-6
        lat, lon, dh = bay_pose_error(m.goal.x, m.goal.y, m.goal.theta, ag.plan.bay, ag.cfg.vehicle)
        assert max(abs(lat), abs(lon), abs(dh)) < 1e-6


def test_within_the_heading_tolerance_nothing_is_reported_as_off() -> None:
    ag = _agent()
    _stand(ag, 0.07, math.radians(2.0))
    ag._arrived(10.0, WorldSnapshot.empty(10.0))
    assert ag.phase is Phase.PARKING
    ev = [e for e in ag._events if isinstance(e, E.ParkingManoeuvre)]
    assert len(ev) == 1 and ev[0].heading_off_deg is None
    assert "heading_off_deg" not in ev[0].to_dict()


def test_off_heading_away_from_the_path_end_is_not_an_arrival() -> None:
    """Near the end point but with much of the path left (a path passing by its own end): still driving."""
    ag = _agent()
    _stand(ag, 20.0, OFF)
    ag._arrived(10.0, WorldSnapshot.empty(10.0))
    assert ag.phase is Phase.DRIVING and not ag._events


def test_proximity_cycle_places_the_car_in_its_bay() -> None:
    ag = _agent("proximity")
    _stand(ag, 0.07, -OFF)
    ag._arrived(10.0, WorldSnapshot.empty(10.0))
    assert ag.phase is Phase.PARKED and ag.parked_in == "proximity"
    lat, lon, dh = bay_pose_error(ag.state.x, ag.state.y, ag.state.theta, ag.plan.bay, ag.cfg.vehicle)
    assert max(abs(lat), abs(lon), abs(dh)) < 1e-6


def test_an_unfinished_agent_says_what_it_does() -> None:
    """AvpAgent.unfinished: the FSM mode and the time without progress while driving, the manoeuvre
    while parking, nothing once parked (the runner's not_handled reason)."""
    ag = _agent()
    assert ag.unfinished(3.0).startswith("nominal, 0 s without progress")  # type: ignore[union-attr]
    _stand(ag, 0.07, 0.0)
    ag._arrived(10.0, WorldSnapshot.empty(10.0))
    assert ag.unfinished(25.0) == "parking into pa:1 for 15 s"
    ag2 = _agent("proximity")
    _stand(ag2, 0.07, 0.0)
    ag2._arrived(10.0, WorldSnapshot.empty(10.0))
    assert ag2.unfinished(25.0) is None
