"""The vehicle's mission (avp_sumo/mission.py): its table, and every transition taken by the real
agent in the SUMO-free test world (avp_sumo/testing/agentworld.py; real planners, FSM and MPC)."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.config import AvpConfig
from avp_sumo.contract import StepResult
from avp_sumo.events import EventKind, Parked, Transition
from avp_sumo.mission import MISSION_TRANSITIONS, Mission, MissionError, Phase
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.testing.agentworld import AgentWorld
from avp_sumo.testing.lots import grid_message
from avp_sumo.testing.world import Mover

D, PK, PD, U, TP, PU = Phase.DRIVING, Phase.PARKING, Phase.PARKED, Phase.UNPARKING, Phase.TO_PICKUP, Phase.PICKED_UP
BAYS = [((0, 0), (0, 1), 0.6, "pa:0"), ((0, 1), (0, 2), 0.5, "pa:1")]
MSG, NAMES = grid_message(2, 3, bays=BAYS, drop=((0, 0), (0, 1), 0.05))
# the parking manoeuvre into pa:0 (centre 22.4, -5.7, nose south) starts at its access node (22.4, -1.6)
IN_FRONT = (22.4, -1.6)


def config(**parking: object) -> AvpConfig:
    # these worlds are (nearly) empty: nothing can confirm the sensors, and the start-up check of
    # the tracker (issue 15) would hold the car; the mission is tested on the raw perception
    return replace(AvpConfig(), parking=ParkingConfig(**parking),  # type: ignore[arg-type]
                   tracking=TrackingConfig(enabled=False))


def phases(w: AgentWorld, vid: str = "ego") -> list[tuple[Phase, Phase]]:
    return [(r.src, r.dst) for r in w.agents[vid].mission.history]


def arrives(vid: str, at: tuple[float, float], heading: float, t: float) -> Mover:
    """A car that stands far away until ``t`` and then stands at ``at`` (from the next tick on)."""
    far = (at[0] + 300.0, at[1] + 300.0)
    return Mover(vid, [far, at], speed=1e4, t_start=t)


# -- the table ------------------------------------------------------------------------------------
def test_the_table_has_the_cycle_and_every_live_phase_can_be_lost() -> None:
    rows = {(tr.src, tr.dst) for tr in MISSION_TRANSITIONS}
    assert {(D, PK), (PK, PD), (PD, U), (U, TP), (TP, PU)} <= rows
    assert {(D, PD), (D, TP), (D, Phase.NO_BAY), (PK, D), (PD, TP), (PD, Phase.FAILED), (U, Phase.FAILED)} <= rows
    assert {p for p, q in rows if q is Phase.LOST} == {D, PK, PD, U, TP}
    assert not {p for p, _ in rows} & {PU, Phase.NO_BAY, Phase.LOST, Phase.FAILED}, "terminal phases"


def test_a_transition_not_in_the_table_is_refused_and_everything_is_recorded() -> None:
    m = Mission()
    with pytest.raises(MissionError):
        m.go(PU, 1.0, "teleported")
    m.go(PK, 2.0, "a")
    m.go(PD, 3.0, "b")
    assert [(r.t, r.src, r.dst, r.reason) for r in m.history] == [(2.0, D, PK, "a"), (3.0, PK, PD, "b")]
    assert m.to_dicts()[1] == {"t": 3.0, "from": "parking", "to": "parked", "reason": "b"}


@pytest.mark.parametrize(("path", "status", "parked", "done_without_pickup"), [
    ((), "driving", False, False),
    ((PK,), "parking", False, False),
    ((PD,), "parked", True, True),
    ((TP,), "returning_no_bay", False, False),
    ((PD, TP), "to_pickup", False, False),
    ((PD, U, TP, PU), "picked_up", False, True),
    ((Phase.NO_BAY,), "no_bay", False, True),
    ((PD, Phase.FAILED), "summon_failed", True, True),
    ((PD, U, Phase.FAILED), "summon_failed", False, True),
    ((PD, Phase.LOST), "lost", True, True),
])
def test_status_done_and_parked_are_derived(path: tuple[Phase, ...], status: str, parked: bool,
                                            done_without_pickup: bool) -> None:
    m = Mission()
    for p in path:
        m.go(p, 0.0, "test")
    assert (m.status, m.parked, m.done(pickup_pending=False)) == (status, parked, done_without_pickup)
    if m.phase is PD:
        assert not m.done(pickup_pending=True), "parked with a pick-up to come is not done"


# -- the agent, SUMO-free ---------------------------------------------------------------------------
def test_driving_parked_then_summoned_from_the_proximity_placement() -> None:
    w = AgentWorld([MSG], config(enabled=False)).run(100.0, until=lambda w: w.agents["ego"].parked)
    ag = w.agents["ego"]
    assert phases(w) == [(D, PD)] and ag.parked_in == "proximity" and ag.done
    res = w.results["ego"][-1]
    assert isinstance(res, StepResult) and res.in_bay and res.parked is not None and res.parked.bay == "pa:0"
    assert isinstance(res.events[-1], Parked) and res.events[-1].kind is EventKind.PARKED
    ag.request_pickup(w.t)
    assert not ag.done
    w.run(w.t + 200.0, until=lambda w: w.agents["ego"].status == "to_pickup")
    s = ag.summary()  # on its way to the pick-up: still names the bay it stood in
    assert s["bay"] == "pa:0" and s["status"] == "to_pickup" and s["parked"] and not s["picked_up"]
    w.run(w.t + 200.0)
    assert phases(w) == [(D, PD), (PD, TP), (TP, PU)] and ag.status == "picked_up" and ag.done
    assert any(r.bay_left == "pa:0" for r in w.results["ego"])
    assert w.kinds("ego")[-1] == "picked_up" and w.safety["ego"].collisions == 0


def test_parking_into_the_bay_and_out_again_to_the_pick_up() -> None:
    w = AgentWorld([MSG], config(enabled=True))
    ag = w.agents["ego"]
    ag.request_pickup(40.0)
    w.run(250.0)
    assert phases(w) == [(D, PK), (PK, PD), (PD, U), (U, TP), (TP, PU)]
    assert ag.parked_in == "bay" and ag.picked_up and ag.summary()["bay"] == "pa:0"
    kinds = w.kinds("ego")
    order = [kinds.index(k) for k in ("parking_manoeuvre", "parked", "summon", "left_bay", "picked_up")]
    assert order == sorted(order)
    off = [r.off_lanes for r in w.results["ego"] if r.phase in (PK, U)]
    assert off and all(off), "the simulator is told it manoeuvres off its lanes"
    assert w.safety["ego"].collisions == 0
    assert all(isinstance(e, Transition) for r in w.results["ego"] for e in r.events if e.kind is EventKind.TRANSITION)


def test_no_manoeuvre_into_any_bay_returns_to_the_pick_up() -> None:
    narrow = replace(MSG, bays=tuple(replace(b, width=2.1) for b in MSG.bays))
    w = AgentWorld([narrow], config(enabled=True)).run(60.0, until=lambda w: w.agents["ego"].phase is TP)
    assert phases(w) == [(D, TP)] and w.agents["ego"].status == "returning_no_bay"
    assert w.kinds("ego") == ["parking_failed", "parking_failed", "return_to_pickup"]


def test_no_bay_and_no_way_to_the_pick_up_stands_for_good() -> None:
    # the pick-up lies on a road the rest of the lot does not reach
    msg, names = grid_message(3, 2, dy=80.0, bays=[((0, 0), (0, 1), 0.6, "pa:0")], drop=((0, 0), (0, 1), 0.05),
                              missing={frozenset(((1, 0), (2, 0))), frozenset(((1, 1), (2, 1)))})
    msg = replace(msg, bays=tuple(replace(b, width=2.1) for b in msg.bays), pickup_node=names[("end", (2, 0), (2, 1))])
    w = AgentWorld([msg], config(enabled=True)).run(60.0)
    ag = w.agents["ego"]
    assert phases(w) == [(D, Phase.NO_BAY)] and ag.done and ag.status == "no_bay"
    assert w.kinds("ego") == ["parking_failed", "no_bay"]
    assert ag.step(w.t, w.snapshot(w.t)).events == (), "terminal: nothing more happens"


def test_a_manoeuvre_not_done_in_time_leaves_the_car_parked_where_it_is() -> None:
    w = AgentWorld([MSG], config(enabled=True, max_manoeuvre_time=1.0)).run(60.0)
    ag = w.agents["ego"]
    assert phases(w) == [(D, PK), (PK, PD)] and ag.parked_in == "manoeuvre_timeout" and ag.parked
    assert w.kinds("ego") == ["parking_manoeuvre", "parking_failed"]


def test_a_bay_blocked_for_good_is_given_up_for_the_next() -> None:
    # a car comes to stand in the bay's entrance while the ego reverses in
    blocker = arrives("blocker", (22.4, -3.8), -math.pi / 2, 9.0)
    cfg = config(enabled=True, max_replans=0, abandon_after=2.0)
    w = AgentWorld([MSG], cfg, actors=[blocker]).run(80.0, until=lambda w: len(phases(w)) >= 2)
    assert phases(w) == [(D, PK), (PK, D)]
    ag = w.agents["ego"]
    assert ag.plan.bay.id == "pa:1" and ag.parking_failures[0]["bay"] == "pa:0"
    assert w.kinds("ego")[-1] == "parking_failed" and w.results["ego"][-1].route_changed


def test_a_summon_whose_way_out_stays_blocked_fails() -> None:
    # parked in the bay by t = 28 s; at t = 30 s a car stands on the aisle right in front of it
    blocker = arrives("blocker", IN_FRONT, 0.0, 29.0)
    w = AgentWorld([MSG], config(enabled=True, summon_patience=0.0), actors=[blocker])
    w.agents["ego"].request_pickup(31.0)
    w.run(60.0)
    ag = w.agents["ego"]
    assert phases(w) == [(D, PK), (PK, PD), (PD, Phase.FAILED)]
    assert ag.status == "summon_failed" and ag.parked and ag.done
    assert w.kinds("ego")[-2:] == ["summon", "summon_failed"]


def test_a_way_out_not_completed_in_time_fails_the_summon() -> None:
    w = AgentWorld([MSG], config(enabled=True, max_manoeuvre_time=25.0))
    w.agents["ego"].request_pickup(28.0)
    w.run(29.0)
    assert phases(w)[-1] == (PD, U)
    w.actors.append(arrives("blocker", (24.8, 0.8), 0.0, w.t))  # type: ignore[attr-defined]
    w.run(90.0)
    ag = w.agents["ego"]
    assert phases(w) == [(D, PK), (PK, PD), (PD, U), (U, Phase.FAILED)]
    assert not ag.parked and ag.status == "summon_failed"


def test_a_vehicle_the_simulator_removed_is_lost() -> None:
    w = AgentWorld([MSG], config()).run(2.0)
    ag = w.agents["ego"]
    ag.mark_lost(w.t)
    assert phases(w) == [(D, Phase.LOST)] and ag.done and ag.status == "lost"
    ag.mark_lost(w.t + 1.0)
    assert len(ag.mission.history) == 1, "once done, nothing changes"
