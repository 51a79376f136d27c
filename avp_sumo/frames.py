"""The one place where SUMO's frame meets the internal frame.

SUMO reports a vehicle's position at its *front bumper* and its angle in
compass degrees (0 = north, clockwise). Internally we use the rear-axle centre
(for the ego model) or the footprint centre (for other vehicles) and a heading
in rad counter-clockwise from east.
"""

from __future__ import annotations

import math

import numpy as np


def heading_to_sumo_angle(theta: float) -> float:
    """Internal heading (rad, CCW from east) → SUMO angle (deg, CW from north) in [0, 360)."""
    return (90.0 - math.degrees(theta)) % 360.0


def sumo_angle_to_heading(angle_deg: float) -> float:
    """SUMO angle (deg, CW from north) → internal heading (rad) in [-pi, pi)."""
    h = math.radians(90.0 - angle_deg)
    return (h + math.pi) % (2.0 * math.pi) - math.pi


def sumo_angles_to_headings(angle_deg: np.ndarray) -> np.ndarray:
    """Vectorised :func:`sumo_angle_to_heading`."""
    h = np.radians(90.0 - np.asarray(angle_deg, dtype=float))
    return (h + np.pi) % (2.0 * np.pi) - np.pi


def rear_axle_to_front_bumper(x: float, y: float, theta: float, rear_to_front: float) -> tuple[float, float]:
    """Front-bumper position (m) of a vehicle whose rear-axle centre is at (x, y)."""
    return x + rear_to_front * math.cos(theta), y + rear_to_front * math.sin(theta)


def front_bumper_to_rear_axle(xf: float, yf: float, theta: float, rear_to_front: float) -> tuple[float, float]:
    """Rear-axle position (m) from the front-bumper position (inverse of the above)."""
    return xf - rear_to_front * math.cos(theta), yf - rear_to_front * math.sin(theta)


def front_bumpers_to_centres(xf: np.ndarray, yf: np.ndarray, heading: np.ndarray,
                             length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Footprint centres (m) of vehicles given their front bumpers, headings (rad) and lengths."""
    half = 0.5 * np.asarray(length, dtype=float)
    return xf - half * np.cos(heading), yf - half * np.sin(heading)
