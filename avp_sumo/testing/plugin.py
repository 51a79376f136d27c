"""The avp_sumo pytest plugin (entry point ``pytest11``): regression tests of your own lots.

Installed with avp_sumo, it gives every test the fixture ``avp_run``::

    def test_my_lot(avp_run):
        s = avp_run("lot.sumocfg", seed=1)
        assert s.collisions == 0 and s.complete

``avp_run(sumocfg, seed=1, end=None, config=None, out=None)`` runs the scenario headless
(libsumo) in a fresh process (:func:`avp_sumo.sumo.runner.run_isolated`) and returns its
:class:`~avp_sumo.testing.summary.RunSummary`. ``sumocfg``: a path, relative ones found from
the working directory or else beside the test file; ``config``: an
:class:`~avp_sumo.config.AvpConfig` or the path of a TOML file; ``end``: simulated seconds at
most; ``out``: where the run's files go (default: a temporary directory of the test).

Bad input is refused as ``avp-sumo run`` refuses it, before the run's process is spawned:
``seed`` and ``end`` are checked like ``--seed`` / ``--end``, and the scenario and configuration
go through the same pre-start checks (:func:`avp_sumo.sumo.runner.preflight`: timing, every
AVP's bays and reachability, SUMO loading every file). The exception is the CLI's
(:class:`~avp_sumo.errors.AvpError`, e.g. ``ScenarioError``) with the same one-line message
the CLI prints after ``avp-sumo: error:``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from avp_sumo.testing.summary import RunSummary

AvpRun = Callable[..., "RunSummary"]


@pytest.fixture
def avp_run(request: pytest.FixtureRequest, tmp_path: Path) -> AvpRun:
    """Run a SUMO scenario with avp_sumo, headless in a fresh process; returns its typed summary."""
    from avp_sumo.config import AvpConfig, load_config
    from avp_sumo.sumo import runner
    from avp_sumo.testing.summary import run_summary

    here = Path(str(request.path)).parent
    runs = [0]

    def run(sumocfg: str | os.PathLike[str], seed: int = 1, end: float | None = None,
            config: AvpConfig | str | os.PathLike[str] | None = None,
            out: str | os.PathLike[str] | None = None, **kwargs: Any) -> RunSummary:
        p = Path(sumocfg)
        if not p.is_absolute() and not p.exists() and (here / p).exists():
            p = here / p
        cfg = config if isinstance(config, AvpConfig) else load_config(config)
        runner.check_seed(seed, "seed")
        if end is not None:
            runner.check_end(end, "end")
        cfg = replace(cfg, sim=replace(cfg.sim, seed=seed, end_time=cfg.sim.end_time if end is None else end))
        runner.preflight(p, cfg)  # the CLI's checks, here, before a process is spawned
        runs[0] += 1
        d = Path(out) if out is not None else tmp_path / f"avp_run{runs[0]}"
        return run_summary(runner.run_isolated(p, d, cfg, plots=False, **kwargs))

    return run
