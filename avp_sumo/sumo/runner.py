"""``avp-sumo run``: one scenario, headless (libsumo) or with sumo-gui (traci), written to DIR.

Outputs in DIR: ``summary.json``, ``events.jsonl``, ``<vehicle>/telemetry.csv``,
``<vehicle>/speed_steering.png`` (Fig. 7 style), ``map.png`` (Fig. 4 style)
and, with ``--fcd``, ``fcd.xml``. If SUMO fails mid-run the summary is still
written, with ``"complete": false`` and everything measured so far.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

from avp_sumo.config import AvpConfig, SimConfig, load_config
from avp_sumo.errors import AvpError
from avp_sumo.infrastructure.netreader import load_scenario
from avp_sumo.sumo import bridge
from avp_sumo.sumo.orchestrator import Orchestrator

log = logging.getLogger(__name__)


def _write_json(path: Path, obj: object) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2), encoding="utf-8")
    os.replace(tmp, path)


def run_scenario(sumocfg: str | os.PathLike[str], out: str | os.PathLike[str] | None, config: AvpConfig,
                 gui: bool = False, fcd: bool = False, progress: bool = False,
                 plots: bool = True, conn: Any = None) -> dict[str, object]:
    """Run ``sumocfg`` to the end (all AVPs parked or rejected, or ``config.sim.end_time``).

    Returns the summary dict (also written to ``out/summary.json`` when ``out`` is given).
    ``conn``: the TraCI-like connection to use (default: libsumo, or traci with ``gui``).
    """
    scenario = load_scenario(sumocfg)
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    conn = bridge.connection(gui) if conn is None else conn
    seed = config.sim.seed
    bridge.start(conn, sumocfg, gui=gui, seed=seed,
                 fcd_file=str(out_dir / "fcd.xml") if (fcd and out_dir is not None) else None)
    events_f = open(out_dir / "events.jsonl", "w", encoding="utf-8") if out_dir is not None else None  # noqa: SIM115

    def on_event(ev: dict[str, object]) -> None:
        if events_f is not None:
            events_f.write(json.dumps(ev) + "\n")
            events_f.flush()

    wall0 = time.perf_counter()
    sumo_err = bridge.sumo_errors(conn)
    orch: Orchestrator | None = None
    error: str | None = None
    sim_t = 0.0
    try:
        orch = Orchestrator(conn, scenario, config, on_event=on_event)
        avp_ids = set(scenario.avp_ids)
        end = config.sim.end_time
        last_print = 0.0
        while True:
            t_step = time.perf_counter()
            conn.simulationStep()
            orch.cost.sumo_step += time.perf_counter() - t_step
            orch.after_sumo_step()
            sim_t = float(conn.simulation.getTime())
            finished = {v for v, a in orch.agents.items() if a.done} | set(orch.failed)
            if avp_ids and avp_ids <= finished:
                break
            if sim_t >= end or conn.simulation.getMinExpectedNumber() == 0:
                break
            if progress and time.perf_counter() - last_print > 2.0:
                last_print = time.perf_counter()
                modes = ", ".join(f"{v}:{'parked' if a.parked else a.behaviour.mode.value}"
                                  for v, a in sorted(orch.agents.items()))
                print(f"  t={sim_t:7.1f} s  {modes}", file=sys.stderr, flush=True)
    except AvpError as exc:
        error = str(exc)
    except sumo_err as exc:  # SUMO died mid-run: keep what was measured
        log.warning("SUMO failed at t=%.1f s: %s", sim_t, exc)
        error = f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else exc}"
    wall = time.perf_counter() - wall0
    world_end = None
    if orch is not None and error is None:
        try:
            world_end = orch.bridge.snapshot()
        except sumo_err as exc:
            log.warning("no final snapshot for the map: %s", exc)
            world_end = None
    try:
        conn.close()
    except sumo_err as exc:  # already closed (e.g. SUMO died)
        log.debug("close: %s", exc)
    if events_f is not None:
        events_f.close()
    avp = orch.summaries() if orch is not None else []
    expected = set(scenario.avp_ids)
    complete = error is None and bool(expected) and all(
        any(a.get("id") == v and (a.get("parked") or a.get("error") or a.get("picked_up")
                                  or a.get("status") == "no_bay") for a in avp) for v in expected)
    summary: dict[str, object] = {
        "scenario": str(sumocfg),
        "seed": seed,
        "sim_time_s": round(sim_t, 3),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim_t / wall, 1) if wall > 0 else None,
        "complete": complete,
        "error": error,
        "avp": avp,
    }
    if orch is not None:
        summary["tick_cost_s"] = {k: round(v, 4) for k, v in orch.cost.as_dict().items()}
    if out_dir is not None:
        _write_json(out_dir / "summary.json", summary)
        if orch is not None:
            _write_outputs(out_dir, orch, world_end, config, plots)
    return summary


def _write_outputs(out: Path, orch: Orchestrator, world: Any, config: AvpConfig, plots: bool) -> None:
    from avp_sumo.plotting import plot_map, plot_speed_steering

    veh = config.vehicle
    tracks = {}
    for vid, ag in sorted(orch.agents.items()):
        d = out / vid
        d.mkdir(exist_ok=True)
        ag.metrics.write_csv(d / "telemetry.csv")
        m = ag.metrics
        if not m.rows:
            continue
        t = m.column("t").astype(float)
        modes = m.column("mode")
        tracks[vid] = (m.column("x").astype(float), m.column("y").astype(float), modes)
        if plots:
            plot_speed_steering(t, m.column("v").astype(float), m.column("steer").astype(float), modes,
                                d / "speed_steering.png", f"{vid}: speed and wheel steering angle",
                                (veh.v_min_kmh, veh.v_max_kmh), veh.max_steer_deg)
    if plots and orch.agents:
        first = orch.agents[sorted(orch.agents)[0]]
        others = []
        if world is not None:
            for i, vid in enumerate(world.ids):
                if vid in orch.agents:
                    continue
                others.append((float(world.x[i]), float(world.y[i]), float(world.heading[i]),
                               float(world.length[i]), float(world.width[i]), bool(world.parked[i])))
        # the AVPs where they ended (in their bays once parked)
        for ag in orch.agents.values():
            st, v = ag.state, config.vehicle
            others.append((st.x + v.rear_to_centre * math.cos(st.theta), st.y + v.rear_to_centre * math.sin(st.theta),
                           st.theta, v.length, v.width, True))
        plot_map(first.msg, first.planner.graph, out / "map.png", others, tracks,
                 {v: list(a.msg.bays) for v, a in orch.agents.items()},
                 {v: a.jams for v, a in orch.agents.items()})


def run_isolated(sumocfg: str | os.PathLike[str], out: str | os.PathLike[str] | None, config: AvpConfig,
                 **kwargs: Any) -> dict[str, object]:
    """:func:`run_scenario` in a fresh process (spawned), returning its summary.

    libsumo keeps one global simulation per process, and a second simulation
    started in a process that already ran one with taken-over vehicles has
    been seen to crash inside SUMO (1.28). Anything that runs several
    simulations (tests, sweeps) runs each in its own process; a crash of that
    process becomes an incomplete summary instead of taking the caller down.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        fut = pool.submit(run_scenario, str(sumocfg), None if out is None else str(out), config, **kwargs)
        try:
            return fut.result()
        except BrokenProcessPool:
            summary: dict[str, object] = {"scenario": str(sumocfg), "seed": config.sim.seed, "complete": False,
                                          "error": "the simulation process died (SUMO crashed)", "avp": []}
            if out is not None:
                p = Path(out) / "summary.json"
                if p.is_file():  # what the child managed to write is kept
                    try:
                        summary = {**json.loads(p.read_text()), **{"complete": False, "error": summary["error"]}}
                    except ValueError:
                        pass
            return summary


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
    r.set_defaults(func=cmd_run)


def cmd_run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    sim = cfg.sim
    if args.seed is not None or args.end is not None:
        if args.end is not None and not (args.end > 0 and math.isfinite(args.end)):
            raise AvpError(f"--end must be a positive number of seconds, got {args.end}")
        from dataclasses import replace

        sim = SimConfig(step_length=sim.step_length, seed=sim.seed if args.seed is None else args.seed,
                        end_time=sim.end_time if args.end is None else args.end)
        cfg = replace(cfg, sim=sim)
    s = run_scenario(args.scenario, args.out, cfg, gui=args.gui, fcd=args.fcd, progress=not args.quiet,
                     plots=not args.no_plots)
    for a in s["avp"]:  # type: ignore[union-attr]
        if "error" in a:
            print(f"{a['id']}: rejected: {a['error']}")
            continue
        print(f"{a['id']}: parked={a['parked']} bay={a['bay']} (first {a['first_bay']}) replans={a['replans']} "
              f"t_park={a['time_to_park_s']} collisions={a['collisions']} "
              f"violations={a['constraint_violations']} fallbacks={a['fallbacks']}")
    print(f"complete={s['complete']} sim={s['sim_time_s']} s wall={s['wall_time_s']} s "
          f"RTF={s['real_time_factor']}x -> {args.out}/summary.json, {args.out}/map.png, "
          f"{args.out}/<vehicle>/speed_steering.png")
    if s.get("error"):
        print(f"avp-sumo: error: {s['error']}", file=sys.stderr)
        return 1
    return 0
