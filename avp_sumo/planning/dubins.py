"""Dubins curves: shortest forward-only paths of bounded curvature (paper section III-B).

All six words LSL, RSR, LSR, RSL, RLR, LRL are solved in closed form from the
geometry of the turning circles, in the start frame scaled to unit radius.
Arc lengths lie in [0, 2π)·R. Conventions (steering kinds, curvature sign,
unwrapped headings): see :mod:`avp_sumo.planning.curves`.
"""

from __future__ import annotations

import math

from avp_sumo.geometry import Pose
from avp_sumo.planning.curves import CurvePath, build, local_goal, one_minus_cos, one_plus_cos

__all__ = ["DUBINS_WORDS", "dubins_all", "dubins_shortest", "dubins_words"]

DUBINS_WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")

_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_TINY = 1e-10  # normalised lengths below this are snapped to 0


def _m2p(a: float) -> float:
    """Angle in [0, 2π), with values within _TINY of 2π snapped to 0."""
    a %= _TWO_PI
    return 0.0 if a > _TWO_PI - _TINY else a


def _lsl(x: float, y: float, phi: float) -> tuple[float, float, float]:
    # Vector from the start's left circle centre (0, 1) to the goal's left centre: along the straight.
    cx, cy = x - math.sin(phi), y - one_minus_cos(phi)
    t = _m2p(math.atan2(cy, cx))  # exact even for tiny offsets (a near-coincident circle means a loop)
    return t, math.hypot(cx, cy), _m2p(phi - t)


def _lsr(x: float, y: float, phi: float) -> tuple[float, float, float] | None:
    # Start left centre (0, 1) to goal right centre; inner tangent needs centre distance >= 2.
    cx, cy = x + math.sin(phi), y - one_plus_cos(phi)
    # |C|² − 4 = cx² + (cy − 2)(cy + 2), with cy + 2 = y + 1 − cos φ computed without cancellation
    d2m4 = cx * cx + (cy - 2.0) * (y + one_minus_cos(phi))
    if d2m4 < 0.0:
        return None
    u = math.sqrt(d2m4)
    t = _m2p(math.atan2(cy, cx) - math.atan2(-2.0, u))
    return t, u, _m2p(t - phi)


def _lrl(x: float, y: float, phi: float) -> tuple[float, float, float] | None:
    # Start and goal left centres C1 = (0, 1), C3; the middle right circle touches both (distance 2).
    cx, cy = x - math.sin(phi), y - one_minus_cos(phi)
    dd = math.hypot(cx, cy)
    if dd > 4.0:
        return None
    base = math.atan2(cy, cx)
    a = math.acos(min(1.0, 0.25 * dd))
    best: tuple[float, float, float] | None = None
    for ang in (base + a, base - a):
        c2x, c2y = 2.0 * math.cos(ang), 2.0 * math.sin(ang)  # C2 − C1
        t = ang + _HALF_PI  # heading at the first tangent point
        h2 = math.atan2(cy - c2y, cx - c2x) - _HALF_PI  # heading at the second tangent point
        cand = (_m2p(t), _m2p(t - h2), _m2p(phi - h2))
        if best is None or sum(cand) < sum(best):
            best = cand
    return best


def dubins_words(x: float, y: float, phi: float) -> list[tuple[str, tuple[float, float, float]]]:
    """All feasible Dubins words for the unit-radius goal (x, y, phi) in the start frame.

    Returns (word, (t, p, q)) with normalised segment lengths (arc angles in rad
    for C, distance / R for S), all ≥ 0.
    """
    out: list[tuple[str, tuple[float, float, float]]] = [("LSL", _lsl(x, y, phi)), ("RSR", _lsl(x, -y, -phi))]
    r = _lsr(x, y, phi)
    if r is not None:
        out.append(("LSR", r))
    r = _lsr(x, -y, -phi)  # mirror image about the start's x axis swaps L and R
    if r is not None:
        out.append(("RSL", r))
    r = _lrl(x, -y, -phi)
    if r is not None:
        out.append(("RLR", r))
    r = _lrl(x, y, phi)
    if r is not None:
        out.append(("LRL", r))
    return out


def _make(start: Pose, word: str, params: tuple[float, float, float], radius: float) -> CurvePath:
    return build(start, word, params, (1, 1, 1), radius, word)


def dubins_all(start: Pose, goal: Pose, radius: float) -> list[CurvePath]:
    """Every feasible Dubins word from ``start`` to ``goal`` at turning radius ``radius`` (m).

    For the CCC words the shorter of the two geometric solutions is returned.
    """
    x, y, phi = local_goal(start, goal, radius)
    return [_make(start, w, p, radius) for w, p in dubins_words(x, y, phi)]


def dubins_shortest(start: Pose, goal: Pose, radius: float) -> CurvePath:
    """The shortest forward-only path from ``start`` to ``goal`` with turning radius ``radius`` (m)."""
    x, y, phi = local_goal(start, goal, radius)
    best_w, best_p = min(dubins_words(x, y, phi), key=lambda wp: wp[1][0] + wp[1][1] + wp[1][2])
    return _make(start, best_w, best_p, radius)
