"""Property and example tests of avp_sumo.planning.dubins (and the shared curves module)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from avp_sumo.geometry import Pose
from avp_sumo.planning.curves import CurvePath, Segment
from avp_sumo.planning.dubins import DUBINS_WORDS, dubins_all, dubins_shortest
from avp_sumo.planning.path import Path

TWO_PI = 2.0 * math.pi

coord = st.floats(-60.0, 60.0, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
poses = st.builds(Pose, coord, coord, angle)
radii = st.floats(0.3, 20.0)
spacings = st.floats(0.05, 2.0)


def ang_err(a: float, b: float) -> float:
    return abs((a - b + math.pi) % TWO_PI - math.pi)


def m2p(a: float, window: float = 1e-11) -> float:
    """Angle in [0, 2π), within ``window`` below 2π counted as 0 (tighter than the solver's 1e-10)."""
    a %= TWO_PI
    return 0.0 if a > TWO_PI - window else a


def pose_err(p: Pose, q: Pose) -> float:
    return max(math.hypot(p.x - q.x, p.y - q.y), ang_err(p.theta, q.theta))


def check_sampled(curve: CurvePath, path: Path, spacing: float) -> None:
    """Everything a sampled curve must satisfy, checked against the kinematics directly."""
    r = curve.radius
    arrays = (path.x, path.y, path.heading, path.curvature, path.direction, path.s)
    assert all(np.all(np.isfinite(a)) for a in arrays)
    assert len(path) >= 2
    # exact start and end
    assert pose_err(path.start, curve.start) == 0.0
    assert pose_err(path.end, curve.end()) < 1e-12
    assert abs(path.s[-1] - curve.length) < 1e-6
    ds = np.diff(path.s)
    assert np.all(ds >= 0.0)
    assert np.all(ds <= spacing + 2e-9)  # unsampled segments < 1e-9 m
    assert np.all(np.abs(path.curvature) <= 1.0 / r + 1e-9)
    assert set(np.unique(path.direction)) <= {-1.0, 1.0}
    k = path.curvature[1:]
    # heading change between samples = curvature · Δs (curvature is dθ/ds_travel); the
    # tolerance covers unsampled segments shorter than 1e-9 m
    dth = np.diff(path.heading)
    assert np.allclose(dth, k * ds, rtol=0.0, atol=1e-8)
    # displacement = direction · chord along the mean facing heading (exact for arcs and lines)
    with np.errstate(divide="ignore", invalid="ignore"):
        chord = np.where(np.abs(k) > 0.0, 2.0 * np.sin(0.5 * np.abs(k) * ds) / np.abs(k), ds)
    mid = 0.5 * (path.heading[1:] + path.heading[:-1])
    d = path.direction[1:]
    assert np.allclose(np.diff(path.x), d * chord * np.cos(mid), rtol=0.0, atol=1e-8)
    assert np.allclose(np.diff(path.y), d * chord * np.sin(mid), rtol=0.0, atol=1e-8)
    # every boundary of a non-empty segment is a sample, with that segment's curvature/direction
    bounds = curve.poses()
    for i, seg in enumerate(curve.segments):
        if seg.length <= 1e-9:
            continue
        b = bounds[i + 1]
        # exact, except that unsampled trailing segments < 1e-9 m may move the last sample
        err = np.hypot(path.x - b.x, path.y - b.y) + np.abs(path.heading - b.theta)
        j = int(np.nonzero(err <= err.min())[0][-1])
        assert err[j] < 1e-8, f"boundary {i} of {curve.word} is not a sample"
        assert path.direction[j] == seg.direction
        assert path.curvature[j] == pytest.approx(seg.curvature(r), abs=1e-12)


def integrate(curve: CurvePath, steps: int = 400) -> Pose:
    """End pose by RK4 integration of x' = d cos θ, y' = d sin θ, θ' = κ over each segment."""
    x, y, th = curve.start.x, curve.start.y, curve.start.theta
    for seg in curve.segments:
        if seg.length == 0.0:
            continue
        h = seg.length / steps
        d, kap = seg.direction, seg.curvature(curve.radius)
        for _ in range(steps):
            # θ' is constant: the RK4 stages only differ in the heading
            t1, t2, t4 = th, th + 0.5 * h * kap, th + h * kap
            x += h * d * (math.cos(t1) + 4.0 * math.cos(t2) + math.cos(t4)) / 6.0
            y += h * d * (math.sin(t1) + 4.0 * math.sin(t2) + math.sin(t4)) / 6.0
            th = t4
    return Pose(x, y, th)


# ---------------------------------------------------------------- brute force (independent of the solver)

def brute_force_lengths(start: Pose, goal: Pose, r: float) -> dict[str, list[float]]:
    """Lengths (m) of the solutions per Dubins word, found by root search over the first arc angle.

    Works in complex numbers in the start frame at unit radius: after a first arc
    of angle t the rest of a CSC / CCC word is fixed by tangency with the goal's
    circle; the tangency residual f(t) is scanned on a grid and refined with
    brentq at sign changes. Touching (double) and near-tangent roots are left
    out, so this finds a subset of the solutions: no solver result may be longer
    than these. Its tolerances are tighter than the solver's noise floor for the
    same reason.
    """
    c, s = math.cos(start.theta), math.sin(start.theta)
    dx, dy = goal.x - start.x, goal.y - start.y
    # the solver's documented noise floor: normalised offsets below 1e-12 are exactly 0
    gx, gy = (c * dx + s * dy) / r, (-s * dx + c * dy) / r
    phi = (goal.theta - start.theta + math.pi) % TWO_PI - math.pi
    gx, gy, phi = (0.0 if abs(v) < 0.5e-12 else v for v in (gx, gy, phi))
    g = complex(gx, gy)
    out: dict[str, list[float]] = {}
    grid = np.linspace(0.0, TWO_PI, 2001)

    for word in DUBINS_WORDS:
        ka = 1.0 if word[0] == "L" else -1.0
        kc = 1.0 if word[2] == "L" else -1.0
        c1 = 1j * ka
        cg = g + 1j * kc * np.exp(1j * phi)  # centre of the goal's final circle

        def first(t: float | np.ndarray, ka: float = ka, c1: complex = c1) -> tuple:
            h = ka * t
            return c1 - 1j * ka * np.exp(1j * h), h

        if word[1] == "S":
            def f(t, kc=kc, cg=cg, first=first):
                p, h = first(t)
                return np.imag(np.exp(-1j * h) * (cg - p)) - kc

            def finish(t, kc=kc, cg=cg, first=first):
                p, h = first(t)
                u = float(np.real(np.exp(-1j * h) * (cg - p)))
                if u < 0.0:  # a straight driven backwards: not a Dubins solution
                    return None
                return t + u + m2p(kc * (phi - h))
        else:
            kb = -ka

            def f(t, kb=kb, cg=cg, first=first):
                p, h = first(t)
                c2 = p + 1j * kb * np.exp(1j * h)
                return np.abs(cg - c2) - 2.0

            def finish(t, kb=kb, kc=kc, cg=cg, first=first):
                p, h = first(t)
                c2 = p + 1j * kb * np.exp(1j * h)
                p2 = 0.5 * (c2 + cg)
                h2 = float(np.angle(1j * kb * (p2 - c2)))
                return t + m2p(kb * (h2 - h)) + m2p(kc * (phi - h2))

        fv = f(grid)
        roots = [grid[i] for i in np.nonzero(fv[:-1] == 0.0)[0]]
        for i in np.nonzero(fv[:-1] * fv[1:] < 0.0)[0]:
            roots.append(brentq(f, grid[i], grid[i + 1], xtol=1e-15, rtol=1e-15))
        lengths = []
        for t in roots:
            slope = (f(t + 1e-6) - f(t - 1e-6)) / 2e-6
            if abs(slope) < 1e-4:
                continue  # near-tangent: rounding decides whether the word exists at all
            total = finish(m2p(t, 1e-11))
            if total is not None:
                lengths.append(float(total) * r)
        out[word] = lengths
    return out


# ---------------------------------------------------------------- properties

@settings(max_examples=200, deadline=None)
@given(poses, poses, radii)
def test_all_words_reach_the_goal(start: Pose, goal: Pose, r: float) -> None:
    paths = dubins_all(start, goal, r)
    assert {"LSL", "RSR"} <= {p.word for p in paths}  # CSC with equal turns always exists
    assert len({p.word for p in paths}) == len(paths)
    for p in paths:
        assert p.word in DUBINS_WORDS
        assert [s.kind for s in p.segments] == list(p.word)
        assert all(s.direction == 1 for s in p.segments)
        assert p.length == pytest.approx(sum(s.length for s in p.segments), abs=1e-9)
        assert pose_err(p.end(), goal) < 1e-6
        # arcs are at most one full turn, the straight is non-negative
        assert all(s.length < TWO_PI * r + 1e-9 for s in p.segments if s.kind != "S")


@settings(max_examples=200, deadline=None)
@given(poses, poses, radii, spacings)
def test_shortest_samples_consistently(start: Pose, goal: Pose, r: float, spacing: float) -> None:
    p = dubins_shortest(start, goal, r)
    assert pose_err(p.end(), goal) < 1e-6
    path = p.sample(spacing)
    check_sampled(p, path, spacing)
    assert pose_err(path.end, goal) < 1e-6
    assert np.all(path.direction == 1.0)
    assert len(path.cusps()) == 0
    assert p.length >= start.distance(goal) - 1e-9


@settings(max_examples=60, deadline=None)
@given(poses, poses, radii)
def test_candidates_verified_by_numeric_integration(start: Pose, goal: Pose, r: float) -> None:
    for p in dubins_all(start, goal, r):
        assert pose_err(integrate(p), goal) < 1e-6 * max(1.0, p.length)


@settings(max_examples=60, deadline=None)
@given(poses, poses, radii)
def test_shortest_is_minimum_of_brute_force(start: Pose, goal: Pose, r: float) -> None:
    brute = brute_force_lengths(start, goal, r)
    solver = {p.word: p for p in dubins_all(start, goal, r)}
    tol = 1e-6 * max(1.0, r)
    for word in DUBINS_WORDS:
        if brute[word]:
            # the solver finds every word the brute force finds, with a solution at least as short
            assert word in solver, word
            assert solver[word].length <= min(brute[word]) + tol, word
    shortest = dubins_shortest(start, goal, r)
    assert pose_err(integrate(shortest), goal) < 1e-6 * max(1.0, shortest.length)
    assert shortest.length == pytest.approx(min(p.length for p in solver.values()), abs=1e-9)
    assert shortest.length <= min((v for lengths in brute.values() for v in lengths), default=math.inf) + tol


def test_brute_force_agrees_on_generic_queries() -> None:
    # away from degenerate poses the brute force finds the optimum too: equality
    rng = np.random.default_rng(5)
    for _ in range(40):
        a, b = rng.uniform(-15, 15, 2), rng.uniform(-15, 15, 2)
        s = Pose(float(a[0]), float(a[1]), float(rng.uniform(-4, 4)))
        g = Pose(float(b[0]), float(b[1]), float(rng.uniform(-4, 4)))
        r = float(rng.uniform(0.5, 8.0))
        best = min(v for lengths in brute_force_lengths(s, g, r).values() for v in lengths)
        assert dubins_shortest(s, g, r).length == pytest.approx(best, abs=1e-9)


# ---------------------------------------------------------------- known cases

@pytest.mark.parametrize("r", [1.0, 5.2])
def test_straight_ahead(r: float) -> None:
    start = Pose(1.0, 2.0, 0.7)
    goal = Pose(*start.to_world(13.0, 0.0), 0.7)
    p = dubins_shortest(start, goal, r)
    assert p.length == pytest.approx(13.0, abs=1e-9)
    assert [s.kind for s in p.segments if s.length > 1e-9] == ["S"]


@pytest.mark.parametrize("r", [1.0, 4.0])
def test_u_turn(r: float) -> None:
    start = Pose(0.0, 0.0, 0.0)
    p = dubins_shortest(start, Pose(0.0, 2.0 * r, math.pi), r)
    assert p.length == pytest.approx(math.pi * r, abs=1e-9)
    assert [s.kind for s in p.segments if s.length > 1e-9] == ["L"]
    q = dubins_shortest(start, Pose(0.0, -2.0 * r, math.pi), r)
    assert q.length == pytest.approx(math.pi * r, abs=1e-9)
    assert [s.kind for s in q.segments if s.length > 1e-9] == ["R"]


@pytest.mark.parametrize("r", [2.0, 5.93])
def test_quarter_turns(r: float) -> None:
    start = Pose(3.0, -1.0, math.pi / 2)  # facing north
    left = dubins_shortest(start, Pose(3.0 - r, -1.0 + r, math.pi), r)
    assert left.length == pytest.approx(0.5 * math.pi * r, abs=1e-9)
    assert [s.kind for s in left.segments if s.length > 1e-9] == ["L"]
    path = left.sample(0.25)
    assert np.allclose(path.curvature, 1.0 / r)
    right = dubins_shortest(start, Pose(3.0 + r, -1.0 + r, 0.0), r)
    assert right.length == pytest.approx(0.5 * math.pi * r, abs=1e-9)
    assert np.allclose(right.sample(0.25).curvature, -1.0 / r)


def test_goal_behind_needs_a_loop() -> None:
    # 10 m straight behind, same heading: forward-only must turn around and back (> 10 m)
    p = dubins_shortest(Pose(0.0, 0.0, 0.0), Pose(-10.0, 0.0, 0.0), 3.0)
    assert p.length > 10.0 + 2.0 * math.pi * 3.0 - 1e-6
    assert pose_err(p.end(), Pose(-10.0, 0.0, 0.0)) < 1e-9


# ---------------------------------------------------------------- degenerate inputs

def test_start_equals_goal() -> None:
    s = Pose(4.0, -2.0, 1.0)
    p = dubins_shortest(s, s, 5.0)
    assert p.length == 0.0
    path = p.sample(0.25)
    assert len(path) >= 2
    assert np.all(np.isfinite(path.x)) and np.all(np.isfinite(path.curvature))
    assert pose_err(path.end, s) == 0.0
    assert path.length == 0.0


@settings(max_examples=100, deadline=None)
@given(poses, st.floats(-1e-6, 1e-6), st.floats(-1e-6, 1e-6), st.floats(-1e-6, 1e-6), radii)
def test_very_close_poses(start: Pose, ex: float, ey: float, eth: float, r: float) -> None:
    goal = Pose(start.x + ex, start.y + ey, start.theta + eth)
    p = dubins_shortest(start, goal, r)
    assert pose_err(p.end(), goal) < 1e-6
    path = p.sample(0.25)
    check_sampled(p, path, 0.25)


def test_large_distance() -> None:
    start, goal = Pose(-4.0e4, 3.0e4, 0.3), Pose(5.0e4, -2.0e4, -2.9)
    p = dubins_shortest(start, goal, 5.0)
    assert pose_err(p.end(), goal) < 1e-6
    assert p.length == pytest.approx(start.distance(goal), rel=1e-3)
    path = p.sample(2.0)
    check_sampled(p, path, 2.0)


def test_unwrapped_heading_input() -> None:
    a = dubins_shortest(Pose(0.0, 0.0, 0.3), Pose(8.0, 3.0, 1.2), 4.0)
    b = dubins_shortest(Pose(0.0, 0.0, 0.3 + 4 * math.pi), Pose(8.0, 3.0, 1.2 - 6 * math.pi), 4.0)
    assert a.word == b.word and a.length == pytest.approx(b.length, abs=1e-9)


def test_invalid_inputs() -> None:
    s = Pose(0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        dubins_shortest(s, s, 0.0)
    with pytest.raises(ValueError):
        dubins_shortest(s, Pose(math.nan, 0.0, 0.0), 1.0)
    with pytest.raises(ValueError):
        dubins_shortest(s, Pose(1.0, 0.0, 0.0), 1.0).sample(0.0)
    with pytest.raises(ValueError):
        Segment("X", 1.0, 1)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Segment("L", -1.0, 1)
    with pytest.raises(ValueError):
        Segment("L", 1.0, 0)
