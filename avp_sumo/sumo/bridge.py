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
_STOPPED_BIT = 1  # getStopState bit 0: standing at a stop of its route
MATCH_THRESHOLD_M = 20.0  # moveToXY lane-search radius (m)
VISIBLE_LATERAL_M = 0.8  # m; a point this close to a lane centre is surely mapped onto that lane
APPROACH_RANGE_M = 30.0  # m; traffic this close and heading for a body point counts for its lane
BODY_ON_LANE_M = 2.5  # m; a body point this close to a lane centre: the body covers part of the lane
PARKED_MATCH_THRESHOLD_M = 0.5  # m; a vehicle in a bay (≥ 1.6 m from any lane centre) stays off-net
# yielding (hold_traffic): SUMO cars stop before the corridor a manoeuvring AVP will sweep
HOLD_LOOKAHEAD_M = 40.0  # m of driving distance within which a car heading for a corridor is held
HOLD_GAP_M = 2.0  # m; a held car stops this far before the corridor's first covered lane position
HOLD_OCCUPANT_HALF_WIDTH_M = 1.0  # m; half width of a car on a lane (1.8 m cars, lateral play)
HOLD_DECEL_FACTOR = 0.8  # of the car's vType decel: the braking the speed cap asks for
CROSSING_LEADER_DEG = 45.0  # deg; a car ahead of an AVP crossing a junction heading this close to its way leads it
# s; a parked SUMO car whose way back onto its lane lies in a corridor keeps at least this much of
# its stop (SUMO puts a car ending its parking straight onto the lane at the stop's end position:
# no speed cap can keep it out of a corridor there)
HOLD_PARKED_S = 2.0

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


def _merge_cover(parts: Iterable[dict[str, tuple[float, float]]]) -> dict[str, tuple[float, float]]:
    """The union of covered lane intervals: per lane the hull of the intervals (m)."""
    out: dict[str, tuple[float, float]] = {}
    for part in parts:
        for lane, (lo, hi) in part.items():
            old = out.get(lane)
            out[lane] = (lo, hi) if old is None else (min(lo, old[0]), max(hi, old[1]))
    return out


def _leads(x: float, y: float, heading: float, front: tuple[float, float, float]) -> bool:
    """Whether a car at (x, y) m heading ``heading`` (rad) is ahead of an AVP's front bumper ``front``
    (x, y, heading) and drives its way (within CROSSING_LEADER_DEG): one of the leaders it follows."""
    fx, fy, fh = front
    return ((x - fx) * math.cos(fh) + (y - fy) * math.sin(fh) > 0.0
            and abs(math.remainder(heading - fh, math.tau)) < math.radians(CROSSING_LEADER_DEG))


_ExitArrays = tuple[list[str], dict[str, list[int]], np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class _ParkExits(dict[str, tuple[str, float, float, tuple[float, float, float, float]]]):
    """:attr:`SumoBridge._park_exit` with its bounding boxes as arrays, rebuilt only when it changes."""

    def __init__(self) -> None:
        super().__init__()
        self._arrays: _ExitArrays | None = None

    def __setitem__(self, key: str, value: tuple[str, float, float, tuple[float, float, float, float]]) -> None:
        self._arrays = None
        super().__setitem__(key, value)

    def pop(self, key: str, *default: object) -> object:  # type: ignore[override]
        self._arrays = None
        return super().pop(key, *default)

    def __delitem__(self, key: str) -> None:
        self._arrays = None
        super().__delitem__(key)

    def clear(self) -> None:
        self._arrays = None
        super().clear()

    def popitem(self) -> tuple[str, tuple[str, float, float, tuple[float, float, float, float]]]:
        self._arrays = None
        return super().popitem()

    def update(self, *args: object, **kwargs: object) -> None:  # type: ignore[override]
        self._arrays = None
        super().update(*args, **kwargs)  # type: ignore[arg-type]

    def setdefault(self, key: str, default: object = None) -> object:  # type: ignore[override]
        self._arrays = None
        return super().setdefault(key, default)  # type: ignore[arg-type]

    def arrays(self) -> _ExitArrays:
        """(car ids in order, their rows by exit lane, min x, max x, min y, max y of each way-out segment, m)."""
        if self._arrays is None:
            seg = np.array([v[3] for v in self.values()], dtype=float).reshape(-1, 4)
            by_lane: dict[str, list[int]] = {}
            for k, v in enumerate(self.values()):
                by_lane.setdefault(v[0], []).append(k)
            self._arrays = (list(self), by_lane, np.minimum(seg[:, 0], seg[:, 2]), np.maximum(seg[:, 0], seg[:, 2]),
                            np.minimum(seg[:, 1], seg[:, 3]), np.maximum(seg[:, 1], seg[:, 3]))
        return self._arrays


def _segment_near(seg: tuple[float, float, float, float], pts: np.ndarray, r: float) -> bool:
    """Whether any of ``pts`` (N, 2) lies within ``r`` (m) of the segment (x0, y0, x1, y1)."""
    if not len(pts):
        return False
    x0, y0, x1, y1 = seg
    if (pts[:, 0].max() < min(x0, x1) - r or pts[:, 0].min() > max(x0, x1) + r
            or pts[:, 1].max() < min(y0, y1) - r or pts[:, 1].min() > max(y0, y1) + r):
        return False
    d = np.array([x1 - x0, y1 - y0])
    rel = pts - np.array([x0, y0])
    u = np.clip(rel @ d / max(float(d @ d), 1e-9), 0.0, 1.0)
    return bool(np.min(np.hypot(rel[:, 0] - u * d[0], rel[:, 1] - u * d[1])) < r)


@dataclass(frozen=True)
class _Gated:
    """A SUMO car the insertion gate took back: what its re-insertion needs. ``pos``: front bumper lane
    position (m); ``stops``: (edge, end pos, lane index, duration, flags, start pos, until) per stop."""

    edges: tuple[str, ...]
    type_id: str
    lane: str
    lane_index: int
    pos: float
    length: float
    speed: float
    decel: float
    stops: tuple[tuple[str, float, int, float, int, float, float], ...]


class SumoBridge:
    """Reads the world from SUMO and writes the AVP vehicles' poses back. One per simulation.

    Long class on purpose: it is the only libsumo/traci user (the layering rule), so every SUMO read and write lives
    here.
    """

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
        # AVPs standing in their bay (notify_parked, "bay" / "proximity"): parked in the snapshot, as
        # SUMO's own parked cars are (else a car standing in a bay beside a junction blocks its
        # crossing area for good: seen at the throughput lot's entry)
        self._in_bay: set[str] = set()
        self._held: dict[str, float] = {}  # SUMO cars held by hold_traffic → the speed cap sent (m/s)
        # SUMO cars parked in a parkingArea → (lane, stop end position m, length m): where SUMO puts
        # them back onto the lane when their parking ends (hold_traffic keeps them parked)
        # and the segment (m, front of the car in its space → that point) it jumps along in one step
        self._park_exit = _ParkExits()
        self._kept: set[str] = set()  # parked cars whose stop hold_traffic prolonged (exit still covered)
        self._waiting: frozenset[str] = frozenset()  # SUMO cars waiting for a corridor (see waiting)
        # the lane intervals the last hold_traffic covered (corridors and crossings), for the insertion gate
        self._gate_cover: dict[str, tuple[float, float]] = {}
        self._gated: dict[str, _Gated] = {}  # SUMO cars taken back at insertion (see _gate_departures)
        # AVPs standing at the drop-off for admission (hold_still): hold_traffic never caps nor releases them
        # (its setSpeed(-1) released one, and SUMO's driver took it away: N = 500 case)
        self._still: set[str] = set()
        self._gate_routes = 0  # routes added for re-inserted cars (their ids are numbered)
        self._decel: dict[str, float] = {}  # vType decel (m/s²) of the held cars, cached
        self._lane_index: tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self._pred: dict[str, tuple[str, ...]] | None = None  # lane → lanes leading into it
        self._drawn: dict[str, str] = {}  # drawn shape id → "polygon" / "poi" (draw_plans)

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
        departed = self._gate_departures(list(sim.getDepartedIDList()))
        for vid in departed:
            veh.subscribe(vid, _SUBSCRIBED)
            self._tracked[vid] = _Tracked(float(veh.getLength(vid)), float(veh.getWidth(vid)))
            self._note_next_stop(vid)
        for vid in sim.getParkingEndingVehiclesIDList():
            self._park_exit.pop(vid, None)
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
                self._note_park_exit(vid)
        for vid in sim.getArrivedIDList():
            self.heading_to.pop(vid, None)
            self._still.discard(vid)
            if vid in self._controlled:  # SUMO removed a vehicle we control (not through remove())
                self._controlled.discard(vid)
                self.lost.add(vid)
            self._true.pop(vid, None)
            self._tracked.pop(vid, None)
            self._routes.pop(vid, None)
            self._held.pop(vid, None)
            self._park_exit.pop(vid, None)
            self._decel.pop(vid, None)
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

    def _note_park_exit(self, vid: str) -> None:
        """Remember where parked car ``vid`` will come back onto its lane (its current stop's lane and end)."""
        try:
            stops = self.conn.vehicle.getStops(vid, 1)
        except self._err as exc:
            log.debug("getStops(%s): %s", vid, exc)
            return
        tr = self._tracked.get(vid)
        if not stops or not str(stops[0].lane) or tr is None or vid not in self._parked:
            return
        lane, end = str(stops[0].lane), float(stops[0].endPos)
        edge, _, idx = lane.rpartition("_")
        try:
            ex, ey = self.conn.simulation.convert2D(edge, end, int(idx))
        except (self._err, ValueError) as exc:
            log.debug("convert2D(%s, %.1f): %s", lane, end, exc)
            return
        sx, sy = self._parked[vid][:2]
        self._park_exit[vid] = (lane, end, tr.length, (float(sx), float(sy), float(ex), float(ey)))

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

    def _compose_snapshot(self, mids: list[str], xf: np.ndarray, yf: np.ndarray, ang: np.ndarray,
                          spd: np.ndarray, ln: np.ndarray, wd: np.ndarray, stopped: np.ndarray,
                          *, batched: bool) -> WorldSnapshot:
        """The snapshot of the moving vehicles ``mids`` (SUMO front bumpers ``xf, yf`` in m, SUMO
        angles ``ang`` in degrees, speed, length, width, parked flag) and the parked ones, sorted by id.

        Shared by :meth:`snapshot` and :meth:`snapshot_batched`; ``batched`` picks how the ids are
        sorted (both stable sorts of the same ids, so the same order).
        """
        # vehicles off the map report −1073741824: drop them from what sensors can see
        ok = (xf > -1e8) & (yf > -1e8)
        h = sumo_angles_to_headings(ang)
        cx, cy = front_bumpers_to_centres(xf, yf, h, ln)
        sids, st = self._static_arrays()
        keep = np.nonzero(ok)[0]
        ids = tuple(mids[i] for i in keep) + sids
        if batched:  # the stable sort of the ids, as snapshot()'s argsort of the object array
            order = np.array(sorted(range(len(ids)), key=ids.__getitem__), dtype=np.int64)
        else:
            order = np.argsort(np.array(ids, dtype=object), kind="stable") if ids else np.zeros(0, dtype=int)
        cat = lambda a, b: np.concatenate([a[keep], b])[order]  # noqa: E731
        return WorldSnapshot(self.time(), tuple(ids[i] for i in order), cat(cx, st[:, 0]), cat(cy, st[:, 1]),
                             cat(h, st[:, 2]), cat(ln, st[:, 3]), cat(wd, st[:, 4]), cat(spd, st[:, 5]),
                             np.concatenate([stopped[keep], np.ones(len(sids), dtype=bool)])[order])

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
            stopped[i] = bool(int(r[VAR_STOPSTATE]) & _PARKING_BIT) or vid in self._in_bay
        return self._compose_snapshot(mids, xf, yf, ang, spd, ln, wd, stopped, batched=False)

    def snapshot_batched(self) -> WorldSnapshot:
        """:meth:`snapshot`, built column by column from the subscription results (issue 17).

        Same arrays, bit for bit (``tests/integration/test_bridge_snapshot.py``), but no
        per-vehicle numpy element writes: one list comprehension per subscribed variable, the
        controlled vehicles' true poses written afterwards, and the id order from one sort.
        """
        res = self.conn.vehicle.getAllSubscriptionResults()
        tracked = self._tracked
        mids = [vid for vid in res if vid in tracked]
        rs = [res[vid] for vid in mids]
        n = len(mids)
        xy = np.array([r[VAR_POSITION] for r in rs], dtype=float).reshape(n, 2)
        xf, yf = xy[:, 0].copy(), xy[:, 1].copy()
        ang = np.array([r[VAR_ANGLE] for r in rs], dtype=float)
        spd = np.array([r[VAR_SPEED] for r in rs], dtype=float)
        ln = np.array([r[VAR_LENGTH] for r in rs], dtype=float)
        wd = np.array([r[VAR_WIDTH] for r in rs], dtype=float)
        stopped = (np.array([int(r[VAR_STOPSTATE]) for r in rs], dtype=np.int64) & _PARKING_BIT) != 0
        if self._in_bay:
            stopped |= np.array([vid in self._in_bay for vid in mids], dtype=bool)
        true = self._true
        if true:
            for i, vid in enumerate(mids):
                tv = true.get(vid)
                if tv is not None:
                    xf[i], yf[i], ang[i], spd[i] = tv
        return self._compose_snapshot(mids, xf, yf, ang, spd, ln, wd, stopped, batched=True)

    def snapshot_from_getters(self) -> WorldSnapshot:
        """The snapshot rebuilt with one getter call per vehicle and variable (slow; the reference
        for the subscription-based snapshots in the tests, and the baseline of the benchmark)."""
        veh = self.conn.vehicle
        ids, rows = [], []
        for vid in sorted(veh.getIDList()):
            if vid not in self._tracked:
                continue
            if vid in self._true:
                xf, yf, ang, spd = self._true[vid]
            else:
                xf, yf = veh.getPosition(vid)
                ang, spd = veh.getAngle(vid), veh.getSpeed(vid)
            if not (xf > -1e8 and yf > -1e8):
                continue
            ids.append(vid)
            rows.append((xf, yf, ang, spd, veh.getLength(vid), veh.getWidth(vid),
                         bool(int(veh.getStopState(vid)) & _PARKING_BIT) or vid in self._in_bay))
        a = np.array(rows, dtype=float).reshape(-1, 7)
        h = sumo_angles_to_headings(a[:, 2])
        cx, cy = front_bumpers_to_centres(a[:, 0], a[:, 1], h, a[:, 4])
        return WorldSnapshot(self.time(), tuple(ids), cx, cy, h, a[:, 4], a[:, 5], a[:, 3], a[:, 6] != 0.0)

    def parked_front_positions(self) -> np.ndarray:
        """(N, 2) front-bumper positions of SUMO cars parked in bays now."""
        pts = [(x, y) for x, y, _ in self._parked.values()]
        res = self.conn.vehicle.getAllSubscriptionResults()
        pts += [r[VAR_POSITION] for r in res.values() if int(r[VAR_STOPSTATE]) & _PARKING_BIT]
        return np.array(pts, dtype=float).reshape(-1, 2)

    def collisions(self) -> list[tuple[str, str]]:
        """SUMO's own collision list this step (collider, victim)."""
        return [(c.collider, c.victim) for c in self.conn.simulation.getCollisions()]

    def lane_position(self, vid: str) -> tuple[str, float]:
        """(lane id, lane position of the front bumper in m) where SUMO has ``vid`` now."""
        veh = self.conn.vehicle
        return str(veh.getLaneID(vid)), float(veh.getLanePosition(vid))

    # -- writing -------------------------------------------------------------------
    def present(self, vid: str) -> bool:
        """Whether ``vid`` departed and SUMO has not removed it since."""
        return vid in self._tracked

    def hold_still(self, vid: str) -> None:
        """Keep ``vid`` standing where it is under SUMO's own driver (an AVP waiting at the drop-off)."""
        self.conn.vehicle.setSpeed(vid, 0.0)
        self._still.add(vid)

    def take_over(self, vid: str) -> None:
        """Switch off SUMO's driver for ``vid``: speed mode 0, lane-change mode 0."""
        veh = self.conn.vehicle
        self._still.discard(vid)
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

    # -- pedestrians --------------------------------------------------------------------
    def persons(self) -> WorldSnapshot:
        """Every walking SUMO person as a snapshot with ``person`` True (footprint centre, heading, size).

        Read with libsumo's person getters (a handful of persons: a few µs each); persons riding
        in a vehicle are left out (the vehicle is in :meth:`snapshot`), as are persons off the map.
        Their ids are SUMO's person ids (distinct from vehicle ids in the lots we generate; a clash
        makes :meth:`WorldSnapshot.merged` raise).
        """
        per = self.conn.person
        ids: list[str] = []
        rows: list[tuple[float, float, float, float, float, float]] = []
        for pid in per.getIDList():
            if per.getVehicle(pid):
                continue
            x, y = per.getPosition(pid)
            if x < -1e8 or y < -1e8:
                continue
            ids.append(str(pid))
            rows.append((float(x), float(y), float(per.getAngle(pid)), float(per.getLength(pid)),
                         float(per.getWidth(pid)), float(per.getSpeed(pid))))
        t = self.time()
        if not ids:
            return WorldSnapshot.empty(t)
        r = np.array(rows)
        h = sumo_angles_to_headings(r[:, 2])
        cx, cy = front_bumpers_to_centres(r[:, 0], r[:, 1], h, r[:, 3])
        n = len(ids)
        return WorldSnapshot(t, tuple(ids), cx, cy, h, r[:, 3], r[:, 4], r[:, 5], np.zeros(n, dtype=bool),
                             np.ones(n, dtype=bool))

    def person_ids(self) -> set[str]:
        """Ids of the SUMO persons in the simulation now."""
        return {str(p) for p in self.conn.person.getIDList()}

    def person_collisions(self) -> list[tuple[str, str]]:
        """SUMO's own collisions this step that involve a person: (collider, victim)."""
        pids = self.person_ids()
        return [(c.collider, c.victim) for c in self.conn.simulation.getCollisions()
                if c.collider in pids or c.victim in pids]

    def place_person(self, pid: str, x: float, y: float, heading: float) -> None:
        """Put person ``pid`` with its centre at (x, y) m facing ``heading`` rad (scripted walkers).

        keepRoute 2: the exact position, also off the lanes (e.g. between parked cars); the
        person stays there until moved again or its walk goes on.
        """
        length = float(self.conn.person.getLength(pid))
        fx, fy = x + 0.5 * length * math.cos(heading), y + 0.5 * length * math.sin(heading)
        self.conn.person.moveToXY(pid, "", fx, fy, heading_to_sumo_angle(heading), 2)

    # -- yielding: SUMO cars stop before what an AVP will sweep --------------------------
    def _lane_segments(self) -> tuple[list[str], np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """All lanes (internal ones included) as segments: ids, (S, 4) [x0, y0, x1, y1], lane row (S,),
        each segment's start position along its lane (S,) (m) and the factor from geometric length to
        SUMO's lane positions (S,). Built once per simulation."""
        if self._lane_index is None:
            lanes = [str(ln) for ln in self.conn.lane.getIDList()]
            segs, owner, start, scales = [], [], [], []
            for k, lane in enumerate(lanes):
                shp = self._lane_shape(lane)
                if shp is None:
                    continue
                d = np.hypot(*(shp[1:] - shp[:-1]).T)
                acc = np.concatenate([[0.0], np.cumsum(d)[:-1]])
                # SUMO's lane positions run along its length, which may differ from the shape's
                # length (junction lanes): scale the geometric positions onto it
                geo, length = float(d.sum()), float(self.conn.lane.getLength(lane))
                scale = length / geo if geo > 1e-9 else 1.0
                for i in range(len(shp) - 1):
                    segs.append((*shp[i], *shp[i + 1]))
                    owner.append(k)
                    start.append(acc[i] * scale)
                    scales.append(scale)
            self._lane_index = (lanes, np.array(segs, dtype=float).reshape(-1, 4), np.array(owner, dtype=int),
                                np.array(start, dtype=float), np.array(scales, dtype=float))
        return self._lane_index

    def corridor_lanes(self, points: np.ndarray, half_width: float) -> dict[str, tuple[float, float]]:
        """The lanes a corridor covers and the lane-position interval (m) covered on each.

        ``points``: (N, 2) centre line of what the AVP will sweep (m, internal frame), sampled
        densely (≤ 1 m apart); ``half_width``: its half width (m, the AVP's plus a margin). A lane
        is covered where a car on it (``HOLD_OCCUPANT_HALF_WIDTH_M`` either side of its centre)
        would overlap the corridor. Internal (junction) lanes are included.
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(pts) > 1:  # consecutive footprints overlap: points closer than 0.25 m add nothing
            pts = pts[np.unique(np.round(pts * 4.0), axis=0, return_index=True)[1]]
        lanes, segs, owner, start, scale = self._lane_segments()
        if not len(pts) or not len(segs):
            return {}
        # only the segments whose bounding box comes within reach of the corridor's
        reach_m = half_width + HOLD_OCCUPANT_HALF_WIDTH_M
        lo_xy, hi_xy = pts.min(0) - reach_m, pts.max(0) + reach_m
        sel = ((np.minimum(segs[:, 0], segs[:, 2]) <= hi_xy[0]) & (np.maximum(segs[:, 0], segs[:, 2]) >= lo_xy[0])
               & (np.minimum(segs[:, 1], segs[:, 3]) <= hi_xy[1])
               & (np.maximum(segs[:, 1], segs[:, 3]) >= lo_xy[1])).nonzero()[0]
        if not sel.size:
            return {}
        segs, owner, start, scale = segs[sel], owner[sel], start[sel], scale[sel]
        a, b = segs[:, 0:2], segs[:, 2:4]
        ab = b - a
        ab2 = np.maximum((ab ** 2).sum(1), 1e-12)
        # (N points, S segments): projection parameter and distance
        t = np.clip(((pts[:, None, 0] - a[None, :, 0]) * ab[None, :, 0]
                     + (pts[:, None, 1] - a[None, :, 1]) * ab[None, :, 1]) / ab2[None, :], 0.0, 1.0)
        qx = a[None, :, 0] + t * ab[None, :, 0]
        qy = a[None, :, 1] + t * ab[None, :, 1]
        d = np.hypot(qx - pts[:, None, 0], qy - pts[:, None, 1])
        pi, si = np.nonzero(d <= reach_m)
        if not pi.size:
            return {}
        pos = start[si] + t[pi, si] * np.sqrt(ab2[si]) * scale[si]
        # the covered interval extends by the reach along the lane of the corridor's width
        along = np.sqrt(np.maximum(0.0, reach_m ** 2 - d[pi, si] ** 2))
        lane_rows = owner[si]
        uniq, inv = np.unique(lane_rows, return_inverse=True)
        lo = np.full(uniq.size, np.inf)
        hi = np.full(uniq.size, -np.inf)
        np.minimum.at(lo, inv, pos - along)
        np.maximum.at(hi, inv, pos + along)
        return {lanes[int(r)]: (max(0.0, float(a)), float(b)) for r, a, b in zip(uniq, lo, hi, strict=True)}

    def _gate_departures(self, departed: list[str]) -> list[str]:
        """The insertion gate: SUMO inserts a car without regard to an AVP it does not have on that lane
        (one manoeuvring across it: seen at a dead end, a flow's car inserted at 14.8 m/s into the lane an
        AVP's U-turn was sweeping, and into its side). A SUMO-driven car SUMO just inserted inside a lane
        interval the last :meth:`hold_traffic` covered, or too close before one to stop
        ``HOLD_GAP_M`` short of it at ``HOLD_DECEL_FACTOR`` × its decel, is taken out again and
        re-inserted (same id, route, vType, lane, position, speed and stops) once that is no longer so, as a
        gate at the lot's edge would hold it. Returns ``departed`` without the cars taken out.

        The re-insertion is checked every step, before the gate: a car re-inserted into a still-covered
        interval (the corridor moved back) is taken out again."""
        veh, cover = self.conn.vehicle, self._gate_cover
        for vid in [v for v, g in self._gated.items() if not self._gate_blocks(g.lane, g.pos, g.length, g.speed,
                                                                               g.decel, cover)]:
            g = self._gated.pop(vid)
            self._gate_routes += 1
            rid = f"avp_gate_{self._gate_routes}"
            try:
                self.conn.route.add(rid, list(g.edges))
                veh.add(vid, rid, typeID=g.type_id, depart="now", departLane=str(g.lane_index),
                        departPos=f"{g.pos:.3f}", departSpeed=f"{g.speed:.3f}")
                for st in g.stops:
                    veh.setStop(vid, st[0], st[1], st[2], st[3], st[4], st[5], st[6])
            except self._err as exc:  # SUMO refused it: the car is lost to the scenario, say so
                log.warning("insertion gate: %s could not be inserted again: %s", vid, exc)
        if not cover or not departed:
            return departed
        out = []
        for vid in departed:
            lane = str(veh.getLaneID(vid))
            pos, length, speed = float(veh.getLanePosition(vid)), float(veh.getLength(vid)), float(veh.getSpeed(vid))
            decel = self._vtype_decel(vid)
            if self.is_avp(vid) or not self._gate_blocks(lane, pos, length, speed, decel, cover, vid):
                out.append(vid)
                continue
            # a stop at a stopping place (parkingArea, busStop, ...) is set again by that place's id
            stops = tuple((st.stoppingPlaceID or st.lane.rpartition("_")[0], st.endPos,
                           int(st.lane.rpartition("_")[2]), st.duration, st.stopFlags, st.startPos, st.until)
                          for st in veh.getStops(vid, 64))
            self._gated[vid] = _Gated(tuple(veh.getRoute(vid)[veh.getRouteIndex(vid):]), str(veh.getTypeID(vid)),
                                      lane, int(veh.getLaneIndex(vid)), pos, length, speed, decel, stops)
            veh.remove(vid)
        return out

    def _gate_blocks(self, lane: str, pos: float, length: float, speed: float, decel: float,
                     cover: dict[str, tuple[float, float]], vid: str | None = None) -> bool:
        """Whether a car with its front at ``pos`` (m) on ``lane`` at ``speed`` (m/s) lies in a covered
        interval or cannot stop ``HOLD_GAP_M`` before one on its way (``vid``: its id, for the driving
        distance to intervals on other lanes; None: only its own lane is looked at)."""
        stop = speed * speed / (2.0 * HOLD_DECEL_FACTOR * max(decel, 0.1)) + HOLD_GAP_M
        iv = cover.get(lane)
        if iv is not None and iv[0] - stop <= pos and pos - length <= iv[1]:
            return True
        if vid is None:
            return False
        for ln, (lo, _hi) in cover.items():
            if ln == lane:
                continue
            edge, _, idx = ln.rpartition("_")
            try:
                d = float(self.conn.vehicle.getDrivingDistance(vid, edge, lo, int(idx)))
            except self._err:
                continue
            if 0.0 <= d < stop:
                return True
        return False

    @property
    def gated(self) -> tuple[str, ...]:
        """SUMO cars the insertion gate holds back now (ids)."""
        return tuple(self._gated)

    def hold_traffic(self, corridors: dict[str, tuple[np.ndarray, float]],
                     crossings: dict[str, tuple[np.ndarray, float]] | None = None) -> dict[str, float]:
        """Make SUMO cars stop before the corridors manoeuvring AVPs will sweep; call every step.

        ``corridors``: AVP id → (points (N, 2), half width) as in :meth:`corridor_lanes` (an empty
        dict releases every held car). A SUMO-driven car whose route reaches a covered lane
        position within ``HOLD_LOOKAHEAD_M`` of driving distance (``vehicle.getDrivingDistance``,
        junction lanes included) gets a speed cap ``sqrt(2·b·(d − HOLD_GAP_M))`` through
        ``setSpeed`` (b: ``HOLD_DECEL_FACTOR`` × its vType decel; its speed mode stays, so SUMO
        still keeps it safe behind its leader): it comes to a halt ``HOLD_GAP_M`` before the
        corridor and waits. A car already inside a covered interval is not held for that lane (it
        must clear it; the AVP's own logic waits for it), and not at all for the corridor of an
        AVP that SUMO has behind it on its lane (a straight connection of the AVP queued behind
        it: held further on, inside that corridor, the car and the AVP would wait for each other).
        Cars no longer heading for any corridor get ``setSpeed(-1)`` back. A car parked in a
        parkingArea whose way back onto its lane lies in a corridor stays parked
        (:meth:`_keep_parked`). ``crossings``: AVP id → the same for the junction an AVP drives
        through on its lanes (``StepResult.crossing``): cars are held before it alike (no image
        extension: SUMO has that AVP on its lanes), except the cars ahead of that AVP driving its way
        (front beyond its front bumper, heading within ``CROSSING_LEADER_DEG``: its leaders, which it
        follows; held, they would wait for it and it for them); parked cars are not kept for it.
        Returns the held cars and their caps (m/s; 0 for the cars kept parked); :attr:`waiting` has
        every car heading for a corridor within the look-ahead (the held ones and the queue behind
        them).
        """
        veh = self.conn.vehicle
        per: dict[str, dict[str, tuple[float, float]]] = {}  # AVP -> its covered lane intervals

        for avp, (pts, hw) in corridors.items():
            mine: dict[str, tuple[float, float]] = {}

            def cover(lane: str, lo: float, hi: float, mine: dict[str, tuple[float, float]] = mine) -> None:
                old = mine.get(lane)
                mine[lane] = (lo, hi) if old is None else (min(lo, old[0]), max(hi, old[1]))

            # SUMO may map the AVP onto a covered lane at any body point, its image then running
            # its length back along the lane from there: the covered interval starts that much
            # earlier (see _cover_sumo_image for the image it has now)
            tr = self._tracked.get(avp)
            image = max(0.0, tr.length - HOLD_OCCUPANT_HALF_WIDTH_M) if tr is not None else 0.0
            for lane, (lo, hi) in self.corridor_lanes(pts, hw).items():
                self._cover_from(lane, lo - image, hi, cover)
            if avp in self._controlled:
                self._cover_sumo_image(avp, cover)
            per[avp] = mine
        covered = _merge_cover(per.values())
        crossings = crossings or {}
        per_x: dict[str, dict[str, tuple[float, float]]] = {}  # crossing AVP -> its covered lane intervals
        pose_x: dict[str, tuple[float, float, float]] = {}  # crossing AVP -> front bumper (m), heading (rad)
        for avp, (pts, hw) in crossings.items():
            iv = self.corridor_lanes(pts, hw)
            if not iv:
                continue
            try:
                fx, fy = veh.getPosition(avp)
                fh = float(sumo_angles_to_headings(np.array([float(veh.getAngle(avp))]))[0])
            except self._err:
                continue
            per_x[avp], pose_x[avp] = iv, (float(fx), float(fy), fh)
        held: dict[str, float] = {}
        waiting: set[str] = set()
        if covered or per_x:
            ids, xy, head, spd = self._sumo_traffic()
            box = np.array([list(p.min(0)) + list(p.max(0)) for p, _ in (*corridors.values(), *crossings.values())
                            if len(p)])
            reach = HOLD_LOOKAHEAD_M + 10.0
            bodies = self._bodies(corridors)
            for i, v in enumerate(ids):
                if v in self._still:
                    continue
                x, y = float(xy[i, 0]), float(xy[i, 1])
                if not len(box) or not np.any((box[:, 0] - reach < x) & (x < box[:, 2] + reach)
                                              & (box[:, 1] - reach < y) & (y < box[:, 3] + reach)):
                    continue
                try:
                    stop_state = int(veh.getStopState(v))
                    if stop_state & _PARKING_BIT:
                        continue
                    cur_lane = str(veh.getLaneID(v))
                    cur_pos = float(veh.getLanePosition(v))
                except self._err:
                    continue
                # a car inside the corridor of an AVP that stands behind it on its lane (a straight
                # connection of the AVP queued behind it) is not held for that corridor: it must
                # drive out of it (seen: such a car held at the junction ahead, inside the corridor,
                # the AVP waiting for it; both stood for good)
                mine_ = [a for a, c in per.items() if (iv := c.get(cur_lane)) is not None
                         and iv[0] - 0.5 <= cur_pos <= iv[1] and self._behind_on(a, cur_lane, cur_pos)]
                # each corridor's intervals on their own: a hull over two corridors on one lane let a
                # car standing between them (past the nearer one's start) go into the farther one
                # (240/h bay seed 7: bg6 released when avp028's corridor began behind it, into avp012)
                parts = list(per.values()) if not mine_ else [c for a, c in per.items() if a not in mine_]
                if per_x:  # a crossing AVP's leaders drive its way out of the junction: not held for it
                    hx = float(head[i])
                    parts += [c for a, c in per_x.items() if not _leads(x, y, hx, pose_x[a])]
                dist = math.inf
                for lane, (lo, _hi) in ((ln, iv) for part in parts for ln, iv in part.items()):
                    if lane == cur_lane:
                        if cur_pos >= lo - 0.5:  # past it: not held for it
                            continue
                        d = lo - cur_pos
                    else:
                        edge, _, idx = lane.rpartition("_")
                        try:
                            d = float(veh.getDrivingDistance(v, edge, lo, int(idx)))
                        except self._err:
                            continue
                        if d < 0.0 or d > 1e8:  # not on its route (SUMO: INVALID)
                            continue
                    dist = min(dist, d)
                # inside a corridor a car is not held for it, but never driven into the AVP's body there
                # (240/h bay seed 10: bg7, inside avp022's reverse manoeuvre behind it, crept on whenever SUMO
                # mapped the AVP onto the other lane, into it)
                iv = bodies.get(cur_lane)
                if iv is not None and cur_pos < iv[0]:
                    dist = min(dist, iv[0] - cur_pos)
                if dist > HOLD_LOOKAHEAD_M:
                    continue
                if not stop_state & _STOPPED_BIT:  # a car at a stop of its route waits for that, not us
                    waiting.add(v)
                b = HOLD_DECEL_FACTOR * self._vtype_decel(v)
                cap = math.sqrt(2.0 * b * max(0.0, dist - HOLD_GAP_M))
                if cap < float(spd[i]) + 2.0 or v in self._held:  # binding soon or already held
                    held[v] = cap
        kept = self._keep_parked(covered, corridors)
        for v, cap in held.items():
            try:
                veh.setSpeed(v, cap)
            except self._err:
                continue
        for v in set(self._held) - set(held):
            try:
                veh.setSpeed(v, -1.0)
            except self._err:  # gone meanwhile
                pass
        self._held = held
        self._waiting = frozenset(waiting)
        self._gate_cover = _merge_cover([covered, *per_x.values()]) if (covered or per_x) else {}
        return {**held, **{v: 0.0 for v in sorted(kept)}}

    def _keep_parked(self, covered: dict[str, tuple[float, float]],
                     corridors: dict[str, tuple[np.ndarray, float]]) -> set[str]:
        """Keep the SUMO cars parked whose way back onto their lane lies in a covered interval.

        SUMO ends a parking by putting the car onto the stop's lane at its end position, the body
        running its length back from there, and only checks for a gap among the vehicles it has on
        that lane (not for a manoeuvring AVP off the lanes, or mapped onto another lane). A car
        coming out inside a corridor is past any speed cap (seen: bg1 leaving its space straight
        into avp009 reversing into the bay beside it, throughput bench 240/h seed 3). So a parked
        car whose exit [end − length, end + HOLD_GAP_M] meets a covered interval keeps at least
        ``HOLD_PARKED_S`` of its stop (``setStopParameter`` "duration", the remaining time); it
        leaves that long after the corridor has moved off. So does a car whose way out, the
        straight line from its front in the space to that exit point (SUMO moves it there in one
        step; a real car drives across the bay mouths), passes within the corridor's half width +
        ``HOLD_OCCUPANT_HALF_WIDTH_M`` of a corridor point (seen: bg3 jumping from its space across
        the mouth of the bay avp032 was reversing into, 240/h seed 2). Returns the cars kept
        parked: prolonged once and their way out still blocked (a car parked for longer yet is left
        alone).
        """
        kept: set[str] = set()
        if not corridors:  # every tick without a manoeuvre: nothing to test the parked cars against
            self._kept = kept
            return kept
        veh = self.conn.vehicle
        # each corridor's points, reach and bounding box (grown by the reach) once, not per parked car
        near = [(pts, r, pts[:, 0].min() - r, pts[:, 0].max() + r, pts[:, 1].min() - r, pts[:, 1].max() + r)
                for pts, hw in corridors.values() if len(pts)
                for r in (hw + HOLD_OCCUPANT_HALF_WIDTH_M,)]
        # the way-out boxes of all parked cars against each corridor's box at once (the same comparisons)
        # (only those, and the cars whose exit lane is covered, can be kept; in their order)
        cars, by_lane, sx0, sx1, sy0, sy1 = self._park_exit.arrays()
        boxed = np.zeros((len(cars), len(near)), dtype=bool)
        for j, (_, _, bx0, bx1, by0, by1) in enumerate(near):
            boxed[:, j] = (sx0 <= bx1) & (sx1 >= bx0) & (sy0 <= by1) & (sy1 >= by0)
        cand = set(boxed.any(axis=1).nonzero()[0].tolist())
        for lane in covered:
            cand.update(by_lane.get(lane, ()))
        for k in sorted(cand):
            v = cars[k]
            lane, end, length, seg = self._park_exit[v]
            iv = covered.get(lane)
            if not (iv is not None and iv[0] < end + HOLD_GAP_M and iv[1] > end - length - 0.5):
                if not any(boxed[k, j] and _segment_near(seg, pts, r) for j, (pts, r, *_) in enumerate(near)):
                    continue
            try:
                stops = veh.getStops(v, 1)
                if stops and float(stops[0].duration) < HOLD_PARKED_S:
                    veh.setStopParameter(v, 0, "duration", f"{HOLD_PARKED_S:g}")
                elif v not in self._kept:
                    continue  # parked for a while yet (most parked cars): nothing to do, nothing to report
            except self._err as exc:
                log.debug("keeping %s parked: %s", v, exc)
                continue
            kept.add(v)
        self._kept = kept
        return kept

    def _behind_on(self, avp: str, lane: str, pos: float) -> bool:
        """Whether SUMO has AVP ``avp`` on ``lane`` behind lane position ``pos`` (m)."""
        try:
            return str(self.conn.vehicle.getLaneID(avp)) == lane and float(self.conn.vehicle.getLanePosition(avp)) < pos
        except self._err:
            return False

    @property
    def waiting(self) -> frozenset[str]:
        """SUMO cars that the last :meth:`hold_traffic` found heading for a corridor within
        ``HOLD_LOOKAHEAD_M`` (held, or queued behind a held car), not standing at a stop of their
        own: they stand only until the manoeuvre has passed (the AVPs' V2I notice,
        :attr:`WorldSnapshot.held`, so that their queue is no jam)."""
        return self._waiting

    def _bodies(self, corridors: dict[str, tuple[np.ndarray, float]]) -> dict[str, tuple[float, float]]:
        """The lane intervals (m) the true bodies of the manoeuvring AVPs cover now (merged per lane): their
        long axis from the front bumper back, with the corridor's half width."""
        out: list[dict[str, tuple[float, float]]] = []
        for avp, (_pts, hw) in corridors.items():
            tr, true = self._tracked.get(avp), self._true.get(avp)
            if tr is None or true is None:
                continue
            xf, yf, ang, _v = true
            h = float(sumo_angles_to_headings(np.array([ang]))[0])
            back = np.linspace(0.0, tr.length, max(2, int(math.ceil(tr.length)) + 1))
            out.append(self.corridor_lanes(np.column_stack([xf - back * math.cos(h), yf - back * math.sin(h)]), hw))
        return _merge_cover(out)

    def _cover_sumo_image(self, vid: str, cover) -> None:
        """Add where SUMO itself believes AVP ``vid`` is now to the covered lanes.

        SUMO puts a vehicle on one lane, its length running back from the mapped front along
        that lane: an AVP across the road (or mapped onto a junction lane) occupies in SUMO's
        eyes up to its length behind the mapped point, further back than its true body. Cars
        are held before that too, else SUMO reports a collision with the image (a car stopped
        clear of the true body).
        """
        try:
            lane = str(self.conn.vehicle.getLaneID(vid))
            pos = float(self.conn.vehicle.getLanePosition(vid))
            length = float(self.conn.vehicle.getLength(vid))
        except self._err:
            return
        if lane and pos > -1e8:  # off the net: SUMO sees nothing
            self._cover_from(lane, pos - length, pos, cover)

    def _cover_from(self, lane: str, lo: float, hi: float, cover) -> None:
        """Cover [lo, hi] of ``lane``; a negative ``lo`` reaches back onto the lanes leading into it."""
        cover(lane, max(0.0, lo), hi)
        back, frontier, seen = -lo, [lane], {lane}
        while back > 0.0 and frontier:
            nxt: list[str] = []
            for ln in frontier:
                for prev in self._predecessors().get(ln, ()):
                    if prev in seen:
                        continue
                    seen.add(prev)
                    plen = float(self.conn.lane.getLength(prev))
                    cover(prev, max(0.0, plen - back), plen)
                    nxt.append(prev)
            back -= min((float(self.conn.lane.getLength(q)) for q in nxt), default=back)
            frontier = nxt

    def _predecessors(self) -> dict[str, tuple[str, ...]]:
        """Lane → the lanes leading into it (junction lanes included), from SUMO's links; cached."""
        if self._pred is None:
            acc: dict[str, set[str]] = {}
            for lane in self._lane_segments()[0]:
                try:
                    links = self.conn.lane.getLinks(lane)
                except self._err:
                    continue
                for lk in links:
                    to, via = str(lk[0]), str(lk[4]) if len(lk) > 4 else ""
                    if via:
                        acc.setdefault(via, set()).add(lane)
                        acc.setdefault(to, set()).add(via)
                    else:
                        acc.setdefault(to, set()).add(lane)
            self._pred = {k: tuple(sorted(v)) for k, v in acc.items()}
        return self._pred

    def _vtype_decel(self, vid: str) -> float:
        d = self._decel.get(vid)
        if d is None:
            try:
                d = float(self.conn.vehicle.getDecel(vid))
            except self._err:
                d = 2.5
            self._decel[vid] = d
        return d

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
        if how in ("bay", "proximity"):  # a manoeuvre that timed out may leave it across the aisle
            self._in_bay.add(vid)
        self.conn.vehicle.setParameter(vid, "avp.parked", bay_id)
        self.conn.vehicle.setParameter(vid, "avp.parked_in", how)
        try:
            self.conn.parkingarea.setParameter(area, f"avp.space.{idx}", vid)
        except self._err as exc:  # older SUMO: parkingarea params not writable; the vehicle param remains
            log.debug("parkingarea %s param: %s", area, exc)


    def remove(self, vid: str) -> None:
        """Take ``vid`` out of the simulation (an AVP handed back to its driver at the pick-up)."""
        self._controlled.discard(vid)
        self._in_bay.discard(vid)
        self._true.pop(vid, None)
        self._tracked.pop(vid, None)
        self._routes.pop(vid, None)
        try:
            self.conn.vehicle.unsubscribe(vid)  # a subscription of a removed vehicle fails the next step
            self.conn.vehicle.remove(vid)
        except self._err as exc:  # already gone
            log.debug("remove %s: %s", vid, exc)

    # -- drawing in sumo-gui (SimConfig.draw_plans): shapes in the internal frame's x, y (= SUMO's)
    def draw_line(self, shape_id: str, xs: Sequence[float], ys: Sequence[float], color: tuple[int, int, int, int],
                  width: float = 0.3, layer: int = 12) -> None:
        """Show the polyline (xs, ys) (m) as the unfilled polygon ``shape_id`` (replaced if it exists)."""
        self._draw_polygon(shape_id, list(zip(map(float, xs), map(float, ys), strict=True)), color, False, width, layer)

    def draw_area(self, shape_id: str, corners: Sequence[tuple[float, float]], color: tuple[int, int, int, int],
                  layer: int = 11) -> None:
        """Show the filled polygon ``corners`` (m) as ``shape_id`` (replaced if it exists)."""
        self._draw_polygon(shape_id, [(float(x), float(y)) for x, y in corners], color, True, 0.1, layer)

    def _draw_polygon(self, shape_id: str, shape: list[tuple[float, float]], color: tuple[int, int, int, int],
                      fill: bool, width: float, layer: int) -> None:
        pg = self.conn.polygon
        if shape_id in self._drawn:
            pg.setShape(shape_id, shape)
            pg.setColor(shape_id, color)
            return
        pg.add(shape_id, shape, color, fill, "avp", layer, width)
        self._drawn[shape_id] = "polygon"

    def draw_point(self, poi_id: str, x: float, y: float, color: tuple[int, int, int, int]) -> None:
        """Show a POI ``poi_id`` at (x, y) (m) (moved if it exists)."""
        poi = self.conn.poi
        if poi_id in self._drawn:
            poi.setPosition(poi_id, float(x), float(y))
            poi.setColor(poi_id, color)
            return
        poi.add(poi_id, float(x), float(y), color, "avp", 13)
        self._drawn[poi_id] = "poi"

    def erase(self, prefix: str) -> None:
        """Remove every drawn polygon and POI whose id starts with ``prefix``."""
        for sid in sorted(d for d in self._drawn if d.startswith(prefix)):
            kind = self._drawn.pop(sid)
            try:
                (self.conn.poi if kind == "poi" else self.conn.polygon).remove(sid)
            except self._err as exc:  # already gone (e.g. the GUI closed it)
                log.debug("erase %s: %s", sid, exc)

    def set_color(self, vid: str, color: tuple[int, int, int, int]) -> None:
        """Colour the vehicle ``vid`` (RGBA 0-255)."""
        try:
            self.conn.vehicle.setColor(vid, color)
        except self._err as exc:  # gone
            log.debug("setColor %s: %s", vid, exc)

    def not_in_bay(self, vid: str) -> None:
        """``vid`` no longer stands in its bay (unparking): the snapshot stops calling it parked."""
        self._in_bay.discard(vid)

    def notify_left(self, vid: str, bay_id: str) -> None:
        """Tell the infrastructure (SUMO params) that ``vid`` has left ``bay_id`` (summoned)."""
        area, _, idx = bay_id.rpartition(":")
        self._in_bay.discard(vid)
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
