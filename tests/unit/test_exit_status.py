"""The exit status of ``avp-sumo run`` from its summary (README "Honest runs")."""

from __future__ import annotations

from avp_sumo.sumo.runner import EXIT_CODES, _status_of, _why_unfinished, exit_status


def _s(**kw: object) -> dict[str, object]:
    return {"error": None, "interrupted": None, "rejected": [], "lost": [], "not_handled": [], **kw}


def test_exit_codes() -> None:
    assert exit_status(_s()) == 0
    assert exit_status(_s(rejected=[{"id": "a", "reason": "x"}])) == 3
    assert exit_status(_s(lost=[{"id": "a", "reason": "x"}])) == 3
    assert exit_status(_s(not_handled=[{"id": "a", "status": "driving"}])) == 3
    assert exit_status(_s(error="FatalTraCIError: x", not_handled=[{"id": "a", "status": "driving"}])) == 1
    assert exit_status(_s(interrupted="SIGTERM", error="x")) == 143
    assert exit_status(_s(interrupted="SIGINT")) == 130
    assert set(EXIT_CODES) == {0, 1, 2, 3, 130, 143}


def test_status_of_an_avp() -> None:
    assert _status_of(None) == "not_departed"
    assert _status_of({"error": "no free bay"}) == "rejected"
    assert _status_of({"status": "parked", "parked": True, "parked_in": "bay"}) == "parked"
    assert _status_of({"status": "parked", "parked": True, "parked_in": "proximity"}) == "parked"
    # a manoeuvre that timed out stopped short of the bay: not parked
    assert _status_of({"status": "parked", "parked": True, "parked_in": "manoeuvre_timeout"}) == "manoeuvre_timeout"
    assert _status_of({"status": "picked_up", "picked_up": True}) == "picked_up"
    assert _status_of({"status": "lost"}) == "lost"


def test_an_unfinished_avp_says_why() -> None:
    """not_handled carries a reason for AVPs still on their way, waiting or never inserted (issue 16)."""
    assert "not inserted" in _why_unfinished(None)["reason"]  # type: ignore[operator]
    w = _why_unfinished({"id": "a", "status": "waiting_admission", "admission_wait_s": 12.5})
    assert w == {"reason": "waiting at the drop-off for admission for 12.5 s"}
    d = _why_unfinished({"id": "a", "status": "driving", "unfinished": "stop, 90 s without progress"})
    assert d == {"reason": "stop, 90 s without progress"}
    # a terminal status says it already (and the watchdog's give-up reason is in the events)
    assert _why_unfinished({"id": "a", "status": "failed"}) == {}
