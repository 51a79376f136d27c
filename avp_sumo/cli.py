"""Command-line interface: ``avp-sumo v2i | plan | make-lot | run | sweep``.

Every user error (bad file, unknown id, invalid parameter, unreachable bay)
prints one line ``avp-sumo: error: …`` on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from avp_sumo.errors import AvpError, ConfigError


def _parse_xy(text: str) -> tuple[float, float]:
    try:
        x, y = (float(t) for t in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y in metres, got {text!r}") from None
    return x, y


def cmd_v2i(args: argparse.Namespace) -> int:
    from avp_sumo.infrastructure.netreader import build_message, load_scenario

    sc = load_scenario(args.scenario)
    msg = build_message(sc, args.vehicle)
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
    for xy in args.block or []:
        if gp.block_near(*xy) is None:
            raise AvpError(f"--block {xy[0]},{xy[1]}: no route arc within 6 m of that point")
        for b in msg.bays:
            w = msg.waypoints[b.access_node]
            if (w.x - xy[0]) ** 2 + (w.y - xy[1]) ** 2 < 64.0:
                gp.excluded_bays.add(b.id)
    plan = gp.plan()
    if isinstance(plan, Unreachable):
        raise AvpError(f"vehicle {args.vehicle!r}: {plan.reason}")
    out = plan.to_dict()
    out["blocked_arcs"] = [list(a) for a in sorted(gp.blocked)]
    if args.plot:
        from avp_sumo.plotting import plot_plan

        plot_plan(msg, plan, args.plot, graph=gp.graph, blocked=gp.blocked, jams=args.block or [])
    print(json.dumps(out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="avp-sumo", description="Ego-based automated valet parking in SUMO")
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

    lotgen.register_cli(sub)
    from avp_sumo.sumo import runner

    runner.register_cli(sub)
    from avp_sumo.experiments import sweep

    sweep.register_cli(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (AvpError, ConfigError) as exc:
        print(f"avp-sumo: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("avp-sumo: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
