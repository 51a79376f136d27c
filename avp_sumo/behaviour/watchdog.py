"""Watchdog of one AVP: no silent standstill, no endless re-plan loop (issue 15, item 6).

Two symptoms were seen in sweeps: an AVP that stood 570 s 0.11 m from its path's end but 5.5°
off (the proximity test needs 5°), with no event; and an AVP whose re-plan failed and that then
cycled Nominal → Stop → Path re-computation → Nominal every 0.5 s for 400 s (33 identical
``replan_failed`` events). The watchdog turns both into a bounded, reported sequence:

1. it watches the vehicle's *progress* while its mission moves it (driving, to the pick-up):
   the remaining distance to its goal (along the path, plus the pose error at its end) must
   shrink by ``progress_distance`` within ``no_progress_time``; and it counts *identical*
   re-plan failures in a row (same reason, same jam within ``same_jam_distance``);
2. when either trips: an event ``watchdog`` with the reason, and a *recovery* — a re-plan from
   where the car stands (the agent asks the Global Planner for a connection from its pose onto
   a route to its bays);
3. after ``max_recoveries`` recoveries without progress: *give up* — the mission ends
   ``failed`` with the reason (the vehicle stands where it is), instead of waiting to the horizon.

A minimal-risk hold (the FSM's ``Minimal-risk stop``: perception cannot show the path ahead free,
a deliberate standstill reported by its own events) is not a stall: its time does not count
towards ``no_progress_time`` (the window is paused, not restarted, so a vehicle flapping between
hold and Nominal without moving still trips), and a re-plan would not cure what it waits for. A
hold that does not end must still end: once the hold time since the last progress reaches
``max_hold_time`` the watchdog gives up at once (no recoveries), with the hold's reason.

Pure bookkeeping: the agent feeds it once per step and acts on what :meth:`Watchdog.step`
returns. Times in s, distances in m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from avp_sumo.configtools import check_bool, check_range


@dataclass(frozen=True)
class WatchdogConfig:
    """When the watchdog acts. Defaults leave every run of the paper scenario untouched."""

    enabled: bool = True
    no_progress_time: float = 60.0  # s moving towards the goal by less than progress_distance
    progress_distance: float = 0.5  # m the remaining distance must shrink by to count as progress
    replan_repeats: int = 4  # identical failed re-plans in a row that make a loop
    same_jam_distance: float = 3.0  # m; failures at jams closer than this are the same
    max_recoveries: int = 2  # re-plans from where the car stands before giving up
    max_hold_time: float = 300.0  # s in minimal-risk hold (since the last progress) before giving up

    def __post_init__(self) -> None:
        check_bool(self, "enabled")
        check_range(self, "no_progress_time", 1.0, 1e5)
        check_range(self, "progress_distance", 0.01, 100.0)
        check_range(self, "replan_repeats", 2, 1000)
        check_range(self, "same_jam_distance", 0.0, 100.0)
        check_range(self, "max_recoveries", 0, 100)
        check_range(self, "max_hold_time", 1.0, 1e5)


class Action(StrEnum):
    NONE = "none"
    RECOVER = "recover"  # emit the event and re-plan from where the vehicle stands
    GIVE_UP = "give_up"  # end the mission: failed, with the reason


@dataclass(frozen=True, slots=True)
class Verdict:
    """What the agent must do now, and why (``reason`` is empty with :attr:`Action.NONE`)."""

    action: Action = Action.NONE
    reason: str = ""
    recoveries: int = 0


class Watchdog:
    """Progress and re-plan-loop monitor of one vehicle (see the module docstring)."""

    def __init__(self, cfg: WatchdogConfig | None = None) -> None:
        self.cfg = cfg or WatchdogConfig()
        self.recoveries = 0
        self._best = math.inf  # least remaining distance seen since the last progress
        self._t_progress: float | None = None
        self._fail_key: tuple[str, float, float] | None = None
        self._fail_run = 0
        self._held = 0.0  # s in minimal-risk hold since the last progress (not counted as no progress)
        self._last_t: float | None = None
        self.trips: list[tuple[float, str]] = []  # (t, reason) of every recovery and the give-up

    def reset(self, t: float) -> None:
        """Forget the progress history (a new plan, a phase without driving)."""
        self._best = math.inf
        self._t_progress = t
        self._held = 0.0

    def new_plan(self, t: float) -> None:
        """A re-plan succeeded: the route changed, progress is measured afresh; loops are broken."""
        self.reset(t)
        self._fail_key, self._fail_run = None, 0

    def no_progress_s(self, t: float) -> float:
        """Time (s) without progress at ``t``, minimal-risk holds not counted (0 before the first step)."""
        return 0.0 if self._t_progress is None else max(0.0, t - self._t_progress - self._held)

    def replan_failed(self, reason: str, jam: tuple[float, float]) -> None:
        """Count a failed re-plan (consecutive identical ones form a loop)."""
        k = self._fail_key
        same = k is not None and k[0] == reason and math.hypot(jam[0] - k[1], jam[1] - k[2]) <= \
            self.cfg.same_jam_distance
        self._fail_run = self._fail_run + 1 if same else 1
        self._fail_key = (reason, float(jam[0]), float(jam[1]))

    def step(self, t: float, remaining: float, stopped: bool, hold: str | None = None) -> Verdict:
        """Feed one step of a driving phase: ``remaining`` (m) to the goal, ``stopped`` (|v| small),
        ``hold``: the reason of the minimal-risk hold the vehicle is in (None: not in one).

        Returns :attr:`Action.RECOVER` or :attr:`Action.GIVE_UP` when the watchdog trips (only
        while the vehicle stands, so that a give-up never leaves a moving car); else NONE.
        """
        c = self.cfg
        if not c.enabled:
            return Verdict()
        if self._t_progress is None:
            self._t_progress = t
        if hold is not None and self._last_t is not None:
            self._held += max(0.0, t - self._last_t)
        self._last_t = t
        if not math.isfinite(self._best):  # the first step of a window: its reference
            self._best = remaining
        elif remaining <= self._best - c.progress_distance:
            self._best = remaining
            self._t_progress = t
            self._held = 0.0
        if hold is not None:  # a deliberate, reported hold: no stall, but not for ever
            if self._held < c.max_hold_time or not stopped:
                return Verdict()
            reason = f"minimal-risk hold for {self._held:.0f} s ({hold})"
            self.trips.append((t, reason))
            return Verdict(Action.GIVE_UP, f"watchdog gave up: {reason}", self.recoveries)
        reason = ""
        idle = t - self._t_progress - self._held  # time without progress, holds not counted
        if self._fail_run >= c.replan_repeats and self._fail_key is not None:
            reason = (f"the same re-plan failed {self._fail_run} times in a row "
                      f"({self._fail_key[0]}; jam at {self._fail_key[1]:.1f}, {self._fail_key[2]:.1f})")
        elif idle >= c.no_progress_time:
            reason = (f"no progress for {idle:.0f} s "
                      f"({remaining:.2f} m from the goal of its plan)")
        if not reason or not stopped:
            return Verdict()
        if self.recoveries >= c.max_recoveries:
            self.trips.append((t, reason))
            return Verdict(Action.GIVE_UP, f"watchdog gave up after {self.recoveries} recoveries: {reason}",
                           self.recoveries)
        self.recoveries += 1
        self.trips.append((t, reason))
        # measured afresh after the recovery: a new window, a new loop count
        self.reset(t)
        self._fail_key, self._fail_run = None, 0
        return Verdict(Action.RECOVER, reason, self.recoveries)
