"""The watchdog in real co-simulations (issue 15, item 6): re-plan loops end in a reported give-up.

tests/golden/lots/lot_narrow: every bay is too narrow, so n0 gives its bays up and returns to the
pick-up, while n1's re-plan fails again and again (52 identical ``replan_failed`` events until
the horizon in the golden run, recorded without the watchdog). With the watchdog on (the
default) n1 is never left in a silent loop: watchdog events with the reason, re-plans from where
it stands, and finally a give-up (mission ``failed``, the reason in the events), and the run says
so (not handled). The same lot with the watchdog off is the golden run (tests/golden).
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from avp_sumo.config import AvpConfig, SimConfig, load_config
from avp_sumo.errors import ConfigError
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.sumo.runner import exit_status, run_isolated

ROOT = Path(__file__).resolve().parents[2]
NARROW = ROOT / "tests" / "golden" / "lots" / "lot_narrow" / "lot.sumocfg"


def test_replan_loop_ends_in_a_reported_give_up(tmp_path: Path) -> None:
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=300.0),
                  parking=ParkingConfig(enabled=True, perception="ground_truth"))
    s = run_isolated(NARROW, tmp_path, cfg, plots=False)
    ev = [json.loads(x) for x in (tmp_path / "events.jsonl").read_text().splitlines()]
    wd = [e for e in ev if e["event"] == "watchdog" and e["vehicle"] == "n1"]
    assert wd, "the loop was noticed"
    assert [e["action"] for e in wd][-1] == "give_up" and all(e["action"] == "recover" for e in wd[:-1])
    assert "same re-plan failed" in wd[0]["reason"] or "no progress" in wd[0]["reason"]
    n1 = next(a for a in s["avp"] if a["id"] == "n1")
    assert n1["status"] == "failed" and n1["parked"] is False and n1["collisions"] == 0
    failed = sum(1 for e in ev if e["event"] == "replan_failed" and e["vehicle"] == "n1")
    assert failed < 52, "bounded: fewer identical failures than the golden run's silent loop"
    assert {"id": "n1", "status": "failed"} in s["not_handled"] and exit_status(s) == 3
    # after the give-up nothing more is asked of n1 (its last event is the give-up)
    assert [e for e in ev if e["vehicle"] == "n1"][-1]["event"] == "watchdog"


@pytest.mark.parametrize("body", ["[behaviour.watchdog]\nno_progress_time = -1\n",
                                  "[behaviour.watchdog]\nenabled = \"yes\"\n",
                                  "[behaviour.watchdog]\nmax_recoverie = 2\n"])
def test_watchdog_config_is_validated(tmp_path: Path, body: str) -> None:
    p = tmp_path / "w.toml"
    p.write_text(body, encoding="utf-8")
    with pytest.raises(ConfigError) as ei:
        load_config(p)
    assert "\n" not in str(ei.value) and ("watchdog" in str(ei.value) or "Watchdog" in str(ei.value))
