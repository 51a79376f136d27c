"""Elementary geometry in the internal frame.

Internal convention everywhere in avp_sumo: SI units, x east, y north, heading
in radians counter-clockwise from the x axis. Conversions to SUMO's frame live
in :mod:`avp_sumo.frames` only.
"""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.basetypes import Pose, wrap_angle, wrap_angles

__all__ = ["Pose", "rectangle_corners", "rectangles_overlap", "wrap_angle", "wrap_angles"]


def rectangle_corners(cx: float, cy: float, heading: float, length: float, width: float) -> np.ndarray:
    """The four corners (4, 2) of a rectangle centred at (cx, cy), long side along heading."""
    c, s = math.cos(heading), math.sin(heading)
    hl, hw = 0.5 * length, 0.5 * width
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    rot = np.array([[c, -s], [s, c]])
    return local @ rot.T + np.array([cx, cy])


def rectangles_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Separating-axis test for two convex quadrilaterals given as (4, 2) corner arrays."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.column_stack([-edges[:, 1], edges[:, 0]])
        pa = a @ normals.T
        pb = b @ normals.T
        if np.any(pa.max(axis=0) < pb.min(axis=0)) or np.any(pb.max(axis=0) < pa.min(axis=0)):
            return False
    return True
