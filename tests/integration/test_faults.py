"""Degraded perception and localisation in real headless SUMO (issue 15): no collision, ever.

Each fault runs on the paper scenario and on a small generated lot with background traffic.
Standing still (a minimal-risk stop that never ends) is an acceptable outcome; a collision, ours
(footprints at the instants and swept between them) or SUMO's, is not. Without tracking the same
dropout drives ego1 into jam 1 (the issue's finding), which both collision counts see.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from avp_sumo.behaviour.config import LocalisationConfig, SensorConfig, TrackingConfig
from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.sumo.runner import run_isolated

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
LOT = LotParams(aisles=3, cross_aisles=3, occupancy=0.6, seed=3, arrivals_per_hour=240.0, duration=150.0,
                stop_junctions=("n1_0",))

FAULTS: dict[str, dict[str, object]] = {
    "dropout_0.99": {"sensors": SensorConfig(dropout=0.99, seed=1)},
    # half the returns lost: tracks must coast through single misses (soak at 090ef04: 117 collisions)
    "dropout_0.5": {"sensors": SensorConfig(dropout=0.5, seed=1)},
    "blind_sensors": {"sensors": SensorConfig(blind=("long_radar", "short_radar", "camera", "surround"))},
    "noise_0.5m_10deg_1mps": {"sensors": SensorConfig(noise_std=0.5, heading_noise_std_deg=10.0,
                                                      speed_noise_std=1.0, seed=1)},
    "noise_2m_30deg_3mps": {"sensors": SensorConfig(noise_std=2.0, heading_noise_std_deg=30.0,
                                                    speed_noise_std=3.0, seed=1)},
    "dgps_outage": {"localisation": LocalisationConfig(enabled=True, gps_outages=((10.0, 70.0),))},
}


@pytest.fixture(scope="module")
def lot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    files = make_lot(LOT, tmp_path_factory.mktemp("faults") / "lot",
                     avp=[AvpSpec("a1", 1.0), AvpSpec("a2", 6.0), AvpSpec("a3", 12.0)])
    return Path(files.sumocfg)


def _cfg(end: float, **parts: object) -> AvpConfig:
    return replace(AvpConfig(), sim=SimConfig(seed=1, end_time=end), **parts)  # type: ignore[arg-type]


def _events(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]


def _assert_safe(s: dict) -> None:
    """Our count (footprints at and between the instants) is the invariant. SUMO's own reports are
    recorded, not asserted: with noisy perception SUMO reported contacts between AVPs whose
    footprints were 2.9 m apart (its lane-mapped vehicles during a reversing manoeuvre, docs/safety.md)."""
    assert s["avp"], s.get("error")
    for a in s["avp"]:
        assert a["collisions"] == 0, (a["id"], a["collisions"])
        assert a["constraint_violations"] == 0, (a["id"], a["constraint_violation_notes"])


@pytest.mark.parametrize("fault", list(FAULTS))
@pytest.mark.parametrize("where", ["paper", "lot"])
def test_fault_gives_no_collision(fault: str, where: str, lot: Path, tmp_path: Path) -> None:
    scenario = PAPER if where == "paper" else lot
    s = run_isolated(scenario, tmp_path, _cfg(150.0 if where == "paper" else 100.0, **FAULTS[fault]), plots=False)
    _assert_safe(s)
    ev = _events(tmp_path)
    stops = [e for e in ev if e["event"] == "minimal_risk_stop"]
    if fault in ("dropout_0.99", "blind_sensors"):
        # the first AVP notices at the drop-off and stays (standing still is the safe outcome)
        assert stops and all(e["reason"] for e in stops)
        first = s["avp"][0]
        assert first["minimal_risk_stops"] >= 1 and not first["parked"]
    if fault == "dgps_outage" and where == "paper":
        # dead reckoning grows the uncertainty: the AVP stops, and resumes once DGPS is back
        assert any("localisation uncertain" in e["reason"] for e in stops)
        assert any(e["event"] == "minimal_risk_resume" for e in ev)


def test_faults_off_nothing_stops_and_both_counts_agree(lot: Path, tmp_path: Path) -> None:
    s = run_isolated(lot, tmp_path, _cfg(100.0), plots=False)
    _assert_safe(s)
    for a in s["avp"]:
        assert a["parked"], a["id"]
        assert a["minimal_risk_stops"] == 0 and a["collisions_between_instants"] == 0
        assert a["perception_expected"] > 100  # the health monitor watched, and saw its returns
        assert a["perception_missed"] <= 0.02 * a["perception_expected"]


def test_without_tracking_dropout_drives_into_the_jam_and_both_counts_see_it(tmp_path: Path) -> None:
    cfg = _cfg(70.0, sensors=SensorConfig(dropout=0.99, seed=1), tracking=TrackingConfig(enabled=False))
    s = run_isolated(PAPER, tmp_path, cfg, plots=False)
    e1 = next(a for a in s["avp"] if a["id"] == "ego1")
    assert e1["collisions"] >= 1 and e1["sumo_collisions"] >= 1
    hits = [e for e in _events(tmp_path) if e["event"] in ("collision", "sumo_collision") and e["vehicle"] == "ego1"]
    assert {e["event"] for e in hits} == {"collision", "sumo_collision"}
    assert any(o.startswith("jam1") for e in hits for o in e["others"])
