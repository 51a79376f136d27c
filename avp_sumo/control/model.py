"""Kinematic single-track (bicycle) model of the ego vehicle, reference point = rear-axle centre.

Continuous model (paper section IV, [26]), state z = (x, y, θ, v, δ), input u = (a, w_δ)::

    ẋ = v cos θ,   ẏ = v sin θ,   θ̇ = v tan δ / L,   v̇ = a,   δ̇ = w_δ

x, y in m (internal frame), θ in rad (CCW from east, the way the car faces), v in m/s (negative
when reversing), δ in rad (positive = left), a in m/s², w_δ in rad/s, L = wheelbase in m.
The inputs are held constant over a sample (zero-order hold) and the model is discretised with
classic RK4 on ``substeps`` equal sub-intervals. v and δ are then integrated exactly (they are
linear in time), x, y and θ with an error below 1e-4 m / 1e-5 rad for Ts = 0.5 s at the ODD's
speeds (tests/unit/test_model.py checks it against a fine reference integration).

Two forms share one implementation written over a backend (numpy or CasADi):

* :func:`step_model` — the plant, numpy/float, used by the closed-loop tests and the SUMO bridge
  to reposition the car. It saturates δ at ±δ_max inside the step (the steering rack stops
  there): the sub-interval after the saturation instant is integrated with δ held at the limit.
* :func:`casadi_step` — the CasADi twin used inside the MPC (no saturation: the MPC constrains δ
  at every node and δ is linear in time within a step, so it stays within the limits anyway).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.control.interface import VehicleState

NX = 5  # (x, y, θ, v, δ)
NU = 2  # (a, w_δ)


@dataclass(frozen=True)
class Backend:
    """The elementary functions a generic model/potential needs, for one numeric backend."""

    name: str
    sin: Any
    cos: Any
    tan: Any
    atan: Any
    sqrt: Any
    exp: Any
    fmin: Any
    fmax: Any
    tanh: Any


NP = Backend("numpy", np.sin, np.cos, np.tan, np.arctan, np.sqrt, np.exp, np.minimum, np.maximum, np.tanh)
CA = Backend("casadi", ca.sin, ca.cos, ca.tan, ca.atan, ca.sqrt, ca.exp, ca.fmin, ca.fmax, ca.tanh)


def _rhs(x: Any, y: Any, th: Any, v: Any, d: Any, a: Any, w: Any, wheelbase: float,
         xp: Backend) -> tuple[Any, Any, Any, Any, Any]:
    """Time derivatives of the single-track model (generic over the backend)."""
    return v * xp.cos(th), v * xp.sin(th), v * xp.tan(d) / wheelbase, a, w


def rk4(z: tuple[Any, Any, Any, Any, Any], a: Any, w: Any, dt: float, substeps: int, wheelbase: float,
        xp: Backend) -> tuple[Any, Any, Any, Any, Any]:
    """Integrate the model over ``dt`` seconds with ``substeps`` RK4 steps; inputs held constant."""
    h = dt / substeps
    x, y, th, v, d = z
    for _ in range(substeps):
        k1 = _rhs(x, y, th, v, d, a, w, wheelbase, xp)
        k2 = _rhs(x + 0.5 * h * k1[0], y + 0.5 * h * k1[1], th + 0.5 * h * k1[2], v + 0.5 * h * k1[3],
                  d + 0.5 * h * k1[4], a, w, wheelbase, xp)
        k3 = _rhs(x + 0.5 * h * k2[0], y + 0.5 * h * k2[1], th + 0.5 * h * k2[2], v + 0.5 * h * k2[3],
                  d + 0.5 * h * k2[4], a, w, wheelbase, xp)
        k4 = _rhs(x + h * k3[0], y + h * k3[1], th + h * k3[2], v + h * k3[3], d + h * k3[4], a, w, wheelbase, xp)
        x = x + h / 6.0 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        y = y + h / 6.0 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        th = th + h / 6.0 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        v = v + h / 6.0 * (k1[3] + 2 * k2[3] + 2 * k3[3] + k4[3])
        d = d + h / 6.0 * (k1[4] + 2 * k2[4] + 2 * k3[4] + k4[4])
    return x, y, th, v, d


# plain-float backend for the plant: math is ~10x faster than numpy on scalars
_FLOAT = Backend("float", math.sin, math.cos, math.tan, math.atan, math.sqrt, math.exp, min, max, math.tanh)


def _rk4_float(z: tuple[float, float, float, float, float], a: float, w: float, dt: float, substeps: int,
               wheelbase: float) -> tuple[float, float, float, float, float]:
    """:func:`rk4` on plain floats with :mod:`math` (the ``_FLOAT`` backend), written out: the same
    operations in the same order (so the same results, ``tests/unit/test_model.py``), without the
    backend's indirections (the plant model runs several times per AVP per tick)."""
    h = dt / substeps
    x, y, th, v, d = z
    cos, sin, tan = math.cos, math.sin, math.tan
    hh = 0.5 * h
    for _ in range(substeps):
        k1x, k1y, k1t = v * cos(th), v * sin(th), v * tan(d) / wheelbase
        th2, v2, d2 = th + hh * k1t, v + hh * a, d + hh * w
        k2x, k2y, k2t = v2 * cos(th2), v2 * sin(th2), v2 * tan(d2) / wheelbase
        th3, v3, d3 = th + hh * k2t, v + hh * a, d + hh * w
        k3x, k3y, k3t = v3 * cos(th3), v3 * sin(th3), v3 * tan(d3) / wheelbase
        th4, v4, d4 = th + h * k3t, v + h * a, d + h * w
        k4x, k4y, k4t = v4 * cos(th4), v4 * sin(th4), v4 * tan(d4) / wheelbase
        h6 = h / 6.0
        x = x + h6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        y = y + h6 * (k1y + 2 * k2y + 2 * k3y + k4y)
        th = th + h6 * (k1t + 2 * k2t + 2 * k3t + k4t)
        v = v + h6 * (a + 2 * a + 2 * a + a)
        d = d + h6 * (w + 2 * w + 2 * w + w)
    return x, y, th, v, d


DEFAULT_SUBSTEPS = 2


def step_model(state: VehicleState, a: float, w_delta: float, ts: float, vehicle: VehicleConfig,
               substeps: int = DEFAULT_SUBSTEPS) -> VehicleState:
    """Advance the plant by ``ts`` seconds with constant (a, w_δ); δ saturates at ±max_steer.

    Returns the new state with ``a`` set to the applied acceleration (for the next jerk bound).
    The heading is not wrapped (it stays continuous); wrap it where a [-π, π) angle is needed.
    """
    lim = vehicle.max_steer
    z = (float(state.x), float(state.y), float(state.theta), float(state.v),
         min(max(float(state.delta), -lim), lim))
    a = float(a)
    w = float(w_delta)
    d0 = z[4]
    # instant at which δ reaches the rack stop, if it does within the step
    t_sat = ts
    if w > 0.0 and d0 + w * ts > lim:
        t_sat = (lim - d0) / w
    elif w < 0.0 and d0 + w * ts < -lim:
        t_sat = (-lim - d0) / w
    if t_sat >= ts:
        z = _rk4_float(z, a, w, ts, substeps, vehicle.wheelbase)
    else:
        n1 = max(1, round(substeps * t_sat / ts))
        if t_sat > 0.0:
            z = _rk4_float(z, a, w, t_sat, n1, vehicle.wheelbase)
        z = (z[0], z[1], z[2], z[3], math.copysign(lim, w))
        z = _rk4_float(z, a, 0.0, ts - t_sat, max(1, substeps - n1 + 1), vehicle.wheelbase)
    return VehicleState(x=z[0], y=z[1], theta=z[2], v=z[3], delta=min(max(z[4], -lim), lim), a=a)


def casadi_step(vehicle: VehicleConfig, ts: float, substeps: int = DEFAULT_SUBSTEPS) -> ca.Function:
    """CasADi twin of the plant (without δ saturation): ``F(z[5], u[2]) -> z_next[5]``."""
    z = ca.SX.sym("z", NX)
    u = ca.SX.sym("u", NU)
    nxt = rk4((z[0], z[1], z[2], z[3], z[4]), u[0], u[1], ts, substeps, vehicle.wheelbase, CA)
    return ca.Function("f_step", [z, u], [ca.vertcat(*nxt)], ["z", "u"], ["z_next"])


def state_array(state: VehicleState) -> np.ndarray:
    """(5,) array [x, y, θ, v, δ] of a :class:`VehicleState`."""
    return np.array([state.x, state.y, state.theta, state.v, state.delta], dtype=float)
