"""Shared SUMO start-up of the integration tests (plain helpers: spawned processes import them).

``headless(*args)`` starts libsumo in this process with SUMO's step log off and always closes it;
``in_fresh_process(fn, *args)`` runs ``fn`` in a fresh spawned process (a second libsumo
simulation in one process can crash SUMO 1.28: see avp_sumo/sumo/runner.py, run_isolated).
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

from avp_sumo.binaries import sumo_binary

T = TypeVar("T")
ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"


@contextmanager
def headless(*args: str | Path) -> Iterator[Any]:
    """``with headless("-c", cfg, "--step-length", "0.5") as sim:`` — libsumo running ``args``."""
    import libsumo

    libsumo.start([sumo_binary("sumo"), *map(str, args), "--no-step-log", "true"])
    try:
        yield libsumo
    finally:
        libsumo.close()


def in_fresh_process(fn: Callable[..., T], *args: Any, timeout: float | None = None) -> T:
    """``fn(*args)`` in a fresh spawned process (``fn`` must be importable: a module-level function)."""
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(fn, *args).result(timeout=timeout)
