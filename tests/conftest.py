"""Shared fixtures of the test suite.

* ``libsumo_sim`` — start headless SUMO in the test's process: ``sim = libsumo_sim("-c", cfg)``;
  closed after the test (tests/sumohelp.py has the same as a context manager, ``headless``, for
  functions that run in a fresh process, and ``in_fresh_process``);
* ``avp_run`` — from the avp_sumo pytest plugin (avp_sumo/testing/plugin.py): a scenario run
  headless in a fresh process, returning its typed summary.

Markers: ``slow`` marks the long integration runs; ``python -m pytest -m "not slow"`` leaves them
out locally (CI runs everything).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import avp_sumo.testing.plugin as _avp_plugin


def pytest_configure(config: pytest.Config) -> None:
    # the plugin is registered by its pytest11 entry point once avp_sumo is installed; a checkout
    # that was installed before the entry point existed registers it here
    if not config.pluginmanager.is_registered(_avp_plugin):
        config.pluginmanager.register(_avp_plugin, "avp_sumo.testing.plugin")


@pytest.fixture
def libsumo_sim() -> Iterator[Any]:
    """A function starting libsumo with the given SUMO arguments (step log off); it returns the
    libsumo module and the simulation is closed after the test."""
    from tests.sumohelp import headless

    ctx: list[Any] = []

    def start(*args: str | Path) -> Any:
        cm = headless(*args)
        sim = cm.__enter__()
        ctx.append(cm)
        return sim

    yield start
    for cm in ctx:
        cm.__exit__(None, None, None)
