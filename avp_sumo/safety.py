"""Collision checks between control instants: swept footprints (addition to the paper, issue 15).

The instant check (:func:`avp_sumo.metrics.clearances_pairs` on each 0.5 s
snapshot) misses two cars that pass through each other between two instants.
:func:`swept_contacts` checks the whole interval instead:

* the ego's footprint follows the poses it actually drove through (``m + 1``
  equally spaced poses over the interval, from the kinematic model), linearly
  interpolated between them;
* the other footprint moves linearly (centre and heading) from its pose at the
  start to its pose at the end of the interval: SUMO only tells where a
  vehicle is at each step;
* between two sample fractions a < b with clearances d_a, d_b > 0 no contact
  is possible when d_a + d_b > L·(b − a), where L bounds how fast the two
  footprints can approach each other (|Δcentre| + |Δheading|·circumradius of
  each, per unit fraction): any point of a footprint moves at most that far.
  Otherwise the interval is halved, until L·(b − a) ≤ ``tol``; an interval
  that cannot be cleared then counts as contact (conservative by at most
  ``tol``).

All pairs and sub-intervals of one level are one vectorised
:func:`~avp_sumo.metrics.clearances_pairs` call (the separating-axis test of
the instant check, not a second implementation). Frame: internal (m, rad).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from avp_sumo.geometry import wrap_angles
from avp_sumo.metrics import _SAT_MARGIN, _corners, clearances_pairs

_MAX_LEVELS = 24
_EPS = 1e-6  # m: far above the round-off of clearances of metre-sized footprints tens of metres out


@dataclass(frozen=True, eq=False)
class SweptResult:
    """Per pair: ``contact`` (bool), ``tau`` first contact as a fraction of the interval (nan: none),
    ``min_clearance`` the smallest clearance sampled (m, 0 at contact)."""

    contact: np.ndarray
    tau: np.ndarray
    min_clearance: np.ndarray


def swept_contacts(ex: np.ndarray, ey: np.ndarray, eh: np.ndarray, elen: np.ndarray, ewid: np.ndarray,
                   ox0: np.ndarray, oy0: np.ndarray, oh0: np.ndarray, ox1: np.ndarray, oy1: np.ndarray,
                   oh1: np.ndarray, olen: np.ndarray, owid: np.ndarray, tol: float = 1e-3,
                   margin: np.ndarray | float = 0.0) -> SweptResult:
    """Contacts of P (ego, other) pairs over one interval.

    ``ex``, ``ey``, ``eh``: (P, m + 1) ego footprint-centre poses (m, rad) at
    the fractions 0, 1/m, …, 1 of the interval; ``elen``, ``ewid`` (P,) its
    size. ``ox0``…``oh1`` (P,): the other's footprint-centre pose at the start
    and the end; ``olen``, ``owid`` (P,). ``margin`` (m, scalar or (P,)): a
    clearance at or below it counts as contact (e.g. the chord error of the
    ego's linear interpolation). ``tol`` (m): resolution of the search.

    One function on purpose: the sampled pass and the refinement of its nearest interval share
    the pairs' arrays (all vectorised over P).
    """
    ex, ey, eh = np.atleast_2d(ex), np.atleast_2d(ey), np.atleast_2d(eh)
    p, m1 = ex.shape
    m = m1 - 1
    contact = np.zeros(p, dtype=bool)
    tau = np.full(p, np.nan)
    dmin = np.full(p, np.inf)
    if p == 0:
        return SweptResult(contact, tau, dmin)
    marg = np.broadcast_to(np.asarray(margin, dtype=float), (p,))
    # sample every pair at the m + 1 given ego poses
    fr = np.linspace(0.0, 1.0, m1)
    dho = wrap_angles(oh1 - oh0)
    ox = ox0[:, None] + (ox1 - ox0)[:, None] * fr
    oy = oy0[:, None] + (oy1 - oy0)[:, None] * fr
    oh = oh0[:, None] + dho[:, None] * fr
    rep = np.repeat(np.arange(p), m1)
    d = _clear(ex.ravel(), ey.ravel(), eh.ravel(), elen[rep], ewid[rep], ox.ravel(), oy.ravel(), oh.ravel(),
               olen[rep], owid[rep]).reshape(p, m1)
    dmin = d.min(axis=1)
    # approach-speed bound per sub-interval and unit fraction of the whole interval
    r_e = 0.5 * np.hypot(elen, ewid)
    r_o = 0.5 * np.hypot(olen, owid)
    lo_e = np.hypot(np.diff(ex, axis=1), np.diff(ey, axis=1)) + np.abs(wrap_angles(np.diff(eh, axis=1))) * r_e[:, None]
    lo_o = (np.hypot(ox1 - ox0, oy1 - oy0) + np.abs(dho) * r_o) / m
    lip = (lo_e + lo_o[:, None]) * m  # (P, m): clearance change per unit fraction, per sub-interval
    hit_at = d <= marg[:, None]
    # work list: (pair, a, b, d_a, d_b, L)
    pi, ji = np.nonzero(~(hit_at[:, :-1] | hit_at[:, 1:]))
    a, b = fr[ji], fr[ji + 1]
    da, db = d[pi, ji], d[pi, ji + 1]
    L = lip[pi, ji]
    # contacts at the samples themselves
    first = np.where(hit_at.any(axis=1), np.argmax(hit_at, axis=1), -1)
    contact[first >= 0] = True
    tau[first >= 0] = fr[first[first >= 0]]
    for _ in range(_MAX_LEVELS):
        open_ = (da - marg[pi]) + (db - marg[pi]) <= L * (b - a)
        pi, a, b, da, db, L = pi[open_], a[open_], b[open_], da[open_], db[open_], L[open_]
        if pi.size == 0:
            break
        fine = L * (b - a) <= tol
        if fine.any():  # not resolvable below tol: contact (conservative)
            _mark(contact, tau, pi[fine], a[fine])
            keep = ~fine
            pi, a, b, da, db, L = pi[keep], a[keep], b[keep], da[keep], db[keep], L[keep]
            if pi.size == 0:
                break
        c = 0.5 * (a + b)
        dc = _at(pi, c, ex, ey, eh, elen, ewid, ox0, oy0, oh0, ox1 - ox0, oy1 - oy0, dho, olen, owid, m)
        np.minimum.at(dmin, pi, dc)
        hit = dc <= marg[pi]
        if hit.any():
            _mark(contact, tau, pi[hit], c[hit])
        keep = ~hit
        pi, a, b, da, db, L, c, dc = pi[keep], a[keep], b[keep], da[keep], db[keep], L[keep], c[keep], dc[keep]
        # both halves
        pi = np.concatenate([pi, pi])
        a, b = np.concatenate([a, c]), np.concatenate([c, b])
        da, db = np.concatenate([da, dc]), np.concatenate([dc, db])
        L = np.concatenate([L, L])
        # pairs already in contact need no further search
        live = ~contact[pi]
        pi, a, b, da, db, L = pi[live], a[live], b[live], da[live], db[live], L[live]
    else:
        _mark(contact, tau, pi, a)
    dmin = np.where(contact, 0.0, dmin)
    return SweptResult(contact, tau, dmin)


def swept_apart(ex: np.ndarray, ey: np.ndarray, eh: np.ndarray, elen: np.ndarray, ewid: np.ndarray,
                ox0: np.ndarray, oy0: np.ndarray, oh0: np.ndarray, ox1: np.ndarray, oy1: np.ndarray,
                oh1: np.ndarray, olen: np.ndarray, owid: np.ndarray, margin: np.ndarray | float = 0.0) -> np.ndarray:
    """(P,) the pairs :func:`swept_contacts` (same arguments) surely finds without contact: a cheap
    pre-filter, so that the exact search only runs on the pairs that come near.

    At every sampled fraction two lower bounds of the clearance: the centres' distance minus both
    circumscribed radii, and the largest gap of the two rectangles' projections on their four edge
    normals (a separating-axis gap never exceeds the distance). A pair is left out only when at all
    m + 1 samples the bound exceeds the margin, and the clearance :func:`swept_contacts` computes
    there is surely the plain vertex-to-edge distance (≥ the bound: a separating axis with a gap
    above round-off, or circles apart beyond its broad-phase margin), and every sub-interval is closed
    by the same approach-speed bound L that it uses: then its search ends at the first level with no
    contact for that pair (each pair's result depends on its own data only). ``_EPS`` covers
    round-off; non-finite data is kept.
    """
    ex, ey, eh = np.atleast_2d(ex), np.atleast_2d(ey), np.atleast_2d(eh)
    p, m1 = ex.shape
    m = m1 - 1
    if p == 0:
        return np.zeros(0, dtype=bool)
    marg = np.broadcast_to(np.asarray(margin, dtype=float), (p,))[:, None]
    fr = np.linspace(0.0, 1.0, m1)
    dho = wrap_angles(oh1 - oh0)
    dx = ox0[:, None] + (ox1 - ox0)[:, None] * fr - ex  # (P, m + 1) centre offsets, other − ego
    dy = oy0[:, None] + (oy1 - oy0)[:, None] * fr - ey
    r_e = 0.5 * np.hypot(elen, ewid)
    r_o = 0.5 * np.hypot(olen, owid)
    circle = np.hypot(dx, dy) - (r_e + r_o)[:, None]
    # separating-axis gaps on the ego's axes (ue, ve) and the other's (uo, vo)
    ce, se = np.cos(eh), np.sin(eh)
    oh = oh0[:, None] + dho[:, None] * fr
    co, so = np.cos(oh), np.sin(oh)
    cd = np.abs(ce * co + se * so)  # |cos(oh − eh)|
    sd = np.abs(se * co - ce * so)  # |sin(oh − eh)|
    hle, hwe = (0.5 * elen)[:, None], (0.5 * ewid)[:, None]
    hlo, hwo = (0.5 * olen)[:, None], (0.5 * owid)[:, None]
    sat = np.maximum(
        np.maximum(np.abs(dx * ce + dy * se) - hle - hlo * cd - hwo * sd,
                   np.abs(dy * ce - dx * se) - hwe - hlo * sd - hwo * cd),
        np.maximum(np.abs(dx * co + dy * so) - hlo - hle * cd - hwe * sd,
                   np.abs(dy * co - dx * so) - hwo - hle * sd - hwe * cd))
    lb = np.maximum(circle, sat) - marg  # (P, m + 1) lower bound of the clearance above the margin
    plain = (sat > _EPS) | (circle > _SAT_MARGIN + _EPS)  # the broad phase cannot report an overlap
    far = ((lb > _EPS) & plain).all(axis=1)
    lo_e = np.hypot(np.diff(ex, axis=1), np.diff(ey, axis=1)) + np.abs(wrap_angles(np.diff(eh, axis=1))) * r_e[:, None]
    lo_o = (np.hypot(ox1 - ox0, oy1 - oy0) + np.abs(dho) * r_o) / m
    lip = (lo_e + lo_o[:, None]) * m
    closed = (lb[:, :-1] + lb[:, 1:] > lip * np.diff(fr) + _EPS).all(axis=1)
    return far & closed


def _mark(contact: np.ndarray, tau: np.ndarray, pi: np.ndarray, at: np.ndarray) -> None:
    contact[pi] = True
    t = np.full(tau.shape, np.inf)
    np.minimum.at(t, pi, at)
    tau[:] = np.where(np.isfinite(t), np.fmin(tau, t), tau)


def _at(pi: np.ndarray, f: np.ndarray, ex: np.ndarray, ey: np.ndarray, eh: np.ndarray, elen: np.ndarray,
        ewid: np.ndarray, ox0: np.ndarray, oy0: np.ndarray, oh0: np.ndarray, dx: np.ndarray, dy: np.ndarray,
        dh: np.ndarray, olen: np.ndarray, owid: np.ndarray, m: int) -> np.ndarray:
    """Clearances of pairs ``pi`` at fractions ``f`` (ego linear between its sub-poses)."""
    j = np.minimum((f * m).astype(int), m - 1)
    w = f * m - j
    x = ex[pi, j] + w * (ex[pi, j + 1] - ex[pi, j])
    y = ey[pi, j] + w * (ey[pi, j + 1] - ey[pi, j])
    h = eh[pi, j] + w * wrap_angles(eh[pi, j + 1] - eh[pi, j])
    return _clear(x, y, h, elen[pi], ewid[pi], ox0[pi] + f * dx[pi], oy0[pi] + f * dy[pi], oh0[pi] + f * dh[pi],
                  olen[pi], owid[pi])


def _clear(x: np.ndarray, y: np.ndarray, h: np.ndarray, ln: np.ndarray, wd: np.ndarray, cx: np.ndarray,
           cy: np.ndarray, ch: np.ndarray, cl: np.ndarray, cw: np.ndarray) -> np.ndarray:
    fx, fy = _corners(x, y, h, ln, wd)  # (4, Q) ego corners
    return clearances_pairs(fx, fy, cx, cy, ch, cl, cw)


def chord_error(step_length: np.ndarray | float, max_curvature: float) -> np.ndarray:
    """The sagitta ds²·κ/8 (m): how far a chord of length ``step_length`` (m) strays from an arc of
    curvature ``max_curvature`` (1/m); pass the footprint centre's step and path curvature."""
    ds = np.asarray(step_length, dtype=float)
    return ds * ds * max_curvature / 8.0
