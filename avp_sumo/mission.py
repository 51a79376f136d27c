"""The vehicle's mission: an explicit state machine over the phases of one AVP cycle.

The behavioural FSM (:mod:`avp_sumo.behaviour.fsm`) says *how* the vehicle drives (nominal, ACC,
stop, precedence, path re-computation); the mission says *what for*. Its phases and transitions
are the data table :data:`MISSION_TRANSITIONS` — ``(from, to, label)`` rows; a transition not
in the table is a programming error (:class:`MissionError`). Every transition taken is recorded
with its time and reason (:attr:`Mission.history`).

============ ============ ================================================================
 from         to           when
============ ============ ================================================================
 driving      parking      at the proximity pose: manoeuvre into the bay planned
 driving      parked       at the proximity pose: placed in the bay (no parking manoeuvre)
 driving      to_pickup    no assigned bay left: back to the pick-up point
 driving      no_bay       no assigned bay left and no way to the pick-up point
 parking      parked       manoeuvre done (in the bay) or timed out (stopped where it is)
 parking      driving      bay abandoned (blocked for good): to the next assigned bay
 parked       unparking    summoned: the way out is planned
 parked       to_pickup    summoned: placed on the aisle (it was placed in the bay)
 driving      failed       the watchdog gave up (no progress, or the same re-plan failing)
 to_pickup    failed       the watchdog gave up
 parked       failed       summon given up
 unparking    to_pickup    out of the bay, on the aisle
 unparking    failed       way out not completed in time
 to_pickup    picked_up    at the pick-up point
 (any live)   lost         SUMO removed the vehicle
============ ============ ================================================================

``status``, ``done`` and ``parked`` are derived from the phase (and the phase it came from),
never stored.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Phase(StrEnum):
    """The mission phases (values are the strings of ``summary.json``'s phase-like fields)."""

    DRIVING = "driving"
    PARKING = "parking"
    PARKED = "parked"
    UNPARKING = "unparking"
    TO_PICKUP = "to_pickup"
    PICKED_UP = "picked_up"
    NO_BAY = "no_bay"
    LOST = "lost"
    FAILED = "failed"


class MissionError(RuntimeError):
    """A transition that the mission table does not have (a bug, not a user error)."""


@dataclass(frozen=True, slots=True)
class MissionTransition:
    """A row of the mission table."""

    src: Phase
    dst: Phase
    label: str


@dataclass(frozen=True, slots=True)
class MissionRecord:
    """One transition taken: time (s), source, destination, why."""

    t: float
    src: Phase
    dst: Phase
    reason: str


D, PK, PD, U, TP, PU = Phase.DRIVING, Phase.PARKING, Phase.PARKED, Phase.UNPARKING, Phase.TO_PICKUP, Phase.PICKED_UP
LIVE = (D, PK, PD, U, TP)
TERMINAL = frozenset({PU, Phase.NO_BAY, Phase.LOST, Phase.FAILED})

#: The mission table (see the module docstring).
MISSION_TRANSITIONS: tuple[MissionTransition, ...] = (
    MissionTransition(D, PK, "at the proximity pose: manoeuvre into the bay planned"),
    MissionTransition(D, PD, "at the proximity pose: placed in the bay"),
    MissionTransition(D, TP, "no assigned bay left: back to the pick-up point"),
    MissionTransition(D, Phase.NO_BAY, "no assigned bay left and no way to the pick-up point"),
    MissionTransition(PK, PD, "manoeuvre done or timed out"),
    MissionTransition(PK, D, "bay abandoned: to the next assigned bay"),
    MissionTransition(D, Phase.FAILED, "the watchdog gave up"),
    MissionTransition(TP, Phase.FAILED, "the watchdog gave up"),
    MissionTransition(PD, U, "summoned: way out planned"),
    MissionTransition(PD, TP, "summoned: placed on the aisle"),
    MissionTransition(PD, Phase.FAILED, "summon given up"),
    MissionTransition(U, TP, "out of the bay"),
    MissionTransition(U, Phase.FAILED, "way out not completed in time"),
    MissionTransition(TP, PU, "at the pick-up point"),
    *(MissionTransition(p, Phase.LOST, "SUMO removed the vehicle") for p in LIVE),
)
_ALLOWED = {(tr.src, tr.dst) for tr in MISSION_TRANSITIONS}

#: ``status`` of ``summary.json`` per phase (TO_PICKUP entered from DRIVING: ``returning_no_bay``).
_STATUS = {D: "driving", PK: "parking", PD: "parked", U: "unparking", TP: "to_pickup", PU: "picked_up",
           Phase.NO_BAY: "no_bay", Phase.LOST: "lost", Phase.FAILED: "summon_failed"}


class Mission:
    """The phase of one vehicle and how it got there; only :meth:`go` changes it."""

    def __init__(self, t0: float = 0.0) -> None:
        self.t0 = t0
        self._phase = Phase.DRIVING
        self._history: list[MissionRecord] = []

    @property
    def phase(self) -> Phase:
        return self._phase

    @property
    def history(self) -> tuple[MissionRecord, ...]:
        """Every transition taken, in order."""
        return tuple(self._history)

    @property
    def came_from(self) -> Phase | None:
        """The phase before the current one (None while still in the first)."""
        return self._history[-1].src if self._history else None

    def go(self, dst: Phase, t: float, reason: str) -> None:
        """Take the transition to ``dst`` at time ``t`` (s); raises :class:`MissionError` if the table has none."""
        if (self._phase, dst) not in _ALLOWED:
            raise MissionError(f"mission: no transition {self._phase.value} -> {dst.value} ({reason})")
        self._history.append(MissionRecord(t, self._phase, dst, reason))
        self._phase = dst

    # -- derived ---------------------------------------------------------------------------
    @property
    def terminal(self) -> bool:
        return self._phase in TERMINAL

    @property
    def parked(self) -> bool:
        """Standing in (or placed at) its bay: parked, or failed/lost while parked."""
        p = self._phase
        return p is PD or (p in (Phase.FAILED, Phase.LOST) and self.came_from is PD)

    def done(self, pickup_pending: bool) -> bool:
        """Nothing more to do: terminal, or parked with no pick-up requested."""
        return self.terminal or (self._phase is PD and not pickup_pending)

    @property
    def status(self) -> str:
        """The ``status`` of ``summary.json``."""
        if self._phase is TP and self.came_from is D:
            return "returning_no_bay"
        if self._phase is Phase.FAILED and self.came_from in (D, TP):
            return "failed"  # the watchdog gave up while it drove
        return _STATUS[self._phase]

    def to_dicts(self) -> list[dict[str, object]]:
        """The history as JSON-ready rows."""
        return [{"t": round(r.t, 2), "from": r.src.value, "to": r.dst.value, "reason": r.reason}
                for r in self._history]
