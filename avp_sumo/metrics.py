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

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import rectangle_corners

TELEMETRY_COLUMNS = ("t", "x", "y", "heading", "v", "a", "steer", "steer_rate", "jerk", "mode", "precedence",
                     "target_bay", "v_des", "s", "lateral_error", "min_clearance", "mpc_ms", "fallback")

# numerical slack when checking constraint (3) on the applied controls
_TOL = 1e-6


@dataclass
class AgentMetrics:
    """Accumulates what one AVP did, step by step."""

    vehicle: VehicleConfig
    ts: float
    rows: list[tuple[object, ...]] = field(default_factory=list)
    distance: float = 0.0
    collisions: int = 0
    constraint_violations: int = 0
    violation_notes: list[str] = field(default_factory=list)
    fallbacks: int = 0
    replans: int = 0
    min_clearance: float = math.inf
    mpc_ms: list[float] = field(default_factory=list)
    _contacts: set[str] = field(default_factory=set)
    _last: tuple[float, float] | None = None

    def record(self, t: float, x: float, y: float, heading: float, v: float, a: float, steer: float,
               steer_rate: float, a_prev: float, mode: str, precedence: int | None, target_bay: str, v_des: float,
               s: float, lateral_error: float, clearance: float, mpc_ms: float, fallback: bool) -> None:
        """Record one step: the state after the step and the control applied during it."""
        veh = self.vehicle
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
        self.rows.append((round(t, 3), x, y, heading, v, a, steer, steer_rate, jerk, mode,
                          "" if precedence is None else precedence, target_bay, v_des, s, lateral_error,
                          clearance, mpc_ms, int(fallback)))

    def contact(self, other_ids: list[str]) -> None:
        """Count a collision once per contact episode with each other vehicle."""
        now = set(other_ids)
        self.collisions += len(now - self._contacts)
        self._contacts = now

    def column(self, name: str) -> np.ndarray:
        i = TELEMETRY_COLUMNS.index(name)
        return np.array([r[i] for r in self.rows])

    def summary(self) -> dict[str, object]:
        if not self.rows:
            return {"distance_m": 0.0, "collisions": self.collisions, "constraint_violations": 0,
                    "fallbacks": 0, "min_clearance_m": None, "max_speed_kmh": 0.0, "min_speed_kmh": 0.0,
                    "max_abs_accel": 0.0, "max_abs_jerk": 0.0, "max_abs_steer_deg": 0.0,
                    "max_abs_steer_rate_deg_s": 0.0, "mpc_ms_median": None, "mpc_ms_p99": None}
        v = self.column("v").astype(float)
        ms = np.array(self.mpc_ms)
        return {
            "distance_m": round(self.distance, 3),
            "collisions": self.collisions,
            "min_clearance_m": None if not math.isfinite(self.min_clearance) else round(self.min_clearance, 3),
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
    """Distance (m) between the ego polygon and each other footprint; 0 where they overlap.

    Vectorised over the N others: minimum of vertex-to-edge distances both
    ways, with a separating-axis test for overlap.
    """
    n = len(cx)
    if n == 0:
        return np.zeros(0)
    c, s = np.cos(heading), np.sin(heading)
    hl, hw = 0.5 * length, 0.5 * width
    loc = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    ox = cx[:, None] + c[:, None] * (loc[None, :, 0] * hl[:, None]) - s[:, None] * (loc[None, :, 1] * hw[:, None])
    oy = cy[:, None] + s[:, None] * (loc[None, :, 0] * hl[:, None]) + c[:, None] * (loc[None, :, 1] * hw[:, None])
    others = np.stack([ox, oy], axis=2)  # (N, 4, 2)
    ego_b = np.broadcast_to(ego, (n, 4, 2))
    d1 = _vertex_edge(ego_b, others)
    d2 = _vertex_edge(others, ego_b)
    dist = np.minimum(d1, d2)
    overlap = _sat_overlap(ego_b, others)
    dist[overlap] = 0.0
    return dist


def _vertex_edge(pts: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a = poly
    b = np.roll(poly, -1, axis=1)
    ab = b - a  # (N, 4, 2)
    p = pts[:, :, None, :]  # (N, 4 pts, 1, 2)
    ap = p - a[:, None, :, :]
    denom = np.maximum((ab ** 2).sum(axis=2), 1e-12)[:, None, :]
    t = np.clip((ap * ab[:, None, :, :]).sum(axis=3) / denom, 0.0, 1.0)
    q = a[:, None, :, :] + t[..., None] * ab[:, None, :, :]
    d = np.sqrt(((p - q) ** 2).sum(axis=3))
    return d.min(axis=(1, 2))


def _sat_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    res = np.ones(a.shape[0], dtype=bool)
    for poly in (a, b):
        e = np.roll(poly, -1, axis=1) - poly
        normals = np.stack([-e[:, :, 1], e[:, :, 0]], axis=2)  # (N, 4, 2)
        pa = np.einsum("nkd,njd->nkj", a, normals)  # (N, 4 corners, 4 axes)
        pb = np.einsum("nkd,njd->nkj", b, normals)
        sep = (pa.max(axis=1) < pb.min(axis=1)) | (pb.max(axis=1) < pa.min(axis=1))
        res &= ~sep.any(axis=1)
    return res
