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
from typing import Any, ClassVar, dataclass_transform


class EventKind(StrEnum):
    """Every kind of event (the ``event`` value of ``events.jsonl``)."""

    # the vehicle's FSM and the Global Planner
    TRANSITION = "transition"
    REPLAN = "replan"
    REPLAN_FAILED = "replan_failed"
    # the minimal-risk stop (issue 15, an addition to the paper)
    MINIMAL_RISK_STOP = "minimal_risk_stop"
    MINIMAL_RISK_RESUME = "minimal_risk_resume"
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
    ADMISSION_WAIT = "admission_wait"
    AVP_REJECTED = "avp_rejected"
    AVP_WARNING = "avp_warning"
    AVP_LOST = "avp_lost"
    COLLISION = "collision"
    PEDESTRIAN_COLLISION = "pedestrian_collision"
    TRAFFIC_HELD = "traffic_held"
    SUMO_COLLISION = "sumo_collision"
    BACKGROUND_REROUTED = "background_rerouted"
    RESERVATION_AT_RISK = "reservation_at_risk"


def _opt() -> Any:
    """An optional field: None by default, and left out of :meth:`Event.to_dict` while None."""
    return field(default=None, metadata={"omit_none": True})


@dataclass_transform(frozen_default=True, kw_only_default=True, field_specifiers=(field,))
class Event:
    """Base of every event: each subclass is a frozen, keyword-only dataclass and names its kind,
    ``class Parked(AboutBay, kind=EventKind.PARKED)``; fields shared by several kinds come from
    the mixins below (their meaning is written once)."""

    kind: ClassVar[EventKind]

    def __init_subclass__(cls, kind: EventKind | None = None, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        if kind is not None:  # None: a mixin of shared fields (:class:`AboutBay`, …), never emitted
            cls.kind = kind
        # keyword-only: a mixin's fields come first, so positional order would depend on the bases
        dataclass(frozen=True, kw_only=True)(cls)

    def to_dict(self) -> dict[str, object]:
        """``{"event": kind, <fields>}``, JSON-ready (tuples become lists)."""
        d: dict[str, object] = {"event": self.kind.value}
        for f in fields(self):
            v = getattr(self, f.name)
            if v is None and f.metadata.get("omit_none"):
                continue
            d[f.name.rstrip("_")] = list(v) if isinstance(v, tuple) else v
        return d


# -- shared fields (mixins: no kind of their own) ----------------------------------------------
class AboutBay(Event):
    """An event about one bay: ``bay`` is its id (``area:index``)."""

    bay: str


class Because(Event):
    """An event with a cause: ``reason`` says it in words, for people (not parsed)."""

    reason: str


class ToPickup(Event):
    """An event on the way to the pick-up: ``pickup_node`` is its waypoint index in the V2I map."""

    pickup_node: int


# -- FSM and global planning -------------------------------------------------------------------
class Transition(Event, kind=EventKind.TRANSITION):
    """An FSM transition (Fig. 3): source and destination mode, its number, the condition that held."""

    from_: str
    to: str
    number: int
    reason: str


class MinimalRiskStop(Because, kind=EventKind.MINIMAL_RISK_STOP):
    """The FSM entered the minimal-risk stop (transition 9) from ``from_``, for ``reason``."""

    from_: str


class MinimalRiskResume(Event, kind=EventKind.MINIMAL_RISK_RESUME):
    """Perception and localisation are healthy again: back to ``to`` (transition 10) after ``stopped_s`` s."""

    to: str
    stopped_s: float


class Replan(Event, kind=EventKind.REPLAN):
    """Global-in-the-loop found a new route: bays, the jam (m), the connection's length, whether it reverses.
    ``jam_cleared``: True when the re-plan was for a stalled connection whose jam is gone (nothing perceived
    there any more): that jam's blocks were lifted and the route may lead through it again."""

    from_bay: str
    to_bay: str
    jam: tuple[float, float]
    connection_m: float
    reverse: bool
    jam_cleared: bool | None = _opt()


class ReplanFailed(Because, kind=EventKind.REPLAN_FAILED):
    """Global-in-the-loop found nothing: the vehicle keeps its route and waits."""

    jam: tuple[float, float]


class Watchdog(Because, kind=EventKind.WATCHDOG):
    """The watchdog tripped (:mod:`avp_sumo.behaviour.watchdog`): ``action`` ``"recover"`` (a re-plan
    from where the vehicle stands; ``outcome`` says how it went) or ``"give_up"`` (the mission
    failed with ``reason``); ``recoveries`` so far."""

    action: str
    recoveries: int
    outcome: str | None = _opt()


# -- parking -----------------------------------------------------------------------------------
class ParkingManoeuvre(AboutBay, kind=EventKind.PARKING_MANOEUVRE):
    """A manoeuvre into the bay was planned (``plan_ms`` is wall-clock time). ``heading_off_deg``: set
    when the car stood at its path's end more than the proximity test's 5° off the proximity pose's
    heading (°, signed): the manoeuvre was planned from that pose."""

    direction: str
    method: str
    cusps: int
    length_m: float
    word: str
    plan_ms: float
    neighbours: int
    heading_off_deg: float | None = _opt()


class ParkingReplanned(AboutBay, kind=EventKind.PARKING_REPLANNED):
    """Held by a blocker, the manoeuvre was planned again from where the vehicle stands."""

    direction: str
    cusps: int
    length_m: float
    plan_ms: float


class ParkingHeld(Because, AboutBay, kind=EventKind.PARKING_HELD):
    """Held by a blocker and no new manoeuvre found (reported once per hold)."""


class ParkingFailed(Because, AboutBay, kind=EventKind.PARKING_FAILED):
    """The bay was given up; ``next_bay`` is the one driven to now (None: none left)."""

    next_bay: str | None


class Parked(AboutBay, kind=EventKind.PARKED):
    """Parked: ``parked_in`` is ``"bay"`` (manoeuvre), ``"proximity"`` (placed) or ``"manoeuvre_timeout"``;
    after a manoeuvre also its duration and the final pose error against the bay."""

    parked_in: str
    time_to_park_s: float
    manoeuvre_s: float | None = _opt()
    lateral_m: float | None = _opt()
    longitudinal_m: float | None = _opt()
    heading_deg: float | None = _opt()


class ReturnToPickup(ToPickup, Because, kind=EventKind.RETURN_TO_PICKUP):
    """No assigned bay left: the vehicle drives back to the pick-up node."""


class NoBay(Because, kind=EventKind.NO_BAY):
    """No bay left and no way to the pick-up: the vehicle stands where it is (terminal)."""


# -- summon ------------------------------------------------------------------------------------
class Summon(ToPickup, AboutBay, kind=EventKind.SUMMON):
    """The vehicle leaves its bay for the pick-up node (with the way out when it manoeuvres)."""

    direction: str | None = _opt()
    cusps: int | None = _opt()
    length_m: float | None = _opt()
    plan_ms: float | None = _opt()


class SummonWait(Because, ToPickup, AboutBay, kind=EventKind.SUMMON_WAIT):
    """The way out is blocked now: tried again later (reported once)."""


class SummonFailed(Because, AboutBay, kind=EventKind.SUMMON_FAILED):
    """The summon was given up (terminal)."""


class LeftBay(Event, kind=EventKind.LEFT_BAY):
    """Out of the bay, on the aisle (the infrastructure may give the bay to others)."""

    bay: str | None


class PickedUp(Event, kind=EventKind.PICKED_UP):
    """At the pick-up node; handed back to its driver."""

    node: int
    time_to_pickup_s: float


# -- orchestrator ------------------------------------------------------------------------------
class AvpTakenOver(AboutBay, kind=EventKind.AVP_TAKEN_OVER):
    """Taken over from SUMO: the bays the infrastructure assigned, and ``bay``, the one driven to first."""

    assigned_bays: tuple[str, ...]
    waited_s: float | None = _opt()  # s it waited at the drop-off for admission (absent: it did not wait)


class AdmissionWait(Event, kind=EventKind.ADMISSION_WAIT):
    """The AVP waits at the drop-off: ``active`` AVPs are on their way in the lot, ``queue`` wait before it."""

    active: int
    queue: int


class AvpRejected(Because, kind=EventKind.AVP_REJECTED):
    """The vehicle was not taken over (bad ``avp.*`` parameters, no reachable bay): it stays SUMO's."""


class AvpWarning(Because, kind=EventKind.AVP_WARNING):
    """Taken over, but part of its request was ignored."""


class AvpLost(Because, kind=EventKind.AVP_LOST):
    """The vehicle vanished from the SUMO simulation while ours (terminal)."""


class Collision(Event, kind=EventKind.COLLISION):
    """Our footprint check found contact with these vehicles (once per contact episode);
    ``between_instants``: those of them found only by the swept check between two control instants."""

    others: tuple[str, ...]
    between_instants: tuple[str, ...] | None = _opt()


class SumoCollision(Event, kind=EventKind.SUMO_COLLISION):
    """SUMO's own collision report involving this AVP (once per contact episode of the pair)."""

    others: tuple[str, ...]


class PedestrianCollision(Event, kind=EventKind.PEDESTRIAN_COLLISION):
    """Contact with these persons, by our footprint check or SUMO's (once per contact episode)."""

    persons: tuple[str, ...]


class TrafficHeld(Event, kind=EventKind.TRAFFIC_HELD):
    """A SUMO car is held before a manoeuvring AVP's corridor (vehicle = that car; once per hold)."""

    avps: tuple[str, ...]
    speed_cap: float


class BackgroundRerouted(Event, kind=EventKind.BACKGROUND_REROUTED):
    """A SUMO car heading for an AVP's bay was sent to another parkingArea (vehicle = that car)."""

    area: str
    to: str
    reserved_bay: str


class ReservationAtRisk(Event, kind=EventKind.RESERVATION_AT_RISK):
    """No other parkingArea for a SUMO car heading for an AVP's bay (vehicle = that car)."""

    area: str
    reserved_bay: str


def record(t: float, vehicle: str, ev: Event) -> dict[str, object]:
    """The ``events.jsonl`` line of ``ev`` at simulation time ``t`` (s) about ``vehicle``."""
    return {"t": round(t, 3), "vehicle": vehicle, **ev.to_dict()}
