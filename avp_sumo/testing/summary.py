"""The typed summary of one run (``summary.json`` as dataclasses), for tests and scripts.

``run_summary(d)`` turns the dict of :func:`avp_sumo.sumo.runner.run_scenario` (or a loaded
``summary.json``) into a :class:`RunSummary`; ``raw`` keeps every field.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["AvpSummary", "RunSummary", "run_summary"]


@dataclass(frozen=True)
class AvpSummary:
    """One AVP: ``status`` is the mission's (``parked``, ``picked_up``, ``no_bay``, …); ``error`` set
    when the vehicle was rejected at the drop-off. Times in s, clearance in m."""

    id: str
    parked: bool
    status: str | None
    bay: str | None
    parked_in: str | None
    picked_up: bool
    time_to_park_s: float | None
    replans: int
    collisions: int
    constraint_violations: int
    fallbacks: int
    min_clearance_m: float | None
    error: str | None
    raw: Mapping[str, Any]


@dataclass(frozen=True)
class RunSummary:
    """One run: ``complete`` (every AVP finished), ``error`` (why the run ended early), per-AVP
    :class:`AvpSummary` in id order; the totals over the AVPs as properties."""

    scenario: str
    seed: int | None
    complete: bool
    error: str | None
    sim_time_s: float | None
    avp: tuple[AvpSummary, ...]
    raw: Mapping[str, Any]

    @property
    def collisions(self) -> int:
        return sum(a.collisions for a in self.avp)

    @property
    def constraint_violations(self) -> int:
        return sum(a.constraint_violations for a in self.avp)

    @property
    def parked(self) -> int:
        """How many AVPs parked."""
        return sum(a.parked for a in self.avp)

    def vehicle(self, vid: str) -> AvpSummary:
        """The AVP ``vid`` (KeyError if the run has none)."""
        for a in self.avp:
            if a.id == vid:
                return a
        raise KeyError(vid)


def _avp(a: Mapping[str, Any]) -> AvpSummary:
    return AvpSummary(
        id=str(a["id"]), parked=bool(a.get("parked")), status=a.get("status"), bay=a.get("bay"),
        parked_in=a.get("parked_in"), picked_up=bool(a.get("picked_up")), time_to_park_s=a.get("time_to_park_s"),
        replans=int(a.get("replans", 0)), collisions=int(a.get("collisions", 0)),
        constraint_violations=int(a.get("constraint_violations", 0)), fallbacks=int(a.get("fallbacks", 0)),
        min_clearance_m=a.get("min_clearance_m"), error=a.get("error"), raw=a)


def run_summary(d: Mapping[str, Any]) -> RunSummary:
    """The typed view of a run's summary dict."""
    return RunSummary(scenario=str(d.get("scenario", "")), seed=d.get("seed"), complete=bool(d.get("complete")),
                      error=d.get("error"), sim_time_s=d.get("sim_time_s"),
                      avp=tuple(_avp(a) for a in d.get("avp", ())), raw=d)
