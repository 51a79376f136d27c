"""Admission at the drop-off in a real co-simulation: an in-bay AVP that arrives while the lot has
``max_active`` AVPs on their way waits where SUMO inserted it, is taken over when one has parked, and
one still waiting at the end is reported (``waiting_admission``), never silently dropped."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.admission import AdmissionConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.sumo.runner import exit_status, run_isolated


def test_arrivals_wait_at_the_drop_off_while_the_lot_is_full_of_avps_on_their_way(tmp_path: Path) -> None:
    lot = make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.5, seed=3), tmp_path / "lot", "lot",
                   avp=[AvpSpec(f"a{i}", 1.0 + 3.0 * i) for i in range(4)])
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=60.0), admission=AdmissionConfig(max_active=1))
    s = run_isolated(lot.sumocfg, tmp_path / "run", cfg, plots=False)
    ev = [json.loads(x) for x in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    by = {a["id"]: a for a in s["avp"]}
    assert by["a0"]["parked_in"] == "bay" and "admission_wait_s" not in by["a0"]
    parked_at = next(e["t"] for e in ev if e["event"] == "parked" and e["vehicle"] == "a0")
    waited = [e for e in ev if e["event"] == "admission_wait"]
    assert [e["vehicle"] for e in waited][:2] == ["a1", "a2"] and waited[0]["active"] == 1
    taken = {e["vehicle"]: e for e in ev if e["event"] == "avp_taken_over"}
    # a1 is taken over only once a0 has parked (one AVP on its way at a time), after waiting for it
    assert taken["a1"]["t"] >= parked_at and taken["a1"]["waited_s"] > 0.0
    assert by["a1"]["admission_wait_s"] == taken["a1"]["waited_s"]
    # a2 still waits at the end (a1 is on its way), a3 could not be inserted behind it: both reported
    assert "a2" not in taken and by["a2"]["status"] == "waiting_admission" and by["a2"]["admission_wait_s"] > 0
    nh = {n["id"]: n["status"] for n in s["not_handled"]}
    assert nh["a2"] == "waiting_admission" and nh.get("a3") in ("not_departed", "waiting_admission")
    assert exit_status(s) == 3 and not s["complete"]
    assert all(a.get("collisions", 0) == 0 for a in s["avp"])


def test_the_cli_reports_an_avp_still_waiting_at_the_drop_off(tmp_path: Path) -> None:
    """``avp-sumo run`` prints a line for an AVP never taken over (it has no stack, no bay, no figures) and
    exits 3; before it died with a KeyError traceback while printing the results."""
    import subprocess
    import sys

    lot = make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.5, seed=3), tmp_path / "lot", "lot",
                   avp=[AvpSpec(f"a{i}", 1.0 + 3.0 * i) for i in range(4)])
    toml = tmp_path / "p.toml"
    toml.write_text("[admission]\nmax_active = 1\n")
    r = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "run", str(lot.sumocfg), "--out", str(tmp_path / "run"),
                        "--config", str(toml), "--end", "60", "--seed", "1", "--no-plots", "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 3, r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert "a2: parked=False status=waiting_admission waited=" in r.stdout
    assert "a2 waiting_admission" in r.stderr  # the one-line reason on stderr
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["complete"] is False
