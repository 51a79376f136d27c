"""``avp-sumo sweep``: traffic-density experiments (arrival rate x occupancy x AVP share x seeds), AVP vs SUMO.

Any SUMO scenario whose additional files hold parkingAreas can be swept: for every (arrivals
per hour, occupancy, seed) the demand is built from the scenario itself
(:mod:`avp_sumo.infrastructure.demand`: parked cars, Poisson arrivals from the entry edges that
park for a while and leave, the AVPs), and for every AVP share the arriving cars are ours or
SUMO's on the same demand. A lot made by ``make-lot`` (with its ``NAME.params.json``) is
regenerated per point instead, as before (``--scenario-demand`` treats it like any other
scenario). Modes: ``avp`` (our stack, co-simulated) and ``sumo`` (every AVP driven by SUMO's
own model to a parkingArea, run once per point and reported for every share). Outputs in DIR:

* ``.netcache/``: the generated lot's net, built once for all points (:func:`lotgen.cached_netconvert`);
* ``runs/KEY.json``: one file per (arrivals, occupancy, seed), written atomically; a sweep
  rerun with the same DIR skips the keys whose record is complete (:func:`check_record`;
  corrupt or incomplete ones are redone, ``--retry-errors`` redoes failed ones too);
* ``runs.csv``: one row per run x mode x share x AVP (:data:`stats.RUN_COLUMNS` first);
  ``traffic.csv``: one row per run x mode x share (arrivals, throughput, the SUMO cars' delays
  from SUMO's tripinfo); ``summary.csv``: per (mode, share, arrivals, occupancy); all rebuilt
  atomically after every finished run;
* ``success_rate.png``, ``time_to_park.png``, ``replans.png``, ``time_loss.png``, ``density.png``;
* ``sweep.json``: the settings (a rerun with different settings into the same DIR is refused).

Everything that can be checked is checked before the first run (options, ``--config``, the
scenario: a lot no entry reaches is refused). Every simulation runs in an OS process of its own
(libsumo holds one simulation per process); the executor only schedules those: local threads
(``ThreadPoolExecutor``), each with a fork server (``python -m avp_sumo.experiments.runone
--serve``: imports the stack once, forks one child per run, where os.fork exists; else a fresh
``python -m avp_sumo.experiments.runone`` per run), or a Dask cluster (``--scheduler ADDRESS``; workers need avp_sumo
installed and the same filesystem paths for DIR and the scenario). A run that fails or whose
process dies is recorded with ``status = "error"`` and its message; the sweep goes on. Same
seed, same demand and results.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from avp_sumo.errors import AvpError, ConfigError, ScenarioError

MODES = ("avp", "sumo")


MAX_SEEDS = 10_000  # seeds per sweep (a sweep of more runs is a mistake, not an experiment)
MAX_SEED = 2**31 - 1  # SUMO's --seed is a 32-bit int
SCHEDULER_RE = re.compile(r"^(?:(?:tcp|tls|ucx|ws|wss|inproc)://)?[A-Za-z0-9_.\-\[\]:]+:\d{1,5}$")


def _dedupe(values: Sequence[Any], fmt: Callable[[Any], str] = lambda v: f"{v:g}") -> tuple[Any, ...]:
    """The values in their order, each once (values that print alike in the run keys count as one)."""
    out: dict[str, Any] = {}
    for v in values:
        out.setdefault(fmt(v), v)
    return tuple(out.values())


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep. Arrivals in vehicles/h, occupancy and AVP share fractions, times in s of simulated time.

    Axis values are deduplicated (in their order). ``n_avp`` None: the scenario's own AVP
    vehicles (a generated lot: 1). ``scenario_demand``: build the demand from the scenario even
    when it is a generated lot (its NAME.params.json is then ignored).
    """

    scenario: str
    arrivals: tuple[float, ...] = (0.0, 60.0, 120.0, 240.0, 480.0)
    occupancy: tuple[float, ...] = (0.5, 0.8, 0.95)
    seeds: tuple[int, ...] = tuple(range(1, 11))
    n_avp: int | None = None
    end_time: float = 300.0
    warmup: float = 60.0  # s of background traffic before the first AVP departs
    modes: tuple[str, ...] = MODES
    config: str | None = None  # AVP parameters (TOML); None = the paper's defaults
    timeout: float | None = None  # s of wall time per run process; None = 60 + 20 x end_time x simulations
    shares: tuple[float, ...] = (0.0,)  # fraction of arriving cars that are AVPs
    entries: tuple[str, ...] | None = None  # entry edges (default: the scenario's fringe edges)
    drop_off: str | None = None  # edge where new AVPs depart (default: where the first AVP departs)
    keep_demand: bool = False  # keep the scenario's own routes too
    scenario_demand: bool = False
    dwell: tuple[float, float] = (60.0, 300.0)  # s an arriving car stays parked (uniform)
    # SUMO persons per hour walking between a bay and the lot's entry (make-lot --pedestrians; a generated lot)
    pedestrians: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        def fix(name: str, value: object) -> None:
            object.__setattr__(self, name, value)

        fix("arrivals", _dedupe(self.arrivals))
        fix("occupancy", _dedupe(self.occupancy))
        fix("shares", _dedupe(self.shares))
        fix("pedestrians", _dedupe(self.pedestrians))
        fix("seeds", _dedupe(self.seeds, str))
        fix("modes", _dedupe(self.modes, str))
        if not self.arrivals or any(not (0.0 <= a <= 3600.0) for a in self.arrivals):
            raise ConfigError(f"--arrivals: need values in [0, 3600] vehicles/h, got {list(self.arrivals)}")
        if not self.occupancy or any(not (0.0 <= o <= 1.0) for o in self.occupancy):
            raise ConfigError(f"--occupancy: need fractions in [0, 1], got {list(self.occupancy)}")
        if not self.shares or any(not (0.0 <= o <= 1.0) for o in self.shares):
            raise ConfigError(f"--avp-share: need fractions in [0, 1], got {list(self.shares)}")
        if not self.pedestrians or any(not (0.0 <= p <= 3600.0) for p in self.pedestrians):
            raise ConfigError(f"--pedestrians: need values in [0, 3600] persons/h, got {list(self.pedestrians)}")
        if not self.seeds:
            raise ConfigError("--seeds: need at least one seed")
        if len(self.seeds) > MAX_SEEDS:
            raise ConfigError(f"--seeds: at most {MAX_SEEDS} seeds per sweep, got {len(self.seeds)}")
        if any(isinstance(x, bool) or not isinstance(x, int) or not 0 <= x <= MAX_SEED for x in self.seeds):
            raise ConfigError(f"--seeds: need integers in [0, {MAX_SEED}]")
        if self.n_avp is not None and not 1 <= self.n_avp <= 50:
            raise ConfigError(f"--avp: need 1..50 AVP vehicles, got {self.n_avp}")
        if not (self.end_time > 0 and math.isfinite(self.end_time)):
            raise ConfigError(f"--end must be a positive number of seconds, got {self.end_time}")
        if not (0.0 <= self.warmup < self.end_time):
            raise ConfigError(f"--warmup must be in [0, end = {self.end_time:g}) s, got {self.warmup}")
        if not self.modes or any(m not in MODES for m in self.modes):
            raise ConfigError(f"--modes: need a subset of {','.join(MODES)}, got {','.join(self.modes)}")
        if self.timeout is not None and not (self.timeout > 0 and math.isfinite(self.timeout)):
            raise ConfigError(f"--timeout must be a positive number of wall seconds, got {self.timeout:g}")
        lo, hi = self.dwell
        if not (0.0 <= lo <= hi and math.isfinite(hi)):
            raise ConfigError(f"--dwell: need 0 <= MIN <= MAX seconds, got {lo:g},{hi:g}")
        if self.entries is not None and not self.entries:
            raise ConfigError("--entries: need at least one edge id")

    def settings(self, source: str = "scenario") -> dict[str, Any]:
        """What makes two runs with the same key comparable (stored in sweep.json)."""
        cfg_hash = None
        if self.config is not None:
            try:
                cfg_hash = hashlib.sha256(Path(self.config).read_bytes()).hexdigest()[:16]
            except OSError as exc:
                raise ConfigError(f"--config {self.config}: cannot read it ({exc.strerror or exc})") from None
        n_avp = 1 if self.n_avp is None and source == "lot" else self.n_avp
        return {"scenario": str(Path(self.scenario).resolve()), "n_avp": n_avp, "end_time": self.end_time,
                "warmup": self.warmup,
                "modes": sorted(self.modes), "config_sha256": cfg_hash,
                "shares": sorted(self.shares), "entries": None if self.entries is None else list(self.entries),
                "drop_off": self.drop_off, "keep_demand": self.keep_demand,
                "scenario_demand": self.scenario_demand, "dwell": list(self.dwell)}


@dataclass(frozen=True)
class SweepResult:
    """Where the outputs went and how many runs there were (rows: run × mode × AVP)."""

    out: Path
    total: int  # tasks (arrivals × occupancy × seeds)
    ran: int  # tasks run now (the others were already done)
    errors: int  # rows with status "error"
    rows: list[dict[str, Any]] = field(default_factory=list)
    summary: list[dict[str, Any]] = field(default_factory=list)


def task_key(arrivals: float, occupancy: float, seed: int, pedestrians: float = 0.0) -> str:
    # without pedestrians the key is the one of sweeps before the axis existed (they resume)
    return f"a{arrivals:g}_o{occupancy:g}_s{seed}" + (f"_p{pedestrians:g}" if pedestrians else "")


def make_tasks(spec: SweepSpec, out: Path, source: str = "lot") -> list[dict[str, Any]]:
    """The JSON task of every (arrivals, occupancy, seed), in sweep order.

    ``source``: ``"lot"`` (a generated lot, regenerated from its parameters) or ``"scenario"``
    (the demand is built from the scenario itself, :mod:`avp_sumo.infrastructure.demand`).
    """
    n_sims = (len(spec.shares) if "avp" in spec.modes else 0) + ("sumo" in spec.modes)
    timeout = spec.timeout or 60.0 + 20.0 * spec.end_time * max(1, n_sims if source == "scenario" else 1)
    scenario = str(Path(spec.scenario).resolve())
    config = None if spec.config is None else str(Path(spec.config).resolve())
    n_avp = spec.n_avp if (spec.n_avp is not None or source == "scenario") else 1
    tasks = []
    for occ in spec.occupancy:
        for arr in spec.arrivals:
            for ped in spec.pedestrians:
                for seed in spec.seeds:
                    key = task_key(arr, occ, seed, ped)
                    tasks.append({"key": key, "source": source, "scenario": scenario, "arrivals": arr,
                                  "occupancy": occ, "pedestrians": ped, "seed": seed, "n_avp": n_avp,
                                  "end_time": spec.end_time, "warmup": spec.warmup, "modes": list(spec.modes),
                                  "shares": list(spec.shares) if source == "scenario" else [0.0],
                                  "entries": None if spec.entries is None else list(spec.entries),
                                  "drop_off": spec.drop_off, "keep_demand": spec.keep_demand,
                                  "dwell": list(spec.dwell), "config": config, "timeout": timeout,
                                  "run_dir": str((out / "runs" / key).resolve()),
                                  # the points of a generated lot share its geometry: one netconvert
                                  "net_cache": str((out / ".netcache").resolve()) if source == "lot" else None})
    return tasks


class _ForkServer:
    """One executor thread's ``runone --serve`` process (started on first use, restarted once if it died)."""

    def __init__(self) -> None:
        self.proc: subprocess.Popen[str] | None = None

    def run(self, task: dict[str, Any], env: dict[str, str]) -> int | None:
        """Exit code of the task's forked run (None: it timed out and was killed)."""
        for _attempt in range(2):
            if self.proc is None or self.proc.poll() is not None:
                self.proc = subprocess.Popen([sys.executable, "-m", "avp_sumo.experiments.runone", "--serve"],
                                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
            assert self.proc.stdin is not None and self.proc.stdout is not None
            try:
                self.proc.stdin.write(json.dumps(task) + "\n")
                self.proc.stdin.flush()
                line = self.proc.stdout.readline()
            except OSError:  # e.g. a broken pipe: the server died
                line = ""
            if line:
                return json.loads(line)["code"]  # type: ignore[no-any-return]
            self.proc = None
        return 1

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(timeout=60)


class _ForkServers:
    """The fork servers of one sweep's executor threads (one each; closed with the executor)."""

    def __init__(self) -> None:
        self._local = threading.local()
        self._all: list[_ForkServer] = []
        self._lock = threading.Lock()

    def get(self) -> _ForkServer:
        srv = getattr(self._local, "srv", None)
        if srv is None:
            srv = self._local.srv = _ForkServer()
            with self._lock:
                self._all.append(srv)
        return srv  # type: ignore[no-any-return]

    def close(self) -> None:
        for srv in self._all:
            srv.close()


def execute_task(task: dict[str, Any], servers: _ForkServers | None = None) -> dict[str, Any]:
    """Run one task in its own process (the executor job): a fresh ``python -m
    avp_sumo.experiments.runone``, or forked from this thread's fork server (``servers``, see
    :func:`avp_sumo.experiments.runone.serve`: the stack imported once, not once per run).

    Never raises for a failed simulation: a process that dies or times out becomes error rows.
    """
    from avp_sumo.experiments.runone import error_rows, stderr_file

    run_dir = Path(task["run_dir"])
    result_file = run_dir / "result.json"
    try:
        result_file.unlink()
    except FileNotFoundError:
        pass
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    # the run process's cwd: CasADi's in-memory JIT fallback writes temporary files there
    cwd = run_dir.parent
    cwd.mkdir(parents=True, exist_ok=True)
    if servers is not None:
        code = servers.get().run(task, env)
        err_path = stderr_file(task)
        try:
            err = err_path.read_text(encoding="utf-8", errors="replace")
            err_path.unlink()
        except OSError:
            err = ""
        if code is None:
            err = f"timed out after {task['timeout']:g} s wall time"
    else:
        try:
            proc = subprocess.run([sys.executable, "-m", "avp_sumo.experiments.runone"], input=json.dumps(task),
                                  capture_output=True, text=True, timeout=float(task["timeout"]), env=env, cwd=cwd)
            code, err = proc.returncode, proc.stderr
        except subprocess.TimeoutExpired:
            code, err = None, f"timed out after {task['timeout']:g} s wall time"
    if code == 0 and result_file.is_file():
        try:
            return json.loads(result_file.read_text(encoding="utf-8"))
        except ValueError:
            pass
    if code is None:
        msg = f"run process {err}"
    else:
        lines = [ln for ln in (err or "").strip().splitlines() if ln.strip()]
        how = f"died of signal {-code}" if code < 0 else f"exited with status {code}"
        msg = f"run process {how}" + (f": {lines[-1].strip()}" if lines else "")
    rows = [r for m in task["modes"] for r in error_rows(task, m, msg)]
    return {"key": task["key"], "rows": rows, "traffic": []}


class Progress:
    """A one-line progress bar with ETA on a stream (stderr); plain lines when it is not a terminal."""

    def __init__(self, total: int, done: int = 0, stream: TextIO | None = None, width: int = 30) -> None:
        self.total, self.done, self.errors, self.width = total, done, 0, width
        self.stream = stream if stream is not None else sys.stderr
        self.t0 = time.perf_counter()
        self.start_done = done
        self._last = 0.0
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())

    def update(self, n: int = 1, errors: int = 0) -> None:
        self.done += n
        self.errors += errors
        now = time.perf_counter()
        if self.tty or now - self._last >= 5.0 or self.done >= self.total:
            self._last = now
            self._draw(now)

    def _draw(self, now: float) -> None:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(round(frac * self.width))
        rate_n = self.done - self.start_done
        el = now - self.t0
        eta = (self.total - self.done) * el / rate_n if rate_n > 0 else math.nan
        eta_s = "--:--" if math.isnan(eta) else f"{int(eta) // 60:02d}:{int(eta) % 60:02d}"
        line = (f"sweep [{bar:<{self.width}}] {self.done}/{self.total} runs, {self.errors} errors, "
                f"elapsed {int(el) // 60:02d}:{int(el) % 60:02d}, ETA {eta_s}")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()


def _atomic_json(path: Path, obj: object) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(obj, indent=1), encoding="utf-8")
    os.replace(tmp, path)


ROW_KEYS = ("mode", "arrivals", "occupancy", "seed", "status", "id")


def check_record(rec: object, task: dict[str, Any]) -> str | None:
    """Why the stored record of ``task`` cannot be used (None: it is complete).

    Complete: the task's key; for every mode and AVP share of the task, rows (all with the
    fields of :data:`ROW_KEYS` and the task's axis values) that either record a failure
    (``status = "error"``) or hold exactly one ``ok`` row per AVP the run reported on
    (``vehicles`` of the record; a generated lot's: its n_avp).
    """
    if not isinstance(rec, dict):
        return "not a JSON object"
    if rec.get("key") != task["key"]:
        return f"its key is {rec.get('key')!r}"
    rows = rec.get("rows")
    if not isinstance(rows, list) or not rows:
        return "no rows"
    if not all(isinstance(r, dict) and all(k in r for k in ROW_KEYS) for r in rows):
        return "a row lacks fields"
    shares = [float(x) for x in task.get("shares", [0.0])]
    vehicles = rec.get("vehicles")
    groups: dict[tuple[str, float], list[dict[str, Any]]] = {}
    try:
        for r in rows:
            if (float(r["arrivals"]), float(r["occupancy"]), int(r["seed"]), float(r.get("pedestrians") or 0.0)) != (
                    float(task["arrivals"]), float(task["occupancy"]), int(task["seed"]),
                    float(task.get("pedestrians", 0.0))):
                return "a row of another point"
            if r["status"] not in ("ok", "error"):
                return f"row status {r['status']!r}"
            groups.setdefault((str(r["mode"]), float(r.get("share", 0.0))), []).append(r)
        for mode in task["modes"]:
            for sh in shares:
                g = groups.get((mode, sh))
                if not g:
                    return f"no rows for mode {mode}, share {sh:g}"
                if all(r["status"] == "error" for r in g):
                    continue
                ids = [r["id"] for r in g]
                if isinstance(vehicles, dict) and isinstance(vehicles.get(f"{sh:g}"), list):
                    want = sorted(map(str, vehicles[f"{sh:g}"]))
                elif task.get("source") != "scenario" and task.get("n_avp"):
                    want = None if len(ids) == int(task["n_avp"]) else []
                else:
                    return "no vehicle list"
                if len(set(ids)) != len(ids) or (want is not None and sorted(map(str, ids)) != want):
                    return f"mode {mode}, share {sh:g}: rows for {len(ids)} vehicles, not one per AVP"
        if len(groups) != len(task["modes"]) * len(shares):
            return "rows of other modes or shares"
        traffic = rec.get("traffic", [])
        if not isinstance(traffic, list) or not all(isinstance(t, dict) and "mode" in t for t in traffic):
            return "malformed traffic rows"
    except (TypeError, ValueError, KeyError) as exc:
        return f"malformed values ({exc})"
    return None


def _load_done(runs_dir: Path, tasks: Sequence[dict[str, Any]]) -> tuple[dict[str, dict[str, Any]], list[str]]:
    """The usable records of ``tasks`` and the keys of records that are corrupt or incomplete (redone)."""
    done, bad = {}, []
    for task in tasks:
        f = runs_dir / f"{task['key']}.json"
        if not f.is_file():
            continue
        try:
            rec = json.loads(f.read_text(encoding="utf-8"))
        except (ValueError, OSError, UnicodeDecodeError):
            rec = None
        why = check_record(rec, task)
        if why is None:
            done[task["key"]] = rec
        else:
            bad.append(f"{task['key']} ({why})")
    return done, bad


#: settings a sweep.json written before they existed holds implicitly (so that such a sweep resumes)
LEGACY_DEFAULTS: dict[str, Any] = {"shares": [0.0], "entries": None, "drop_off": None, "keep_demand": False,
                                   "scenario_demand": False, "dwell": [60.0, 300.0]}


def _check_settings(out: Path, spec: SweepSpec, source: str = "scenario") -> None:
    meta = out / "sweep.json"
    settings = spec.settings(source)
    if meta.is_file():
        try:
            old = json.loads(meta.read_text(encoding="utf-8"))
        except (ValueError, OSError, UnicodeDecodeError) as exc:
            raise AvpError(f"{meta} is corrupt ({type(exc).__name__}); delete it (the runs are checked "
                           f"one by one) or use another --out") from None
        if not isinstance(old, dict):
            raise AvpError(f"{meta} is corrupt (not a JSON object); delete it or use another --out")
        diff = sorted(k for k in settings if old.get(k, LEGACY_DEFAULTS.get(k)) != settings[k])
        if diff:
            raise AvpError(f"{out} holds a sweep with other settings ({', '.join(diff)} differ); "
                           f"use another --out or delete {meta}")
    else:
        _atomic_json(meta, settings)


def check_scheduler(address: str) -> str:
    """A Dask scheduler address ``[tcp://]HOST:PORT``; ConfigError otherwise."""
    if not SCHEDULER_RE.match(address) or not 0 < int(address.rsplit(":", 1)[1]) < 65536:
        raise ConfigError(f"--scheduler: expected an address like tcp://HOST:8786, got {address!r}")
    return address


def make_executor(workers: int, scheduler: str | None,
                  servers: _ForkServers | None = None) -> tuple[Executor, Callable[[], None]]:
    """Local threads or a Dask cluster's executor; returns (executor, close). ``close`` also closes
    ``servers`` (the local threads' fork servers).

    Threads are enough locally: a task (:func:`execute_task`) starts its run process and waits for it,
    the simulation never runs in this process. (A spawned pool process per task cost 0.2-0.3 CPU s
    of interpreter start and imports for each run before it started the run process.)
    """
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise AvpError("--scheduler needs dask.distributed (pip install 'avp_sumo[dask]')") from None
        try:
            client = Client(scheduler, timeout="20s")
        except OSError as exc:
            raise AvpError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        ex = client.get_executor(pure=False)

        def close() -> None:
            ex.shutdown(wait=False)
            client.close()

        return ex, close
    from concurrent.futures import ThreadPoolExecutor

    ex = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="avp-sweep")

    def close_local() -> None:
        ex.shutdown(wait=True, cancel_futures=True)
        if servers is not None:
            servers.close()

    return ex, close_local


def write_outputs(out: Path, records: dict[str, dict[str, Any]], plots: bool = True
                  ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rebuild runs.csv, traffic.csv and summary.csv (atomically) and the figures from the run records."""
    from avp_sumo.experiments import stats

    rows = stats.sort_rows(r for rec in records.values() for r in rec["rows"])
    stats.write_csv(out / "runs.csv", rows, stats.RUN_COLUMNS)
    traffic = stats.sort_rows(t for rec in records.values() for t in rec.get("traffic", ()))
    if traffic or (out / "traffic.csv").exists():
        stats.write_csv(out / "traffic.csv", traffic, stats.TRAFFIC_COLUMNS)
    summary = stats.summarize(rows, traffic)
    stats.write_csv(out / "summary.csv", summary, stats.SUMMARY_COLUMNS, extra=False)
    if plots and summary:
        from avp_sumo.experiments.plots import plot_sweep

        plot_sweep(summary, out)
    return rows, summary


def _is_lot(scenario: str) -> bool:
    from avp_sumo.infrastructure.lotgen import load_lot_params

    try:
        load_lot_params(scenario)
    except ScenarioError:
        return False
    return True


def _source(spec: SweepSpec) -> str:
    """``"lot"`` for a generated lot swept by regeneration (as make-lot made it), else ``"scenario"``."""
    from avp_sumo.infrastructure.lotgen import load_lot_params

    if spec.pedestrians != (0.0,) and (spec.scenario_demand or not _is_lot(spec.scenario)):
        raise ConfigError(f"--pedestrians needs a lot generated by make-lot, swept by regeneration (its walking "
                          f"drivers come from the lot generator); {spec.scenario} is swept as a plain scenario")
    if spec.scenario_demand:
        return "scenario"
    try:
        load_lot_params(spec.scenario)
    except ScenarioError as exc:
        if "no lot parameters" in str(exc):
            return "scenario"
        raise
    extra = [name for name, on in (("--avp-share", spec.shares != (0.0,)), ("--entries", spec.entries is not None),
                                   ("--drop-off", spec.drop_off is not None), ("--keep-demand", spec.keep_demand),
                                   ("--dwell", spec.dwell != (60.0, 300.0))) if on]
    if extra:
        raise ConfigError(f"{' '.join(extra)} need the demand built from the scenario, but {spec.scenario} is a "
                          f"generated lot swept by regeneration: add --scenario-demand")
    return "lot"


def prepare(spec: SweepSpec, workers: int = 1, scheduler: str | None = None) -> tuple[str, str | None]:
    """Check everything before a sweep starts; returns (source, a line describing the lot or None)."""
    from avp_sumo.config import load_config

    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise ConfigError(f"--workers must be in 1..256, got {workers}")
    if scheduler is not None:
        check_scheduler(scheduler)
    load_config(spec.config)  # unknown keys, bad values: one line now, not an error per run
    source = _source(spec)
    if source == "lot":
        return source, None
    from avp_sumo.infrastructure.demand import inspect_lot

    info = inspect_lot(spec.scenario, spec.entries, spec.drop_off)
    if spec.n_avp is None and not info.scenario.avp_ids:
        pass  # one new AVP at the drop-off
    return source, f"sweep: {spec.scenario}: {info.describe()}"


def run_sweep(spec: SweepSpec, out: str | os.PathLike[str], workers: int = 1, scheduler: str | None = None,
              retry_errors: bool = False, plots: bool = True, progress: bool = True,
              stream: TextIO | None = None) -> SweepResult:
    """Run (or resume) a sweep into ``out``; see the module docstring for the outputs."""
    source, line = prepare(spec, workers, scheduler)
    stream = stream if stream is not None else sys.stderr
    if line and progress:
        print(line, file=stream, flush=True)
    out_dir = Path(out)
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    _check_settings(out_dir, spec, source)
    tasks = make_tasks(spec, out_dir, source)
    records, bad = _load_done(runs_dir, tasks)
    if bad and progress:
        print(f"sweep: {len(bad)} run record(s) incomplete or corrupt, redone: {', '.join(bad[:5])}"
              f"{' ...' if len(bad) > 5 else ''}", file=stream, flush=True)
    if retry_errors:
        records = {k: v for k, v in records.items() if all(r.get("status") == "ok" for r in v["rows"])}
    todo = [t for t in tasks if t["key"] not in records]
    write_outputs(out_dir, records, plots=False)  # runs.csv exists (maybe empty) from the start
    bar = Progress(len(tasks), len(tasks) - len(todo), stream) if progress else None
    if todo:
        # locally, each thread's runs are forked from a server that imported the stack once
        servers = _ForkServers() if scheduler is None and hasattr(os, "fork") else None
        ex, close = make_executor(workers, scheduler, servers)
        try:
            futs: dict[Future[dict[str, Any]], dict[str, Any]] = {ex.submit(execute_task, t, servers): t
                                                                   for t in todo}
            for fut in as_completed(futs):
                task = futs[fut]
                try:
                    rec = fut.result()
                    if check_record(rec, task) is not None:
                        raise RuntimeError(f"the run returned an incomplete record ({check_record(rec, task)})")
                except Exception as exc:  # noqa: BLE001 - e.g. a broken pool or a lost Dask worker
                    from avp_sumo.experiments.runone import error_rows

                    msg = f"executor failed: {type(exc).__name__}: {exc}".strip()
                    rec = {"key": task["key"], "traffic": [],
                           "rows": [r for m in task["modes"] for r in error_rows(task, m, msg)]}
                _atomic_json(runs_dir / f"{task['key']}.json", rec)
                records[task["key"]] = rec
                write_outputs(out_dir, records, plots=False)
                if bar is not None:
                    bar.update(1, sum(1 for r in rec["rows"] if r.get("status") != "ok"))
        finally:
            close()
    rows, summary = write_outputs(out_dir, records, plots=plots)
    return SweepResult(out_dir, len(tasks), len(todo), sum(1 for r in rows if r.get("status") != "ok"), rows, summary)


# -- CLI ------------------------------------------------------------------------------------------
def _floats(text: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return vals


def _pair(text: str) -> tuple[float, float]:
    vals = _floats(text)
    if len(vals) != 2:
        raise argparse.ArgumentTypeError(f"expected MIN,MAX, got {text!r}")
    return vals[0], vals[1]


def _edges(text: str) -> tuple[str, ...]:
    vals = tuple(t.strip() for t in text.split(",") if t.strip())
    if not vals:
        raise argparse.ArgumentTypeError(f"expected comma-separated edge ids, got {text!r}")
    return vals


def _seeds(text: str) -> tuple[int, ...]:
    """``N`` = seeds 1..N; ``A-B`` = A..B; ``a,b,c`` = those seeds (at most :data:`MAX_SEEDS`, each 0..2^31-1)."""
    try:
        if "," in text:
            vals = [int(t) for t in text.split(",") if t.strip()]
            lo, n = (min(vals), len(vals)) if vals else (1, 0)
            hi = max(vals) if vals else 1
        elif "-" in text.strip()[1:]:
            a, b = text.split("-", 1)
            lo, hi = int(a), int(b)
            n = hi - lo + 1
            vals = None
        else:
            n = int(text)
            lo, hi, vals = 1, n, None
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N, A-B or a,b,c, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"need at least one seed, got {text!r}")
    if n > MAX_SEEDS:
        raise argparse.ArgumentTypeError(f"at most {MAX_SEEDS} seeds per sweep, got {n}")
    if lo < 0 or hi > MAX_SEED:
        raise argparse.ArgumentTypeError(f"seeds must be in [0, {MAX_SEED}], got {text!r}")
    return tuple(vals) if vals is not None else tuple(range(lo, hi + 1))


def _scheduler(text: str) -> str:
    try:
        return check_scheduler(text)
    except ConfigError as exc:
        raise argparse.ArgumentTypeError(str(exc).split(": ", 1)[1]) from None


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return v


def register_cli(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    d = SweepSpec(scenario="")
    s = sub.add_parser("sweep", help="traffic-density sweep: arrivals x occupancy x AVP share x seeds, AVP vs SUMO",
                       description=__doc__.splitlines()[0] if __doc__ else None)
    s.add_argument("scenario", help="SUMO .sumocfg whose additional files hold parkingAreas (any lot; a generated "
                                    "one with its NAME.params.json is regenerated per point)")
    s.add_argument("--arrivals", type=_floats, default=d.arrivals, metavar="A1,A2,...",
                   help="arriving cars per hour (default: 0,60,120,240,480)")
    s.add_argument("--occupancy", type=_floats, default=d.occupancy, metavar="O1,O2,...",
                   help="initial fraction of occupied bays (default: 0.5,0.8,0.95)")
    s.add_argument("--avp-share", type=_floats, default=d.shares, metavar="S1,S2,...", dest="shares",
                   help="fraction of arriving cars that are AVPs (default 0: SUMO's driver only)")
    s.add_argument("--pedestrians", type=_floats, default=d.pedestrians, metavar="P1,P2,...",
                   help="SUMO persons per hour walking between their bays and the entry, as make-lot --pedestrians "
                        "(a generated lot; default 0: none)")
    s.add_argument("--seeds", type=_seeds, default=d.seeds, metavar="N",
                   help="N = seeds 1..N (or A-B, or a,b,c; default 10)")
    s.add_argument("--avp", type=int, default=None, metavar="K",
                   help="K new AVP vehicles at --drop-off (default: the scenario's own AVPs; a generated lot: 1)")
    s.add_argument("--drop-off", metavar="EDGE", help="where new AVPs depart (default: where the first AVP departs)")
    s.add_argument("--entries", type=_edges, metavar="E1,E2", help="entry edges of arriving cars "
                   "(default: the scenario's fringe edges)")
    s.add_argument("--dwell", type=_pair, default=d.dwell, metavar="MIN,MAX",
                   help="s an arriving car stays parked, uniform (default 60,300)")
    s.add_argument("--keep-demand", action="store_true", help="keep the scenario's own routes as well")
    s.add_argument("--scenario-demand", action="store_true",
                   help="build the demand from the scenario even for a generated lot (ignore NAME.params.json)")
    s.add_argument("--end", type=float, default=d.end_time, help="simulated seconds per run (default 300)")
    s.add_argument("--warmup", type=float, default=d.warmup,
                   help="s of background traffic before the first AVP departs (default 60)")
    s.add_argument("--modes", default=",".join(d.modes), help="avp,sumo (default both)")
    s.add_argument("--config", metavar="PARAMS.toml", help="AVP parameters (TOML)")
    s.add_argument("--out", required=True, help="output directory (rerun with the same one to resume)")
    s.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 1)),
                   help="local worker processes (default: CPU count)")
    s.add_argument("--scheduler", type=_scheduler, metavar="ADDRESS", help="Dask scheduler address (tcp://host:8786)")
    s.add_argument("--timeout", type=_positive, default=None,
                   help="wall seconds per run process (default 60 + 20 x end per simulation)")
    s.add_argument("--retry-errors", action="store_true", help="rerun the runs recorded with an error")
    s.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    spec = SweepSpec(scenario=args.scenario, arrivals=args.arrivals, occupancy=args.occupancy, seeds=args.seeds,
                     n_avp=args.avp, end_time=args.end, warmup=args.warmup,
                     modes=tuple(m.strip() for m in args.modes.split(",") if m.strip()), config=args.config,
                     timeout=args.timeout, shares=args.shares, entries=args.entries, drop_off=args.drop_off,
                     keep_demand=args.keep_demand, scenario_demand=args.scenario_demand, dwell=args.dwell,
                     pedestrians=args.pedestrians)
    res = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                    retry_errors=args.retry_errors, plots=not args.no_plots, progress=not args.quiet,
                    stream=sys.stderr)
    for r in res.summary:
        extra = ""
        if r.get("throughput_per_h") is not None and not _isnan(r["throughput_per_h"]):
            extra = (f"  throughput {r['throughput_per_h']:.0f}/h  SUMO cars' time loss "
                     f"{_num(r['sumo_time_loss_s'])} s")
        ped = (f" pedestrians={r['pedestrians']:g}/h ({r['pedestrian_collisions']} hit, min clearance "
               f"{_num(r['min_pedestrian_clearance_min'])} m)") if spec.pedestrians != (0.0,) else ""
        print(f"{r['mode']:4s} share={r['share']:.2f} arrivals={r['arrivals']:6g}/h "
              f"occupancy={r['occupancy']:.2f}{ped}: "
              f"success {r['successes']}/{r['n']} = {_pct(r['success_rate'])} "
              f"[{_pct(r['success_lo'])}, {_pct(r['success_hi'])}]  "
              f"t_park median {_num(r['time_to_park_median'])} s  errors {r['n_error']}{extra}")
    print(f"{res.total} runs ({res.ran} now, {res.total - res.ran} already done), {res.errors} error rows "
          f"-> {res.out}/runs.csv, {res.out}/summary.csv, {res.out}/*.png")
    return 0


def _isnan(x: Any) -> bool:
    return isinstance(x, float) and math.isnan(x)


def _pct(x: float) -> str:
    return "  n/a" if x is None or math.isnan(x) else f"{100 * x:5.1f}%"


def _num(x: float) -> str:
    return "n/a" if x is None or math.isnan(x) else f"{x:.1f}"


def spec_dict(spec: SweepSpec) -> dict[str, Any]:
    return asdict(spec)


__all__: Sequence[str] = ("SweepSpec", "SweepResult", "run_sweep", "execute_task", "make_tasks", "register_cli")
