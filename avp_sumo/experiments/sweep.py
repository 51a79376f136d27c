"""``avp-sumo sweep``: traffic-density experiments (arrival rate × occupancy × seeds), AVP vs SUMO.

For every (arrivals per hour, occupancy, seed) the scenario's lot is regenerated with that
background demand (:mod:`avp_sumo.experiments.runone`), and K AVP vehicles are run twice:
``mode = "avp"`` (our stack, co-simulated) and ``mode = "sumo"`` (the same vehicles driven by
SUMO's own model to the same parkingArea). Outputs in DIR:

* ``runs/KEY.json``: one file per (arrivals, occupancy, seed), written atomically; a sweep
  rerun with the same DIR skips the keys that have one (``--retry-errors`` redoes failed ones);
* ``runs.csv``: one row per run × mode × AVP (:data:`stats.RUN_COLUMNS` first), rebuilt
  atomically after every finished run; ``summary.csv``: per (mode, arrivals, occupancy);
* ``success_rate.png``, ``time_to_park.png``, ``replans.png``, ``density.png``;
* ``sweep.json``: the settings (a rerun with different settings into the same DIR is refused).

Every simulation runs in a fresh OS process (``python -m avp_sumo.experiments.runone``, libsumo
holds one simulation per process); the executor only schedules those: local processes
(``ProcessPoolExecutor``, spawn, ``max_tasks_per_child=1``) or a Dask cluster
(``--scheduler ADDRESS``; workers need avp_sumo installed and the same filesystem paths for
DIR and the scenario). A run that fails or whose process dies is recorded with
``status = "error"`` and its message; the sweep goes on. Same seed, same demand and results.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, TextIO

from avp_sumo.errors import AvpError, ConfigError

MODES = ("avp", "sumo")


@dataclass(frozen=True)
class SweepSpec:
    """What to sweep. Arrivals in vehicles/h, occupancy a fraction, end time in s of simulated time."""

    scenario: str
    arrivals: tuple[float, ...] = (0.0, 60.0, 120.0, 240.0, 480.0)
    occupancy: tuple[float, ...] = (0.5, 0.8, 0.95)
    seeds: tuple[int, ...] = tuple(range(1, 11))
    n_avp: int = 1
    end_time: float = 300.0
    warmup: float = 60.0  # s of background traffic before the first AVP departs
    modes: tuple[str, ...] = MODES
    config: str | None = None  # AVP parameters (TOML); None = the paper's defaults
    timeout: float = 0.0  # s of wall time per run process; 0 = 60 + 20 x end_time

    def __post_init__(self) -> None:
        if not self.arrivals or any(not (0.0 <= a <= 3600.0) for a in self.arrivals):
            raise ConfigError(f"--arrivals: need values in [0, 3600] vehicles/h, got {list(self.arrivals)}")
        if not self.occupancy or any(not (0.0 <= o <= 1.0) for o in self.occupancy):
            raise ConfigError(f"--occupancy: need fractions in [0, 1], got {list(self.occupancy)}")
        if not self.seeds:
            raise ConfigError("--seeds: need at least one seed")
        if not 1 <= self.n_avp <= 50:
            raise ConfigError(f"--avp: need 1..50 AVP vehicles, got {self.n_avp}")
        if not (self.end_time > 0 and math.isfinite(self.end_time)):
            raise ConfigError(f"--end must be a positive number of seconds, got {self.end_time}")
        if not (0.0 <= self.warmup < self.end_time):
            raise ConfigError(f"--warmup must be in [0, end = {self.end_time:g}) s, got {self.warmup}")
        if not self.modes or any(m not in MODES for m in self.modes):
            raise ConfigError(f"--modes: need a subset of {','.join(MODES)}, got {','.join(self.modes)}")

    def settings(self) -> dict[str, Any]:
        """What makes two runs with the same key comparable (stored in sweep.json)."""
        cfg_hash = None
        if self.config is not None:
            cfg_hash = hashlib.sha256(Path(self.config).read_bytes()).hexdigest()[:16]
        return {"scenario": str(Path(self.scenario).resolve()), "n_avp": self.n_avp, "end_time": self.end_time,
                "warmup": self.warmup,
                "modes": sorted(self.modes), "config_sha256": cfg_hash}


@dataclass(frozen=True)
class SweepResult:
    """Where the outputs went and how many runs there were (rows: run × mode × AVP)."""

    out: Path
    total: int  # tasks (arrivals × occupancy × seeds)
    ran: int  # tasks run now (the others were already done)
    errors: int  # rows with status "error"
    rows: list[dict[str, Any]] = field(default_factory=list)
    summary: list[dict[str, Any]] = field(default_factory=list)


def task_key(arrivals: float, occupancy: float, seed: int) -> str:
    return f"a{arrivals:g}_o{occupancy:g}_s{seed}"


def make_tasks(spec: SweepSpec, out: Path) -> list[dict[str, Any]]:
    """The JSON task of every (arrivals, occupancy, seed), in sweep order."""
    timeout = spec.timeout or 60.0 + 20.0 * spec.end_time
    scenario = str(Path(spec.scenario).resolve())
    config = None if spec.config is None else str(Path(spec.config).resolve())
    tasks = []
    for occ in spec.occupancy:
        for arr in spec.arrivals:
            for seed in spec.seeds:
                key = task_key(arr, occ, seed)
                tasks.append({"key": key, "scenario": scenario, "arrivals": arr, "occupancy": occ, "seed": seed,
                              "n_avp": spec.n_avp, "end_time": spec.end_time, "warmup": spec.warmup,
                              "modes": list(spec.modes),
                              "config": config, "timeout": timeout,
                              "run_dir": str((out / "runs" / key).resolve())})
    return tasks


def execute_task(task: dict[str, Any]) -> dict[str, Any]:
    """Run one task in a fresh ``python -m avp_sumo.experiments.runone`` process (the executor job).

    Never raises for a failed simulation: a process that dies or times out becomes error rows.
    """
    from avp_sumo.experiments.runone import error_rows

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
    return {"key": task["key"], "rows": rows}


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


def _load_done(runs_dir: Path) -> dict[str, dict[str, Any]]:
    done = {}
    for f in sorted(runs_dir.glob("*.json")):
        try:
            rec = json.loads(f.read_text(encoding="utf-8"))
        except ValueError:  # cannot happen with atomic writes; a stray file is simply redone
            continue
        if isinstance(rec, dict) and rec.get("key") == f.stem and isinstance(rec.get("rows"), list):
            done[f.stem] = rec
    return done


def _check_settings(out: Path, spec: SweepSpec) -> None:
    meta = out / "sweep.json"
    settings = spec.settings()
    if meta.is_file():
        old = json.loads(meta.read_text(encoding="utf-8"))
        diff = sorted(k for k in settings if old.get(k) != settings[k])
        if diff:
            raise AvpError(f"{out} holds a sweep with other settings ({', '.join(diff)} differ); "
                           f"use another --out or delete {meta}")
    else:
        _atomic_json(meta, settings)


def make_executor(workers: int, scheduler: str | None) -> tuple[Executor, Callable[[], None]]:
    """Local spawn processes (one task each) or a Dask cluster's executor; returns (executor, close)."""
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
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ex = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             max_tasks_per_child=1)
    return ex, lambda: ex.shutdown(wait=True, cancel_futures=True)


def write_outputs(out: Path, records: dict[str, dict[str, Any]], plots: bool = True
                  ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rebuild runs.csv and summary.csv (atomically) and the figures from the run records."""
    from avp_sumo.experiments import stats

    rows = stats.sort_rows(r for rec in records.values() for r in rec["rows"])
    stats.write_csv(out / "runs.csv", rows, stats.RUN_COLUMNS)
    summary = stats.summarize(rows)
    stats.write_csv(out / "summary.csv", summary, stats.SUMMARY_COLUMNS, extra=False)
    if plots and summary:
        from avp_sumo.experiments.plots import plot_sweep

        plot_sweep(summary, out)
    return rows, summary


def run_sweep(spec: SweepSpec, out: str | os.PathLike[str], workers: int = 1, scheduler: str | None = None,
              retry_errors: bool = False, plots: bool = True, progress: bool = True,
              stream: TextIO | None = None) -> SweepResult:
    """Run (or resume) a sweep into ``out``; see the module docstring for the outputs."""
    from avp_sumo.infrastructure.lotgen import load_lot_params

    load_lot_params(spec.scenario)  # fail fast, with one line, for a scenario that is not a generated lot
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    out_dir = Path(out)
    runs_dir = out_dir / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    _check_settings(out_dir, spec)
    tasks = make_tasks(spec, out_dir)
    keys = {t["key"] for t in tasks}
    records = {k: v for k, v in _load_done(runs_dir).items() if k in keys}
    if retry_errors:
        records = {k: v for k, v in records.items() if all(r.get("status") == "ok" for r in v["rows"])}
    todo = [t for t in tasks if t["key"] not in records]
    write_outputs(out_dir, records, plots=False)  # runs.csv exists (maybe empty) from the start
    bar = Progress(len(tasks), len(tasks) - len(todo), stream) if progress else None
    if todo:
        ex, close = make_executor(workers, scheduler)
        try:
            futs: dict[Future[dict[str, Any]], dict[str, Any]] = {ex.submit(execute_task, t): t for t in todo}
            for fut in as_completed(futs):
                task = futs[fut]
                try:
                    rec = fut.result()
                except Exception as exc:  # noqa: BLE001 - e.g. a broken pool or a lost Dask worker
                    from avp_sumo.experiments.runone import error_rows

                    msg = f"executor failed: {type(exc).__name__}: {exc}".strip()
                    rec = {"key": task["key"], "rows": [r for m in task["modes"] for r in error_rows(task, m, msg)]}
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
        return tuple(float(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _seeds(text: str) -> tuple[int, ...]:
    """``N`` = seeds 1..N; ``A-B`` = A..B; ``a,b,c`` = those seeds."""
    try:
        if "," in text:
            return tuple(int(t) for t in text.split(",") if t.strip())
        if "-" in text.strip()[1:]:
            a, b = text.split("-", 1)
            return tuple(range(int(a), int(b) + 1))
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N, A-B or a,b,c, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"need at least one seed, got {n}")
    return tuple(range(1, n + 1))


def register_cli(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    d = SweepSpec(scenario="")
    s = sub.add_parser("sweep", help="traffic-density sweep: arrivals x occupancy x seeds, AVP vs SUMO",
                       description=__doc__.splitlines()[0] if __doc__ else None)
    s.add_argument("scenario", help="SUMO .sumocfg of a generated lot (with its NAME.params.json)")
    s.add_argument("--arrivals", type=_floats, default=d.arrivals, metavar="A1,A2,...",
                   help="background arrivals per hour (default: 0,60,120,240,480)")
    s.add_argument("--occupancy", type=_floats, default=d.occupancy, metavar="O1,O2,...",
                   help="initial fraction of occupied bays (default: 0.5,0.8,0.95)")
    s.add_argument("--seeds", type=_seeds, default=d.seeds, metavar="N",
                   help="N = seeds 1..N (or A-B, or a,b,c; default 10)")
    s.add_argument("--avp", type=int, default=d.n_avp, metavar="K", help="AVP vehicles per run (default 1)")
    s.add_argument("--end", type=float, default=d.end_time, help="simulated seconds per run (default 300)")
    s.add_argument("--warmup", type=float, default=d.warmup,
                   help="s of background traffic before the first AVP departs (default 60)")
    s.add_argument("--modes", default=",".join(d.modes), help="avp,sumo (default both)")
    s.add_argument("--config", metavar="PARAMS.toml", help="AVP parameters (TOML)")
    s.add_argument("--out", required=True, help="output directory (rerun with the same one to resume)")
    s.add_argument("--workers", type=int, default=max(1, (os.cpu_count() or 1)),
                   help="local worker processes (default: CPU count)")
    s.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://host:8786)")
    s.add_argument("--timeout", type=float, default=0.0, help="wall seconds per run (default 60 + 20 x end)")
    s.add_argument("--retry-errors", action="store_true", help="rerun the runs recorded with an error")
    s.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_sweep)


def cmd_sweep(args: argparse.Namespace) -> int:
    spec = SweepSpec(scenario=args.scenario, arrivals=args.arrivals, occupancy=args.occupancy, seeds=args.seeds,
                     n_avp=args.avp, end_time=args.end, warmup=args.warmup,
                     modes=tuple(m.strip() for m in args.modes.split(",") if m.strip()), config=args.config,
                     timeout=args.timeout)
    res = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                    retry_errors=args.retry_errors, plots=not args.no_plots, progress=not args.quiet)
    for r in res.summary:
        print(f"{r['mode']:4s} arrivals={r['arrivals']:6g}/h occupancy={r['occupancy']:.2f}: "
              f"success {r['successes']}/{r['n']} = {_pct(r['success_rate'])} "
              f"[{_pct(r['success_lo'])}, {_pct(r['success_hi'])}]  "
              f"t_park median {_num(r['time_to_park_median'])} s  errors {r['n_error']}")
    print(f"{res.total} runs ({res.ran} now, {res.total - res.ran} already done), {res.errors} error rows "
          f"-> {res.out}/runs.csv, {res.out}/summary.csv, {res.out}/*.png")
    return 0


def _pct(x: float) -> str:
    return "  n/a" if x is None or math.isnan(x) else f"{100 * x:5.1f}%"


def _num(x: float) -> str:
    return "n/a" if x is None or math.isnan(x) else f"{x:.1f}"


def spec_dict(spec: SweepSpec) -> dict[str, Any]:
    return asdict(spec)


__all__: Sequence[str] = ("SweepSpec", "SweepResult", "run_sweep", "execute_task", "make_tasks", "register_cli")
