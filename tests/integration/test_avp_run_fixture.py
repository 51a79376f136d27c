"""The pytest plugin's ``avp_run`` fixture (avp_sumo/testing/plugin.py), as a user's test uses it."""

from __future__ import annotations

import tomllib
from pathlib import Path

from avp_sumo.testing import RunSummary

ROOT = Path(__file__).resolve().parents[2]


def test_avp_run_runs_a_lot_and_returns_its_typed_summary(avp_run) -> None:
    # a path relative to this test file, and the parameters from a TOML file (in-bay parking)
    s = avp_run("../golden/lots/lot_summon/lot.sumocfg", seed=1, end=400.0, config=ROOT / "examples" / "parking.toml")
    assert isinstance(s, RunSummary)
    assert s.complete and s.error is None and s.seed == 1
    assert s.collisions == 0 and s.constraint_violations == 0
    assert [a.id for a in s.avp] == ["a1", "a2"] and s.parked == 2
    a1 = s.vehicle("a1")
    assert a1.parked_in == "bay" and a1.status == "picked_up" and a1.picked_up
    assert a1.raw["assigned_bays"] and a1.bay in a1.raw["assigned_bays"]


def test_the_plugin_is_a_pytest11_entry_point() -> None:
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    assert meta["project"]["entry-points"]["pytest11"] == {"avp_sumo": "avp_sumo.testing.plugin"}
    import avp_sumo.testing.plugin as plugin

    assert callable(plugin.avp_run)


def test_avp_run_refuses_bad_input_as_the_cli_does_before_spawning_a_run(avp_run, monkeypatch, tmp_path) -> None:
    import subprocess
    import sys

    import pytest

    from avp_sumo.errors import AvpError
    from avp_sumo.sumo import runner

    def no_run(*a: object, **k: object) -> None:
        raise AssertionError("a run process was started for input the pre-start checks refuse")

    monkeypatch.setattr(runner, "run_isolated", no_run)
    lot = ROOT / "tests" / "golden" / "lots" / "lot_summon" / "lot.sumocfg"
    bad = tmp_path / "bad.toml"
    bad.write_text("[mpc]\nts = 1.0\n", encoding="utf-8")
    with pytest.raises(AvpError) as exc:
        avp_run(lot, config=bad, end=5.0)
    cli = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "run", str(lot), "--config", str(bad), "--end", "5",
                          "--out", str(tmp_path / "cli"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert cli.returncode == 2, cli.stderr
    assert cli.stderr.strip() == f"avp-sumo: error: {exc.value}"  # the same one line
    assert "mpc.ts = 1 s must equal sim.step_length" in str(exc.value)
    with pytest.raises(AvpError, match=r"^seed must be in 0\.\.2147483647"):
        avp_run(lot, seed=-1)
    with pytest.raises(AvpError, match=r"^end must be a positive number of seconds"):
        avp_run(lot, end=float("nan"))
