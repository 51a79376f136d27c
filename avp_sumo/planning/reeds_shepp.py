"""Reeds–Shepp curves: shortest paths of bounded curvature driving forward and reverse (paper III-B).

Closed-form solutions of the families of Reeds & Shepp (1990), formulas 8.1–8.11
(CSC, CCC, CCCC, CCSC, CCSCC), each combined with the time-flip, reflection
and backwards symmetries: the 48 words (``"L+S+R+"``, ``"L+R-L+"``, …).
Work happens in the start frame scaled to unit radius; the base formulas
return *signed* normalised lengths whose sign is the driving direction.
Conventions (steering kinds, curvature sign, unwrapped headings): see
:mod:`avp_sumo.planning.curves`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from avp_sumo.geometry import Pose
from avp_sumo.planning.curves import CurvePath, build, local_goal, one_minus_cos, one_plus_cos
from avp_sumo.planning.dubins import dubins_words

__all__ = ["reeds_shepp_all", "reeds_shepp_candidates", "reeds_shepp_shortest"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_HALF_PI = 0.5 * math.pi
_Z = 1e-10  # tolerance of the sign conditions (normalised units)

Params = tuple[float, ...]
Base = Callable[[float, float, float], "Params | None"]


def _pos(a: float) -> float:
    """Wrap to (−π, π] (for a parameter that must be ≥ 0: an exact half turn stays +π)."""
    return _PI - (_PI - a) % _TWO_PI


def _neg(a: float) -> float:
    """Wrap to [−π, π) (for a parameter that must be ≤ 0)."""
    return (a + _PI) % _TWO_PI - _PI


def _polar(x: float, y: float) -> tuple[float, float]:
    return math.hypot(x, y), math.atan2(y, x)


# --- base formulas; the comment gives the word with the sign pattern of the parameters ---

def _lp_sp_lp(x: float, y: float, phi: float) -> Params | None:
    # L+ S+ L+   (8.1)
    u, t = _polar(x - math.sin(phi), y - one_minus_cos(phi))
    if t < -_Z:
        return None
    v = _pos(phi - t)
    if v < -_Z:
        return None
    return t, u, v


def _lp_sp_rp(x: float, y: float, phi: float) -> Params | None:
    # L+ S+ R+   (8.2)
    xi, eta = x + math.sin(phi), y - one_plus_cos(phi)
    t1 = math.atan2(eta, xi)
    u1 = xi * xi + (eta - 2.0) * (y + one_minus_cos(phi))  # |·|² − 4 without cancellation
    if u1 < 0.0:
        return None
    u = math.sqrt(u1)
    t = _pos(t1 + math.atan2(2.0, u))
    v = _pos(t - phi)
    if t < -_Z or v < -_Z:
        return None
    return t, u, v


def _lp_rm_l(x: float, y: float, phi: float) -> Params | None:
    # L+ R- L±   (8.3/8.4: C|C|C and C|CC)
    xi, eta = x - math.sin(phi), y - one_minus_cos(phi)
    u1, theta = _polar(xi, eta)
    if u1 > 4.0:
        return None
    u = -2.0 * math.asin(0.25 * u1)
    t = _pos(theta + 0.5 * u + _PI)
    v = _pos(phi - t + u)  # either sign
    if t < -_Z or u > _Z:
        return None
    return t, u, v


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _neg(u - v)
    a = math.sin(u) - math.sin(delta)
    b = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * a - xi * b, xi * a + eta * b)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _pos(t1 + _PI) if t2 < 0.0 else _pos(t1)
    return tau, tau - u + v - phi


def _lp_rup_lum_rm(x: float, y: float, phi: float) -> Params | None:
    # L+ R+ L- R-   (8.7: CCu|CuC)
    xi, eta = x + math.sin(phi), y - one_plus_cos(phi)
    rho = 0.25 * (2.0 + math.hypot(xi, eta))
    if rho > 1.0:
        return None
    u = math.acos(rho)
    t, w = _tau_omega(u, -u, xi, eta, phi)
    v = _neg(w)
    if t < -_Z or v > _Z:
        return None
    return t, u, -u, v


def _lp_rum_lum_rp(x: float, y: float, phi: float) -> Params | None:
    # L+ R- L- R+   (8.8: C|CuCu|C)
    xi, eta = x + math.sin(phi), y - one_plus_cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if not 0.0 <= rho <= 1.0:
        return None
    u = -math.acos(rho)
    if u < -_HALF_PI:
        return None
    t, w = _tau_omega(u, u, xi, eta, phi)
    v = _pos(w)
    if t < -_Z or v < -_Z:
        return None
    return t, u, u, v


def _lp_rm_sm_lm(x: float, y: float, phi: float) -> Params | None:
    # L+ R-(π/2) S- L-   (8.9)
    xi, eta = x - math.sin(phi), y - one_minus_cos(phi)
    rho, theta = _polar(xi, eta)
    if rho < 2.0:
        return None
    r = math.sqrt(rho * rho - 4.0)
    u = 2.0 - r
    t = _pos(theta + math.atan2(r, -2.0))
    v = _neg(phi - _HALF_PI - t)
    if t < -_Z or u > _Z or v > _Z:
        return None
    return t, -_HALF_PI, u, v


def _lp_rm_sm_rm(x: float, y: float, phi: float) -> Params | None:
    # L+ R-(π/2) S- R-   (8.10)
    xi, eta = x + math.sin(phi), y - one_plus_cos(phi)
    rho, theta = _polar(-eta, xi)
    if rho < 2.0:
        return None
    t = theta
    u = 2.0 - rho
    v = _neg(t + _HALF_PI - phi)
    if t < -_Z or u > _Z or v > _Z:
        return None
    return t, -_HALF_PI, u, v


def _lp_rm_s_lm_rp(x: float, y: float, phi: float) -> Params | None:
    # L+ R-(π/2) S- L-(π/2) R+   (8.11)
    xi, eta = x + math.sin(phi), y - one_plus_cos(phi)
    rho, _ = _polar(xi, eta)
    if rho < 2.0:
        return None
    u = 4.0 - math.sqrt(rho * rho - 4.0)
    if u > _Z:
        return None
    t = _pos(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    v = _pos(t - phi)
    if t < -_Z or v < -_Z:
        return None
    return t, -_HALF_PI, u, -_HALF_PI, v


# (base formula, its steering kinds, its direction pattern (0: either), also apply "backwards")
_FAMILIES: tuple[tuple[Base, str, tuple[int, ...], bool], ...] = (
    (_lp_sp_lp, "LSL", (1, 1, 1), False),
    (_lp_sp_rp, "LSR", (1, 1, 1), False),
    (_lp_rm_l, "LRL", (1, -1, 0), True),
    (_lp_rup_lum_rm, "LRLR", (1, 1, -1, -1), False),
    (_lp_rum_lum_rp, "LRLR", (1, -1, -1, 1), False),
    (_lp_rm_sm_lm, "LRSL", (1, -1, -1, -1), True),
    (_lp_rm_sm_rm, "LRSR", (1, -1, -1, -1), True),
    (_lp_rm_s_lm_rp, "LRSLR", (1, -1, -1, -1, 1), False),
)

_SWAP = str.maketrans("LR", "RL")


def _directions(params: Params, pattern: tuple[int, ...]) -> tuple[int, ...]:
    """Driving direction of each segment: the parameter's sign; for a segment within the
    tolerance of zero the word's own sign (so the word stays one of the 48) or, where
    the word allows both, the sign of the value or else the neighbour's."""
    dirs = []
    for p, pat in zip(params, pattern, strict=True):
        if abs(p) > _Z or (pat == 0 and p != 0.0):
            dirs.append(1 if p > 0.0 else -1)
        else:
            dirs.append(pat)
    prev = next((d for d in dirs if d != 0), 1)
    for i, d in enumerate(dirs):
        if d == 0:
            dirs[i] = prev
        else:
            prev = d
    return tuple(dirs)


def _cusps(dirs: tuple[int, ...], params: Params) -> int:
    n = 0
    prev = 0
    for d, p in zip(dirs, params, strict=True):
        if abs(p) > _Z:
            if prev and d != prev:
                n += 1
            prev = d
    return n


Candidate = tuple[str, Params, tuple[int, ...]]


def reeds_shepp_candidates(x: float, y: float, phi: float) -> list[Candidate]:
    """All Reeds–Shepp solutions for the unit-radius goal (x, y, phi) in the start frame.

    Returns (kinds, signed normalised lengths, direction pattern): e.g.
    ("LSR", (t, u, v), (1, 1, 1)); a negative length is driven in reverse, the
    pattern gives the word's direction of each segment (0: either sign).
    """
    out: list[Candidate] = []
    cphi, sphi = math.cos(phi), math.sin(phi)
    xb, yb = x * cphi + y * sphi, x * sphi - y * cphi
    for base, kinds, pat, backwards in _FAMILIES:
        mirrored = kinds.translate(_SWAP)
        npat = tuple(-d for d in pat)
        # identity, time flip (drive it reversed), reflection (mirror L/R), both
        r = base(x, y, phi)
        if r is not None:
            out.append((kinds, r, pat))
        r = base(-x, y, -phi)
        if r is not None:
            out.append((kinds, tuple(-p for p in r), npat))
        r = base(x, -y, -phi)
        if r is not None:
            out.append((mirrored, r, pat))
        r = base(-x, -y, phi)
        if r is not None:
            out.append((mirrored, tuple(-p for p in r), npat))
        if backwards:
            # the same word driven from the goal to the start: reversed segment order
            rk, rm, rp, rn = kinds[::-1], mirrored[::-1], pat[::-1], npat[::-1]
            r = base(xb, yb, phi)
            if r is not None:
                out.append((rk, r[::-1], rp))
            r = base(-xb, yb, -phi)
            if r is not None:
                out.append((rk, tuple(-p for p in r[::-1]), rn))
            r = base(xb, -yb, -phi)
            if r is not None:
                out.append((rm, r[::-1], rp))
            r = base(-xb, -yb, phi)
            if r is not None:
                out.append((rm, tuple(-p for p in r[::-1]), rn))
    return out


def _word(kinds: str, dirs: tuple[int, ...]) -> str:
    return "".join(k + ("+" if d > 0 else "-") for k, d in zip(kinds, dirs, strict=True))


def _make(start: Pose, kinds: str, params: Params, pattern: tuple[int, ...], radius: float) -> CurvePath:
    dirs = _directions(params, pattern)
    # a value a hair on the wrong side of zero (accepted by the tolerance) becomes 0, not a
    # tiny move the wrong way
    lengths = tuple(0.0 if p * d < 0.0 else p for p, d in zip(params, dirs, strict=True))
    return build(start, kinds, lengths, dirs, radius, _word(kinds, dirs))


def reeds_shepp_all(start: Pose, goal: Pose, radius: float, *, max_cusps: int | None = None) -> list[CurvePath]:
    """Every Reeds–Shepp solution from ``start`` to ``goal`` at turning radius ``radius`` (m).

    ``max_cusps`` keeps only the solutions with at most that many direction
    changes (zero-length segments do not count).
    """
    x, y, phi = local_goal(start, goal, radius)
    out = []
    for kinds, params, pat in reeds_shepp_candidates(x, y, phi):
        if max_cusps is not None and _cusps(_directions(params, pat), params) > max_cusps:
            continue
        out.append(_make(start, kinds, params, pat, radius))
    return out


def reeds_shepp_shortest(start: Pose, goal: Pose, radius: float, *, max_cusps: int | None = None,
                         forward_only: bool = False) -> CurvePath:
    """The shortest Reeds–Shepp path from ``start`` to ``goal`` at turning radius ``radius`` (m).

    Ties (within 1e-9·R) go to the solution with fewer cusps. ``forward_only``
    returns the Dubins shortest path instead. With ``max_cusps`` set, the
    candidates are the Reeds–Shepp solutions with at most that many cusps plus
    the forward-only and the reverse-only Dubins paths (so a path always
    exists; for ``max_cusps=0`` the result is the optimal cusp-free path, for
    larger limits it is the best of those candidates, not a proven optimum).
    """
    if forward_only:
        from avp_sumo.planning.dubins import dubins_shortest
        return dubins_shortest(start, goal, radius)
    if max_cusps is not None and max_cusps < 0:
        raise ValueError(f"max_cusps must be >= 0 or None, got {max_cusps!r}")
    x, y, phi = local_goal(start, goal, radius)
    cands = reeds_shepp_candidates(x, y, phi)
    if max_cusps is not None:
        # forward Dubins, and reverse Dubins = a forward path from the goal to the start driven backwards
        for w, p in dubins_words(x, y, phi):
            cands.append((w, p, (1, 1, 1)))
        cphi, sphi = math.cos(phi), math.sin(phi)
        bx, by = -(x * cphi + y * sphi), x * sphi - y * cphi  # start in the goal's frame
        for w, p in dubins_words(bx, by, -phi):
            cands.append((w[::-1], tuple(-q for q in p[::-1]), (-1, -1, -1)))
    best: Candidate | None = None
    best_len = math.inf
    best_cusps = 0
    for cand in cands:
        params = cand[1]
        length = sum(abs(p) for p in params)
        if length > best_len + _Z:
            continue
        cusps = _cusps(_directions(params, cand[2]), params)
        if max_cusps is not None and cusps > max_cusps:
            continue
        if length < best_len - _Z or cusps < best_cusps:
            best, best_len, best_cusps = cand, length, cusps
    assert best is not None  # the CSC family always has a solution
    return _make(start, best[0], best[1], best[2], radius)
