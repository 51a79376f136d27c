"""Artificial potential fields (APFs) of cost (2), as pure functions over a numeric backend.

Every function takes ``xp`` (:data:`~avp_sumo.control.model.NP` for numpy/float arrays, or
:data:`~avp_sumo.control.model.CA` for CasADi symbols) and evaluates the *same* expression in
both, so the numpy form (plots, tests, diagnostics) and the CasADi form (inside the MPC) agree
to rounding. Each potential is returned as a *residual* P: cost (2) uses W·P², which keeps the
cost a sum of squares (Gauss–Newton friendly). Shapes and default parameters are documented in
docs/mpc.md and drawn by docs/plot_apf.py.

Frames: internal (x east, y north, rad CCW from east), lengths in m, speeds in m/s.
"""

from __future__ import annotations

from typing import Any

from avp_sumo.control.model import NP, Backend


def lane_offset(px: Any, py: Any, rx: Any, ry: Any, rth: Any, rk: Any, xp: Backend = NP) -> Any:
    """Signed lateral offset (m, left of the reference heading positive) of (px, py) from a path.

    The path is approximated around the reference sample (rx, ry) by the circular arc tangent to
    the heading ``rth`` with curvature ``rk`` (1/m, positive = turning left when moving along
    ``rth``; use direction·curvature for reverse segments). The distance to that arc is exact
    for straight lines and arcs and insensitive to a longitudinal mismatch between the point and
    the sample::

        q = 2w − κ(u² + w²),   e = q / (1 + sqrt(1 − κ q))      (→ w when κ → 0)

    with (u, w) the point in the sample's frame.
    """
    dx = px - rx
    dy = py - ry
    c = xp.cos(rth)
    s = xp.sin(rth)
    u = c * dx + s * dy
    w = -s * dx + c * dy
    q = 2.0 * w - rk * (u * u + w * w)
    # 1 − κq = (κ·distance to the arc centre)² ≥ 0; the floor only guards the centre itself
    return q / (1.0 + xp.sqrt(xp.fmax(1.0 - rk * q, 1e-12)))


def p_lane(e: Any, half_free: Any, k_border: float, xp: Backend = NP) -> Any:
    """Lane-keeping potential P_L for a lateral offset ``e`` (m).

    ``half_free`` = lane_width/2 − ego half width (m): the offset at which the ego's side touches
    the lane border. With r = e / half_free, P_L = r (1 + k_border r⁴): a quadratic well
    (cost ≈ r²) near the centre that turns into a steep repulsive wall near the borders
    (cost (1 + k_border)² at r = ±1, ∝ r¹⁰ beyond).
    """
    r = e / half_free
    r2 = r * r
    return r * (1.0 + k_border * r2 * r2)


def obstacle_rho(px: Any, py: Any, ox: Any, oy: Any, oheading: Any, semi_u: Any, semi_w: Any,
                 power: int, xp: Backend = NP) -> Any:
    """Normalised superellipse distance ρ of (px, py) from an obstacle centred at (ox, oy).

    In the obstacle frame (u along ``oheading``, w to its left),
    ρ = ((u/semi_u)^p + (w/semi_w)^p)^(1/p) with even ``power`` p: ρ < 1 inside the inflated
    footprint, ρ = 1 on its boundary, ρ ≈ distance/semi-axis far away. The caller inflates the
    semi-axes (half length, half width of the obstacle) by the ego's covering-disc radius.
    """
    if power % 2:
        raise ValueError(f"obstacle superellipse power must be even, got {power}")
    dx = px - ox
    dy = py - oy
    c = xp.cos(oheading)
    s = xp.sin(oheading)
    u = (c * dx + s * dy) / semi_u
    w = (-s * dx + c * dy) / semi_w
    return (u ** power + w ** power + 1e-12) ** (1.0 / power)


def p_obstacle(rho: Any, decay: float, xp: Backend = NP) -> Any:
    """Obstacle potential P_o = exp(−decay·(ρ − 1)): 1 on the inflated footprint, e^decay at the centre."""
    return xp.exp(-decay * (rho - 1.0))


def acc_gap_error(gap: Any, v: Any, d0: float, t_headway: float) -> Any:
    """e = gap − (d0 + T_h·v): the gap (m) minus the safe gap at ego speed v (m/s)."""
    return gap - (d0 + t_headway * v)


def p_acc(gap: Any, v: Any, d0: float, t_headway: float, sigma: float, sat: float, xp: Backend = NP) -> Any:
    """ACC potential P_ACC = sat·tanh(e/sat)/σ: attractive towards the safe gap d0 + T_h·v.

    Linear (e/σ) within a few metres of the safe gap; the attraction fades beyond ``sat`` m so
    that a far leader does not drive the car above its reference speed (see :func:`acc_fade`).
    """
    return sat * xp.tanh(acc_gap_error(gap, v, d0, t_headway) / sat) / sigma


def acc_fade(gap: Any, v: Any, d0: float, t_headway: float, e_mid: float, width: float, xp: Backend = NP) -> Any:
    """Factor in [0, 1] on the speed-tracking term in ACC mode: 0 near the safe gap, 1 far behind.

    g = (1 + tanh((e − e_mid)/width))/2: with the leader close the ACC potential alone sets the
    speed; with the leader far (e ≫ e_mid) the car tracks v_des as on a free road.
    """
    return 0.5 * (1.0 + xp.tanh((acc_gap_error(gap, v, d0, t_headway) - e_mid) / width))


def p_acc_close(gap: Any, v: Any, d0: float, t_headway: float, sigma: float, k_close: float,
                xp: Backend = NP) -> Any:
    """One-sided part of the ACC potential: k_close·min(e, 0)/σ, so closing in is dearer than lagging."""
    return k_close * xp.fmin(acc_gap_error(gap, v, d0, t_headway), 0.0) / sigma


def p_sink(s_remaining: Any, sigma: float) -> Any:
    """Sink potential P_sink = s_remaining/σ: attractive towards the target (m of path left, signed)."""
    return s_remaining / sigma
