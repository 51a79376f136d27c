"""What the CLI parser and the sweep's scheduling import (start-up cost of every process that runs them).

Each check runs in a fresh interpreter: in this one the stack is long imported.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

HEAVY = ("numpy", "scipy", "casadi", "osqp", "libsumo", "matplotlib")


def _imported(code: str) -> list[str]:
    probe = f"{code}\nimport json, sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [None, ["run"], ["sweep"], ["v2i"], ["run", "x.sumocfg", "--no-plots"]])
def test_the_cli_parser_imports_no_stack(argv):
    code = ("from avp_sumo.cli import build_parser\n"
            f"p = build_parser({argv!r})\n"
            + (f"p.parse_args({argv!r})\n" if argv and len(argv) > 1 else ""))
    assert _imported(code) == []


def test_the_sweep_scheduler_imports_no_arrays():
    # what scheduling runs needs (execute_task, the error rows; a Dask worker imports this to run a
    # task): the simulation is a process of its own
    assert _imported("import avp_sumo.experiments.sweep\nfrom avp_sumo.experiments.runone import error_rows\n"
                     "import avp_sumo.errors") == []
