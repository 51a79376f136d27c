"""The watchdog's bookkeeping (no SUMO): progress windows, re-plan loops, recoveries, give-up."""

from __future__ import annotations

import pytest

from avp_sumo.behaviour.watchdog import Action, Watchdog, WatchdogConfig
from avp_sumo.configtools import from_mapping
from avp_sumo.errors import ConfigError


def test_progress_keeps_it_quiet() -> None:
    w = Watchdog(WatchdogConfig(no_progress_time=10.0))
    for k in range(200):  # 1 m per 0.5 s step
        assert w.step(0.5 * k, 200.0 - k, stopped=False).action is Action.NONE


def test_standstill_near_the_goal_recovers_then_gives_up() -> None:
    """The 0.11 m / 5.5° case: standing still close to the goal trips after no_progress_time."""
    w = Watchdog(WatchdogConfig(no_progress_time=20.0, max_recoveries=2))
    acts = []
    for k in range(400):
        v = w.step(0.5 * k, 0.11, stopped=True)
        if v.action is not Action.NONE:
            acts.append((0.5 * k, v.action, v.reason))
    assert [a[1] for a in acts[:3]] == [Action.RECOVER, Action.RECOVER, Action.GIVE_UP]
    assert acts[0][0] == pytest.approx(20.0) and acts[1][0] == pytest.approx(40.0)
    assert "no progress" in acts[0][2] and "gave up after 2 recoveries" in acts[2][2]


def test_a_moving_vehicle_is_never_given_up() -> None:
    w = Watchdog(WatchdogConfig(no_progress_time=5.0, max_recoveries=0))
    assert all(w.step(0.5 * k, 10.0, stopped=False).action is Action.NONE for k in range(100))
    assert w.step(50.0, 10.0, stopped=True).action is Action.GIVE_UP


def test_identical_replan_failures_are_a_loop() -> None:
    w = Watchdog(WatchdogConfig(replan_repeats=3, max_recoveries=1))
    t = 0.0
    for _ in range(2):
        w.replan_failed("no feasible connection", (55.7, 42.5))
        assert w.step(t, 30.0 - t, stopped=True).action is Action.NONE
        t += 5.0
    w.replan_failed("no feasible connection", (55.9, 42.4))  # the same jam (within 3 m)
    v = w.step(t, 30.0 - t, stopped=True)
    assert v.action is Action.RECOVER and "same re-plan failed 3 times" in v.reason
    # another jam breaks the run; a success resets it
    w.replan_failed("no feasible connection", (10.0, 10.0))
    w.replan_failed("no feasible connection", (55.7, 42.5))
    w.new_plan(t)
    assert w.step(t + 1, 1.0, stopped=True).action is Action.NONE


def test_disabled_and_validated() -> None:
    w = Watchdog(WatchdogConfig(enabled=False, no_progress_time=1.0))
    assert all(w.step(float(k), 1.0, stopped=True).action is Action.NONE for k in range(100))
    with pytest.raises(ConfigError):
        WatchdogConfig(no_progress_time=0.0)
    with pytest.raises(ConfigError):
        from_mapping(WatchdogConfig, {"max_recoveries": -1})
    with pytest.raises(ConfigError):
        from_mapping(WatchdogConfig, {"enabled": "yes"})


def test_a_minimal_risk_hold_is_not_a_stall_but_ends_in_a_give_up() -> None:
    """Standing in a minimal-risk hold does not count as no progress (no recovery: a re-plan would not
    cure the perception it waits for); a hold of max_hold_time gives up at once, with its reason."""
    w = Watchdog(WatchdogConfig(no_progress_time=20.0, max_recoveries=2, max_hold_time=100.0))
    acts = []
    for k in range(400):
        v = w.step(0.5 * k, 30.0, stopped=True, hold="perception degraded: long_radar blind")
        if v.action is not Action.NONE:
            acts.append((0.5 * k, v))
    assert acts and acts[0][0] == 100.0 and all(v.action is Action.GIVE_UP for _, v in acts)
    assert "minimal-risk hold for 100 s (perception degraded: long_radar blind)" in acts[0][1].reason
    assert w.recoveries == 0


def test_hold_time_is_paused_not_restarted_and_progress_clears_it() -> None:
    c = WatchdogConfig(no_progress_time=20.0, max_recoveries=0, max_hold_time=50.0)
    # 15 s standing, 30 s hold, 4.5 s standing: 19.5 s without progress outside the hold, no trip yet
    w, t = Watchdog(c), 0.0
    for k in range(100):
        t = 0.5 * k
        hold = "x" if 15.0 <= t < 45.0 else None
        assert w.step(t, 30.0, stopped=True, hold=hold).action is Action.NONE
    assert w.step(50.0, 30.0, stopped=True).action is Action.GIVE_UP  # 20 s outside holds: a stall
    # flapping hold <-> no hold without moving: the holds add up to max_hold_time
    w = Watchdog(WatchdogConfig(no_progress_time=1000.0, max_hold_time=50.0))
    got = [w.step(0.5 * k, 30.0, stopped=True, hold="x" if k % 4 else None).action for k in range(200)]
    assert Action.GIVE_UP in got and got.index(Action.GIVE_UP) * 0.5 < 80.0
    # progress clears the hold time: moving on between short holds never gives up
    w = Watchdog(WatchdogConfig(no_progress_time=20.0, max_hold_time=10.0))
    for k in range(400):
        hold = "x" if k % 30 < 15 else None
        assert w.step(0.5 * k, 300.0 - 0.5 * k, stopped=hold is not None, hold=hold).action is Action.NONE
    with pytest.raises(ConfigError):
        WatchdogConfig(max_hold_time=0.0)
