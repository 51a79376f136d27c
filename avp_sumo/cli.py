"""Command-line interface: ``avp-sumo v2i | plan | make-lot | run | sweep``.

Every user error (bad file, unknown id, invalid parameter, unreachable bay)
prints one line ``avp-sumo: error: …`` on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import sys
from collections.abc import Sequence
from typing import NoReturn

from avp_sumo.errors import AvpError, ConfigError


class _Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors: ``avp-sumo: error: <command>: <message>``, status 2."""

    def error(self, message: str) -> NoReturn:
        sub = self.prog.split(" ", 1)[1] if " " in self.prog else ""
        self.exit(2, f"avp-sumo: error: {sub + ': ' if sub else ''}{message} (see {self.prog} --help)\n")


def _parse_xy(text: str) -> tuple[float, float]:
    try:
        x, y = (float(t) for t in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected finite X,Y in metres, got {text!r}")
    return x, y


def _cmd_make_lot(args: argparse.Namespace) -> int:
    """lotgen's make-lot, with its error line in the CLI's format."""
    import contextlib
    import io

    from avp_sumo.infrastructure import lotgen

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = lotgen.run_cli(args)
    for line in err.getvalue().splitlines():
        if line.startswith("make-lot: error: "):
            line = "avp-sumo: error: make-lot: " + line[len("make-lot: error: "):]
        print(line, file=sys.stderr)
    return rc


def cmd_v2i(args: argparse.Namespace) -> int:
    from avp_sumo.infrastructure.netreader import build_message, load_scenario, rejected_bays

    sc = load_scenario(args.scenario)
    msg = build_message(sc, args.vehicle)
    for _sid, why in sorted(rejected_bays(sc, args.vehicle).items()):  # spaces too small: the reason
        print(f"avp-sumo: note: {why}: not a bay" if not why.endswith("no bays") else f"avp-sumo: note: {why}",
              file=sys.stderr)
    print(msg.to_json(indent=2))
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    from avp_sumo.config import load_config
    from avp_sumo.infrastructure.netreader import build_message, load_scenario
    from avp_sumo.planning.global_planner import GlobalPlanner
    from avp_sumo.planning.plan import Unreachable

    cfg = load_config(args.config)
    sc = load_scenario(args.scenario)
    msg = build_message(sc, args.vehicle, rear_to_front=cfg.vehicle.rear_to_front_bumper)
    gp = GlobalPlanner(msg, cfg.vehicle, cfg.planner)
    # junction turns SUMO connects that no curve at r_min drives inside the drivable area: routes avoid them
    infeasible = [{"from": j, "to": k, "kind": kind, "x": round(msg.waypoints[j].x, 2),
                   "y": round(msg.waypoints[j].y, 2), "uturn": (j, k) in gp.graph.infeasible_uturns}
                  for j, k, kind in gp.graph.infeasible]
    for t in infeasible:
        if t["uturn"]:  # most 2 x 3.2 m roads: no U-turn at r_min fits; listed in the JSON, named on failure
            continue
        print(f"avp-sumo: note: the {t['kind']} turn from waypoint {t['from']} at ({t['x']}, {t['y']}) is tighter "
              f"than r_min = {cfg.vehicle.r_min:.2f} m inside the drivable area: no arc, routes avoid it",
              file=sys.stderr)
    for xy in args.block or []:
        if gp.block_near(*xy) is None:
            raise AvpError(f"--block {xy[0]},{xy[1]}: no route arc within 6 m of that point")
        for b in msg.bays:
            w = msg.waypoints[b.access_node]
            if (w.x - xy[0]) ** 2 + (w.y - xy[1]) ** 2 < 64.0:
                gp.excluded_bays.add(b.id)
    plan = gp.plan()
    if isinstance(plan, Unreachable):
        u = [t for t in infeasible if t["uturn"]]
        hint = (f" ({len(u)} SUMO turnaround(s) fit no multi-point turn at r_min = {cfg.vehicle.r_min:.2f} m inside "
                f"the drivable area, e.g. from waypoint {u[0]['from']} at ({u[0]['x']}, {u[0]['y']}))") if u else ""
        raise AvpError(f"vehicle {args.vehicle!r}: {plan.reason}{hint}")
    out = plan.to_dict()
    out["blocked_arcs"] = [list(a) for a in sorted(gp.blocked)]
    out["infeasible_turns"] = infeasible
    if args.plot:
        from avp_sumo.plotting import plot_plan

        plot_plan(msg, plan, args.plot, graph=gp.graph, blocked=gp.blocked, jams=args.block or [])
    print(json.dumps(out))
    return 0


# subcommands whose parsers live in their own modules: imported only when used ("run"'s parser module
# imports nothing of the stack: the command imports libsumo and the MPC stack, ~0.8 s, when it runs)
_LAZY_COMMANDS = {
    "run": ("avp_sumo.sumo.run_cli", "run a scenario with AVP vehicles (headless by default)"),
    "sweep": ("avp_sumo.experiments.sweep", "traffic-density sweep: arrivals x occupancy x seeds, AVP vs SUMO"),
}


def _command_of(argv: Sequence[str] | None) -> str | None:
    """The subcommand named in argv (first non-option word), or None."""
    for a in argv or ():
        if not a.startswith("-"):
            return a
    return None


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The CLI parser; with ``argv``, only the chosen heavy subcommand's module is imported."""
    p = _Parser(prog="avp-sumo", description="Ego-based automated valet parking in SUMO")
    sub = p.add_subparsers(dest="command", required=True)

    v = sub.add_parser("v2i", help="print the V2I drop-off message of an AVP vehicle as JSON")
    v.add_argument("scenario", help="SUMO .sumocfg")
    v.add_argument("--vehicle", required=True, help="id of an AVP-tagged vehicle")
    v.set_defaults(func=cmd_v2i)

    pl = sub.add_parser("plan", help="global plan of an AVP vehicle as JSON")
    pl.add_argument("scenario", help="SUMO .sumocfg")
    pl.add_argument("--vehicle", required=True)
    pl.add_argument("--block", type=_parse_xy, action="append", metavar="X,Y",
                    help="a jam at X,Y (m): block the nearest arc before planning (repeatable)")
    pl.add_argument("--plot", metavar="FILE.png", help="draw lot, waypoints, route and path")
    pl.add_argument("--config", metavar="PARAMS.toml")
    pl.set_defaults(func=cmd_plan)

    from avp_sumo.infrastructure import lotgen

    lotgen.register_cli(sub).set_defaults(func=_cmd_make_lot)
    wanted = _command_of(argv)
    for name, (module, help_) in _LAZY_COMMANDS.items():
        if argv is None or wanted is None or wanted == name:
            importlib.import_module(module).register_cli(sub)
        else:  # keeps the command in the choices; its module is not imported
            sub.add_parser(name, help=help_, add_help=False)
    return p


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (AvpError, ConfigError) as exc:
        print(f"avp-sumo: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. an output directory that cannot be written
        if isinstance(exc, BrokenPipeError):
            return 0
        where = f": {exc.filename}" if exc.filename else ""
        print(f"avp-sumo: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("avp-sumo: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
