"""The ``avp-sumo run`` parser, without the stack it runs.

Building the parser must not import libsumo, CasADi, OSQP and the agent (≈ 0.8 s): ``avp-sumo
run --help`` or a bad option answers at once. The command itself (:func:`avp_sumo.sumo.runner.cmd_run`)
is imported when it runs.
"""

from __future__ import annotations

import argparse


def _cmd_run(args: argparse.Namespace) -> int:
    from avp_sumo.sumo.runner import cmd_run

    return cmd_run(args)


def register_cli(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    r = sub.add_parser("run", help="run a scenario with AVP vehicles (headless by default)")
    r.add_argument("scenario", help="SUMO .sumocfg")
    r.add_argument("--out", default="out", help="output directory (default: out)")
    r.add_argument("--config", metavar="PARAMS.toml", help="parameters (TOML); defaults are the paper's")
    r.add_argument("--seed", type=int, help="SUMO random seed (default: from the config, 1)")
    r.add_argument("--end", type=float, help="stop at this simulated time (s)")
    r.add_argument("--gui", action="store_true", help="run in sumo-gui through traci")
    r.add_argument("--fcd", action="store_true", help="also write SUMO's FCD output")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    r.add_argument("--quiet", action="store_true", help="no progress lines")
    r.set_defaults(func=_cmd_run)
