"""Checks of a run before SUMO starts: everything about the input that can be known up front.

``avp-sumo run`` (and :func:`avp_sumo.sumo.runner.run_scenario`) calls :func:`check_run`
after loading the scenario and before starting SUMO, so that bad input ends with one line
``avp-sumo: error: …`` and exit status 2 instead of a run that fails, or silently does less,
after it started. Loading the scenario (:func:`~avp_sumo.infrastructure.netreader.load_scenario`)
already refuses malformed files, unknown ids, ``avp`` tags that are not SUMO booleans and AVP
departures that do not name one place (``departLane`` / ``departPos``). On top of that:

* timing: ``mpc.ts`` must equal ``sim.step_length`` (the SUMO step). The controller acts once per
  SUMO step and integrates its model over Ts; with Ts = 1.0 s on a 0.5 s step SUMO saw the car
  jump 2.8 m in one step (20 km/h) while our own checks reported no violation;
* every AVP's bays: its ``avp.bays`` entries (format, parkingArea, space index) and, on the
  waypoint map its V2I message would carry, that the bays can be reached from its drop-off
  (an explicit bay that can never be reached is named; with the infrastructure's own choice at
  least one of the bays nearest by driving must be reachable). A departure edge that leads
  nowhere (a dead end) fails here. Occupancy is not part of this check: which bays are free is
  known only when the vehicle departs (the orchestrator then rejects it, reported, exit 3).

* SUMO itself loads every input file (:func:`check_sumo_loads`): SUMO reads route files in
  200 s chunks while it runs, so e.g. an unknown vType of a car departing at 300 s used to end a
  run at 300 s. The check runs the ``sumo`` binary once with all routes loaded up front and one
  step over the whole horizon (about 0.1 s on the paper lot); the co-simulation itself then
  runs exactly as before. Outputs the sumocfg names go to the null device in that check
  (outputs of additional-file elements, e.g. edgeData, are written by it and then again by the
  run).

All problems are collected and reported together in one line.
"""

from __future__ import annotations

import math
import os
import subprocess
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

from avp_sumo.config import AvpConfig
from avp_sumo.errors import AvpError, ScenarioError
from avp_sumo.infrastructure.netreader import Scenario, build_message, parse_bay_list

STEP_TOL = 1e-9  # s
LOAD_CHECK_HORIZON_S = 1e6  # s; one step this long: every flow's begin lies before the end
LOAD_CHECK_TIMEOUT_S = 300.0  # s of wall time for SUMO to load the scenario


def check_timing(config: AvpConfig) -> str | None:
    """The reason why ``config``'s MPC sample time and SUMO step length cannot run together, or None."""
    ts, dt = config.mpc.ts, config.sim.step_length
    if abs(ts - dt) > STEP_TOL:
        return (f"mpc.ts = {ts:g} s must equal sim.step_length = {dt:g} s (the SUMO step; the controller "
                f"acts once per step and SUMO moves the car by what the model drove in Ts)")
    return None


def avp_problems(scenario: Scenario, vehicle_id: str, config: AvpConfig) -> list[str]:
    """What keeps AVP ``vehicle_id`` from being handled whatever the occupancy (empty: nothing)."""
    from scipy.sparse.csgraph import dijkstra

    from avp_sumo.planning.global_planner import GlobalPlanner

    v = scenario.vehicles[vehicle_id]
    explicit = "avp.bays" in v.params
    try:
        if explicit:
            parse_bay_list(scenario, v.params["avp.bays"], vehicle_id)
        msg = build_message(scenario, vehicle_id, occupied=set(), rear_to_front=config.vehicle.rear_to_front_bumper)
        gp = GlobalPlanner(msg, config.vehicle, config.planner)
    except AvpError as exc:
        return [str(exc)]
    dist = dijkstra(gp.graph.csr(set()), directed=True, indices=msg.drop_off_node)
    unreachable = [b.id for b in msg.bays if not math.isfinite(float(dist[b.access_node]))]
    if not unreachable:
        return []
    if explicit:
        return [f"vehicle {vehicle_id!r}: avp.bays {' '.join(unreachable)} cannot be reached from its drop-off "
                f"on edge {v.first_edge!r}"]
    if len(unreachable) == len(msg.bays):
        return [f"vehicle {vehicle_id!r}: no bay can be reached from its drop-off on edge {v.first_edge!r}"]
    return []


def _output_options(sumocfg: Path) -> list[str]:
    """The sumocfg's output options (``<output>`` section and every ``*-output``), as CLI options."""
    try:
        root = ET.parse(sumocfg).getroot()
    except (OSError, ET.ParseError):
        return []
    names = {el.tag for el in root.iter() if el.get("value") is not None
             and (el.tag.endswith("-output") or el.tag in ("netstate-dump", "output-file"))}
    return [f"--{n}" for n in sorted(names)]


def check_sumo_loads(sumocfg: str | os.PathLike[str]) -> str | None:
    """SUMO's first error message when it loads ``sumocfg`` with all routes, or None when it loads."""
    from avp_sumo.sumo.bridge import SAFE_OPTIONS, merge_options, sumo_binary

    forced = {**SAFE_OPTIONS, "--route-steps": "0", "--step-length": f"{LOAD_CHECK_HORIZON_S:g}",
              "--end": f"{LOAD_CHECK_HORIZON_S:g}", "--no-warnings": "true", "--duration-log.disable": "true",
              **dict.fromkeys(_output_options(Path(sumocfg)), os.devnull)}
    cmd = [sumo_binary(False), "-c", str(Path(sumocfg).resolve()), *merge_options([], forced)]
    with tempfile.TemporaryDirectory(prefix="avp_sumo_preflight_") as tmp:
        try:  # an argument list, no shell; cwd: a stray relative output lands in a directory we remove
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=LOAD_CHECK_TIMEOUT_S, cwd=tmp)
        except subprocess.TimeoutExpired:
            return f"SUMO did not finish loading it within {LOAD_CHECK_TIMEOUT_S:g} s"
        except OSError as exc:
            return f"cannot run SUMO: {exc.strerror or exc}"
    if r.returncode == 0:
        return None
    lines = [ln.strip() for ln in (r.stderr + "\n" + r.stdout).splitlines() if ln.strip()]
    errs = [ln for ln in lines if ln.startswith("Error:")]
    msg = (errs or [ln for ln in lines if "SUMO_HOME" not in ln] or [f"exit status {r.returncode}"])[0]
    return f"SUMO cannot load it: {msg.removeprefix('Error:').strip()}"


def check_run(scenario: Scenario, config: AvpConfig, sumo_load: bool = True) -> None:
    """Raise :class:`ScenarioError` (one line, every problem) unless the run can start.

    ``sumo_load``: also let SUMO load the scenario (:func:`check_sumo_loads`).
    """
    problems = []
    timing = check_timing(config)
    if timing is not None:
        problems.append(timing)
    for vid in scenario.avp_ids:
        problems += avp_problems(scenario, vid, config)
    if sumo_load and not problems and scenario.sumocfg != scenario.net_file:
        err = check_sumo_loads(scenario.sumocfg)
        if err is not None:
            problems.append(err)
    if problems:
        more = f" ({len(problems)} problems)" if len(problems) > 1 else ""
        raise ScenarioError(f"{scenario.sumocfg}: " + "; ".join(problems) + more)
