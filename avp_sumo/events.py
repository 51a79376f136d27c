"""Typed events: what an AVP (or the orchestrator about it) reports, one frozen dataclass per kind.

The agent returns them in :attr:`avp_sumo.contract.StepResult.events`; the orchestrator stamps
each with the simulation time and the vehicle id and writes it as one JSON line of
``events.jsonl`` (:func:`record`): ``{"t": …, "event": <kind>, "vehicle": <id>, <fields>}``.
A field whose name ends in ``_`` drops the underscore (``from_`` → ``"from"``); optional fields
(declared with :func:`_opt`) are left out while they are None. Units: m, s, degrees where the
name says so; positions in the internal frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import StrEnum
from typing import Any, ClassVar


class EventKind(StrEnum):
    """Every kind of event (the ``event`` value of ``events.jsonl``)."""

    # the vehicle's FSM and the Global Planner
    TRANSITION = "transition"
    REPLAN = "replan"
    REPLAN_FAILED = "replan_failed"
    WATCHDOG = "watchdog"
    # parking (into the bay)
    PARKING_MANOEUVRE = "parking_manoeuvre"
    PARKING_REPLANNED = "parking_replanned"
    PARKING_HELD = "parking_held"
    PARKING_FAILED = "parking_failed"
    PARKED = "parked"
    RETURN_TO_PICKUP = "return_to_pickup"
    NO_BAY = "no_bay"
    # summon (out of the bay, to the pick-up point)
    SUMMON = "summon"
    SUMMON_WAIT = "summon_wait"
    SUMMON_FAILED = "summon_failed"
    LEFT_BAY = "left_bay"
    PICKED_UP = "picked_up"
    # the orchestrator's
    AVP_TAKEN_OVER = "avp_taken_over"
    AVP_REJECTED = "avp_rejected"
    AVP_WARNING = "avp_warning"
    AVP_LOST = "avp_lost"
    COLLISION = "collision"
    BACKGROUND_REROUTED = "background_rerouted"
    RESERVATION_AT_RISK = "reservation_at_risk"


def _opt() -> Any:
    """An optional field: None by default, and left out of :meth:`Event.to_dict` while None."""
    return field(default=None, metadata={"omit_none": True})


@dataclass(frozen=True)
class Event:
    """Base of every event; ``kind`` is fixed per subclass."""

    kind: ClassVar[EventKind]

    def to_dict(self) -> dict[str, object]:
        """``{"event": kind, <fields>}``, JSON-ready (tuples become lists)."""
        d: dict[str, object] = {"event": self.kind.value}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.metadata.get("omit_none"):
                continue
            d[f.name.rstrip("_")] = list(v) if isinstance(v, tuple) else v
        return d


# -- FSM and global planning -------------------------------------------------------------------
@dataclass(frozen=True)
class Transition(Event):
    """An FSM transition (Fig. 3): source and destination mode, its number, the condition that held."""

    kind: ClassVar[EventKind] = EventKind.TRANSITION
    from_: str
    to: str
    number: int
    reason: str


@dataclass(frozen=True)
class Replan(Event):
    """Global-in-the-loop found a new route: bays, the jam (m), the connection's length, whether it reverses."""

    kind: ClassVar[EventKind] = EventKind.REPLAN
    from_bay: str
    to_bay: str
    jam: tuple[float, float]
    connection_m: float
    reverse: bool


@dataclass(frozen=True)
class ReplanFailed(Event):
    """Global-in-the-loop found nothing: the vehicle keeps its route and waits."""

    kind: ClassVar[EventKind] = EventKind.REPLAN_FAILED
    reason: str
    jam: tuple[float, float]


@dataclass(frozen=True)
class Watchdog(Event):
    """The watchdog tripped (:mod:`avp_sumo.behaviour.watchdog`): ``action`` ``"recover"`` (a re-plan
    from where the vehicle stands; ``outcome`` says how it went) or ``"give_up"`` (the mission
    failed with ``reason``); ``recoveries`` so far."""

    kind: ClassVar[EventKind] = EventKind.WATCHDOG
    action: str
    reason: str
    recoveries: int
    outcome: str | None = _opt()


# -- parking -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class ParkingManoeuvre(Event):
    """A manoeuvre into the bay was planned (``plan_ms`` is wall-clock time)."""

    kind: ClassVar[EventKind] = EventKind.PARKING_MANOEUVRE
    bay: str
    direction: str
    method: str
    cusps: int
    length_m: float
    word: str
    plan_ms: float
    neighbours: int


@dataclass(frozen=True)
class ParkingReplanned(Event):
    """Held by a blocker, the manoeuvre was planned again from where the vehicle stands."""

    kind: ClassVar[EventKind] = EventKind.PARKING_REPLANNED
    bay: str
    direction: str
    cusps: int
    length_m: float
    plan_ms: float


@dataclass(frozen=True)
class ParkingHeld(Event):
    """Held by a blocker and no new manoeuvre found (reported once per hold)."""

    kind: ClassVar[EventKind] = EventKind.PARKING_HELD
    bay: str
    reason: str


@dataclass(frozen=True)
class ParkingFailed(Event):
    """The bay was given up; ``next_bay`` is the one driven to now (None: none left)."""

    kind: ClassVar[EventKind] = EventKind.PARKING_FAILED
    bay: str
    reason: str
    next_bay: str | None


@dataclass(frozen=True)
class Parked(Event):
    """Parked: ``parked_in`` is ``"bay"`` (manoeuvre), ``"proximity"`` (placed) or ``"manoeuvre_timeout"``;
    after a manoeuvre also its duration and the final pose error against the bay."""

    kind: ClassVar[EventKind] = EventKind.PARKED
    bay: str
    parked_in: str
    time_to_park_s: float
    manoeuvre_s: float | None = _opt()
    lateral_m: float | None = _opt()
    longitudinal_m: float | None = _opt()
    heading_deg: float | None = _opt()


@dataclass(frozen=True)
class ReturnToPickup(Event):
    """No assigned bay left: the vehicle drives back to the pick-up node."""

    kind: ClassVar[EventKind] = EventKind.RETURN_TO_PICKUP
    reason: str
    pickup_node: int


@dataclass(frozen=True)
class NoBay(Event):
    """No bay left and no way to the pick-up: the vehicle stands where it is (terminal)."""

    kind: ClassVar[EventKind] = EventKind.NO_BAY
    reason: str


# -- summon ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Summon(Event):
    """The vehicle leaves its bay for the pick-up node (with the way out when it manoeuvres)."""

    kind: ClassVar[EventKind] = EventKind.SUMMON
    bay: str
    pickup_node: int
    direction: str | None = _opt()
    cusps: int | None = _opt()
    length_m: float | None = _opt()
    plan_ms: float | None = _opt()


@dataclass(frozen=True)
class SummonWait(Event):
    """The way out is blocked now: tried again later (reported once)."""

    kind: ClassVar[EventKind] = EventKind.SUMMON_WAIT
    bay: str
    pickup_node: int
    reason: str


@dataclass(frozen=True)
class SummonFailed(Event):
    """The summon was given up (terminal)."""

    kind: ClassVar[EventKind] = EventKind.SUMMON_FAILED
    bay: str
    reason: str


@dataclass(frozen=True)
class LeftBay(Event):
    """Out of the bay, on the aisle (the infrastructure may give the bay to others)."""

    kind: ClassVar[EventKind] = EventKind.LEFT_BAY
    bay: str | None


@dataclass(frozen=True)
class PickedUp(Event):
    """At the pick-up node; handed back to its driver."""

    kind: ClassVar[EventKind] = EventKind.PICKED_UP
    node: int
    time_to_pickup_s: float


# -- orchestrator ------------------------------------------------------------------------------
@dataclass(frozen=True)
class AvpTakenOver(Event):
    kind: ClassVar[EventKind] = EventKind.AVP_TAKEN_OVER
    assigned_bays: tuple[str, ...]
    bay: str


@dataclass(frozen=True)
class AvpRejected(Event):
    kind: ClassVar[EventKind] = EventKind.AVP_REJECTED
    reason: str


@dataclass(frozen=True)
class AvpWarning(Event):
    kind: ClassVar[EventKind] = EventKind.AVP_WARNING
    reason: str


@dataclass(frozen=True)
class AvpLost(Event):
    kind: ClassVar[EventKind] = EventKind.AVP_LOST
    reason: str


@dataclass(frozen=True)
class Collision(Event):
    """Our footprint check found contact with these vehicles (once per contact episode)."""

    kind: ClassVar[EventKind] = EventKind.COLLISION
    others: tuple[str, ...]


@dataclass(frozen=True)
class BackgroundRerouted(Event):
    """A SUMO car heading for an AVP's bay was sent to another parkingArea (vehicle = that car)."""

    kind: ClassVar[EventKind] = EventKind.BACKGROUND_REROUTED
    area: str
    to: str
    reserved_bay: str


@dataclass(frozen=True)
class ReservationAtRisk(Event):
    """No other parkingArea for a SUMO car heading for an AVP's bay (vehicle = that car)."""

    kind: ClassVar[EventKind] = EventKind.RESERVATION_AT_RISK
    area: str
    reserved_bay: str


def record(t: float, vehicle: str, ev: Event) -> dict[str, object]:
    """The ``events.jsonl`` line of ``ev`` at simulation time ``t`` (s) about ``vehicle``."""
    return {"t": round(t, 3), "vehicle": vehicle, **ev.to_dict()}
