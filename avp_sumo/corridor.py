"""The corridor a manoeuvring AVP will sweep, as told to SUMO so that its cars stop before it.

Pure geometry (internal frame, m): the footprint centre line of the vehicle
now and along its path for the next stretch, sampled densely, with a half
width. :meth:`avp_sumo.sumo.bridge.SumoBridge.hold_traffic` maps it onto
SUMO's lanes and holds the SUMO cars whose route reaches it (docs/traffic.md).

What counts as manoeuvring (reverse connections, parking and unparking
manoeuvres, standing across a lane) is the agent's to say; this module only
turns a path stretch into points.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from avp_sumo.config import VehicleConfig
from avp_sumo.planning.path import Path

#: m added to the vehicle's half width for the corridor
CORRIDOR_MARGIN_M = 0.3
#: spacing (m) of the corridor's centre-line samples (≤ 1 m, see SumoBridge.corridor_lanes)
CORRIDOR_SPACING_M = 1.0


def corridor_points(path: Path, s_from: float, s_to: float, vehicle: VehicleConfig,
                    spacing: float = CORRIDOR_SPACING_M) -> np.ndarray:
    """(N, 2) centre-line points of the footprints the vehicle occupies along ``path`` from arc
    length ``s_from`` to ``s_to`` (m, rear-axle arc lengths; clipped to the path).

    Each rear-axle pose contributes its footprint's long axis (rear bumper to front bumper)
    sampled ``spacing`` apart, so the union of the points widened by the corridor's half
    width covers every footprint swept in between, whatever the direction of travel.
    """
    s0 = float(np.clip(min(s_from, s_to), path.s[0], path.s[-1]))
    s1 = float(np.clip(max(s_from, s_to), path.s[0], path.s[-1]))
    n = max(2, int(math.ceil((s1 - s0) / spacing)) + 1)
    ss = np.linspace(s0, s1, n)
    x = np.interp(ss, path.s, path.x)
    y = np.interp(ss, path.s, path.y)
    # the heading interpolated on the unwrapped samples (no jump at ±π)
    h = np.interp(ss, path.s, _unwrapped(path))
    k = max(2, int(math.ceil(vehicle.length / spacing)) + 1)
    along = np.linspace(-vehicle.rear_overhang, vehicle.rear_to_front_bumper, k)  # from the rear axle
    c, s = np.cos(h)[:, None], np.sin(h)[:, None]
    px = x[:, None] + c * along[None, :]
    py = y[:, None] + s * along[None, :]
    return np.column_stack([px.ravel(), py.ravel()])


# the unwrapped headings of each path asked for (a path's samples never change; the corridor of a
# manoeuvring AVP is asked for every tick, each time on the same path)
_UNWRAPPED: weakref.WeakKeyDictionary[Path, np.ndarray] = weakref.WeakKeyDictionary()


def _unwrapped(path: Path) -> np.ndarray:
    """``np.unwrap(path.heading)``, once per path."""
    h = _UNWRAPPED.get(path)
    if h is None:
        h = _UNWRAPPED[path] = np.unwrap(path.heading)
        h.setflags(write=False)
    return h


def corridor_half_width(vehicle: VehicleConfig, margin: float = CORRIDOR_MARGIN_M) -> float:
    """Half width (m) of the corridor around its centre-line points."""
    return 0.5 * vehicle.width + margin
