"""The exit status of ``avp-sumo run`` from its summary (README "Honest runs")."""

from __future__ import annotations

from avp_sumo.sumo.runner import EXIT_CODES, _status_of, exit_status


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
