"""APFs: the numpy and CasADi forms agree, and each potential has the documented shape."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from avp_sumo.control import potentials as apf
from avp_sumo.control.model import CA, NP

RNG = np.random.default_rng(7)


def _both(fn, n_args: int, samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # noqa: ANN001
    syms = [ca.SX.sym(f"a{i}") for i in range(n_args)]
    f = ca.Function("f", syms, [fn(*syms, CA)])
    num = np.array([fn(*row, NP) for row in samples], dtype=float)
    sym = np.array([float(f(*row)) for row in samples])
    return num, sym


CASES = {
    "lane_offset": (lambda px, py, rx, ry, rth, rk, xp: apf.lane_offset(px, py, rx, ry, rth, rk, xp), 6,
                    lambda n: np.column_stack([RNG.uniform(-10, 10, (n, 4)), RNG.uniform(-4, 4, n),
                                               RNG.uniform(-0.17, 0.17, n)])),
    "p_lane": (lambda e, b, xp: apf.p_lane(e, b, 4.0, xp), 2,
               lambda n: np.column_stack([RNG.uniform(-2, 2, n), RNG.uniform(0.2, 2, n)])),
    "p_obstacle": (lambda px, py, ox, oy, oh, su, sw, xp: apf.p_obstacle(
        apf.obstacle_rho(px, py, ox, oy, oh, su, sw, 4, xp), 6.0, xp), 7,
        lambda n: np.column_stack([RNG.uniform(-8, 8, (n, 4)), RNG.uniform(-4, 4, n), RNG.uniform(1, 4, (n, 2))])),
    "p_acc": (lambda g, v, xp: apf.p_acc(g, v, 3.0, 1.0, 2.0, 6.0, xp), 2,
              lambda n: np.column_stack([RNG.uniform(0, 30, n), RNG.uniform(0, 4, n)])),
    "p_acc_close": (lambda g, v, xp: apf.p_acc_close(g, v, 3.0, 1.0, 2.0, 3.0, xp), 2,
                    lambda n: np.column_stack([RNG.uniform(0, 30, n), RNG.uniform(0, 4, n)])),
    "acc_fade": (lambda g, v, xp: apf.acc_fade(g, v, 3.0, 1.0, 3.0, 1.0, xp), 2,
                 lambda n: np.column_stack([RNG.uniform(0, 30, n), RNG.uniform(0, 4, n)])),
    "p_sink": (lambda s, xp: apf.p_sink(s, 5.0), 1, lambda n: RNG.uniform(-10, 50, (n, 1))),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_numpy_and_casadi_forms_agree(name: str) -> None:
    fn, n_args, gen = CASES[name]
    num, sym = _both(fn, n_args, gen(200))
    assert np.all(np.isfinite(num))
    assert np.max(np.abs(num - sym)) <= 1e-9 * max(1.0, np.max(np.abs(num)))


def test_lane_offset_is_exact_on_lines_and_arcs() -> None:
    # straight path along +x: offset = y, whatever the longitudinal position
    assert apf.lane_offset(7.0, 0.4, 0.0, 0.0, 0.0, 0.0) == pytest.approx(0.4, abs=1e-12)
    # left arc of radius 8 starting at the origin heading east, centre (0, 8)
    r, k = 8.0, 1.0 / 8.0
    for phi in (0.0, 0.3, 1.0):
        for e in (-0.5, 0.2, 0.9):
            px, py = (r - e) * math.sin(phi), 8.0 - (r - e) * math.cos(phi)
            assert apf.lane_offset(px, py, 0.0, 0.0, 0.0, k) == pytest.approx(e, abs=1e-9)
    # a right arc (negative curvature) and a rotated frame
    px, py = 8.3 * math.sin(0.5), -8.0 + 8.3 * math.cos(0.5)
    assert apf.lane_offset(px, py, 0.0, 0.0, 0.0, -1.0 / 8.0) == pytest.approx(0.3, abs=1e-9)
    assert apf.lane_offset(-0.5, 3.0, 0.0, 0.0, math.pi / 2, 0.0) == pytest.approx(0.5, abs=1e-12)


def test_lane_potential_is_a_well_with_walls() -> None:
    e = np.linspace(-1.2, 1.2, 241)
    p = apf.p_lane(e, 0.85, 4.0)
    assert apf.p_lane(0.0, 0.85, 4.0) == 0.0
    assert np.allclose(p, -p[::-1])  # odd residual, even cost
    assert np.all(np.diff(p) > 0)
    assert apf.p_lane(0.85, 0.85, 4.0) == pytest.approx(5.0)
    # near the centre it behaves like r; at the border 5x steeper than the linear well
    assert apf.p_lane(0.085, 0.85, 4.0) == pytest.approx(0.1, rel=1e-3)


def test_obstacle_potential_follows_the_footprint_and_heading() -> None:
    # obstacle at (10, 5), heading 90°: its long semi-axis (3) points north
    su, sw = 3.0, 1.5
    for px, py in ((10.0, 8.0), (10.0, 2.0), (11.5, 5.0), (8.5, 5.0)):
        rho = apf.obstacle_rho(px, py, 10.0, 5.0, math.pi / 2, su, sw, 4)
        assert rho == pytest.approx(1.0, abs=1e-6)
        assert apf.p_obstacle(rho, 6.0) == pytest.approx(1.0, abs=1e-5)
    inside = apf.p_obstacle(apf.obstacle_rho(10.0, 5.5, 10.0, 5.0, math.pi / 2, su, sw, 4), 6.0)
    outside = apf.p_obstacle(apf.obstacle_rho(12.5, 5.0, 10.0, 5.0, math.pi / 2, su, sw, 4), 6.0)
    assert inside > 100.0 and outside < 0.05
    with pytest.raises(ValueError):
        apf.obstacle_rho(0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 1.0, 3)


def test_acc_potential_attracts_to_the_safe_gap() -> None:
    v = 2.0
    safe = 3.0 + 1.0 * v
    assert apf.p_acc(safe, v, 3.0, 1.0, 2.0, 3.0) == 0.0
    assert apf.p_acc(safe + 0.2, v, 3.0, 1.0, 2.0, 3.0) == pytest.approx(0.1, rel=1e-2)  # linear near the gap
    assert apf.p_acc(safe + 30.0, v, 3.0, 1.0, 2.0, 3.0) == pytest.approx(1.5, rel=1e-6)  # saturated far away
    assert apf.p_acc(safe - 1.0, v, 3.0, 1.0, 2.0, 3.0) < 0.0
    # speed-term fade: ~0 at the safe gap, 1/2 at e_mid, ~1 far behind
    assert apf.acc_fade(safe, v, 3.0, 1.0, 3.0, 1.0) < 0.01
    assert apf.acc_fade(safe + 3.0, v, 3.0, 1.0, 3.0, 1.0) == pytest.approx(0.5)
    assert apf.acc_fade(safe + 10.0, v, 3.0, 1.0, 3.0, 1.0) > 0.99
    assert apf.p_acc_close(safe + 4.0, v, 3.0, 1.0, 2.0, 3.0) == 0.0
    assert apf.p_acc_close(safe - 1.0, v, 3.0, 1.0, 2.0, 3.0) == pytest.approx(-1.5)
    assert apf.p_sink(10.0, 5.0) == 2.0 and apf.p_sink(-5.0, 5.0) == -1.0
