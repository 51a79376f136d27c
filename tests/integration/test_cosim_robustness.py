"""Failure handling and step-length rules of the co-simulation (real headless SUMO)."""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

from avp_sumo.config import AvpConfig, SimConfig

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"


def _in_fresh_process(fn: Any, *args: Any) -> Any:
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(fn, *args).result()


class _DiesAfter:
    """libsumo, except that simulationStep raises after ``n`` steps (SUMO dying mid-run)."""

    def __init__(self, n: int) -> None:
        import libsumo

        self._c = libsumo
        self._n = n

    def __getattr__(self, name: str) -> Any:
        return getattr(self._c, name)

    def simulationStep(self, *a: Any) -> None:  # noqa: N802 - TraCI's name
        self._n -= 1
        if self._n < 0:
            raise self._c.FatalTraCIError("connection lost (injected)")  # what TraCI raises then
        self._c.simulationStep(*a)


def _run_dying(out: str) -> dict:
    from avp_sumo.sumo.runner import run_scenario

    cfg = replace(AvpConfig(), sim=SimConfig(end_time=300.0))
    return run_scenario(PAPER, out, cfg, plots=False, conn=_DiesAfter(60))


def test_sumo_failing_mid_run_keeps_what_was_measured(tmp_path: Path) -> None:
    s = _in_fresh_process(_run_dying, str(tmp_path))
    assert s["complete"] is False and "injected" in s["error"]
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["complete"] is False and on_disk["avp"], "the summary with the AVPs measured so far is written"
    ego1 = next(a for a in on_disk["avp"] if a["id"] == "ego1")
    assert ego1["distance_m"] > 10.0 and (tmp_path / "ego1" / "telemetry.csv").stat().st_size > 100
    assert (tmp_path / "events.jsonl").read_text().strip()


def _plugin_with_step(step: str) -> tuple[str, list[dict]]:
    import libsumo

    from avp_sumo.errors import AvpError
    from avp_sumo.sumo.bridge import sumo_binary
    from avp_sumo.sumo.plugin import attach

    libsumo.start([sumo_binary(), "-c", str(PAPER), "--step-length", step, "--no-step-log", "true",
                   "--time-to-teleport", "-1", "--collision.action", "warn"])
    try:
        try:
            h = attach(libsumo, replace(AvpConfig(), sim=SimConfig(end_time=200.0)))
        except AvpError as exc:
            return str(exc), []
        while libsumo.simulation.getTime() < 200 and not h.all_parked():
            libsumo.simulationStep()
        return "", h.summary()
    finally:
        libsumo.close()


def test_plugin_acts_every_half_second_with_a_shorter_step() -> None:
    err, summ = _in_fresh_process(_plugin_with_step, "0.25")
    assert err == ""
    assert summ and all(a["parked"] and a["collisions"] == 0 and a["constraint_violations"] == 0 for a in summ)


def test_plugin_refuses_a_step_length_that_does_not_divide_ts() -> None:
    err, _ = _in_fresh_process(_plugin_with_step, "0.3")
    assert "step length" in err and "0.3" in err


def _run_fcd(out: str) -> dict:
    from avp_sumo.sumo.runner import run_scenario

    return run_scenario(PAPER, out, replace(AvpConfig(), sim=SimConfig(end_time=40.0)), plots=False, fcd=True)


def test_fcd_output_is_written(tmp_path: Path) -> None:
    _in_fresh_process(_run_fcd, str(tmp_path))
    text = (tmp_path / "fcd.xml").read_text()
    assert "<fcd-export" in text and 'id="ego1"' in text
