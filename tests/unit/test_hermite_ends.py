"""graph.hermite_end_curvature: the end curvatures of hermite_path's piece, without sampling it."""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.geometry import Pose
from avp_sumo.planning.graph import hermite_end_curvature, hermite_path


def test_end_curvature_equals_the_sampled_path_at_its_ends() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = Pose(float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)), float(rng.uniform(-math.pi, math.pi)))
        b = Pose(float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20)),
                 a.theta + float(rng.uniform(-0.3, 0.3)))
        p = hermite_path([a, b], 0.1)
        want = max(abs(p.curvature[0]), abs(p.curvature[-1]))
        assert math.isclose(hermite_end_curvature(a, b), want, rel_tol=1e-9, abs_tol=1e-12)
        assert hermite_end_curvature(a, b) <= float(np.max(np.abs(p.curvature))) + 1e-12


def test_lane_change_between_parallel_lanes() -> None:
    # 6 v / d² at both ends: a 3.2 m change over 5 m curves at 0.54 1/m, over 15 m at 0.08 1/m
    for u in (5.0, 10.0, 15.0):
        k = hermite_end_curvature(Pose(0.0, 0.0, 0.0), Pose(u, 3.2, 0.0))
        assert math.isclose(k, 6 * 3.2 / (u * u + 3.2 * 3.2))
    assert hermite_end_curvature(Pose(1.0, 1.0, 0.3), Pose(1.0, 1.0, 0.3)) == math.inf
