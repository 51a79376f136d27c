"""A jam that has gone is lifted when its connection stalls (AvpAgent._replan, issue 16 throughput).

Seen in benchmarks/throughput_bench.py at 240 AVPs/h: an AVP stopped behind a queue of AVPs waiting
for a parking manoeuvre, was re-planned round it (the arc blocked) onto a reverse connection the MPC
could not drive, and was re-planned to the same answer every ``stall_time`` s for 400 s after the
queue had long gone, its body across the lot's entry. Here the real agent is asked directly: a jam on
its route is blocked; a stalled request for the same jam lifts the block when nothing stands there
any more, and keeps it while something does (or while the sensors do not cover the place).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from avp_sumo import events as E
from avp_sumo.agent import AvpAgent
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.behaviour.detections import JamDetection
from avp_sumo.behaviour.fsm import ReplanRequest
from avp_sumo.behaviour.sensing import Perception
from avp_sumo.config import AvpConfig
from avp_sumo.testing.lots import grid_message

# the route runs east along y = -1.6 from the drop-off (9.2, -1.6) through node 2 (32, -1.6) to pa:1
MSG, _ = grid_message(3, 3, bays=[((0, 1), (0, 2), 0.5, "pa:1")], drop=((0, 0), (0, 1), 0.05))
JAM = (25.0, -1.6)  # on the first arc of the route
COVERAGE = np.array([80.0, 30.0, 40.0, 15.0])  # the default sensors' free-space ranges (m)


def _agent() -> AvpAgent:
    return AvpAgent(MSG, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)), t0=0.0)


def _request(ag: AvpAgent, t: float, stalled: bool) -> ReplanRequest:
    return ReplanRequest(JAM[0], JAM[1], t, ag.sensed, None, JamDetection(JAM[0], JAM[1], 10.0, ("car",), False),
                         stalled)


def _seen(ag: AvpAgent, t: float, at: tuple[float, float] | None, parked: bool = False,
          coverage: np.ndarray | None = COVERAGE) -> Perception:
    if at is None:
        return Perception.empty(t, ag.sensed, coverage)
    one = np.ones(1)
    return Perception(t, ag.sensed, np.zeros(1, dtype=int), ("car",), one * at[0], one * at[1], one * 0.0,
                      one * 4.5, one * 1.8, one * 0.0, np.array([parked]), np.ones(1, dtype=np.uint8),
                      coverage=coverage)


def _replans(ag: AvpAgent) -> list[E.Replan]:
    return [e for e in ag._events if isinstance(e, E.Replan)]


def test_a_stalled_request_lifts_the_block_of_a_jam_that_has_gone() -> None:
    ag = _agent()
    first = ag.plan.route_nodes
    assert first[:2] == (1, 2)
    ag._replan(1.0, _request(ag, 1.0, stalled=False), _seen(ag, 1.0, JAM))
    assert (1, 2) in ag._blocked and ag.plan.route_nodes[:2] != (1, 2), "round the jam"
    # the queue has moved on; only a car parked in a bay beside the aisle is near the place
    ag._replan(8.0, _request(ag, 8.0, stalled=True), _seen(ag, 8.0, (JAM[0], JAM[1] - 4.0), parked=True))
    assert (1, 2) not in ag._blocked and ag._jam_blocks == []
    # straight on along the first route again (onto it ahead of the car), no reverse detour
    assert set(ag.plan.route_nodes) <= set(first) and not _replans(ag)[-1].reverse
    assert _replans(ag)[0].reverse, "the detour began with a reverse connection"
    assert [e.jam_cleared for e in _replans(ag)] == [None, True]
    assert "jam_cleared" not in _replans(ag)[0].to_dict(), "ordinary re-plans are recorded as before"


def test_the_block_stays_while_something_stands_there_or_the_place_is_not_covered() -> None:
    for seen in ((JAM[0] + 3.5, JAM[1]), "blind"):
        ag = _agent()
        ag._replan(1.0, _request(ag, 1.0, stalled=False), _seen(ag, 1.0, JAM))
        around = ag.plan.route_nodes
        p = _seen(ag, 8.0, None, coverage=np.zeros(4)) if seen == "blind" else _seen(ag, 8.0, seen)
        ag._replan(8.0, _request(ag, 8.0, stalled=True), p)
        assert (1, 2) in ag._blocked, seen
        assert ag.plan.route_nodes == around and [e.jam_cleared for e in _replans(ag)] == [None, None], seen


def test_a_request_that_is_not_a_stall_never_lifts_a_block() -> None:
    ag = _agent()
    ag._replan(1.0, _request(ag, 1.0, stalled=False), _seen(ag, 1.0, JAM))
    ag._replan(8.0, _request(ag, 8.0, stalled=False), _seen(ag, 8.0, None))
    assert (1, 2) in ag._blocked and len(ag._jam_blocks) == 2
