"""Soak test: many short co-simulations across lots, densities, seeds and faults, with a table.

    python benchmarks/soak.py --out out/soak [--runs 1000] [--workers 2] [--lots paper,small]
        [--arrivals 0,120,480] [--occupancy 0.5,0.9] [--seeds 10] [--faults none,dropout_0.99,...]
        [--end 150] [--avp 2] [--timeout S] [--retry-errors]
    python benchmarks/soak.py --ci --out DIR      # the 20-run version of the test suite

Every run is one point (lot, arrivals per hour, occupancy, seed, fault): the lot is regenerated
with that background demand (as ``avp-sumo sweep`` does, :func:`avp_sumo.experiments.runone.build_lot`),
K AVPs get one free bay each, and the co-simulation runs with the fault's configuration
overrides (:data:`FAULTS`: sensor dropout, noise, ranges; localisation faults once the
configuration has a ``localisation`` section) in a fresh process (libsumo holds one simulation
per process; a crash or a timeout becomes an error record, the soak goes on).

Each run's record is written atomically to ``DIR/runs/KEY.json``; a rerun with the same
``DIR`` skips the keys whose record is valid (same task, one entry per AVP) and redoes the
others, so an interrupted soak resumes. The table counts, per fault and in total: runs, AVPs,
parked, collisions (ours: footprint overlap at a control instant; SUMO's: its collision output
involving an AVP), constraint violations, minimal-risk stops (events), stalls (watchdog
events, or an AVP that ended unparked after standing still for ``STALL_S``), and the AVPs that
were not handled, by reason. Figures are only what the records say; timings are not measured.

Cost per run: a fresh interpreter importing the stack (numpy, scipy, CasADi, shapely, libsumo)
takes seconds, more than a short run itself. With ``--fork`` (the default where ``os.fork``
exists) each worker keeps one *fork server*: a process that imports everything once and then
forks one child per run. Every run is still its own process with one libsumo simulation (the
server never starts one); a crash or a hang of a run kills only that child (``--no-fork``: one
fresh interpreter per run, as before).
"""

from __future__ import annotations

import argparse
import concurrent.futures
import csv
import json
import math
import os
import re
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

RECORD_VERSION = 1
STALL_S = 60.0  # s of standstill at the end of a run that make an unparked AVP "stalled"
STOP_SPEED = 0.1  # m/s

#: fault name -> configuration overrides (a TOML-like mapping, checked like a --config file)
FAULTS: dict[str, dict[str, dict[str, Any]]] = {
    "none": {},
    "dropout_0.5": {"sensors": {"dropout": 0.5}},
    "dropout_0.9": {"sensors": {"dropout": 0.9}},
    "dropout_0.99": {"sensors": {"dropout": 0.99}},
    "noise_0.1": {"sensors": {"noise_std": 0.1, "heading_noise_std_deg": 2.0, "speed_noise_std": 0.2}},
    "noise_0.5": {"sensors": {"noise_std": 0.5, "heading_noise_std_deg": 10.0, "speed_noise_std": 1.0}},
    "noise_2": {"sensors": {"noise_std": 2.0, "heading_noise_std_deg": 30.0, "speed_noise_std": 3.0}},
    "blind": {"sensors": {"long_radar_range": 0.01, "short_radar_range": 0.01, "camera_range": 0.01,
                          "surround_range": 0.01}},
    "short_range": {"sensors": {"long_radar_range": 10.0, "short_radar_range": 5.0, "camera_range": 8.0,
                                "surround_range": 3.0}},
    # faults of configuration fields that newer versions have (skipped where AvpConfig lacks them):
    # SensorConfig.blind, the localisation EKF (issue 15 items 1 and 2)
    "blind_all": {"sensors": {"blind": ["long_radar", "short_radar", "camera", "surround"]}},
    "dgps_noise": {"localisation": {"enabled": True, "gps_std": 0.5}},
    "dgps_outage": {"localisation": {"enabled": True, "gps_outages": [[20.0, 50.0]]}},
}
DEFAULT_FAULTS = ("none", "dropout_0.5", "dropout_0.99", "noise_0.1", "noise_0.5", "noise_2", "blind",
                  "short_range", "blind_all", "dgps_noise", "dgps_outage")
CI_FAULTS = ("none", "dropout_0.99", "noise_0.5", "blind", "noise_2")

#: the small generated lot (3 x 3 roads, 6 bays a side)
SMALL_LOT = {"aisles": 3, "cross_aisles": 3, "bays_per_side": 6, "aisle_length": 40.0, "duration": 600.0}


def available_faults() -> list[str]:
    """The faults this version of AvpConfig accepts (its overrides load without a ConfigError)."""
    from avp_sumo.config import AvpConfig
    from avp_sumo.configtools import from_mapping
    from avp_sumo.errors import ConfigError

    ok = []
    for k, v in FAULTS.items():
        try:
            from_mapping(AvpConfig, v)
        except ConfigError:
            continue
        ok.append(k)
    return ok


# ----------------------------------------------------------------------------- lots and tasks
def prepare_lots(names: list[str], out: Path) -> dict[str, str]:
    """Source scenario (a sumocfg with NAME.params.json) of every lot name."""
    from avp_sumo.infrastructure import lotgen

    src = {}
    for n in names:
        if n == "paper":
            src[n] = str(ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg")
        elif n == "small":
            d = out / "lots" / "small"
            cfg = d / "small.sumocfg"
            if not cfg.is_file():
                lotgen.make_lot(lotgen.LotParams(**SMALL_LOT), d, "small")
            src[n] = str(cfg)
        else:
            raise SystemExit(f"soak: error: unknown lot {n!r} (paper, small)")
    return src


def task_key(t: dict[str, Any]) -> str:
    return f"{t['lot']}_{t['fault']}_a{t['arrivals']:g}_o{t['occupancy']:g}_s{t['seed']}"


def record_path(task: dict[str, Any]) -> Path:
    """``DIR/runs/KEY.json`` (beside the run's directory ``DIR/runs/KEY``)."""
    d = Path(task["run_dir"])
    return d.with_name(d.name + ".json")


def make_tasks(args: argparse.Namespace, lots: dict[str, str], out: Path) -> list[dict[str, Any]]:
    """Every point, in an order whose prefixes cover all faults and lots first (for --runs N)."""
    tasks = []
    for seed in range(1, args.seeds + 1):
        for occ in args.occupancy:
            for arr in args.arrivals:
                for lot in args.lots:
                    for fault in args.faults:
                        t = {"lot": lot, "scenario": lots[lot], "fault": fault, "arrivals": arr, "occupancy": occ,
                             "seed": seed, "n_avp": args.avp, "end_time": args.end, "warmup": args.warmup,
                             "timeout": args.timeout or 60.0 + 20.0 * args.end}
                        t["key"] = task_key(t)
                        t["run_dir"] = str((out / "runs" / t["key"]).resolve())
                        tasks.append(t)
    return tasks[: args.runs] if args.runs else tasks


# ----------------------------------------------------------------------------- one run (child process)
def _atomic_json(path: Path, obj: object) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(obj, indent=1), encoding="utf-8")
    os.replace(tmp, path)


def _add_collision_output(sumocfg: Path) -> Path:
    """SUMO's own collision output for this run (written next to the sumocfg)."""
    tree = ET.parse(sumocfg)
    root = tree.getroot()
    out = root.find("output")
    if out is None:
        out = ET.SubElement(root, "output")
    ET.SubElement(out, "collision-output", value="collisions.xml")
    tree.write(sumocfg, encoding="UTF-8", xml_declaration=True)
    return sumocfg.with_name("collisions.xml")


def _sumo_collisions(path: Path, ids: set[str]) -> Counter[str]:
    n: Counter[str] = Counter()
    if not path.is_file():
        return n
    try:
        for el in ET.parse(path).getroot().iter("collision"):
            for who in {el.get("collider"), el.get("victim")}:
                if who in ids:
                    n[str(who)] += 1
    except ET.ParseError:
        pass
    return n


def _standstill_s(telemetry: Path) -> float:
    """Seconds the vehicle stood still (|v| < STOP_SPEED) at the end of its telemetry."""
    if not telemetry.is_file():
        return 0.0
    with telemetry.open(newline="", encoding="utf-8") as f:
        rows = [(float(r["t"]), abs(float(r["v"]))) for r in csv.DictReader(f)]
    if not rows:
        return 0.0
    t_end = rows[-1][0]
    t0 = t_end
    for t, v in reversed(rows):
        if v >= STOP_SPEED:
            break
        t0 = t
    return t_end - t0


def _is_mrm(kind: str) -> bool:
    return bool(re.search(r"minimal.?risk|\bmrm", kind))


def _is_stall(kind: str) -> bool:
    return bool(re.search(r"stall|watchdog|no_progress|replan_loop", kind))


def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Build the lot, run the co-simulation and count; never raises for a failed run."""
    import dataclasses
    import shutil

    from avp_sumo.config import AvpConfig, SimConfig
    from avp_sumo.configtools import from_mapping
    from avp_sumo.experiments.runone import build_lot
    from avp_sumo.sumo.runner import exit_status, run_scenario

    run_dir = Path(task["run_dir"])
    if run_dir.exists():
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    rec: dict[str, Any] = {"version": RECORD_VERSION, "key": task["key"], "task": task, "status": "ok",
                           "error": None, "avps": []}
    t0 = time.perf_counter()
    try:
        cfg = from_mapping(AvpConfig, FAULTS[task["fault"]])
        cfg = dataclasses.replace(cfg, sim=SimConfig(seed=int(task["seed"]), end_time=float(task["end_time"])))
        files, specs = build_lot({**task, "config": None}, run_dir / "lot")
        coll = _add_collision_output(files.sumocfg)
        s = run_scenario(files.sumocfg, run_dir / "avp", cfg, plots=False)
    except Exception as exc:  # noqa: BLE001 - recorded; the soak goes on
        msg = " ".join(str(exc).split())
        rec.update(status="error", error=f"{type(exc).__name__}: {msg}"[:300])
        rec["wall_s"] = round(time.perf_counter() - t0, 2)
        return rec
    ids = {sp.id for sp in specs}
    sumo_n = _sumo_collisions(coll, ids)
    events: list[dict[str, Any]] = []
    ev_file = run_dir / "avp" / "events.jsonl"
    if ev_file.is_file():
        events = [json.loads(ln) for ln in ev_file.read_text(encoding="utf-8").splitlines() if ln.strip()]
    by_id = {a["id"]: a for a in s["avp"]}  # type: ignore[union-attr]
    not_handled = {a["id"]: a["status"] for a in s.get("not_handled", [])}  # type: ignore[union-attr]
    for sp in specs:
        a = by_id.get(sp.id, {})
        ev = [e for e in events if e.get("vehicle") == sp.id]
        stand = _standstill_s(run_dir / "avp" / sp.id / "telemetry.csv")
        status = not_handled.get(sp.id, "parked" if a.get("parked") else "unknown")
        stalled = any(_is_stall(str(e.get("event"))) for e in ev) or (status not in ("parked", "picked_up")
                                                                       and stand >= STALL_S)
        reason = None
        if sp.id in not_handled:
            reason = a.get("error") or next((e.get("reason") for e in reversed(ev)
                                             if str(e.get("event")) in ("mission_failed", "gave_up", "avp_gave_up")
                                             and e.get("reason")), None)
            reason = f"{status}: {reason}" if reason else (f"{status} (stalled {stand:.0f} s)" if stalled else status)
        rec["avps"].append({
            "id": sp.id, "status": status, "parked": bool(a.get("parked")), "parked_in": a.get("parked_in"),
            "collisions": int(a.get("collisions") or 0),
            "sumo_collisions": int(a["sumo_collisions"]) if a.get("sumo_collisions") is not None else sumo_n[sp.id],
            "violations": int(a.get("constraint_violations") or 0),
            "minimal_risk_stops": sum(1 for e in ev if _is_mrm(str(e.get("event")))),
            "stalled": stalled, "standstill_end_s": round(stand, 1), "reason": reason,
            "time_to_park_s": a.get("time_to_park_s"),
        })
    rec.update(sim_time_s=s.get("sim_time_s"), complete=s.get("complete"), exit_status=exit_status(s),
               run_error=s.get("error"), wall_s=round(time.perf_counter() - t0, 2))
    if s.get("error"):
        rec.update(status="error", error=str(s["error"])[:300])
    # keep the record, drop the bulky files (the lot is regenerated from the task if needed)
    shutil.rmtree(run_dir / "lot", ignore_errors=True)
    return rec


def _child() -> int:
    task = json.loads(sys.stdin.read())
    rec = run_one(task)
    _atomic_json(record_path(task), rec)
    return 0


def _preload() -> None:
    """Import what a run needs (not starting SUMO), so that forked children begin ready."""
    import avp_sumo.agent  # noqa: F401
    import avp_sumo.experiments.runone  # noqa: F401
    import avp_sumo.sumo.orchestrator  # noqa: F401
    import avp_sumo.sumo.runner  # noqa: F401
    from avp_sumo.sumo import bridge

    bridge.connection(False)  # imports libsumo; no simulation is started here


def _fork_server() -> int:
    """Serve runs: one JSON task a line on stdin -> fork a child that runs it -> one JSON line
    ``{"code": exit code or null (timed out), "err": stderr tail}`` on stdout."""
    from avp_sumo.experiments.runone import run_forked

    _preload()
    for line in sys.stdin:
        if not line.strip():
            continue
        task = json.loads(line)
        err_file = record_path(task).with_suffix(".stderr")
        err_file.parent.mkdir(parents=True, exist_ok=True)

        def job(task: dict[str, Any] = task) -> None:
            _atomic_json(record_path(task), run_one(task))

        code = run_forked(job, err_file, float(task["timeout"]))
        try:
            tail = [ln for ln in err_file.read_text(encoding="utf-8", errors="replace").splitlines() if ln.strip()]
        except OSError:
            tail = []
        if code == 0:
            err_file.unlink(missing_ok=True)
        print(json.dumps({"code": code, "err": "\n".join(tail[-5:])}), flush=True)
    return 0


class _Server:
    """One worker's fork server (started on first use, restarted if it died)."""

    def __init__(self, env: dict[str, str]) -> None:
        self.env = env
        self.proc: subprocess.Popen[str] | None = None

    def run(self, task: dict[str, Any]) -> tuple[int | None, str]:
        for _attempt in range(2):
            if self.proc is None or self.proc.poll() is not None:
                self.proc = subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "--fork-server"],
                                             stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=self.env)
            assert self.proc.stdin is not None and self.proc.stdout is not None
            try:
                self.proc.stdin.write(json.dumps(task) + "\n")
                self.proc.stdin.flush()
                line = self.proc.stdout.readline()
            except (BrokenPipeError, OSError):
                line = ""
            if line:
                ans = json.loads(line)
                return ans["code"], ans["err"] if ans["code"] is not None else f"timed out after {task['timeout']:g} s"
            self.proc = None  # the server died: start another and try once more
        return 1, "the fork server died"

    def close(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            assert self.proc.stdin is not None
            self.proc.stdin.close()
            self.proc.wait(timeout=30)


_servers = threading.local()
_all_servers: list[_Server] = []


# ----------------------------------------------------------------------------- the parent
def record_ok(path: Path, task: dict[str, Any], retry_errors: bool) -> bool:
    """A record that can be kept on resume: readable, this version, this task, one entry per AVP."""
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    if not isinstance(rec, dict) or rec.get("version") != RECORD_VERSION or rec.get("key") != task["key"]:
        return False
    if rec.get("task") != task:
        return False
    if rec.get("status") == "error":
        return not retry_errors
    avps = rec.get("avps")
    return isinstance(avps, list) and len(avps) == int(task["n_avp"]) and all(isinstance(a, dict) for a in avps)


def execute(task: dict[str, Any], fork: bool = False) -> dict[str, Any]:
    """One run in its own process (forked from this worker's fork server with ``fork``, else a
    fresh interpreter); a dead or hung process becomes an error record."""
    rec_file = record_path(task)
    env = {**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)}
    if fork:
        srv = getattr(_servers, "srv", None)
        if srv is None:
            srv = _servers.srv = _Server(env)
            _all_servers.append(srv)
        code, err = srv.run(task)
    else:
        try:
            p = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--one"], input=json.dumps(task),
                               capture_output=True, text=True, timeout=float(task["timeout"]), env=env)
            code, err = p.returncode, p.stderr
        except subprocess.TimeoutExpired:
            code, err = None, f"timed out after {task['timeout']:g} s"
    if code == 0 and record_ok(rec_file, task, retry_errors=False):
        return json.loads(rec_file.read_text(encoding="utf-8"))
    lines = [ln for ln in (err or "").splitlines() if ln.strip()]
    how = "timed out" if code is None else (f"died of signal {-code}" if code < 0 else f"exited with {code}")
    rec = {"version": RECORD_VERSION, "key": task["key"], "task": task, "status": "error",
           "error": f"run process {how}" + (f": {lines[-1].strip()[:200]}" if lines else ""), "avps": []}
    _atomic_json(rec_file, rec)
    return rec


def _norm(reason: str) -> str:
    """A reason without ids and numbers, for grouping."""
    r = re.sub(r"'[^']*'", "'…'", reason)
    r = re.sub(r"\b[\w]+:\d+\b", "BAY", r)
    return re.sub(r"\d+(\.\d+)?", "N", r)


#: mission phases an AVP may still be in when the horizon ends the run
_LIVE = ("driving", "parking", "unparking", "to_pickup", "returning_no_bay")


def _label(reason: str) -> str:
    """A readable failure label: a live phase alone means the run's end time came first."""
    head, _, rest = reason.partition(" ")
    if head in _LIVE:
        return f"unfinished at the end time ({head}{' ' + rest if rest else ''})"
    return reason


def table(records: list[dict[str, Any]]) -> str:
    """The soak table: per fault and in total, then failures by reason."""
    rows: dict[str, Counter[str]] = {}
    reasons: Counter[str] = Counter()
    for rec in records:
        fault = rec["task"]["fault"]
        for key in (fault, "TOTAL"):
            c = rows.setdefault(key, Counter())
            c["runs"] += 1
            c["run errors"] += rec["status"] == "error" and not rec["avps"]
            for a in rec["avps"]:
                c["AVPs"] += 1
                c["parked"] += a["status"] in ("parked", "picked_up")
                c["collisions"] += a["collisions"]
                c["AVPs colliding"] += a["collisions"] > 0
                c["SUMO collisions"] += a["sumo_collisions"]
                c["violations"] += a["violations"]
                c["MRM stops"] += a["minimal_risk_stops"]
                c["stalls"] += a["stalled"]
                c["not handled"] += a["reason"] is not None
        if rec["status"] == "error" and not rec["avps"]:
            reasons[f"run error: {_norm(str(rec['error']))}"] += 1
        for a in rec["avps"]:
            if a["reason"] is not None:
                reasons[_norm(_label(str(a["reason"])))] += 1
    cols = ["runs", "run errors", "AVPs", "parked", "collisions", "AVPs colliding", "SUMO collisions", "violations",
            "MRM stops", "stalls", "not handled"]
    order = [k for k in FAULTS if k in rows] + [k for k in rows if k not in FAULTS and k != "TOTAL"] + ["TOTAL"]
    w = max([len(k) for k in order] + [5])
    out = [f"{'fault':<{w}} | " + " | ".join(cols), "-" * (w + 3 + sum(len(c) + 3 for c in cols))]
    for k in order:
        if k in rows:
            out.append(f"{k:<{w}} | " + " | ".join(f"{rows[k][c]:>{len(c)}}" for c in cols))
    out.append("")
    out.append("not handled / run errors, by reason:")
    for r, n in reasons.most_common():
        out.append(f"  {n:5d}  {r}")
    if not reasons:
        out.append("      0  (none)")
    return "\n".join(out)


def _floats(text: str) -> list[float]:
    try:
        vals = sorted({float(x) for x in text.split(",") if x.strip()})
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise argparse.ArgumentTypeError(f"expected finite numbers, got {text!r}")
    return vals


def _names(text: str) -> list[str]:
    return list(dict.fromkeys(t.strip() for t in text.split(",") if t.strip()))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--fork-server", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--fork", action=argparse.BooleanOptionalAction, default=hasattr(os, "fork"),
                    help="fork each run from a per-worker server that imported the stack once (default where "
                         "os.fork exists); --no-fork: a fresh interpreter per run")
    ap.add_argument("--out", default="out/soak")
    ap.add_argument("--ci", action="store_true", help="the 20-run version (small lot, 5 faults, 60 s horizon)")
    ap.add_argument("--runs", type=int, default=0, help="at most this many points (0: all)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--lots", type=_names, default=["paper", "small"])
    ap.add_argument("--arrivals", type=_floats, default=[0.0, 120.0, 480.0])
    ap.add_argument("--occupancy", type=_floats, default=[0.5, 0.9])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--faults", type=_names, default=None)
    ap.add_argument("--avp", type=int, default=2)
    ap.add_argument("--end", type=float, default=150.0)
    ap.add_argument("--warmup", type=float, default=10.0)
    ap.add_argument("--timeout", type=float, default=0.0)
    ap.add_argument("--retry-errors", action="store_true")
    args = ap.parse_args(argv)
    if args.one:
        return _child()
    if args.fork_server:
        return _fork_server()
    if args.ci:
        args.lots, args.arrivals, args.occupancy, args.seeds = ["small"], [0.0, 240.0], [0.5], 2
        args.faults, args.avp, args.end, args.warmup, args.runs = list(CI_FAULTS), 1, 60.0, 5.0, 20
    avail = available_faults()
    args.faults = args.faults or [f for f in DEFAULT_FAULTS if f in avail]
    bad = [f for f in args.faults if f not in FAULTS]
    if bad:
        ap.error(f"unknown fault {bad[0]!r} (known: {', '.join(FAULTS)})")
    skipped = [f for f in args.faults if f not in avail]
    if skipped:
        print(f"soak: skipping faults this configuration has no section for: {', '.join(skipped)}", file=sys.stderr)
        args.faults = [f for f in args.faults if f in avail]
    if not (args.workers >= 1 and args.seeds >= 1 and args.avp >= 1 and args.end > args.warmup >= 0):
        ap.error("need --workers >= 1, --seeds >= 1, --avp >= 1 and 0 <= --warmup < --end")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    tasks = make_tasks(args, prepare_lots(args.lots, out), out)
    if args.ci and len(tasks) < args.runs:
        ap.error("the CI grid has fewer points than --runs")
    todo = [t for t in tasks if not record_ok(record_path(t), t, args.retry_errors)]
    print(f"soak: {len(tasks)} runs, {len(tasks) - len(todo)} done before, {len(todo)} to run with "
          f"{args.workers} workers", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    done = 0
    try:
        with concurrent.futures.ThreadPoolExecutor(args.workers) as ex:  # threads: each run is its own process
            for fut in concurrent.futures.as_completed([ex.submit(execute, t, args.fork) for t in todo]):
                fut.result()
                done += 1
                if done % 10 == 0 or done == len(todo):
                    el = time.perf_counter() - t0
                    print(f"soak: {done}/{len(todo)} in {el:.0f} s ({el / done:.1f} s a run)", file=sys.stderr,
                          flush=True)
    finally:
        for srv in _all_servers:
            srv.close()
    records = [json.loads(record_path(t).read_text(encoding="utf-8")) for t in tasks]
    _atomic_json(out / "soak.json", {"settings": {k: v for k, v in vars(args).items() if k != "one"},
                                     "runs": len(records), "ran_now": len(todo)})
    text = table(records)
    (out / "table.txt").write_text(text + "\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
