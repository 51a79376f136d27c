"""The corridor of a manoeuvring AVP: points that cover every footprint swept along the path stretch."""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.behaviour.testworld import arc, chain, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.corridor import corridor_half_width, corridor_points
from avp_sumo.metrics import footprint

VEH = VehicleConfig()


def _covered(pts: np.ndarray, hw: float, x: float, y: float, th: float) -> bool:
    corners = footprint(x, y, th, VEH)
    d = np.hypot(corners[:, None, 0] - pts[None, :, 0], corners[:, None, 1] - pts[None, :, 1]).min(axis=1)
    return bool(np.all(d <= hw))


def test_corridor_covers_every_footprint_of_a_reverse_turn_and_nothing_far_beyond() -> None:
    # a backward connection: reverse 6 m, then a reverse quarter turn of radius 6 m
    path = chain([straight(0.0, 0.0, 0.0, 6.0, direction=-1), arc(-6.0, 0.0, 0.0, 6.0, -math.pi / 2)])
    path = type(path)(path.x, path.y, path.heading, path.curvature, -np.abs(path.direction), path.s)
    hw = corridor_half_width(VEH)
    pts = corridor_points(path, 2.0, 12.0, VEH)
    assert pts.shape[1] == 2
    for s in np.linspace(2.0, 12.0, 41):
        i = int(np.searchsorted(path.s, s))
        assert _covered(pts, hw, float(path.x[i]), float(path.y[i]), float(path.heading[i])), s
    # the vehicle's own footprint at s = 0 reaches only partly into the corridor from s = 2
    assert not _covered(pts, hw, float(path.x[0]) + 3.0, float(path.y[0]), float(path.heading[0]))


def test_corridor_clips_to_the_path_and_accepts_reversed_bounds() -> None:
    path = straight(0.0, 0.0, 0.0, 10.0)
    a = corridor_points(path, 8.0, 30.0, VEH)
    b = corridor_points(path, 30.0, 8.0, VEH)
    assert np.array_equal(a, b)
    assert a[:, 0].max() <= 10.0 + VEH.rear_to_front_bumper + 1e-9


def test_the_unwrapped_headings_are_kept_per_path_and_give_the_uncached_points() -> None:
    # a loop through ±π and a straight one, asked for alternately (the per-path cache must not mix them)
    loop = chain([straight(0.0, 0.0, math.pi - 0.2, 5.0), arc(-4.9, 1.0, math.pi - 0.2, 4.0, 1.5)])
    line = straight(0.0, 0.0, 0.3, 20.0)
    for path in (loop, line, loop, line):
        got = corridor_points(path, 1.0, 15.0, VEH)
        # the same computation with np.unwrap every time
        s0, s1 = float(np.clip(1.0, path.s[0], path.s[-1])), float(np.clip(15.0, path.s[0], path.s[-1]))
        ss = np.linspace(s0, s1, max(2, int(math.ceil(s1 - s0)) + 1))
        h = np.interp(ss, path.s, np.unwrap(path.heading))
        along = np.linspace(-VEH.rear_overhang, VEH.rear_to_front_bumper, max(2, int(math.ceil(VEH.length)) + 1))
        want = np.column_stack([(np.interp(ss, path.s, path.x)[:, None] + np.cos(h)[:, None] * along).ravel(),
                                (np.interp(ss, path.s, path.y)[:, None] + np.sin(h)[:, None] * along).ravel()])
        assert np.array_equal(got, want)


def test_a_parked_cars_way_out_is_blocked_by_a_corridor_across_it() -> None:
    """bg3 (240/h seed 2) jumped from its space to its lane across the mouth of the bay avp032 was
    reversing into: the straight way out (space front → lane exit point) meets that corridor."""
    from avp_sumo.sumo.bridge import _segment_near

    seg = (93.75, 13.3, 110.25, 19.9)  # bg3's front in its space → its exit point on the lane (m)
    across = np.column_stack([np.full(10, 100.0), np.linspace(10.0, 20.0, 10)])  # reversing into a bay there
    assert _segment_near(seg, across, 1.0 + 1.0)
    assert not _segment_near(seg, across + np.array([20.0, 0.0]), 2.0)  # a bay mouth further along
    assert not _segment_near(seg, across + np.array([0.0, -12.0]), 2.0)  # the bay row behind the space
    assert not _segment_near(seg, np.zeros((0, 2)), 2.0)
