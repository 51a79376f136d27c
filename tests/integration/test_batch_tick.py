"""The batched tick against the per-vehicle tick, in real headless SUMO (libsumo).

``tick="batched"`` (batched perception, one batched MPC step with per-vehicle OSQP solves,
subscription snapshot, grid collision check) must give the same summaries and events as
``tick="per_vehicle"`` on the paper scenario, bit for bit (wall-clock fields aside).
``tick="batched_block"`` solves the QPs as one block-diagonal OSQP problem: its closed loops
differ within OSQP's tolerance, so it must park every AVP in the same bay without collision or
violation, with times to park within 2 s of the per-vehicle tick's.
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

from avp_sumo.behaviour.config import LocalisationConfig, SensorConfig
from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.sumo.runner import run_isolated

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
WALL = ("wall_time_s", "real_time_factor", "tick_cost_s")


def _strip(s: dict) -> dict:
    out = {k: v for k, v in s.items() if k not in WALL}
    out["avp"] = [{k: v for k, v in a.items() if not k.startswith("mpc_ms")} for a in s["avp"]]
    return out


def test_batched_tick_gives_the_per_vehicle_results_on_the_paper_scenario(tmp_path: Path) -> None:
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=400.0))
    per = run_isolated(PAPER, tmp_path / "per", cfg, plots=False, tick="per_vehicle")
    bat = run_isolated(PAPER, tmp_path / "bat", cfg, plots=False, tick="batched")
    assert per["complete"] and len(per["avp"]) == 4
    assert _strip(bat) == _strip(per)
    assert (tmp_path / "bat" / "events.jsonl").read_text() == (tmp_path / "per" / "events.jsonl").read_text()
    blk = run_isolated(PAPER, tmp_path / "blk", cfg, plots=False, tick="batched_block")
    assert blk["complete"]
    for a, b in zip(per["avp"], blk["avp"], strict=True):
        assert b["parked"] and b["collisions"] == 0 and b["constraint_violations"] == 0, b
        assert b["bay"] == a["bay"]
        assert abs(b["time_to_park_s"] - a["time_to_park_s"]) <= 2.0, (a["time_to_park_s"], b["time_to_park_s"])


def test_batched_tick_gives_the_per_vehicle_results_with_noise_dropout_and_localisation(tmp_path: Path) -> None:
    # noisy sensors are perceived agent by agent (their noise streams), but their tracking is
    # prepared in the batched pass; the EKF's estimate is the pose the expectations are made from
    cfg = replace(AvpConfig(), sim=SimConfig(seed=3, end_time=400.0),
                  sensors=SensorConfig(noise_std=0.1, heading_noise_std_deg=1.0, speed_noise_std=0.05, dropout=0.2,
                                       seed=3),
                  localisation=LocalisationConfig(enabled=True))
    per = run_isolated(PAPER, tmp_path / "per", cfg, plots=False, tick="per_vehicle")
    bat = run_isolated(PAPER, tmp_path / "bat", cfg, plots=False, tick="batched")
    assert per["complete"] and len(per["avp"]) == 4
    assert _strip(bat) == _strip(per)
    assert (tmp_path / "bat" / "events.jsonl").read_text() == (tmp_path / "per" / "events.jsonl").read_text()
    for v in ("ego1", "ego2", "ego3", "ego4"):
        a, b = (_telemetry(tmp_path / k / v / "telemetry.csv") for k in ("per", "bat"))
        assert a == b, v


def _telemetry(path: Path) -> list[dict[str, str]]:
    """The rows of a telemetry file without the solver's wall-clock column."""
    with path.open(newline="") as f:
        return [{k: v for k, v in r.items() if k != "mpc_ms"} for r in csv.DictReader(f)]


def test_unknown_tick_is_refused() -> None:
    import pytest

    from avp_sumo.errors import AvpError
    from avp_sumo.sumo.orchestrator import Orchestrator

    with pytest.raises(AvpError, match="unknown tick"):
        Orchestrator(None, None, None, tick="sideways")  # type: ignore[arg-type]
