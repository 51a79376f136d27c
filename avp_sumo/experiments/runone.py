"""One point of a traffic-density sweep, in its own process: ``python -m avp_sumo.experiments.runone``.

Reads a task (JSON, :func:`avp_sumo.experiments.sweep.make_tasks`) on stdin, and for one
(arrivals, occupancy, seed):

* a generated lot (``source = "lot"``):

  1. regenerates the scenario's lot with that demand (``lotgen.make_lot`` with the scenario's
     ``NAME.params.json``; occupancy, arrival rate and seed replaced, arrivals generated over the
     whole run) and K AVP vehicles, each assigned one free bay drawn with the seed, departing
     ``warmup`` s later than in the scenario (so that they meet the background traffic); the net
     comes from the task's ``net_cache`` (built by netconvert once per geometry, the demand alone changes);
  2. ``mode = "sumo"``: the same files with the AVP vehicles untagged (type ``car``) on the
     shortest route to their bay's parkingArea with ``<stop parkingArea=… parking="true">``,
     driven by SUMO's own model (the ``sumo`` binary, same safety options as the co-simulation);
     time to park = start of that stop − departure (SUMO's stop-output);
  3. ``mode = "avp"``: :func:`avp_sumo.sumo.runner.run_scenario` (libsumo, this process is fresh);

* any other scenario (``source = "scenario"``): the demand of :func:`demand.build_point`; the
  SUMO-driver run once, reported for every AVP share (the AVPs of that share and the egos are
  its measured vehicles), and one co-simulation per share, each in a fresh process of its own
  (:func:`avp_sumo.sumo.runner.run_isolated`). Per (mode, share) also a traffic row
  (:func:`traffic_row`: throughput, the SUMO cars' delays from SUMO's tripinfo).

Writes ``RUN_DIR/result.json`` (atomically): ``{"key", "rows": [one row per mode × share × AVP],
"traffic": [...], "vehicles": {share: [ids reported on]}}``. Every failure of one mode becomes
rows with ``status = "error"`` and the message; the process exits 0 unless it dies. Units: s,
m, km/h as in the run summary.
"""

from __future__ import annotations

import csv
import json
import math
import os
import random
import shutil
import subprocess
import sys
import time
import traceback
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

#: test hook: comma-separated task keys whose process aborts (a real crash, to test the recording)
CRASH_ENV = "AVP_SUMO_SWEEP_CRASH"
STOP_SPEED = 0.1  # m/s: below this a vehicle is standing (SUMO's halting threshold)
DEPART_FIRST = 5.0  # s: first AVP departure when the scenario names fewer AVPs than asked for
DEPART_GAP = 15.0  # s between further AVP departures


def _atomic_json(path: Path, obj: object) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(obj, indent=1, default=_json_default), encoding="utf-8")
    os.replace(tmp, path)


def _json_default(o: object) -> object:
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return str(o)


def _one_line(exc: BaseException) -> str:
    msg = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {msg[-1] if msg else ''}".strip()


# -- the lot ------------------------------------------------------------------------------------
def build_lot(task: dict[str, Any], lot_dir: Path) -> tuple[Any, list[Any]]:
    """Regenerate the scenario's lot for this task; returns (LotFiles, AVP specs)."""
    from avp_sumo.errors import ScenarioError
    from avp_sumo.infrastructure import lotgen

    src = lotgen.load_lot_params(task["scenario"])
    params = replace(src.params, arrivals_per_hour=float(task["arrivals"]), occupancy=float(task["occupancy"]),
                     seed=int(task["seed"]), duration=float(task["end_time"]),
                     pedestrians_per_hour=float(task.get("pedestrians", 0.0)))
    layout = lotgen.lot_layout(params)
    free = [sp for a in layout.areas for sp in a.spaces[a.occupied:]]
    k = int(task["n_avp"])
    if len(free) < k:
        raise ScenarioError(f"occupancy {params.occupancy:g} leaves {len(free)} free bays for {k} AVP vehicles")
    rng = random.Random(int(task["seed"]) * 7919 + 11)  # bay choice: same seed, same bays
    bays = rng.sample(free, k)
    specs = []
    for i in range(k):
        depart = float(task.get("warmup", 0.0)) + (src.avp[i].depart if i < len(src.avp)
                                                   else DEPART_FIRST + DEPART_GAP * i)
        vid = src.avp[i].id if i < len(src.avp) else f"ego{i + 1}"
        specs.append(lotgen.AvpSpec(vid, depart, (bays[i].bay_id,)))
    files = lotgen.make_lot(params, lot_dir, src.name, avp=specs, scripted=src.scripted,
                            net_cache=task.get("net_cache"))
    return files, specs


def sumo_baseline_files(files: Any, specs: list[Any]) -> Path:
    """Write ``NAME.sumo.rou.xml`` / ``NAME.sumo.sumocfg``: the AVPs as plain SUMO cars to their bay's area."""
    from avp_sumo.infrastructure.lotgen import PARKED_STOP_DURATION, shortest_route

    tree = ET.parse(files.rou)
    root = tree.getroot()
    by_id = {s.id: s for s in specs}
    for v in root.findall("vehicle"):
        spec = by_id.get(v.get("id", ""))
        if spec is None:
            continue
        area = spec.bays[0].rpartition(":")[0]
        start = v.find("route").get("edges").split()[0]  # type: ignore[union-attr]
        edges = shortest_route(files.net, start, area[len("pa_"):])
        for child in list(v):
            v.remove(child)
        v.set("type", "car")
        ET.SubElement(v, "route", edges=" ".join(edges))
        ET.SubElement(v, "stop", parkingArea=area, duration=f"{PARKED_STOP_DURATION:g}", parking="true")
    ET.indent(tree, "    ")
    rou = files.rou.with_name(files.rou.name.replace(".rou.xml", ".sumo.rou.xml"))
    tree.write(rou, encoding="UTF-8", xml_declaration=True)
    cfg = ET.parse(files.sumocfg)
    cfg.getroot().find("input/route-files").set("value", rou.name)  # type: ignore[union-attr]
    out = files.sumocfg.with_name(files.sumocfg.name.replace(".sumocfg", ".sumo.sumocfg"))
    cfg.write(out, encoding="UTF-8", xml_declaration=True)
    return out


# -- the two modes ------------------------------------------------------------------------------
def _base_row(task: dict[str, Any], mode: str, share: float = 0.0) -> dict[str, Any]:
    return {"key": task["key"], "mode": mode, "share": float(share), "arrivals": float(task["arrivals"]),
            "occupancy": float(task["occupancy"]), "pedestrians": float(task.get("pedestrians", 0.0)),
            "seed": int(task["seed"])}


@dataclass(frozen=True)
class Target:
    """A vehicle a run reports on: its id, the parkingArea SUMO's driver takes it to, its assigned bays."""

    id: str
    area: str | None
    bays: tuple[str, ...] = ()
    role: str = "ego"  # "ego" (the measured AVPs) or "arrival" (an arriving car that is an AVP)
    depart: float | None = None
    any_area: bool = False  # parked in any parkingArea counts (SUMO may reroute the car to another)


def _lot_targets(specs: list[Any]) -> list[Target]:
    return [Target(s.id, s.bays[0].rpartition(":")[0], tuple(s.bays)) for s in specs]


def run_sumo_sim(task: dict[str, Any], sumocfg: Path, out: Path) -> float:
    """Run SUMO's own driver model on ``sumocfg`` (outputs in ``out``); returns the wall time (s)."""
    from avp_sumo.sumo.bridge import SAFE_OPTIONS, merge_options, sumo_binary

    out.mkdir(parents=True, exist_ok=True)
    forced = {**SAFE_OPTIONS, "--seed": str(int(task["seed"])), "--end": f"{float(task['end_time']):g}",
              "--stop-output": str(out / "stops.xml"), "--stop-output.write-unfinished": "true",
              "--tripinfo-output": str(out / "tripinfo.xml"), "--tripinfo-output.write-unfinished": "true",
              "--collision-output": str(out / "collisions.xml"), "--no-warnings": "true"}
    cmd = [sumo_binary(False), "-c", str(sumocfg), *merge_options([], forced)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=float(task["timeout"]))
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()
        raise RuntimeError(f"sumo exited with {proc.returncode}: {tail[-1] if tail else ''}")
    return wall


def _parking_stops(path: Path) -> dict[str, list[dict[str, str]]]:
    """Each vehicle's parkingArea stops that it reached (SUMO's stop-output), in order.

    With ``write-unfinished`` SUMO also lists a stop the vehicle has not reached yet (a car
    waiting in front of a full parkingArea), with ``started="-0.00"``: not a parked car.
    """
    out: dict[str, list[dict[str, str]]] = {}
    if path.is_file():
        for el in ET.parse(path).getroot().iter("stopinfo"):
            if (el.get("parking") in ("1", "true") and el.get("parkingArea")
                    and not el.get("started", "-1").strip().startswith("-")):
                out.setdefault(el.get("id", ""), []).append(dict(el.attrib))
    return out


def _tripinfos(path: Path) -> dict[str, dict[str, str]]:
    if not path.is_file():
        return {}
    return {el.get("id", ""): dict(el.attrib) for el in ET.parse(path).getroot().iter("tripinfo")}


def person_ids(sumocfg: Path) -> set[str]:
    """Ids of the SUMO persons in the route files of ``sumocfg`` (e.g. a generated lot's walking drivers)."""
    cfg = ET.parse(sumocfg).getroot().find("input/route-files")
    out: set[str] = set()
    for name in (cfg.get("value", "") if cfg is not None else "").split(","):
        f = sumocfg.parent / name.strip()
        if name.strip() and f.is_file():
            out |= {el.get("id", "") for el in ET.parse(f).getroot().iter("person")}
    return out


def sumo_rows(task: dict[str, Any], out: Path, targets: list[Target], wall: float, share: float = 0.0,
              persons: set[str] | frozenset[str] = frozenset()) -> list[dict[str, Any]]:
    """One row per target of a SUMO-driver run (time to park = start of its parking stop − departure).

    ``collisions``: SUMO's collisions of the car with vehicles; ``pedestrian_collisions``: with one of
    ``persons`` (SUMO measures no clearance: ``min_pedestrian_clearance_m`` is None)."""
    ids = {t.id for t in targets}
    stops = _parking_stops(out / "stops.xml")
    trip = {k: v for k, v in _tripinfos(out / "tripinfo.xml").items() if k in ids}
    n_coll = dict.fromkeys(ids, 0)
    n_ped = dict.fromkeys(ids, 0)
    coll = out / "collisions.xml"
    if coll.is_file():
        for el in ET.parse(coll).getroot().iter("collision"):
            pair = (el.get("collider"), el.get("victim"))
            for who, other in (pair, pair[::-1]):
                if who in n_coll:
                    if other in persons:
                        n_ped[who] += 1
                    else:
                        n_coll[who] += 1
    rows = []
    end = float(task["end_time"])
    for s in targets:
        tr = trip.get(s.id, {})
        st = (stops.get(s.id) or [None])[0]
        depart = float(tr.get("depart", -1))
        started = float(st["started"]) if st is not None else -1.0
        # a generated lot's AVP must reach its bay's area; elsewhere SUMO's driver may have been sent to
        # another area by SUMO's parkingAreaReroute (the area it headed for was full)
        parked = (st is not None and (s.any_area or st.get("parkingArea") == s.area) and started >= depart >= 0.0)
        rows.append({**_base_row(task, "sumo", share), "role": s.role, "status": "ok", "error": None,
                     "sim_time_s": end, "wall_time_s": round(wall, 3),
                     "real_time_factor": round(end / wall, 1) if wall > 0 else None,
                     "complete": parked, "id": s.id, "assigned_bays": list(s.bays) or None,
                     "first_bay": s.bays[0] if s.bays else None,
                     "parked": parked, "parked_in": st.get("parkingArea") if parked and st else None,
                     "bay": st.get("parkingArea") if parked and st else None,
                     "time_to_park_s": round(started - depart, 2) if parked else None,
                     "distance_m": float(tr["routeLength"]) if "routeLength" in tr else None,
                     "replans": 0, "stops": int(tr["waitingCount"]) if "waitingCount" in tr else None,
                     "collisions": n_coll[s.id], "pedestrian_collisions": n_ped[s.id],
                     "min_pedestrian_clearance_m": None, "stuck": not parked})
    return rows


def run_sumo_mode(task: dict[str, Any], sumocfg: Path, specs: list[Any], out: Path) -> list[dict[str, Any]]:
    """SUMO's own driver model on a generated lot; one row per AVP vehicle."""
    wall = run_sumo_sim(task, sumocfg, out)
    return sumo_rows(task, out, _lot_targets(specs), wall, persons=person_ids(sumocfg))


def count_stops(v: list[float], threshold: float = STOP_SPEED) -> int:
    """Standstill episodes (|v| < threshold, m/s) the vehicle later drove on from (the final halt does not count)."""
    n, moving, standing = 0, False, False
    for x in v:
        if abs(x) >= threshold:
            if standing:
                n += 1
            moving, standing = True, False
        elif moving:
            standing = True
    return n


def _stops_from_telemetry(path: Path) -> int | None:
    if not path.is_file():
        return None
    with path.open(newline="", encoding="utf-8") as f:
        return count_stops([float(r["v"]) for r in csv.DictReader(f)])


def run_avp_mode(task: dict[str, Any], sumocfg: Path, specs: list[Any], out: Path, share: float = 0.0,
                 targets: list[Target] | None = None) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The co-simulation with our AVP stack; one row per target (default: the lot's AVP specs), and the summary.

    With ``targets`` (a task of several co-simulations) each runs in a fresh process of its own:
    a second libsumo simulation in one process can crash SUMO.
    """
    from avp_sumo.config import SimConfig, load_config
    from avp_sumo.sumo.runner import run_isolated, run_scenario

    cfg = load_config(task.get("config"))
    cfg = replace(cfg, sim=SimConfig(step_length=cfg.sim.step_length, seed=int(task["seed"]),
                                     end_time=float(task["end_time"])))
    s = (run_scenario if targets is None else run_isolated)(sumocfg, out, cfg, plots=False)
    status = "ok" if not s.get("error") else "error"
    top = {k: s.get(k) for k in ("sim_time_s", "wall_time_s", "real_time_factor", "complete")}
    if targets is not None:  # the run goes on to --end (see demand.HORIZON_ID): complete = it got there
        top["complete"] = status == "ok" and float(s.get("sim_time_s") or 0.0) >= float(task["end_time"]) - 0.5
    got = {a["id"]: a for a in s.get("avp", [])}  # type: ignore[union-attr]
    rows = []
    for t in targets if targets is not None else _lot_targets(specs):
        a = dict(got.get(t.id, {"id": t.id, "parked": False}))
        if "status" in a:
            a["avp_status"] = a.pop("status")
        if "error" in a:  # rejected by the orchestrator (e.g. no route): measured, not a crash
            a["avp_error"] = a.pop("error")
        if t.bays:
            a.setdefault("assigned_bays", list(t.bays))
            a.setdefault("first_bay", t.bays[0])
        a["stops"] = _stops_from_telemetry(out / t.id / "telemetry.csv")
        a["stuck"] = not a.get("parked", False)
        rows.append({**_base_row(task, "avp", share), "role": t.role, "status": status, "error": s.get("error"),
                     **top, **a})
    return rows, s


def error_rows(task: dict[str, Any], mode: str, message: str, ids: list[str] | None = None,
               share: float | None = None) -> list[dict[str, Any]]:
    """Rows recording a failed run (one per AVP id, or one with id None if the ids are unknown).

    ``share`` None: one set of rows per AVP share of the task.
    """
    shares = [share] if share is not None else [float(x) for x in task.get("shares", [0.0])]
    return [{**_base_row(task, mode, sh), "status": "error", "error": message, "id": vid, "parked": False}
            for sh in shares for vid in (ids or [None])]


def traffic_row(task: dict[str, Any], mode: str, share: float, out: Path, arrivals: list[Any],
                avp_ids: set[str], parked_avps: set[str]) -> dict[str, Any]:
    """Run-level figures of one (mode, share): arrivals, throughput, the SUMO cars' delays (tripinfo).

    SUMO cars: every vehicle of the run that is not an AVP at this share (the baseline's AVPs
    count as AVPs too, so that both modes describe the same cars), is not one of the initially
    parked cars and departed; unfinished trips count with their time so far.
    ``timeLoss``: s lost against driving at the desired speed (stops excluded).
    """
    from avp_sumo.infrastructure.demand import HORIZON_ID, PARKED_PREFIX

    trips = _tripinfos(out / "tripinfo.xml")
    stops = _parking_stops(out / "stops.xml")
    loss, wait, dur = [], [], []
    for vid, tr in trips.items():
        if vid in avp_ids or vid == HORIZON_ID or vid.startswith(PARKED_PREFIX) or float(tr.get("depart", -1)) < 0:
            continue
        loss.append(float(tr.get("timeLoss", "nan")))
        wait.append(float(tr.get("waitingTime", "nan")))
        dur.append(float(tr.get("duration", "nan")))
    n_parked = 0
    for a in arrivals:
        if a.id in avp_ids and mode == "avp":
            n_parked += a.id in parked_avps
        else:
            n_parked += bool(stops.get(a.id))
    end = float(task["end_time"])
    import numpy as np

    def agg(v: list[float], how: str) -> float | None:
        x = np.array([e for e in v if math.isfinite(e)], dtype=float)
        if x.size == 0:
            return None
        return round(float(np.percentile(x, 95) if how == "p95" else getattr(np, how)(x)), 3)

    return {**_base_row(task, mode, share), "n_arrivals": len(arrivals),
            "n_avp_arrivals": sum(1 for a in arrivals if a.id in avp_ids), "arrivals_parked": n_parked,
            "throughput_per_h": round(n_parked * 3600.0 / end, 3), "sumo_cars": len(loss),
            "sumo_time_loss_mean": agg(loss, "mean"), "sumo_time_loss_p95": agg(loss, "p95"),
            "sumo_waiting_mean": agg(wait, "mean"), "sumo_duration_mean": agg(dur, "mean")}


def run_scenario_task(task: dict[str, Any], run_dir: Path) -> dict[str, Any]:
    """A point on any scenario: demand built from the scenario itself (:mod:`demand`), every share."""
    from avp_sumo.infrastructure import demand

    modes = list(task["modes"])
    shares = [float(x) for x in task["shares"]]
    try:
        info = demand.inspect_lot(task["scenario"], task.get("entries"), task.get("drop_off"))
        spec = demand.PointSpec(arrivals=float(task["arrivals"]), occupancy=float(task["occupancy"]),
                                seed=int(task["seed"]), end_time=float(task["end_time"]),
                                warmup=float(task["warmup"]), shares=tuple(shares), n_avp=task.get("n_avp"),
                                dwell=tuple(task.get("dwell", (60.0, 300.0))),  # type: ignore[arg-type]
                                keep_demand=bool(task.get("keep_demand")), pickup=bool(task.get("pickup")))
        pf = demand.build_point(info, spec, run_dir / "lot", run_dir)
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        msg = f"demand generation failed: {_one_line(exc)}"
        return {"key": task["key"], "rows": [r for m in modes for r in error_rows(task, m, msg)], "traffic": []}
    if task["key"] in os.environ.get(CRASH_ENV, "").split(","):
        os.abort()  # test hook: die like a crashing SUMO would
    by_id = {a.id: a for a in pf.arrivals}
    egos = [Target(e.id, e.area or None, role="ego", depart=e.depart, any_area=True) for e in pf.egos]

    def targets(share: float) -> list[Target]:
        return egos + [Target(v, by_id[v].area, role="arrival", depart=by_id[v].depart, any_area=True)
                       for v in pf.measured[share] if v in by_id]

    rows: list[dict[str, Any]] = []
    traffic: list[dict[str, Any]] = []
    ego_ids = {e.id for e in pf.egos}
    for mode in modes:
        if mode == "sumo":
            out = run_dir / "sumo"
            try:
                wall = run_sumo_sim(task, pf.sumo_cfg, out)
                for sh in shares:
                    tg = targets(sh)
                    rows += sumo_rows(task, out, tg, wall, sh)
                    avps = ego_ids | {a.id for a in pf.avp_arrivals(sh)}
                    traffic.append(traffic_row(task, "sumo", sh, out, list(pf.arrivals), avps, set()))
            except Exception as exc:  # noqa: BLE001
                traceback.print_exc(file=sys.stderr)
                for sh in shares:
                    rows += error_rows(task, mode, _one_line(exc), [t.id for t in targets(sh)], sh)
            continue
        for sh in shares:
            tg = targets(sh)
            out = run_dir / f"avp_s{sh:g}"
            try:
                r, summ = run_avp_mode(task, pf.avp_cfgs[sh], [], out, sh, tg)
                rows += r
                avps = ego_ids | {a.id for a in pf.avp_arrivals(sh)}
                parked = {a["id"] for a in summ.get("avp", []) if a.get("parked")}  # type: ignore[union-attr]
                traffic.append(traffic_row(task, "avp", sh, out, list(pf.arrivals), avps, parked))
            except Exception as exc:  # noqa: BLE001
                traceback.print_exc(file=sys.stderr)
                rows += error_rows(task, mode, _one_line(exc), [t.id for t in tg], sh)
    return {"key": task["key"], "rows": rows, "traffic": traffic,
            "vehicles": {f"{sh:g}": [t.id for t in targets(sh)] for sh in shares},
            "lot": {"parked": pf.parked, "arrivals": len(pf.arrivals), "entries": list(info.entries),
                    "drop_off": info.drop_off, "bays": info.n_bays}}


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """Every mode (and AVP share) of one task; never raises (failures become error rows)."""
    run_dir = Path(task["run_dir"])
    if run_dir.exists():  # leftovers of an interrupted attempt
        shutil.rmtree(run_dir)
    run_dir.mkdir(parents=True)
    if task.get("source") == "scenario":
        return run_scenario_task(task, run_dir)
    modes = list(task["modes"])
    rows: list[dict[str, Any]] = []
    try:
        files, specs = build_lot(task, run_dir / "lot")
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        msg = f"lot generation failed: {_one_line(exc)}"
        return {"key": task["key"], "rows": [r for m in modes for r in error_rows(task, m, msg)]}
    ids = [s.id for s in specs]
    if task["key"] in os.environ.get(CRASH_ENV, "").split(","):
        os.abort()  # test hook: die like a crashing SUMO would
    for mode in modes:
        try:
            if mode == "sumo":
                rows += run_sumo_mode(task, sumo_baseline_files(files, specs), specs, run_dir / "sumo")
            else:
                rows += run_avp_mode(task, files.sumocfg, specs, run_dir / "avp")[0]
        except Exception as exc:  # noqa: BLE001
            traceback.print_exc(file=sys.stderr)
            rows += error_rows(task, mode, _one_line(exc), ids)
    return {"key": task["key"], "rows": rows, "vehicles": {"0": ids}}


def main() -> int:
    if sys.argv[1:] == ["--serve"]:
        return serve()
    task = json.loads(sys.stdin.read())
    result = run_task(task)
    _atomic_json(Path(task["run_dir"]) / "result.json", result)
    return 0


def stderr_file(task: dict[str, Any]) -> Path:
    """Where a forked run's stdout and stderr go (next to its run directory, which the run recreates)."""
    run_dir = Path(task["run_dir"])
    return run_dir.with_name(f".{run_dir.name}.stderr")


def _preload() -> None:
    """Import what a run needs without starting SUMO, so that forked runs begin ready (≈ 1 CPU s each)."""
    import avp_sumo.infrastructure.demand  # noqa: F401
    import avp_sumo.infrastructure.lotgen  # noqa: F401
    import avp_sumo.sumo.runner  # noqa: F401
    from avp_sumo.sumo import bridge

    bridge.connection(False)  # imports libsumo; no simulation is started in the server


def run_forked(job: Callable[[], None], stderr_path: Path, timeout: float, cwd: Path | None = None) -> int | None:
    """Run ``job()`` in a forked child whose stdout and stderr go to ``stderr_path``; wait for it.

    Returns the child's exit code (0 when ``job`` returned, 1 when it raised: the traceback is in
    ``stderr_path``), or None when it was killed after ``timeout`` s. The child leaves with
    ``os._exit``, without the parent's cleanup. Used by the fork servers of this module and of
    ``benchmarks/soak.py``.
    """
    import signal

    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:  # the child: one run, then leave without the server's cleanup
        code = 1
        try:
            fd = os.open(stderr_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            os.dup2(fd, 1)
            os.dup2(fd, 2)
            if cwd is not None:
                os.chdir(cwd)
            job()
            code = 0
        except BaseException:  # noqa: BLE001 - reported through the exit code and the stderr file
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    deadline = time.monotonic() + float(timeout)
    while True:
        done, st = os.waitpid(pid, os.WNOHANG)
        if done:
            return os.waitstatus_to_exitcode(st)
        if time.monotonic() > deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            return None
        time.sleep(0.02)


def serve() -> int:
    """Fork server (``python -m avp_sumo.experiments.runone --serve``): one JSON task a line on stdin ->
    a forked child runs it like a fresh ``runone`` process (its own libsumo simulation, result.json)
    -> one JSON line ``{"code": exit code, or null when it timed out}`` on stdout.

    The server imports the stack once and never starts a simulation; every run is still a process
    of its own, so a crash or a hang kills only that child. The children start from the same
    state as a fresh interpreter after the imports (nothing has run), so the results are the same.
    """
    _preload()
    for line in sys.stdin:
        if not line.strip():
            continue
        task = json.loads(line)
        err = stderr_file(task)
        err.parent.mkdir(parents=True, exist_ok=True)
        run_dir = Path(task["run_dir"])

        def job(task: dict = task, run_dir: Path = run_dir) -> None:
            _atomic_json(run_dir / "result.json", run_task(task))

        # cwd as execute_task's (CasADi's JIT temp files)
        code = run_forked(job, err, float(task["timeout"]), cwd=run_dir.parent)
        print(json.dumps({"code": code}), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
