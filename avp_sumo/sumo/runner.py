"""``avp-sumo run``: one scenario, headless (libsumo) or with sumo-gui (traci), written to DIR.

Outputs in DIR: ``summary.json``, ``events.jsonl``, ``<vehicle>/telemetry.csv``,
``<vehicle>/speed_steering.png`` (Fig. 7 style), ``map.png`` (Fig. 4 style)
and, with ``--fcd``, ``fcd.xml``.

Honest runs (issue 15):

* everything about the input that can be checked is checked before SUMO starts
  (:mod:`avp_sumo.preflight`): bad input is one line ``avp-sumo: error: …``, exit 2;
* if SUMO fails mid-run, or the run is interrupted (SIGINT, SIGTERM), the summary is still
  written, with ``"complete": false``, the reason in ``"error"`` / ``"interrupted"`` and
  everything measured so far, and every vehicle's telemetry is written;
* all randomness comes from the one seed ``sim.seed`` (``--seed``): SUMO's, and every other
  ``seed`` of the configuration is mixed with it (:func:`resolve_seeds`);
* the exit status says how the AVPs fared (:data:`EXIT_CODES`); the last line names only
  files that were written.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import logging
import math
import os
import signal
import sys
import threading
import time
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from avp_sumo.config import AvpConfig, SimConfig, load_config
from avp_sumo.errors import AvpError, ScenarioError
from avp_sumo.infrastructure.netreader import Scenario, load_scenario
from avp_sumo.preflight import check_run
from avp_sumo.sumo import bridge
from avp_sumo.sumo.orchestrator import Orchestrator

#: exit status of ``avp-sumo run`` (README "Exit status")
EXIT_OK = 0  # every AVP of the scenario parked (and, when summoned, was picked up)
EXIT_FAILED = 1  # SUMO failed mid-run (summary written with complete = false)
EXIT_BAD_INPUT = 2  # bad input, refused before SUMO started
EXIT_AVP_NOT_HANDLED = 3  # some AVP was rejected, lost, gave up or had not finished by the end time
EXIT_CODES = {EXIT_OK: "all AVPs handled", EXIT_FAILED: "the simulation failed mid-run",
              EXIT_BAD_INPUT: "bad input", EXIT_AVP_NOT_HANDLED: "some AVP rejected, lost, failed or unfinished",
              128 + signal.SIGINT: "interrupted (SIGINT)", 128 + signal.SIGTERM: "terminated (SIGTERM)"}

#: AVP statuses that end its mission as asked
_HANDLED = ("parked", "picked_up")


class RunInterrupted(BaseException):
    """SIGINT or SIGTERM arrived during a run (a BaseException: no ``except Exception`` swallows it)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def _signals_interrupt() -> Iterator[dict[str, int]]:
    """While active, the first SIGINT / SIGTERM raises :class:`RunInterrupted` in the run loop;
    further ones (while the outputs are written) are noted and ignored. Main thread only (signal
    handlers cannot be installed elsewhere); the previous handlers are restored on exit."""
    got: dict[str, int] = {}
    if threading.current_thread() is not threading.main_thread():
        yield got
        return

    def handler(signum: int, frame: object) -> None:
        if "signum" in got or "finishing" in got:
            got.setdefault("late", signum)
            return
        got["signum"] = signum
        raise RunInterrupted(signum)

    old = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield got
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def derive_seed(master: int, name: str, own: int = 0) -> int:
    """A seed for the random stream ``name``, determined by the run's seed ``master`` and the
    stream's own configured seed ``own`` (0..2**63-1): same inputs, same seed; any change, another."""
    ss = np.random.SeedSequence([int(master) & (2**64 - 1), zlib.crc32(name.encode()), int(own)])
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(1))


def resolve_seeds(config: AvpConfig) -> AvpConfig:
    """``config`` with every ``seed`` field of its sections (sensors, …; not ``sim``) replaced by
    :func:`derive_seed` of ``sim.seed``, the section name and that field: all randomness of a
    run then follows ``--seed``, and a section's own ``seed`` still picks another draw."""
    changes = {}
    for f in dataclasses.fields(config):
        sec = getattr(config, f.name)
        if f.name == "sim" or not dataclasses.is_dataclass(sec) or not hasattr(sec, "seed"):
            continue
        changes[f.name] = dataclasses.replace(sec, seed=derive_seed(config.sim.seed, f.name, sec.seed))
    return dataclasses.replace(config, **changes)


def check_gui() -> None:
    """Refuse ``--gui`` where no display exists (sumo-gui would fail to open one)."""
    if sys.platform.startswith(("linux", "freebsd", "openbsd")) and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise ScenarioError("--gui needs a display, but DISPLAY is not set (run without --gui for a headless run)")


log = logging.getLogger(__name__)


def _write_json(path: Path, obj: object) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2), encoding="utf-8")
    os.replace(tmp, path)


SEED_MAX = 2**31 - 1  # SUMO's seed range is 0..SEED_MAX


def check_seed(seed: object, what: str = "--seed") -> None:
    """Raise :class:`AvpError` (one line) unless ``seed`` is an int SUMO accepts."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= SEED_MAX:
        raise AvpError(f"{what} must be in 0..{SEED_MAX} (SUMO's seed range), got {seed}")


def check_end(end: object, what: str = "--end") -> None:
    """Raise :class:`AvpError` (one line) unless ``end`` is a positive, finite number of seconds."""
    if isinstance(end, bool) or not isinstance(end, int | float) or not (end > 0 and math.isfinite(end)):
        raise AvpError(f"{what} must be a positive number of seconds, got {end}")


def preflight(sumocfg: str | os.PathLike[str], config: AvpConfig) -> tuple[Scenario, AvpConfig]:
    """Load ``sumocfg`` and check the run before SUMO starts (:func:`avp_sumo.preflight.check_run`).

    Returns the scenario and ``config`` with its seeds resolved (:func:`resolve_seeds`). Raises
    :class:`~avp_sumo.errors.AvpError` (one line, every problem) for bad input. The CLI (through
    :func:`run_scenario`) and the pytest plugin's ``avp_run`` (before it spawns the run's
    process) call this same function, so both refuse the same input with the same line.
    """
    scenario = load_scenario(sumocfg)
    config = resolve_seeds(config)
    check_run(scenario, config)
    return scenario, config


def run_scenario(sumocfg: str | os.PathLike[str], out: str | os.PathLike[str] | None, config: AvpConfig,
                 gui: bool = False, fcd: bool = False, progress: bool = False,
                 plots: bool = True, conn: Any = None, tick: str = "batched") -> dict[str, object]:
    """Run ``sumocfg`` to the end (all AVPs parked or rejected, or ``config.sim.end_time``).

    Returns the summary dict (also written to ``out/summary.json`` when ``out`` is given).
    ``conn``: the TraCI-like connection to use (default: libsumo, or traci with ``gui``); ``tick``:
    the orchestrator's tick (``"per_vehicle"``, ``"batched"``, ``"batched_block"``, see :class:`Orchestrator`).
    Raises :class:`~avp_sumo.errors.AvpError` for bad input, before SUMO starts. SIGINT /
    SIGTERM during the run end it early: the summary (``"complete": false``, ``"interrupted"``:
    the signal's name) and the telemetry are written, then the summary is returned.

    Long: it is the run's lifecycle in order (validate, prepare the output, start SUMO, step,
    finish on every exit path), and the finish must see every local it set up.
    """
    scenario, config = preflight(sumocfg, config)
    if gui:
        check_gui()
        if config.sim.draw_plans is None:  # sumo-gui shows the plans unless the config says no
            config = dataclasses.replace(config, sim=dataclasses.replace(config.sim, draw_plans=True))
    out_dir = Path(out) if out is not None else None
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        for stale in ("summary.json", "map.png", "fcd.xml"):  # a file from an earlier run would lie
            with contextlib.suppress(FileNotFoundError):
                (out_dir / stale).unlink()
    conn = bridge.connection(gui) if conn is None else conn
    seed = config.sim.seed
    bridge.start(conn, sumocfg, gui=gui, seed=seed, step_length=config.sim.step_length,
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
    interrupted: str | None = None
    sim_t = 0.0
    with _signals_interrupt() as sig:
        try:
            orch = Orchestrator(conn, scenario, config, on_event=on_event, tick=tick)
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
        except RunInterrupted as exc:
            interrupted = str(exc)
            with contextlib.suppress(*sumo_err):
                sim_t = float(conn.simulation.getTime())
        except AvpError as exc:
            error = str(exc)
        except sumo_err as exc:  # SUMO died mid-run: keep what was measured
            log.warning("SUMO failed at t=%.1f s: %s", sim_t, exc)
            error = f"{type(exc).__name__}: {str(exc).strip().splitlines()[-1] if str(exc).strip() else exc}"
        sig["finishing"] = 1  # from here on a signal no longer interrupts: the outputs are being written
        return _finish(sumocfg, scenario, config, conn, orch, out_dir, events_f, error, interrupted, sim_t,
                       time.perf_counter() - wall0, plots and interrupted is None)


def _finish(sumocfg: str | os.PathLike[str], scenario: Any, config: AvpConfig, conn: Any, orch: Orchestrator | None,
            out_dir: Path | None, events_f: Any, error: str | None, interrupted: str | None, sim_t: float,
            wall: float, plots: bool) -> dict[str, object]:
    """Close SUMO and write the summary and the outputs (also after a failure or an interrupt)."""
    sumo_err = bridge.sumo_errors(conn)
    world_end = None
    if orch is not None and error is None and interrupted is None:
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
    by_id = {a.get("id"): a for a in avp}
    terminal = all(v in by_id and (by_id[v].get("parked") or by_id[v].get("error") or by_id[v].get("picked_up")
                                   or by_id[v].get("status") in ("no_bay", "lost", "summon_failed")) for v in expected)
    rejected = [{"id": a["id"], "reason": a["error"]} for a in avp if a.get("error")]
    lost = [{"id": a["id"], "reason": "the vehicle left the SUMO simulation"} for a in avp if a.get("status") == "lost"]
    not_handled = [{"id": v, "status": _status_of(by_id.get(v)), **_why_unfinished(by_id.get(v))}
                   for v in sorted(expected) if _status_of(by_id.get(v)) not in _HANDLED]
    complete = error is None and interrupted is None and bool(expected) and terminal and not rejected and not lost
    summary: dict[str, object] = {
        "scenario": str(sumocfg),
        "seed": config.sim.seed,
        "seeds": {"sumo": config.sim.seed,
                  **{f.name: getattr(config, f.name).seed for f in dataclasses.fields(config)
                     if f.name != "sim" and hasattr(getattr(config, f.name), "seed")}},
        "sim_time_s": round(sim_t, 3),
        "wall_time_s": round(wall, 3),
        "real_time_factor": round(sim_t / wall, 1) if wall > 0 else None,
        "complete": complete,
        "error": error,
        "interrupted": interrupted,
        "rejected": rejected,
        "lost": lost,
        "not_handled": not_handled,
        "avp": avp,
    }
    if orch is not None:
        summary["tick_cost_s"] = {k: round(v, 4) for k, v in orch.cost.as_dict().items()}
        summary["tick_cost_s"]["avp_ticks"] = orch.cost.avp_ticks  # a count (what per AVP-tick costs divide by)
    if out_dir is not None:
        # the telemetry first: a second signal while the figures are drawn loses only figures
        if orch is not None:
            _write_telemetry(out_dir, orch)
        _write_json(out_dir / "summary.json", summary)
        if orch is not None and plots:
            _write_plots(out_dir, orch, world_end, config)
    return summary


def _why_unfinished(a: dict[str, object] | None) -> dict[str, object]:
    """``{"reason": ...}`` for an AVP still on its way at the end (what it does, what holds it), or for one
    SUMO never inserted / still waiting at the drop-off; ``{}`` otherwise (a terminal status says it)."""
    if a is None:
        return {"reason": "not inserted by SUMO by the end (the drop-off lane occupied)"}
    if a.get("status") == "waiting_admission":
        return {"reason": f"waiting at the drop-off for admission for {a.get('admission_wait_s')} s"}
    return {"reason": a["unfinished"]} if a.get("unfinished") else {}


def _status_of(a: dict[str, object] | None) -> str:
    """One word for how an AVP ended: parked, picked_up, rejected, lost, not_departed, or its status."""
    if a is None:
        return "not_departed"
    if a.get("error"):
        return "rejected"
    if a.get("picked_up"):
        return "picked_up"
    status = str(a.get("status") or "")
    if status == "parked" and a.get("parked_in") not in ("bay", "proximity"):
        # stopped short of its bay (e.g. a parking manoeuvre that timed out): not parked
        return str(a.get("parked_in") or "not_in_bay")
    return status or "unknown"


def exit_status(summary: dict[str, object]) -> int:
    """The exit status of ``avp-sumo run`` for ``summary`` (see :data:`EXIT_CODES`)."""
    if summary.get("interrupted"):
        return 128 + int(signal.Signals[str(summary["interrupted"])])
    if summary.get("error"):
        return EXIT_FAILED
    if summary.get("not_handled") or summary.get("rejected") or summary.get("lost"):
        return EXIT_AVP_NOT_HANDLED
    return EXIT_OK


def _write_telemetry(out: Path, orch: Orchestrator) -> None:
    for vid, ag in sorted(orch.agents.items()):
        d = out / vid
        d.mkdir(exist_ok=True)
        ag.metrics.write_csv(d / "telemetry.csv")


def _write_plots(out: Path, orch: Orchestrator, world: Any, config: AvpConfig) -> None:
    from avp_sumo.plotting import plot_map, plot_speed_steering

    veh = config.vehicle
    tracks = {}
    for vid, ag in sorted(orch.agents.items()):
        m = ag.metrics
        if not m.rows:
            continue
        t = m.column("t").astype(float)
        modes = m.column("mode")
        tracks[vid] = (m.column("x").astype(float), m.column("y").astype(float), modes)
        plot_speed_steering(t, m.column("v").astype(float), m.column("steer").astype(float), modes,
                            out / vid / "speed_steering.png", f"{vid}: speed and wheel steering angle",
                            (veh.v_min_kmh, veh.v_max_kmh), veh.max_steer_deg)
    if orch.agents:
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


def written_files(out: Path) -> list[str]:
    """The outputs of a run in ``out`` that exist, for the last line of ``avp-sumo run``."""
    names = [p for p in ("summary.json", "events.jsonl", "map.png", "fcd.xml") if (out / p).is_file()]
    subs = sorted(d for d in out.iterdir() if d.is_dir()) if out.is_dir() else []
    for kind in ("telemetry.csv", "speed_steering.png"):
        n = sum(1 for d in subs if (d / kind).is_file())
        if n:
            names.append(f"<vehicle>/{kind} ({n})")
    return [str(out / n) for n in names]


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


def cmd_run(args: argparse.Namespace) -> int:
    cfg = load_config(args.config)
    sim = cfg.sim
    if args.seed is not None or args.end is not None:
        if args.end is not None:
            check_end(args.end)
        if args.seed is not None:
            check_seed(args.seed)
        sim = SimConfig(step_length=sim.step_length, seed=sim.seed if args.seed is None else args.seed,
                        end_time=sim.end_time if args.end is None else args.end)
        cfg = dataclasses.replace(cfg, sim=sim)
    s = run_scenario(args.scenario, args.out, cfg, gui=args.gui, fcd=args.fcd, progress=not args.quiet,
                     plots=not args.no_plots)
    for a in s["avp"]:  # type: ignore[union-attr]
        if "error" in a:
            print(f"{a['id']}: rejected: {a['error']}")
            continue
        if "bay" not in a:  # never taken over (waiting at the drop-off for admission): no stack, no figures
            wait = a.get("admission_wait_s")
            print(f"{a['id']}: parked={a['parked']} status={_status_of(a)}"
                  + (f" waited={wait} s" if wait is not None else ""))
            continue
        print(f"{a['id']}: parked={a['parked']} bay={a['bay']} (first {a['first_bay']}) replans={a['replans']} "
              f"t_park={a['time_to_park_s']} collisions={a['collisions']} "
              f"violations={a['constraint_violations']} fallbacks={a['fallbacks']} status={_status_of(a)}")
    rc = exit_status(s)
    files = written_files(Path(args.out))
    print(f"complete={s['complete']} sim={s['sim_time_s']} s wall={s['wall_time_s']} s "
          f"RTF={s['real_time_factor']}x exit={rc} ({EXIT_CODES.get(rc, '')}) -> "
          f"{', '.join(files) if files else 'no files written'}")
    if s.get("interrupted"):
        print(f"avp-sumo: interrupted by {s['interrupted']}: summary written with complete=false", file=sys.stderr)
    elif s.get("error"):
        print(f"avp-sumo: error: {s['error']}", file=sys.stderr)
    elif rc == EXIT_AVP_NOT_HANDLED:
        bad = ", ".join(f"{a['id']} {a['status']}" for a in s["not_handled"])  # type: ignore[union-attr]
        print(f"avp-sumo: not every AVP was handled: {bad}", file=sys.stderr)
    return rc
