"""Admission at the drop-off: the lot lets an in-bay AVP in only while few AVPs are on their way.

An AVP that parks in its bay holds the aisle for its manoeuvre (about 20 s, docs/parking.md); the
AVPs behind it queue. Dropped off faster than they park (one every 4 s), the queue grows back to
the entry junction, blocks the cars turning off it, and the lot gridlocks (20 of 50 in their bays
after 600 s). The infrastructure therefore sequences arrivals: an AVP that reaches the drop-off
while ``max_active`` AVPs are driving, manoeuvring or leaving in the lot waits at the drop-off,
standing where SUMO inserted it (SUMO's driver holds it; followers queue behind it on the drop-off
lane, outside the lot), and is taken over in order of arrival as soon as one of them has parked
or left. Its bays are assigned then, from the occupancy at that moment.

Pure Python (no SUMO): the orchestrator asks :meth:`AdmissionQueue.admit` once per control step.
"""

from __future__ import annotations

from dataclasses import dataclass

from avp_sumo.configtools import check_int, check_range


@dataclass(frozen=True)
class AdmissionConfig:
    """``max_active``: AVPs at most in the lot that are neither parked nor gone (driving to their bay,
    parking, unparking, driving to the pick-up) before an arriving in-bay AVP waits at the drop-off;
    0 = no admission control (every AVP is taken over when SUMO inserts it, as before). AVPs that stop
    at the proximity pose (the paper's cycle) are never held. ``benchmarks/throughput_bench.py``
    measured the value (docs/parking.md)."""

    max_active: int = 8

    def __post_init__(self) -> None:
        check_int(self, "max_active")
        check_range(self, "max_active", 0, 100000)


class AdmissionQueue:
    """The AVPs waiting at the drop-off, first come first served."""

    def __init__(self, cfg: AdmissionConfig) -> None:
        self.cfg = cfg
        self.waiting: dict[str, float] = {}  # vehicle id -> time it arrived at the drop-off (s), in order

    def must_wait(self, active: int) -> bool:
        """Whether an AVP arriving now waits, with ``active`` AVPs on their way in the lot."""
        return self.cfg.max_active > 0 and (bool(self.waiting) or active >= self.cfg.max_active)

    def arrive(self, vid: str, t: float) -> None:
        self.waiting[vid] = t

    def admit(self, active: int) -> list[tuple[str, float]]:
        """(id, arrival time) of the waiting AVPs to take over now, in arrival order, given ``active``."""
        n = len(self.waiting) if self.cfg.max_active <= 0 else max(0, self.cfg.max_active - active)
        out = list(self.waiting.items())[:n]
        for vid, _ in out:
            del self.waiting[vid]
        return out

    def drop(self, vid: str) -> None:
        self.waiting.pop(vid, None)
