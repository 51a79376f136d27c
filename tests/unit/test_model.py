"""Kinematic single-track model: accuracy of the RK4 discretisation, δ saturation, CasADi twin."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.control.model import casadi_step, state_array, step_model

VEH = VehicleConfig()
TS = 0.5


def _fine(state: VehicleState, a: float, w: float, ts: float, n: int = 20000) -> np.ndarray:
    """Explicit Euler with tiny steps and δ clipped at the rack stop: the reference solution."""
    x, y, th, v, d = state_array(state)
    h = ts / n
    for _ in range(n):
        x += h * v * math.cos(th)
        y += h * v * math.sin(th)
        th += h * v * math.tan(d) / VEH.wheelbase
        v += h * a
        d = min(max(d + h * w, -VEH.max_steer), VEH.max_steer)
    return np.array([x, y, th, v, d])


def test_straight_constant_speed_is_exact() -> None:
    s = step_model(VehicleState(1.0, 2.0, 0.3, v=3.0), 0.0, 0.0, TS, VEH)
    assert s.x == pytest.approx(1.0 + 1.5 * math.cos(0.3), abs=1e-12)
    assert s.y == pytest.approx(2.0 + 1.5 * math.sin(0.3), abs=1e-12)
    assert s.theta == pytest.approx(0.3, abs=1e-15)


def test_constant_steering_follows_the_circle() -> None:
    d = 0.3
    r = VEH.wheelbase / math.tan(d)
    s = step_model(VehicleState(0.0, 0.0, 0.0, v=2.0, delta=d), 0.0, 0.0, TS, VEH)
    phi = 2.0 * TS / r
    assert s.theta == pytest.approx(phi, abs=1e-12)
    assert s.x == pytest.approx(r * math.sin(phi), abs=1e-5)
    assert s.y == pytest.approx(r * (1.0 - math.cos(phi)), abs=1e-5)


@pytest.mark.parametrize(("v", "a", "d", "w"), [(4.0, -2.0, 0.1, 0.4), (0.5, 1.5, -0.2, -0.43), (-1.5, 0.5, 0.3, -0.3)])
def test_rk4_matches_a_fine_integration(v: float, a: float, d: float, w: float) -> None:
    st = VehicleState(0.0, 0.0, 0.5, v=v, delta=d)
    s = state_array(step_model(st, a, w, TS, VEH))
    ref = _fine(st, a, w, TS)
    assert np.max(np.abs(s[:2] - ref[:2])) < 2e-4  # m (the Euler reference itself is off by ~1e-4)
    assert abs(s[2] - ref[2]) < 1e-4
    assert s[3] == pytest.approx(v + a * TS, abs=1e-12)
    assert s[4] == pytest.approx(d + w * TS, abs=1e-12)


def test_steering_saturates_at_the_rack_stop() -> None:
    st = VehicleState(0.0, 0.0, 0.0, v=3.0, delta=VEH.max_steer - 0.05)
    s = step_model(st, 0.0, VEH.steer_rate_max, TS, VEH)
    assert s.delta == pytest.approx(VEH.max_steer, abs=1e-15)
    ref = _fine(st, 0.0, VEH.steer_rate_max, TS)
    assert abs(s.theta - ref[2]) < 1e-4
    assert math.hypot(s.x - ref[0], s.y - ref[1]) < 2e-4
    s2 = step_model(VehicleState(0.0, 0.0, 0.0, v=3.0, delta=-VEH.max_steer + 0.01), 0.0, -1.0, TS, VEH)
    assert s2.delta == pytest.approx(-VEH.max_steer, abs=1e-15)


def test_applied_acceleration_is_kept_for_the_jerk_bound() -> None:
    assert step_model(VehicleState(0.0, 0.0, 0.0, v=1.0, a=0.3), -0.7, 0.0, TS, VEH).a == -0.7


def test_casadi_twin_agrees_with_the_plant() -> None:
    f = casadi_step(VEH, TS)
    rng = np.random.default_rng(3)
    for _ in range(20):
        z = np.array([*rng.uniform(-5, 5, 2), rng.uniform(-3, 3), rng.uniform(-1.9, 4.1), rng.uniform(-0.2, 0.2)])
        a, w = rng.uniform(-2.5, 1.5), rng.uniform(-0.4, 0.4)
        plant = state_array(step_model(VehicleState(*z), a, w, TS, VEH))
        twin = np.asarray(f(z, [a, w])).ravel()
        assert np.max(np.abs(plant - twin)) < 1e-12


def test_the_written_out_float_rk4_is_the_generic_one_bit_for_bit() -> None:
    # step_model's plant integration (_rk4_float) against rk4 on the math backend, random states and
    # inputs (steering at and beyond the rack stop, reversing, zero speed), 1-3 substeps
    from avp_sumo.control.model import _FLOAT, _rk4_float, rk4

    rng = np.random.default_rng(12)
    for _ in range(3000):
        z = (float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100)), float(rng.uniform(-7, 7)),
             float(rng.choice([0.0, rng.uniform(-3, 5)])), float(rng.uniform(-0.7, 0.7)))
        a, w = float(rng.uniform(-4, 3)), float(rng.choice([0.0, rng.uniform(-0.6, 0.6)]))
        dt, n, wb = float(rng.uniform(0.01, 0.6)), int(rng.integers(1, 4)), float(rng.uniform(2.3, 3.2))
        assert _rk4_float(z, a, w, dt, n, wb) == rk4(z, a, w, dt, n, wb, _FLOAT)
