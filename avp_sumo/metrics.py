"""Per-vehicle metrics and telemetry of one AVP journey (pure numpy, no SUMO).

Quantities are SI internally; the summary reports speeds in km/h and angles
in degrees where the key says so, as ``summary.json`` documents.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field

import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.geometry import rectangle_corners

TELEMETRY_COLUMNS = ("t", "x", "y", "heading", "v", "a", "steer", "steer_rate", "jerk", "mode", "precedence",
                     "target_bay", "v_des", "s", "lateral_error", "min_clearance", "mpc_ms", "fallback")

# numerical slack when checking constraint (3) on the applied controls
_TOL = 1e-6
# footprint corners (hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw) as signs, and each corner's successor
_LOC_X = np.array([1.0, -1.0, -1.0, 1.0])[:, None]
_LOC_Y = np.array([1.0, 1.0, -1.0, -1.0])[:, None]
# clearances(): circumscribed circles this far apart (m) are separated whatever the round-off
_SAT_MARGIN = 0.01
_NEXT = np.array([1, 2, 3, 0])


@dataclass(frozen=True, slots=True)
class StepRecord:
    """One telemetry row: the state after a step and the control applied during it.

    ``t`` (s, end of the step); ``x``, ``y`` (m, rear axle), ``heading`` (rad), ``v`` (m/s),
    ``a`` (m/s²), ``steer`` (rad), ``steer_rate`` (rad/s); ``a_prev``: the acceleration before the
    step (for the jerk); ``mode``: the FSM mode, or the mission phase during a manoeuvre;
    ``precedence``: 1, 2 or None; ``target_bay``; ``v_des`` (m/s); ``s``, ``lateral_error`` (m)
    along the reference path; ``clearance`` (m) to the nearest other vehicle; ``mpc_ms``: the
    solve's wall-clock time; ``fallback``: the MPC failed and braked.
    """

    t: float
    x: float
    y: float
    heading: float
    v: float
    a: float
    steer: float
    steer_rate: float
    a_prev: float
    mode: str
    precedence: int | None
    target_bay: str
    v_des: float
    s: float
    lateral_error: float
    clearance: float
    mpc_ms: float
    fallback: bool


@dataclass
class SafetyRecord:
    """What the runner's footprint check found for one vehicle: collisions and clearances (m).

    Kept by the runner (the orchestrator checks every vehicle, parked ones too, each tick);
    the agent only receives the clearances for its telemetry.
    """

    collisions: int = 0
    last_clearance: float = math.inf
    min_clearance: float = math.inf
    max_off_road: float | None = None  # m: the footprint's largest distance outside the drivable area
    between_instants: int = 0  # of the collisions, those only the swept check found (issue 15)
    sumo_collisions: int = 0  # SUMO's own collision reports involving this vehicle, per contact episode
    _contacts: set[str] = field(default_factory=set)
    _sumo_contacts: set[str] = field(default_factory=set)

    def contact(self, other_ids: list[str]) -> bool:
        """Count a collision once per contact episode with each other vehicle; True if a new one began."""
        now = set(other_ids)
        new = len(now - self._contacts)
        self.collisions += new
        self._contacts = now
        return new > 0

    def sumo_contact(self, other_ids: list[str]) -> list[str]:
        """SUMO's collision reports with these vehicles this SUMO step; the ones that began now."""
        now = set(other_ids)
        new = sorted(now - self._sumo_contacts)
        self.sumo_collisions += len(new)
        self._sumo_contacts = now
        return new

    def clearance(self, d: float) -> None:
        """The distance (m) to the nearest other footprint now."""
        self.last_clearance = d
        self.min_clearance = min(self.min_clearance, d)

    def off_road(self, d: float) -> None:
        """How far (m) the footprint reaches outside the drivable area now (0 inside)."""
        self.max_off_road = d if self.max_off_road is None else max(self.max_off_road, d)


def _off(safety: SafetyRecord) -> float | None:
    """summary.json's max_off_road_m: None when the message had no drivable area to check against."""
    return None if safety.max_off_road is None else round(safety.max_off_road, 3)


@dataclass
class AgentMetrics:
    """Accumulates what one AVP did, step by step.

    Just over the limit: the accumulators and the summary built from them stay together.
    """

    vehicle: VehicleConfig
    ts: float
    rows: list[tuple[object, ...]] = field(default_factory=list)
    distance: float = 0.0
    constraint_violations: int = 0
    violation_notes: list[str] = field(default_factory=list)
    fallbacks: int = 0
    replans: int = 0
    mpc_ms: list[float] = field(default_factory=list)
    _last: tuple[float, float] | None = None

    def record(self, r: StepRecord) -> None:
        """Record one step (:class:`StepRecord`); checks constraint (3) on the applied controls."""
        veh = self.vehicle
        t, x, y, v, a, steer, steer_rate = r.t, r.x, r.y, r.v, r.a, r.steer, r.steer_rate
        a_prev, fallback, mpc_ms = r.a_prev, r.fallback, r.mpc_ms
        jerk = (a - a_prev) / self.ts
        if self._last is not None:
            self.distance += math.hypot(x - self._last[0], y - self._last[1])
        self._last = (x, y)
        checks = (
            (veh.v_min - _TOL <= v <= veh.v_max + _TOL, f"speed {v * 3.6:.3f} km/h"),
            (veh.a_min - _TOL <= a <= veh.a_max + _TOL, f"acceleration {a:.3f} m/s²"),
            (veh.jerk_min - _TOL <= jerk <= veh.jerk_max + _TOL, f"jerk {jerk:.3f} m/s³"),
            (abs(steer) <= veh.max_steer + _TOL, f"steering {math.degrees(steer):.3f}°"),
            (abs(steer_rate) <= veh.steer_rate_max + _TOL, f"steering rate {math.degrees(steer_rate):.3f}°/s"),
        )
        for ok, what in checks:
            if not ok:
                self.constraint_violations += 1
                if len(self.violation_notes) < 20:
                    self.violation_notes.append(f"t={t:.1f}s {what}")
        if fallback:
            self.fallbacks += 1
        self.mpc_ms.append(mpc_ms)
        self.rows.append((round(t, 3), x, y, r.heading, v, a, steer, steer_rate, jerk, r.mode,
                          "" if r.precedence is None else r.precedence, r.target_bay, r.v_des, r.s,
                          r.lateral_error, r.clearance, mpc_ms, int(fallback)))

    def column(self, name: str) -> np.ndarray:
        i = TELEMETRY_COLUMNS.index(name)
        return np.array([r[i] for r in self.rows])

    def summary(self, safety: SafetyRecord | None = None) -> dict[str, object]:
        """The per-vehicle figures of ``summary.json`` (collisions and clearance from ``safety``)."""
        safety = safety or SafetyRecord()
        if not self.rows:
            return {"distance_m": 0.0, "collisions": safety.collisions,
                    "collisions_between_instants": safety.between_instants,
                    "sumo_collisions": safety.sumo_collisions, "constraint_violations": 0,
                    "fallbacks": 0, "min_clearance_m": None, "max_speed_kmh": 0.0, "min_speed_kmh": 0.0,
                    "max_abs_accel": 0.0, "max_abs_jerk": 0.0, "max_abs_steer_deg": 0.0,
                    "max_abs_steer_rate_deg_s": 0.0, "mpc_ms_median": None, "mpc_ms_p99": None,
                    "max_off_road_m": _off(safety)}
        v = self.column("v").astype(float)
        ms = np.array(self.mpc_ms)
        return {
            "distance_m": round(self.distance, 3),
            "collisions": safety.collisions,
            "collisions_between_instants": safety.between_instants,
            "sumo_collisions": safety.sumo_collisions,
            "min_clearance_m": None if not math.isfinite(safety.min_clearance) else round(safety.min_clearance, 3),
            "max_off_road_m": _off(safety),
            "max_speed_kmh": round(float(v.max()) * 3.6, 3),
            "min_speed_kmh": round(float(v.min()) * 3.6, 3),
            "max_abs_accel": round(float(np.abs(self.column("a").astype(float)).max()), 4),
            "max_abs_jerk": round(float(np.abs(self.column("jerk").astype(float)).max()), 4),
            "max_abs_steer_deg": round(math.degrees(float(np.abs(self.column("steer").astype(float)).max())), 3),
            "max_abs_steer_rate_deg_s": round(
                math.degrees(float(np.abs(self.column("steer_rate").astype(float)).max())), 3),
            "constraint_violations": self.constraint_violations,
            "constraint_violation_notes": self.violation_notes,
            "fallbacks": self.fallbacks,
            "mpc_ms_median": round(float(np.median(ms)), 4),
            "mpc_ms_p99": round(float(np.percentile(ms, 99)), 4),
        }

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        tmp = f"{path}.tmp"
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(TELEMETRY_COLUMNS)
            for r in self.rows:
                w.writerow([f"{c:.6g}" if isinstance(c, float) else c for c in r])
        os.replace(tmp, path)


def footprint(x: float, y: float, theta: float, vehicle: VehicleConfig) -> np.ndarray:
    """(4, 2) corners of the ego footprint; (x, y) is the rear-axle centre."""
    cx = x + vehicle.rear_to_centre * math.cos(theta)
    cy = y + vehicle.rear_to_centre * math.sin(theta)
    return rectangle_corners(cx, cy, theta, vehicle.length, vehicle.width)


def clearances(ego: np.ndarray, cx: np.ndarray, cy: np.ndarray, heading: np.ndarray, length: np.ndarray,
               width: np.ndarray) -> np.ndarray:
    """Distance (m) between the ego polygon ``ego`` (4, 2) and each of N other footprints; 0 where they overlap.

    Others: centres (cx, cy) (m), headings (rad), lengths and widths (m), arrays
    of length N. Vectorised over the N others: minimum of vertex-to-edge
    distances both ways, with a separating-axis test for overlap (only for the
    others whose circumscribed circle comes near the ego's). Corners are (4, N)
    x and y arrays (N last, so numpy loops run over the others) with a fixed
    next-vertex index; the arithmetic is the straightforward one, term by term.
    """
    if len(cx) == 0:
        return np.zeros(0)
    ox, oy = _corners(cx, cy, heading, length, width)  # (4, N) corners of the others
    ex, ey = ego[:, 0:1], ego[:, 1:2]  # (4, 1)
    oex, oey = ox[_NEXT] - ox, oy[_NEXT] - oy  # edges of the others
    eex, eey = ex[_NEXT] - ex, ey[_NEXT] - ey  # edges of the ego
    d2 = np.minimum(_vertex_edge(ex, ey, ox, oy, oex, oey), _vertex_edge(ox, oy, ex, ey, eex, eey))
    dist = np.sqrt(d2)  # sqrt is monotonic: sqrt(min) == min(sqrt)
    # broad phase: circumscribed circles apart by a margin far above round-off cannot overlap
    corners = ego.tolist()  # four (x, y): plain floats are cheaper than numpy on 4 numbers
    ecx, ecy = sum(q[0] for q in corners) / 4.0, sum(q[1] for q in corners) / 4.0
    r_ego = max(math.hypot(q[0] - ecx, q[1] - ecy) for q in corners)
    near = (np.hypot(cx - ecx, cy - ecy) <= r_ego + 0.5 * np.hypot(length, width) + _SAT_MARGIN).nonzero()[0]
    if near.size:
        hit = _sat_overlap(ex, ey, ox[:, near], oy[:, near], -eey, eex, -oey[:, near], oex[:, near])
        dist[near[hit]] = 0.0
    return dist


def clearances_pairs(ex: np.ndarray, ey: np.ndarray, cx: np.ndarray, cy: np.ndarray, heading: np.ndarray,
                     length: np.ndarray, width: np.ndarray) -> np.ndarray:
    """:func:`clearances` for P (ego, other) pairs at once: ego corners ``ex``, ``ey`` (4, P) (m).

    The orchestrator checks every AVP against its neighbours in one call per step; the
    arithmetic per pair is the same as :func:`clearances`'s.
    """
    if len(cx) == 0:
        return np.zeros(0)
    ox, oy = _corners(cx, cy, heading, length, width)
    oex, oey = ox[_NEXT] - ox, oy[_NEXT] - oy
    eex, eey = ex[_NEXT] - ex, ey[_NEXT] - ey
    dist = np.sqrt(np.minimum(_vertex_edge(ex, ey, ox, oy, oex, oey), _vertex_edge(ox, oy, ex, ey, eex, eey)))
    ecx, ecy = ex.mean(axis=0), ey.mean(axis=0)
    r_ego = np.hypot(ex - ecx, ey - ecy).max(axis=0)
    near = (np.hypot(cx - ecx, cy - ecy) <= r_ego + 0.5 * np.hypot(length, width) + _SAT_MARGIN).nonzero()[0]
    if near.size:
        hit = _sat_overlap(ex[:, near], ey[:, near], ox[:, near], oy[:, near], -eey[:, near], eex[:, near],
                           -oey[:, near], oex[:, near])
        dist[near[hit]] = 0.0
    return dist


def _corners(cx: np.ndarray, cy: np.ndarray, heading: np.ndarray, length: np.ndarray,
             width: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(4, N) x and y of the corners of N rectangles (centre, heading, length, width)."""
    c, s = np.cos(heading), np.sin(heading)
    u = _LOC_X * (0.5 * length)
    v = _LOC_Y * (0.5 * width)
    return cx + c * u - s * v, cy + s * u + c * v


def _vertex_edge(px: np.ndarray, py: np.ndarray, ax: np.ndarray, ay: np.ndarray, abx: np.ndarray,
                 aby: np.ndarray) -> np.ndarray:
    """Squared distance from the nearest of the 4 points (px, py) to the nearest of the 4 edges a→a+ab.

    Arrays are (4, N) or (4, 1) (broadcast); returns (N,).
    """
    denom = np.maximum(abx * abx + aby * aby, 1e-12)
    apx = px[:, None] - ax  # (4 points, 4 edges, N)
    apy = py[:, None] - ay
    t = np.minimum(np.maximum((apx * abx + apy * aby) / denom, 0.0), 1.0)  # == np.clip, cheaper call
    dx = px[:, None] - (ax + t * abx)
    dy = py[:, None] - (ay + t * aby)
    return np.minimum.reduce(dx * dx + dy * dy, axis=(0, 1))


def _sat_overlap(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray, anx: np.ndarray, any_: np.ndarray,
                 bnx: np.ndarray, bny: np.ndarray) -> np.ndarray:
    """Separating-axis overlap test of quadrilaterals a and b: corners (4, ·), edge normals (4, ·); returns (N,)."""
    sep = None
    for nx, ny in ((anx, any_), (bnx, bny)):
        pa = ax[:, None] * nx + ay[:, None] * ny  # (4 corners, 4 axes, ·)
        pb = bx[:, None] * nx + by[:, None] * ny
        mx, mn = np.maximum.reduce, np.minimum.reduce  # ufunc reductions: no Python wrapper per call
        s = np.logical_or.reduce((mx(pa, axis=0) < mn(pb, axis=0)) | (mx(pb, axis=0) < mn(pa, axis=0)), axis=0)
        sep = s if sep is None else sep | s
    assert sep is not None
    return ~sep
