"""The SUMO bridge: the only module of avp_sumo that talks to a running SUMO.

The connection is passed in: the ``libsumo`` module (headless, in-process) or
the ``traci`` module / a ``traci.Connection`` (e.g. with sumo-gui). Nothing
here imports either at module level, so the same code serves both.

Measured SUMO 1.28 behaviour handled here (see shared notes):

* positions are front bumpers; angles are compass degrees — converted by
  :mod:`avp_sumo.frames`;
* a remote-controlled vehicle more than ~2.45 m off its lane centre is
  off-net and then disappears after a step without ``moveToXY``: every
  controlled vehicle is moved every step, parked ones included;
* ``setPreviousSpeed`` after ``moveToXY`` zeroed the reported speed: never
  called; ``setSpeed`` (speed mode 0) sets what SUMO reports;
* background cars respect the AVP at junctions only when its upcoming edges
  are set: :meth:`SumoBridge.sync_route` keeps its SUMO route in step with
  the plan.
"""

from __future__ import annotations

import logging
import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from avp_sumo.binaries import sumo_binary as _binary
from avp_sumo.configtools import parse_sumo_bool
from avp_sumo.control.interface import VehicleState
from avp_sumo.errors import ScenarioError
from avp_sumo.frames import (
    front_bumpers_to_centres,
    heading_to_sumo_angle,
    rear_axle_to_front_bumper,
    sumo_angles_to_headings,
)
from avp_sumo.world import WorldSnapshot

log = logging.getLogger(__name__)

# TraCI variable ids (traci.constants); literal so that no traci import is needed here
VAR_SPEED = 0x40
VAR_POSITION = 0x42
VAR_ANGLE = 0x43
VAR_LENGTH = 0x44
VAR_WIDTH = 0x4D
VAR_STOPSTATE = 0xB5
VAR_ROAD_ID = 0x50
_SUBSCRIBED = (VAR_POSITION, VAR_ANGLE, VAR_SPEED, VAR_LENGTH, VAR_WIDTH, VAR_STOPSTATE)
_PARKING_BIT = 2  # getStopState bit 1: parking
MATCH_THRESHOLD_M = 20.0  # moveToXY lane-search radius (m)
VISIBLE_LATERAL_M = 0.8  # m; a point this close to a lane centre is surely mapped onto that lane
APPROACH_RANGE_M = 30.0  # m; traffic this close and heading for a body point counts for its lane
BODY_ON_LANE_M = 2.5  # m; a body point this close to a lane centre: the body covers part of the lane
PARKED_MATCH_THRESHOLD_M = 0.5  # m; a vehicle in a bay (≥ 1.6 m from any lane centre) stays off-net

#: options the co-simulation needs; the scenario may set others but not these
SAFE_OPTIONS: dict[str, str] = {
    "--step-length": "0.5",
    "--time-to-teleport": "-1",
    "--collision.action": "warn",
    "--collision.check-junctions": "true",
    "--collision.mingap-factor": "0",
    "--no-step-log": "true",
}


def connection(gui: bool) -> Any:
    """libsumo for headless runs, traci for sumo-gui (LIBSUMO_AS_TRACI makes traci libsumo)."""
    if gui:
        import traci

        return traci
    import libsumo

    return libsumo


def step_listener_base() -> type:
    """TraCI's StepListener class (for connections that do not carry one, e.g. a traci.Connection)."""
    import traci

    return traci.StepListener


def sumo_binary(gui: bool = False) -> str:
    """Path of ``sumo`` (or ``sumo-gui``): :func:`avp_sumo.binaries.sumo_binary`."""
    return _binary("sumo-gui" if gui else "sumo")


def sumo_errors(conn: Any) -> tuple[type[BaseException], ...]:
    """The exception classes a TraCI/libsumo call on ``conn`` raises when SUMO refuses it
    (``TraCIException``) or has gone (``FatalTraCIError``)."""
    found = [getattr(conn, n, None) for n in ("TraCIException", "FatalTraCIError")]
    if not all(isinstance(c, type) for c in found):  # a traci.Connection carries no classes
        import traci

        found = [traci.TraCIException, traci.FatalTraCIError]
    return tuple(c for c in found if isinstance(c, type) and issubclass(c, BaseException))


def merge_options(user: Sequence[str], forced: dict[str, str]) -> list[str]:
    """Command-line options with ``forced`` overriding the same option in ``user`` (no duplicates)."""
    out: list[str] = []
    skip = False
    forced_keys = set(forced)
    for i, tok in enumerate(user):
        if skip:
            skip = False
            continue
        key = tok.split("=", 1)[0]
        if key in forced_keys:
            # drop the user's value, whether given as "--k v" or "--k=v"
            skip = "=" not in tok and i + 1 < len(user) and not user[i + 1].startswith("--")
            continue
        out.append(tok)
    for k, v in forced.items():
        out.extend([k, v])
    return out


def start(conn: Any, sumocfg: str | os.PathLike[str], extra: Sequence[str] = (), gui: bool = False,
          seed: int | None = None, fcd_file: str | None = None, step_length: float | None = None) -> None:
    """Start SUMO on ``conn`` from a sumocfg with the co-simulation's safe options.

    ``step_length`` (s) replaces the default 0.5 s. With ``gui`` (``conn`` is the traci module)
    sumo-gui is launched here and a sumo-gui that exits before TraCI connects (no display, a
    broken installation) is one :class:`ScenarioError` with its first message, not a minute of
    retries (traci.start restarts a dying server up to 60 times).
    """
    forced = dict(SAFE_OPTIONS)
    if step_length is not None:
        forced["--step-length"] = f"{float(step_length):g}"
    if seed is not None:
        forced["--seed"] = str(int(seed))
    if fcd_file is not None:
        forced["--fcd-output"] = str(fcd_file)
    cmd = [sumo_binary(gui), "-c", str(sumocfg), *merge_options(list(extra), forced)]
    if gui:
        cmd += ["--start", "true", "--quit-on-end", "true"]
        _start_gui(conn, cmd, sumocfg)
        return
    try:
        conn.start(cmd)
    except (*sumo_errors(conn), OSError) as exc:  # SUMO's own message (or the binary did not start)
        log.info("SUMO refused %s: %s", sumocfg, exc)
        raise ScenarioError(f"SUMO refused {sumocfg}: {str(exc).strip().splitlines()[-1] if str(exc) else exc}") \
            from None


GUI_CONNECT_TIMEOUT_S = 60.0  # s a starting sumo-gui may take to accept the TraCI connection


def _start_gui(traci: Any, cmd: list[str], sumocfg: str | os.PathLike[str]) -> None:
    """Launch sumo-gui (an argument list, no shell) and connect TraCI to it, or fail in one line."""
    import contextlib
    import io
    import subprocess
    import tempfile

    port = int(traci.getFreeSocketPort()) if hasattr(traci, "getFreeSocketPort") else 8813
    err = tempfile.TemporaryFile(mode="w+")  # a file, not a pipe: a long GUI session cannot block on it
    try:
        proc = subprocess.Popen([*cmd, "--remote-port", str(port)], stdout=subprocess.DEVNULL, stderr=err)
    except OSError as exc:
        err.close()
        raise ScenarioError(f"cannot start sumo-gui: {exc.strerror or exc}") from None
    tries = int(GUI_CONNECT_TIMEOUT_S)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # traci prints every retry
            traci.init(port=port, numRetries=tries, proc=proc)
    except Exception:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
            why = f"no TraCI connection within {GUI_CONNECT_TIMEOUT_S:g} s"
        else:
            err.seek(0)
            lines = [ln.strip() for ln in err.read().splitlines() if ln.strip()]
            why = f"it exited with status {proc.returncode}" + (f": {lines[0]}" if lines else "")
        raise ScenarioError(f"sumo-gui could not start for {sumocfg}: {why}") from None
    finally:
        err.close()


@dataclass
class _Tracked:
    length: float
    width: float


class SumoBridge:
    """Reads the world from SUMO and writes the AVP vehicles' poses back. One per simulation."""

    def __init__(self, conn: Any, rear_to_front: float) -> None:
        self.conn = conn
        self._err = sumo_errors(conn)  # what a refused TraCI call raises
        self.rear_to_front = rear_to_front
        self._tracked: dict[str, _Tracked] = {}
        self._routes: dict[str, tuple[str, ...]] = {}
        self._edge_cache: dict[tuple[int, int], str] = {}
        self._succ_cache: dict[str, frozenset[str]] = {}
        # parkingArea of the next stop of each SUMO-driven vehicle that has one (not yet parked there)
        self.heading_to: dict[str, str] = {}
        # true front bumper, compass angle and speed of each controlled vehicle (SUMO may have a
        # lane point instead while it manoeuvres off its lanes)
        self._true: dict[str, tuple[float, float, float, float]] = {}
        self._shapes: dict[str, np.ndarray] = {}  # lane centre lines (m), cached
        self.lost: set[str] = set()  # controlled vehicles SUMO took out of the simulation itself
        self._traffic: tuple[float, list[str], np.ndarray, np.ndarray, np.ndarray] | None = None  # per step
        self._parked: dict[str, tuple[float, float, float]] = {}  # front x, y, compass angle
        self._static: tuple[tuple[str, ...], np.ndarray] | None = None  # cached parked-car arrays
        self._controlled: set[str] = set()

    # -- time and membership -------------------------------------------------------
    def time(self) -> float:
        return float(self.conn.simulation.getTime())

    def step_length(self) -> float:
        return float(self.conn.simulation.getDeltaT())

    def step(self) -> None:
        self.conn.simulationStep()

    def expected(self) -> int:
        """Vehicles still to come or running (0 when the scenario is over)."""
        return int(self.conn.simulation.getMinExpectedNumber())

    def update_membership(self) -> list[str]:
        """Subscribe newly departed vehicles, forget arrived ones; returns the departed ids.

        Cars parked in a bay do not move: when one starts parking its pose is
        stored and its subscription dropped (the per-step subscription
        results then hold only moving vehicles); it is subscribed again when
        its parking ends.
        """
        sim, veh = self.conn.simulation, self.conn.vehicle
        departed = list(sim.getDepartedIDList())
        for vid in departed:
            veh.subscribe(vid, _SUBSCRIBED)
            self._tracked[vid] = _Tracked(float(veh.getLength(vid)), float(veh.getWidth(vid)))
            self._note_next_stop(vid)
        for vid in sim.getParkingEndingVehiclesIDList():
            self._note_next_stop(vid)
            if self._parked.pop(vid, None) is not None:
                self._static = None
                veh.subscribe(vid, _SUBSCRIBED)
        for vid in sim.getParkingStartingVehiclesIDList():
            self.heading_to.pop(vid, None)
            if vid in self._tracked and vid not in self._controlled:
                xf, yf = veh.getPosition(vid)
                self._parked[vid] = (float(xf), float(yf), float(veh.getAngle(vid)))
                self._static = None
                veh.unsubscribe(vid)
        for vid in sim.getArrivedIDList():
            self.heading_to.pop(vid, None)
            if vid in self._controlled:  # SUMO removed a vehicle we control (not through remove())
                self._controlled.discard(vid)
                self.lost.add(vid)
            self._true.pop(vid, None)
            self._tracked.pop(vid, None)
            self._routes.pop(vid, None)
            if self._parked.pop(vid, None) is not None:
                self._static = None
        return departed

    def _note_next_stop(self, vid: str) -> None:
        """Remember the parkingArea of ``vid``'s next stop (for the space reservations)."""
        try:
            stops = self.conn.vehicle.getStops(vid, 1)
        except self._err as exc:
            log.debug("getStops(%s): %s", vid, exc)
            return
        for st in stops:
            pa = str(getattr(st, "stoppingPlaceID", "") or "")
            if pa:
                self.heading_to[vid] = pa
                return
        self.heading_to.pop(vid, None)

    def parked_front_positions_in(self, area: str) -> np.ndarray:
        """(N, 2) front bumpers of the SUMO cars parked in ``area`` now."""
        try:
            ids = self.conn.parkingarea.getVehicleIDs(area)
        except self._err as exc:
            log.debug("parkingarea %s: %s", area, exc)
            return np.zeros((0, 2))
        pts = [self._parked[v][:2] for v in ids if v in self._parked]
        return np.array(pts, dtype=float).reshape(-1, 2)

    def reroute_parking(self, vid: str, area: str) -> bool:
        """Send SUMO car ``vid`` to park in ``area`` instead of its next parkingArea; False if SUMO refuses."""
        try:
            self.conn.vehicle.rerouteParkingArea(vid, area)
        except self._err as exc:
            log.info("SUMO refused to reroute %s to parkingArea %s: %s", vid, area, exc)
            return False
        self.heading_to[vid] = area
        return True

    def is_avp(self, vid: str) -> bool:
        """AVP-tagged: ``avp`` true (any SUMO boolean spelling) on the vehicle, else on its vType."""
        veh = self.conn.vehicle
        own = str(veh.getParameter(vid, "avp"))
        if own:  # the vehicle's own param decides (avp=false on it overrides its vType)
            return parse_sumo_bool(own) is True
        vt = veh.getTypeID(vid)
        return parse_sumo_bool(str(self.conn.vehicletype.getParameter(vt, "avp"))) is True

    # -- reading -------------------------------------------------------------------
    def _static_arrays(self) -> tuple[tuple[str, ...], np.ndarray]:
        """Ids and (N, 6) rows [cx, cy, heading, length, width, 0] of the cars parked in bays."""
        if self._static is None:
            ids = tuple(sorted(self._parked))
            rows = np.zeros((len(ids), 6))
            for i, vid in enumerate(ids):
                xf, yf, ang = self._parked[vid]
                tr = self._tracked[vid]
                rows[i, :5] = (xf, yf, ang, tr.length, tr.width)
            if len(ids):
                h = sumo_angles_to_headings(rows[:, 2])
                cx, cy = front_bumpers_to_centres(rows[:, 0], rows[:, 1], h, rows[:, 3])
                rows[:, 0], rows[:, 1], rows[:, 2] = cx, cy, h
            self._static = (ids, rows)
        return self._static

    def snapshot(self) -> WorldSnapshot:
        """Every tracked vehicle (footprint centre, heading, size, speed, parked flag)."""
        res = self.conn.vehicle.getAllSubscriptionResults()
        tracked = self._tracked
        mids = [vid for vid in res if vid in tracked]
        n = len(mids)
        xf = np.empty(n)
        yf = np.empty(n)
        ang = np.empty(n)
        spd = np.empty(n)
        ln = np.empty(n)
        wd = np.empty(n)
        stopped = np.zeros(n, dtype=bool)
        true = self._true
        for i, vid in enumerate(mids):
            r = res[vid]
            if vid in true:
                xf[i], yf[i], ang[i], spd[i] = true[vid]
            else:
                xf[i], yf[i] = r[VAR_POSITION]
                ang[i] = r[VAR_ANGLE]
                spd[i] = r[VAR_SPEED]
            ln[i] = r[VAR_LENGTH]
            wd[i] = r[VAR_WIDTH]
            stopped[i] = bool(int(r[VAR_STOPSTATE]) & _PARKING_BIT)
        # vehicles off the map report −1073741824: drop them from what sensors can see
        ok = (xf > -1e8) & (yf > -1e8)
        h = sumo_angles_to_headings(ang)
        cx, cy = front_bumpers_to_centres(xf, yf, h, ln)
        sids, st = self._static_arrays()
        keep = np.nonzero(ok)[0]
        ids = tuple(mids[i] for i in keep) + sids
        order = np.argsort(np.array(ids, dtype=object), kind="stable") if ids else np.zeros(0, dtype=int)
        cat = lambda a, b: np.concatenate([a[keep], b])[order]  # noqa: E731
        return WorldSnapshot(self.time(), tuple(ids[i] for i in order), cat(cx, st[:, 0]), cat(cy, st[:, 1]),
                             cat(h, st[:, 2]), cat(ln, st[:, 3]), cat(wd, st[:, 4]), cat(spd, st[:, 5]),
                             np.concatenate([stopped[keep], np.ones(len(sids), dtype=bool)])[order])

    def parked_front_positions(self) -> np.ndarray:
        """(N, 2) front-bumper positions of SUMO cars parked in bays now."""
        pts = [(x, y) for x, y, _ in self._parked.values()]
        res = self.conn.vehicle.getAllSubscriptionResults()
        pts += [r[VAR_POSITION] for r in res.values() if int(r[VAR_STOPSTATE]) & _PARKING_BIT]
        return np.array(pts, dtype=float).reshape(-1, 2)

    def collisions(self) -> list[tuple[str, str]]:
        """SUMO's own collision list this step (collider, victim)."""
        return [(c.collider, c.victim) for c in self.conn.simulation.getCollisions()]

    # -- writing -------------------------------------------------------------------
    def take_over(self, vid: str) -> None:
        """Switch off SUMO's driver for ``vid``: speed mode 0, lane-change mode 0."""
        veh = self.conn.vehicle
        self._controlled.add(vid)
        veh.setSpeedMode(vid, 0)
        veh.setLaneChangeMode(vid, 0)
        veh.setParameter(vid, "avp.controlled", "true")

    def reposition(self, vid: str, state: VehicleState, in_bay: bool = False, manoeuvring: bool = False) -> None:
        """Place ``vid`` at the model state (rear axle → front bumper) and report its speed.

        ``in_bay``: the vehicle stands in a bay; it is kept off the net (SUMO maps a front bumper
        within ~2.45 m of a lane centre onto the lane, and a car reversed into a bay has its bumper
        0.25 m inside the bay line: background cars queued behind it).
        ``manoeuvring``: off its lanes (parking manoeuvre, connection): while its body still
        covers a lane SUMO is given a point of that lane (see :meth:`_visible_front`), else
        followers would drive through it. Our own snapshot keeps the true pose.
        """
        xf, yf = rear_axle_to_front_bumper(state.x, state.y, state.theta, self.rear_to_front)
        self._true[vid] = (xf, yf, heading_to_sumo_angle(state.theta), state.v)  # signed along the heading
        sx, sy, edge, lane, ang = xf, yf, "", -1, heading_to_sumo_angle(state.theta)
        speed = abs(state.v)
        if manoeuvring and not in_bay:
            q = self._visible_front(vid, xf, yf, state)
            if q is not None:
                sx, sy, edge, lane = q[:4]
                ang = heading_to_sumo_angle(q[4])
                # what SUMO's cars on that lane should see: the motion along it (0 when against it)
                speed = max(0.0, state.v * math.cos(state.theta - q[4]))
        veh = self.conn.vehicle
        # matchThreshold bounds SUMO's lane search: 100 m (default) costs ~0.06 ms a call on the
        # paper lot, 20 m ~0.006 ms with the same mapping (a lane is matched only within ~2.45 m)
        veh.moveToXY(vid, edge, lane, sx, sy, ang, 2,
                     PARKED_MATCH_THRESHOLD_M if in_bay else MATCH_THRESHOLD_M)
        # speed mode 0: setSpeed is what SUMO reports (followers read it); never setPreviousSpeed
        veh.setSpeed(vid, speed)

    def _sumo_traffic(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray]:
        """Ids, front-bumper positions (N, 2), headings (rad) and speeds (m/s) of the SUMO-driven
        vehicles now (subscribed ones: cars parked in bays are not); built once per simulation step."""
        t = self.time()
        if self._traffic is None or self._traffic[0] != t:
            res = self.conn.vehicle.getAllSubscriptionResults()
            ids = [v for v in res if v not in self._controlled]
            xy = np.array([res[v][VAR_POSITION] for v in ids], dtype=float).reshape(-1, 2)
            head = sumo_angles_to_headings(np.array([res[v][VAR_ANGLE] for v in ids], dtype=float))
            spd = np.array([res[v][VAR_SPEED] for v in ids], dtype=float)
            self._traffic = (t, ids, xy, head, spd)
        return self._traffic[1], self._traffic[2], self._traffic[3], self._traffic[4]

    def _lane_shape(self, lane: str) -> np.ndarray | None:
        shp = self._shapes.get(lane)
        if shp is None:
            try:
                shp = np.array(self.conn.lane.getShape(lane), dtype=float).reshape(-1, 2)
            except self._err as exc:
                log.debug("lane %s: %s", lane, exc)
                shp = np.zeros((0, 2))
            self._shapes[lane] = shp
        return shp if len(shp) >= 2 else None

    def _near_on_lane(self, lane: str, x: float, y: float) -> tuple[float, float, float, float] | None:
        """Nearest point of ``lane``'s centre line to (x, y), its distance (m) and the lane's heading there."""
        shp = self._lane_shape(lane)
        if shp is None:
            return None
        a, b = shp[:-1], shp[1:]
        ab = b - a
        t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / np.maximum((ab ** 2).sum(1), 1e-12), 0, 1)
        q = a + t[:, None] * ab
        d = np.hypot(q[:, 0] - x, q[:, 1] - y)
        i = int(np.argmin(d))
        return float(q[i, 0]), float(q[i, 1]), float(d[i]), math.atan2(float(ab[i, 1]), float(ab[i, 0]))

    def _visible_front(self, vid: str, xf: float, yf: float,
                       state: VehicleState) -> tuple[float, float, str, int, float] | None:
        """A front-bumper position that puts ``vid`` where SUMO traffic heading for it sees it, or None.

        SUMO puts a vehicle on one lane, mapped from its front bumper. For each SUMO-driven
        vehicle heading for a point of the body (front bumper, centre, rear bumper; within
        ``APPROACH_RANGE_M`` ahead of it and 2 m of its line of travel), the lanes it is on and
        will take next (junction lanes included) are candidates. The car that reaches the body
        first (distance / speed: a car driving at it before one waiting behind it) decides, then
        the body point and lane closest together (within ``BODY_ON_LANE_M``); the point is pulled
        to ``VISIBLE_LATERAL_M`` of the lane's centre line (a front bumper already that close stays
        where it is). None (the true pose) when no such traffic exists.
        """
        c, s = math.cos(state.theta), math.sin(state.theta)
        pts = [(xf - back * c, yf - back * s) for back in (0.0, 0.5 * self.rear_to_front, self.rear_to_front + 1.0)]
        ids, xy, head, spd = self._sumo_traffic()
        if not ids:
            return None
        near = np.nonzero((np.abs(xy[:, 0] - xf) < APPROACH_RANGE_M + 6.0)
                          & (np.abs(xy[:, 1] - yf) < APPROACH_RANGE_M + 6.0))[0]
        best: tuple[float, float, float, float, float, str, float] | None = None
        best_key: tuple[float, float] | None = None
        for i in near:
            v = ids[i]
            vx, vy, h = float(xy[i, 0]), float(xy[i, 1]), float(head[i])
            along = [(px - vx) * math.cos(h) + (py - vy) * math.sin(h) for px, py in pts]
            hit = [(px, py, a) for (px, py), a in zip(pts, along, strict=True)
                   if 0.0 < a < APPROACH_RANGE_M and abs(-(px - vx) * math.sin(h) + (py - vy) * math.cos(h)) < 2.0]
            if not hit:
                continue
            # the most urgent car wins (time to reach the body): one driving at it before one
            # waiting behind it (SUMO puts the AVP on one lane only)
            t_reach = min(a for _, _, a in hit) / max(float(spd[i]), 0.1)
            try:
                lanes = [str(self.conn.vehicle.getLaneID(v))]
                for lk in self.conn.vehicle.getNextLinks(v)[:2]:
                    lanes += [str(lk[4]), str(lk[0])]  # the junction lane, then the lane after it
            except self._err as exc:  # e.g. it left the net this step
                log.debug("lanes of %s: %s", v, exc)
                continue
            for lane in lanes:
                for px, py, _ in hit:
                    q = self._near_on_lane(lane, px, py) if lane else None
                    if q is None or q[2] > BODY_ON_LANE_M:
                        continue
                    key = (t_reach, q[2])
                    if best_key is None or key < best_key:
                        best, best_key = (q[0], q[1], q[2], px, py, lane, q[3]), key
        if best is None:
            return None
        lx, ly, d, px, py, lane_id, lane_heading = best
        k = min(1.0, VISIBLE_LATERAL_M / d) if d > 0 else 1.0
        edge, _, idx = lane_id.rpartition("_")
        # the lane as a hint and its direction as the angle: otherwise SUMO prefers the lanes of
        # the vehicle's route, or among overlapping junction lanes the one nearest its heading
        return lx + k * (px - lx), ly + k * (py - ly), edge, int(idx), lane_heading

    def release(self, vid: str) -> None:
        """Hand ``vid`` back to SUMO's driver (used when our control ends)."""
        veh = self.conn.vehicle
        veh.setSpeed(vid, -1)
        veh.setSpeedMode(vid, 31)

    def road_of(self, x: float, y: float) -> str:
        """Normal (non-internal) edge id under (x, y) in m, or '' (cached on a 1 m grid)."""
        key = (int(math.floor(x)), int(math.floor(y)))
        e = self._edge_cache.get(key)
        if e is None:
            try:
                e = str(self.conn.simulation.convertRoad(x, y, False, "passenger")[0])
            except self._err as exc:  # no road there
                log.debug("convertRoad(%.1f, %.1f): %s", x, y, exc)
                e = ""
            if e.startswith(":"):
                e = ""
            self._edge_cache[key] = e
        return e

    def edges_along(self, xs: Iterable[float], ys: Iterable[float]) -> tuple[str, ...]:
        """The sequence of normal edges under the given points (consecutive duplicates removed)."""
        out: list[str] = []
        for x, y in zip(xs, ys, strict=True):
            e = self.road_of(float(x), float(y))
            if e and (not out or out[-1] != e):
                out.append(e)
        return tuple(out)

    def sync_route(self, vid: str, planned_edges: Sequence[str]) -> None:
        """Keep the SUMO route of ``vid`` equal to the rest of the plan from its current edge.

        Called when the current edge or the plan changes; SUMO needs the
        upcoming edges so that background cars treat the AVP as a foe at
        junctions.
        """
        veh = self.conn.vehicle
        cur = veh.getRoadID(vid)
        if not cur or cur.startswith(":"):
            return
        try:
            i = list(planned_edges).index(cur)
        except ValueError:
            rest: tuple[str, ...] = (cur,)
        else:
            rest = tuple(planned_edges[i:])
        if self._routes.get(vid) == rest:
            return
        # remembered whatever happens: a request SUMO refused is not sent again every step
        self._routes[vid] = rest
        if not all(n in self._successors(e) for e, n in zip(rest, rest[1:], strict=False)):
            # the plan leaves the net (e.g. reversing through a junction): keep only the current edge
            rest = (cur,)
        try:
            veh.setRoute(vid, list(rest))
        except self._err as exc:  # refused after all: at least no stale edges ahead
            log.info("SUMO refused the route of %s (%s): %s", vid, " ".join(rest), exc)
            try:
                veh.setRoute(vid, [cur])
            except self._err as exc2:
                log.warning("SUMO refused even the current edge %s as the route of %s: %s", cur, vid, exc2)

    def _successors(self, edge: str) -> frozenset[str]:
        """Normal edges reachable from ``edge`` through one junction (SUMO's lane links, cached)."""
        out = self._succ_cache.get(edge)
        if out is None:
            found: set[str] = set()
            try:
                for i in range(int(self.conn.edge.getLaneNumber(edge))):
                    found.update(str(lk[0]).rpartition("_")[0] for lk in self.conn.lane.getLinks(f"{edge}_{i}"))
            except self._err as exc:  # unknown edge: nothing follows it
                log.debug("links of edge %s: %s", edge, exc)
            out = self._succ_cache[edge] = frozenset(found)
        return out

    def notify_parked(self, vid: str, bay_id: str, how: str) -> None:
        """Tell the infrastructure (SUMO params) that ``vid`` reached ``bay_id``."""
        area, _, idx = bay_id.rpartition(":")
        self.conn.vehicle.setParameter(vid, "avp.parked", bay_id)
        self.conn.vehicle.setParameter(vid, "avp.parked_in", how)
        try:
            self.conn.parkingarea.setParameter(area, f"avp.space.{idx}", vid)
        except self._err as exc:  # older SUMO: parkingarea params not writable; the vehicle param remains
            log.debug("parkingarea %s param: %s", area, exc)


    def remove(self, vid: str) -> None:
        """Take ``vid`` out of the simulation (an AVP handed back to its driver at the pick-up)."""
        self._controlled.discard(vid)
        self._true.pop(vid, None)
        self._tracked.pop(vid, None)
        self._routes.pop(vid, None)
        try:
            self.conn.vehicle.unsubscribe(vid)  # a subscription of a removed vehicle fails the next step
            self.conn.vehicle.remove(vid)
        except self._err as exc:  # already gone
            log.debug("remove %s: %s", vid, exc)

    def notify_left(self, vid: str, bay_id: str) -> None:
        """Tell the infrastructure (SUMO params) that ``vid`` has left ``bay_id`` (summoned)."""
        area, _, idx = bay_id.rpartition(":")
        self.conn.vehicle.setParameter(vid, "avp.parked", "")
        self.conn.vehicle.setParameter(vid, "avp.left", bay_id)
        try:
            self.conn.parkingarea.setParameter(area, f"avp.space.{idx}", "")
        except self._err as exc:  # older SUMO: parkingarea params not writable
            log.debug("parkingarea %s param: %s", area, exc)


def occupied_spaces(front_xy: np.ndarray, spaces: dict[str, tuple[float, float]], tol: float = 0.5) -> set[str]:
    """Bay ids whose SUMO space position (front bumper) has a parked car within ``tol`` m."""
    if len(front_xy) == 0 or not spaces:
        return set()
    ids = list(spaces)
    pts = np.array([spaces[i] for i in ids])
    d2 = ((pts[:, None, :] - front_xy[None, :, :]) ** 2).sum(axis=2)
    return {ids[i] for i in np.nonzero(d2.min(axis=1) < tol * tol)[0]}
