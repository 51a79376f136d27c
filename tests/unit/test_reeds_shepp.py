"""Property and example tests of avp_sumo.planning.reeds_shepp; rsplan is the (test-only) oracle."""

from __future__ import annotations

import math

import numpy as np
import pytest
import rsplan
from hypothesis import given, settings
from hypothesis import strategies as st

from avp_sumo.geometry import Pose
from avp_sumo.planning.curves import CurvePath, steering_curvature
from avp_sumo.planning.dubins import dubins_shortest
from avp_sumo.planning.path import Path
from avp_sumo.planning.reeds_shepp import reeds_shepp_all, reeds_shepp_shortest

TWO_PI = 2.0 * math.pi

coord = st.floats(-60.0, 60.0, allow_nan=False)
angle = st.floats(-10.0, 10.0, allow_nan=False)
poses = st.builds(Pose, coord, coord, angle)
radii = st.floats(0.3, 20.0)
spacings = st.floats(0.05, 2.0)
# Absolute length tolerance (m) of comparisons between solvers: near-coincident poses the
# optimal length grows like sqrt(offset), which amplifies float rounding (~1e-9 m at 1e-11 m).
LTOL = 1e-7

# The 48 words of Reeds & Shepp (1990), as sign patterns of the segment sequence.
_BASE = ["L+S+L+", "L+S+R+", "L+R-L+", "L+R-L-", "L-R-L+", "L+R+L-R-", "L+R-L-R+",
         "L+R-S-L-", "L+R-S-R-", "L-S-R-L+", "L-S-L-R+", "L+R-S-L-R+"]


def _variants(word: str) -> set[str]:
    flip = word.translate(str.maketrans("+-", "-+"))
    out = set()
    for w in (word, flip):
        out.add(w)
        out.add(w.translate(str.maketrans("LR", "RL")))
    return out


RS_WORDS = set().union(*(_variants(w) for w in _BASE))


def ang_err(a: float, b: float) -> float:
    return abs((a - b + math.pi) % TWO_PI - math.pi)


def pose_err(p: Pose, q: Pose) -> float:
    return max(math.hypot(p.x - q.x, p.y - q.y), ang_err(p.theta, q.theta))


def check_sampled(curve: CurvePath, path: Path, spacing: float) -> None:
    """Sampled curve against the kinematics: x' = d·cos θ, y' = d·sin θ, θ' = κ per travelled metre."""
    r = curve.radius
    assert all(np.all(np.isfinite(a)) for a in (path.x, path.y, path.heading, path.curvature, path.s))
    assert len(path) >= 2
    assert pose_err(path.start, curve.start) == 0.0
    assert pose_err(path.end, curve.end()) < 1e-12
    assert abs(path.s[-1] - curve.length) < 1e-6
    ds = np.diff(path.s)
    assert np.all(ds >= 0.0)
    assert np.all(ds <= spacing + 2e-9)  # unsampled segments < 1e-9 m
    assert np.all(np.abs(path.curvature) <= 1.0 / r + 1e-9)
    k = path.curvature[1:]
    assert np.allclose(np.diff(path.heading), k * ds, rtol=0.0, atol=1e-8)
    with np.errstate(divide="ignore", invalid="ignore"):
        chord = np.where(np.abs(k) > 0.0, 2.0 * np.sin(0.5 * np.abs(k) * ds) / np.abs(k), ds)
    mid = 0.5 * (path.heading[1:] + path.heading[:-1])
    d = path.direction[1:]
    assert np.allclose(np.diff(path.x), d * chord * np.cos(mid), rtol=0.0, atol=1e-8)
    assert np.allclose(np.diff(path.y), d * chord * np.sin(mid), rtol=0.0, atol=1e-8)
    # samples follow the segments: direction and curvature sign (L+/R- turn CCW, R+/L- CW)
    live = [s for s in curve.segments if s.length > 1e-9]
    changes = sum(a.direction != b.direction for a, b in zip(live, live[1:], strict=False))
    assert len(path.cusps()) == curve.cusps == changes
    bounds = curve.poses()
    for i, seg in enumerate(curve.segments):
        if seg.length <= 1e-9:
            continue
        b = bounds[i + 1]
        # exact, except that unsampled trailing segments < 1e-9 m may move the last sample
        err = np.hypot(path.x - b.x, path.y - b.y) + np.abs(path.heading - b.theta)
        j = int(np.nonzero(err <= err.min())[0][-1])
        assert err[j] < 1e-8
        assert path.direction[j] == seg.direction
        want = {"L": 1.0, "S": 0.0, "R": -1.0}[seg.kind] * seg.direction / r
        assert path.curvature[j] == pytest.approx(want, abs=1e-12)


def integrate(curve: CurvePath, steps: int = 200) -> Pose:
    """End pose by RK4 integration of x' = d cos θ, y' = d sin θ, θ' = κ over each segment."""
    x, y, th = curve.start.x, curve.start.y, curve.start.theta
    for seg in curve.segments:
        if seg.length == 0.0:
            continue
        h = seg.length / steps
        d, kap = seg.direction, seg.curvature(curve.radius)
        for _ in range(steps):
            t1, t2, t4 = th, th + 0.5 * h * kap, th + h * kap
            x += h * d * (math.cos(t1) + 4.0 * math.cos(t2) + math.cos(t4)) / 6.0
            y += h * d * (math.sin(t1) + 4.0 * math.sin(t2) + math.sin(t4)) / 6.0
            th = t4
    return Pose(x, y, th)


def rsplan_length(start: Pose, goal: Pose, r: float) -> float:
    """Shortest length by rsplan; length_tolerance=0 makes it return the true shortest."""
    p = rsplan.path((start.x, start.y, start.theta), (goal.x, goal.y, goal.theta), r, 0.0, 0.5,
                    length_tolerance=0.0)
    return float(p.total_length)


# ---------------------------------------------------------------- properties

@settings(max_examples=200, deadline=None)
@given(poses, poses, radii)
def test_all_words_reach_the_goal(start: Pose, goal: Pose, r: float) -> None:
    paths = reeds_shepp_all(start, goal, r)
    assert paths
    for p in paths:
        assert p.word in RS_WORDS, p.word
        assert "".join(s.symbol for s in p.segments) == p.word
        assert all(s.length >= 0.0 for s in p.segments)
        assert p.length == pytest.approx(sum(s.length for s in p.segments), abs=1e-9)
        assert pose_err(p.end(), goal) < 1e-6, p.word


@settings(max_examples=200, deadline=None)
@given(poses, poses, radii)
def test_shortest_matches_rsplan_and_beats_dubins(start: Pose, goal: Pose, r: float) -> None:
    p = reeds_shepp_shortest(start, goal, r)
    assert pose_err(p.end(), goal) < 1e-6
    assert pose_err(integrate(p), goal) < 1e-6 * max(1.0, p.length)
    # Equal to rsplan's shortest, or shorter: our path is verified to reach the goal above, so
    # shorter means rsplan is suboptimal (it is for tiny non-zero headings, e.g. theta = 1e-20).
    ref = rsplan_length(start, goal, r)
    assert p.length <= ref * (1.0 + 1e-6) + LTOL
    assert p.length == pytest.approx(min(q.length for q in reeds_shepp_all(start, goal, r)), abs=LTOL)
    assert p.length <= dubins_shortest(start, goal, r).length + LTOL
    assert p.length >= start.distance(goal) - 1e-9
    # symmetric: the reversed query has the same optimal length
    assert reeds_shepp_shortest(goal, start, r).length == pytest.approx(p.length, rel=1e-9, abs=LTOL)


def test_equals_rsplan_on_random_batch() -> None:
    # generic (non-degenerate) queries: the same optimum as rsplan to 1e-9 relative
    rng = np.random.default_rng(11)
    for _ in range(300):
        a, b = rng.uniform(-30, 30, 2), rng.uniform(-30, 30, 2)
        s = Pose(float(a[0]), float(a[1]), float(rng.uniform(-4, 4)))
        g = Pose(float(b[0]), float(b[1]), float(rng.uniform(-4, 4)))
        r = float(rng.uniform(0.5, 10.0))
        assert reeds_shepp_shortest(s, g, r).length == pytest.approx(rsplan_length(s, g, r), rel=1e-9)


@settings(max_examples=200, deadline=None)
@given(poses, poses, radii, spacings)
def test_shortest_samples_consistently(start: Pose, goal: Pose, r: float, spacing: float) -> None:
    p = reeds_shepp_shortest(start, goal, r)
    path = p.sample(spacing)
    check_sampled(p, path, spacing)
    assert pose_err(path.end, goal) < 1e-6


@settings(max_examples=100, deadline=None)
@given(poses, poses, radii)
def test_every_word_samples_consistently(start: Pose, goal: Pose, r: float) -> None:
    for p in reeds_shepp_all(start, goal, r):
        check_sampled(p, p.sample(0.5), 0.5)


@settings(max_examples=200, deadline=None)
@given(poses, poses, radii, st.integers(0, 3))
def test_max_cusps(start: Pose, goal: Pose, r: float, k: int) -> None:
    for p in reeds_shepp_all(start, goal, r, max_cusps=k):
        assert p.cusps <= k
    best = reeds_shepp_shortest(start, goal, r, max_cusps=k)
    assert best.cusps <= k
    assert pose_err(best.end(), goal) < 1e-6
    assert best.length >= reeds_shepp_shortest(start, goal, r).length - LTOL
    if k == 0:
        # optimal cusp-free path = better of forward-only and reverse-only Dubins
        fwd = dubins_shortest(start, goal, r).length
        rev = dubins_shortest(goal, start, r).length
        assert best.length == pytest.approx(min(fwd, rev), abs=LTOL)
    else:
        assert best.length <= reeds_shepp_shortest(start, goal, r, max_cusps=k - 1).length + LTOL


# ---------------------------------------------------------------- known cases

@pytest.mark.parametrize("r", [1.0, 5.2])
def test_straight_ahead_and_reverse(r: float) -> None:
    start = Pose(1.0, 2.0, 0.7)
    ahead = reeds_shepp_shortest(start, Pose(*start.to_world(13.0, 0.0), 0.7), r)
    tiny = reeds_shepp_shortest(Pose(0.0, 0.0, 1e-20), Pose(2.0, 0.0, 1e-20), r)  # rsplan: 3.99 at r=1
    assert tiny.length == pytest.approx(2.0, abs=1e-12)
    assert ahead.length == pytest.approx(13.0, abs=1e-9)
    assert [s.symbol for s in ahead.segments if s.length > 1e-9] == ["S+"]
    back = reeds_shepp_shortest(start, Pose(*start.to_world(-6.0, 0.0), 0.7), r)
    assert back.length == pytest.approx(6.0, abs=1e-9)
    assert [s.symbol for s in back.segments if s.length > 1e-9] == ["S-"]
    path = back.sample(0.25)
    assert np.all(path.direction == -1.0)
    assert np.allclose(path.heading, 0.7)  # facing forward while reversing
    assert np.allclose(path.curvature, 0.0)
    assert path.x[-1] < path.x[0]


def test_u_turn() -> None:
    r = 3.0
    p = reeds_shepp_shortest(Pose(0.0, 0.0, 0.0), Pose(0.0, 2.0 * r, math.pi), r)
    assert p.length == pytest.approx(math.pi * r, abs=1e-9)
    assert [s.symbol for s in p.segments if s.length > 1e-9] == ["L+"]


def test_quarter_turn_forward_and_reverse() -> None:
    r = 5.93
    start = Pose(0.0, 0.0, 0.0)
    fwd = reeds_shepp_shortest(start, Pose(r, r, 0.5 * math.pi), r)
    assert fwd.length == pytest.approx(0.5 * math.pi * r, abs=1e-9)
    assert [s.symbol for s in fwd.segments if s.length > 1e-9] == ["L+"]
    # reversing on the left circle: heading turns clockwise, curvature (dθ/ds) is −1/R
    rev = reeds_shepp_shortest(start, Pose(-r, r, -0.5 * math.pi), r)
    assert rev.length == pytest.approx(0.5 * math.pi * r, abs=1e-9)
    assert [s.symbol for s in rev.segments if s.length > 1e-9] == ["L-"]
    path = rev.sample(0.25)
    assert np.allclose(path.curvature, -1.0 / r)
    assert np.allclose(steering_curvature(path), 1.0 / r)  # wheels steered left
    assert np.all(np.diff(path.heading) < 0.0)


def test_parallel_shift_uses_cusps() -> None:
    # 1 m to the side, same heading: far shorter than any forward-only path
    start, goal = Pose(0.0, 0.0, 0.0), Pose(0.0, 1.0, 0.0)
    p = reeds_shepp_shortest(start, goal, 5.0)
    assert p.cusps >= 1
    assert p.length < 0.5 * dubins_shortest(start, goal, 5.0).length
    assert p.length == pytest.approx(rsplan_length(start, goal, 5.0), rel=1e-9)


def test_forward_only_is_dubins() -> None:
    s, g = Pose(0.0, 0.0, 0.0), Pose(-5.0, 2.0, 1.0)
    a = reeds_shepp_shortest(s, g, 4.0, forward_only=True)
    b = dubins_shortest(s, g, 4.0)
    assert a.word == b.word and a.length == b.length


def test_all_48_words_occur() -> None:
    rng = np.random.default_rng(7)
    seen: set[str] = set()
    for _ in range(3000):
        a, b = rng.uniform(-8, 8, 2), rng.uniform(-8, 8, 2)
        s = Pose(float(a[0]), float(a[1]), float(rng.uniform(-math.pi, math.pi)))
        g = Pose(float(b[0]), float(b[1]), float(rng.uniform(-math.pi, math.pi)))
        seen |= {p.word for p in reeds_shepp_all(s, g, 2.0)}
    assert seen == RS_WORDS
    assert len(RS_WORDS) == 48


# ---------------------------------------------------------------- degenerate inputs

def test_start_equals_goal() -> None:
    s = Pose(4.0, -2.0, 1.0)
    p = reeds_shepp_shortest(s, s, 5.0)
    assert p.length == 0.0
    path = p.sample(0.25)
    assert len(path) >= 2
    assert all(np.all(np.isfinite(a)) for a in (path.x, path.y, path.heading, path.curvature, path.s))
    assert pose_err(path.end, s) == 0.0


@settings(max_examples=100, deadline=None)
@given(poses, st.floats(-1e-6, 1e-6), st.floats(-1e-6, 1e-6), st.floats(-1e-6, 1e-6), radii)
def test_very_close_poses(start: Pose, ex: float, ey: float, eth: float, r: float) -> None:
    goal = Pose(start.x + ex, start.y + ey, start.theta + eth)
    p = reeds_shepp_shortest(start, goal, r)
    assert pose_err(p.end(), goal) < 1e-6
    assert p.length < 0.1  # small motions stay small with cusps allowed
    check_sampled(p, p.sample(0.25), 0.25)


def test_large_distance() -> None:
    start, goal = Pose(-4.0e4, 3.0e4, 0.3), Pose(5.0e4, -2.0e4, -2.9)
    p = reeds_shepp_shortest(start, goal, 5.0)
    assert pose_err(p.end(), goal) < 1e-6
    assert p.length <= rsplan_length(start, goal, 5.0) * (1.0 + 1e-9)
    check_sampled(p, p.sample(2.0), 2.0)


def test_invalid_inputs() -> None:
    s = Pose(0.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        reeds_shepp_shortest(s, s, -1.0)
    with pytest.raises(ValueError):
        reeds_shepp_shortest(s, Pose(0.0, math.inf, 0.0), 1.0)
    with pytest.raises(ValueError):
        reeds_shepp_shortest(s, s, 1.0, max_cusps=-1)
