"""Where the SUMO executables are (``sumo``, ``sumo-gui``, ``netconvert``, ``netgenerate``)."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from avp_sumo.errors import ScenarioError


def sumo_binary(name: str = "sumo") -> str:
    """Path of the SUMO executable ``name``: the eclipse-sumo wheel's ``SUMO_HOME/bin`` (the binary
    itself), else beside the Python interpreter (the wheel's launcher scripts), else on PATH."""
    try:
        import sumo  # the eclipse-sumo wheel

        cand = Path(sumo.SUMO_HOME) / "bin" / name
        if cand.exists():
            return str(cand)
    except ImportError:
        pass
    cand = Path(sys.executable).parent / name
    if cand.exists():
        return str(cand)
    found = shutil.which(name)
    if found:
        return found
    raise ScenarioError(f"SUMO executable {name!r} not found (install the eclipse-sumo wheel)")


def sumo_home() -> str:
    """SUMO_HOME of the installed SUMO: the eclipse-sumo wheel's, else the environment's."""
    try:
        import sumo  # the eclipse-sumo wheel

        return str(sumo.SUMO_HOME)
    except ImportError:
        pass
    import os

    home = os.environ.get("SUMO_HOME")
    if home:
        return home
    raise ScenarioError("SUMO_HOME not found (install the eclipse-sumo wheel)")


def sumo_tool(name: str) -> str:
    """Path of one of SUMO's Python tools (e.g. ``generateParkingLots.py``) under ``SUMO_HOME/tools``."""
    cand = Path(sumo_home()) / "tools" / name
    if not cand.exists():
        raise ScenarioError(f"SUMO tool {name!r} not found under {cand.parent}")
    return str(cand)
