"""netreader._fillet: curved lanes' polylines rounded at their vertices (nodes drivable at the lane's curvature)."""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.infrastructure.netreader import _fillet


def _turn_rates(p: np.ndarray) -> np.ndarray:
    d = np.diff(p, axis=0)
    h = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    ds = 0.5 * (np.hypot(*d[:-1].T) + np.hypot(*d[1:].T))
    return np.abs(np.diff(h)) / ds


def test_an_arc_drawn_with_11_degree_kinks_becomes_that_arc() -> None:
    r = 21.6
    ts = np.linspace(0.0, math.pi / 2, 9)  # SUMO's roundabout lane: 11.25° kinks every 4.2 m
    poly = np.column_stack([r * np.cos(ts), r * np.sin(ts)])
    f = _fillet(poly, 0.8)
    assert np.allclose(f[0], poly[0]) and np.allclose(f[-1], poly[-1])
    # the end headings are the polyline's
    for a, b, c, d in ((f[0], f[1], poly[0], poly[1]), (f[-2], f[-1], poly[-2], poly[-1])):
        ha, hb = math.atan2(*(b - a)[::-1]), math.atan2(*(d - c)[::-1])
        assert abs(ha - hb) < 1e-6
    # curvature of the rounded line: the arc's (within 5 %), nowhere a kink
    assert float(np.max(_turn_rates(f))) < 1.05 / (r * math.cos(math.radians(11.25 / 2)))
    assert float(np.max(np.hypot(*f.T))) <= r + 1e-9 and float(np.min(np.hypot(*f.T))) > r - 0.2


def test_a_sharp_corner_is_cut_by_at_most_max_dev() -> None:
    poly = np.array([(0.0, 0.0), (30.0, 0.0), (30.0 + 30 * math.cos(math.pi / 4), 30 * math.sin(math.pi / 4))])
    f = _fillet(poly, 0.8)
    corner = np.min(np.hypot(f[:, 0] - 30.0, f[:, 1]))
    assert 0.8 - 1e-9 <= corner < 0.82  # limited by the cut, not the room (points 0.25 m apart)
    radius = 0.8 / (1.0 / math.cos(math.pi / 8) - 1.0)
    assert abs(1.0 / float(np.max(_turn_rates(f))) - radius) < 0.05 * radius
    # straight polylines and two-point lanes are unchanged
    assert np.array_equal(_fillet(poly[:2], 0.8), poly[:2])
    line = np.array([(0.0, 0.0), (5.0, 0.0), (9.0, 0.0)])
    assert np.allclose(_fillet(line, 0.8), line)
