"""Swept-footprint collision check between control instants (avp_sumo.safety)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from avp_sumo.metrics import clearances_pairs
from avp_sumo.safety import swept_contacts

L, W = 4.5, 1.8


def one(e0, e1, o0, o1, m=1, **kw):
    """Pair of one ego moving linearly e0 -> e1 (x, y, h) in m steps and one other o0 -> o1."""
    f = np.linspace(0.0, 1.0, m + 1)
    dh = (e1[2] - e0[2] + math.pi) % (2 * math.pi) - math.pi
    ex = (e0[0] + (e1[0] - e0[0]) * f)[None]
    ey = (e0[1] + (e1[1] - e0[1]) * f)[None]
    eh = (e0[2] + dh * f)[None]
    a = lambda v: np.array([float(v)])  # noqa: E731
    return swept_contacts(ex, ey, eh, a(L), a(W), a(o0[0]), a(o0[1]), a(o0[2]), a(o1[0]), a(o1[1]), a(o1[2]),
                          a(L), a(W), **kw)


def dense(e0, e1, o0, o1, n=2000):
    """Smallest clearance over n + 1 instants (brute-force reference, one vectorised call)."""
    f = np.linspace(0.0, 1.0, n + 1)
    dh_e = (e1[2] - e0[2] + math.pi) % (2 * math.pi) - math.pi
    dh_o = (o1[2] - o0[2] + math.pi) % (2 * math.pi) - math.pi
    c, s = np.cos(e0[2] + f * dh_e), np.sin(e0[2] + f * dh_e)
    x, y = e0[0] + f * (e1[0] - e0[0]), e0[1] + f * (e1[1] - e0[1])
    u = np.array([1.0, -1.0, -1.0, 1.0])[:, None] * (0.5 * L)
    v = np.array([1.0, 1.0, -1.0, -1.0])[:, None] * (0.5 * W)
    fx, fy = x + c * u - s * v, y + s * u + c * v
    d = clearances_pairs(fx, fy, o0[0] + f * (o1[0] - o0[0]), o0[1] + f * (o1[1] - o0[1]), o0[2] + f * dh_o,
                         np.full(n + 1, L), np.full(n + 1, W))
    return float(d.min())


def test_cars_passing_through_each_other_between_instants_are_a_contact() -> None:
    # head-on in one lane at 15 km/h each: 0.5 s apart they have swapped sides without ever overlapping at an instant
    e0, e1 = (0.0, 0.0, 0.0), (6.0, 0.0, 0.0)
    o0, o1 = (6.0, 0.0, math.pi), (0.0, 0.0, math.pi)
    assert dense(e0, e0, o0, o0, 1) > 1.0 and dense(e1, e1, o1, o1, 1) > 1.0  # apart at both instants
    r = one(e0, e1, o0, o1)
    assert r.contact[0] and 0.0 <= r.tau[0] <= 0.5
    # side by side in adjacent lanes: no contact, clearance 1.4 m
    r = one(e0, e1, (6.0, 3.2, math.pi), (0.0, 3.2, math.pi))
    assert not r.contact[0] and abs(r.min_clearance[0] - 1.4) < 1e-6


def test_standing_pair_equals_the_instant_check() -> None:
    for gap in (0.5, 0.01, 0.0, -0.3):
        e = (0.0, 0.0, 0.0)
        o = (L + gap, 0.0, 0.0)
        r = one(e, e, o, o)
        assert r.contact[0] == (gap <= 0.0)


def test_margin_counts_near_misses() -> None:
    e = (0.0, 0.0, 0.0)
    o = (L + 0.004, 0.0, 0.0)
    assert not one(e, e, o, o).contact[0]
    assert one(e, e, o, o, margin=0.005).contact[0]


def test_vectorised_over_pairs_and_sub_poses() -> None:
    # three pairs at once, the ego driving a quarter circle in 8 sub-poses
    m = 8
    th = np.linspace(0.0, math.pi / 2, m + 1)
    R = 6.0
    ex, ey, eh = R * np.sin(th), R - R * np.cos(th), th
    E = lambda a: np.repeat(a[None], 3, axis=0)  # noqa: E731
    ox = np.array([R, 20.0, 3.0])
    oy = np.array([R - 0.5, 20.0, 3.0])  # on the arc's end / far away / inside the turn
    oh = np.array([math.pi / 2, 0.0, 0.0])
    r = swept_contacts(E(ex), E(ey), E(eh), np.full(3, L), np.full(3, W), ox, oy, oh, ox, oy, oh,
                       np.full(3, L), np.full(3, W))
    assert r.contact.tolist() == [True, False, True]


coord = st.floats(-8.0, 8.0)
ang = st.floats(-math.pi, math.pi)


@settings(max_examples=150, deadline=None)
@given(coord, coord, ang, coord, coord, ang, coord, coord, ang, coord, coord, ang)
def test_agrees_with_dense_sampling(ax, ay, ah, bx, by, bh, cx, cy, ch, dx, dy, dh) -> None:
    e0, e1, o0, o1 = (ax, ay, ah), (bx, by, bh), (cx, cy, ch), (dx, dy, dh)
    r = one(e0, e1, o0, o1, tol=1e-3)
    ref = dense(e0, e1, o0, o1)
    if ref <= 0.0:
        assert r.contact[0]  # sound: never misses a contact dense sampling finds
    if r.contact[0]:
        # and conservative by little: dense sampling comes within the resolution of the sampling
        step = (math.hypot(bx - ax, by - ay) + math.hypot(dx - cx, dy - cy) + 2 * math.pi * math.hypot(L, W)) / 2000
        assert ref <= 1e-3 + step


def test_pre_filter_leaves_out_only_pairs_without_contact_and_the_rest_is_unchanged() -> None:
    """swept_apart (the orchestrator's pre-filter) never drops a pair that swept_contacts finds in contact,
    and swept_contacts on the kept pairs gives those pairs' results bit for bit (each pair on its own data)."""
    rng = np.random.default_rng(7)
    n, m = 4000, 5
    # ego: a short arc of up to 2 m and 0.4 rad; the other: parked nearby or moving up to 3 m, any size
    x0, y0, h0 = rng.uniform(-3, 3, n), rng.uniform(-3, 3, n), rng.uniform(-math.pi, math.pi, n)
    f = np.linspace(0.0, 1.0, m + 1)
    ds, dth = rng.uniform(-2, 2, n), rng.uniform(-0.4, 0.4, n)
    eh = h0[:, None] + dth[:, None] * f
    ex = x0[:, None] + ds[:, None] * f * np.cos(eh)
    ey = y0[:, None] + ds[:, None] * f * np.sin(eh)
    r = rng.uniform(0.0, 9.0, n)
    a = rng.uniform(-math.pi, math.pi, n)
    ox0, oy0, oh0 = r * np.cos(a), r * np.sin(a), rng.uniform(-math.pi, math.pi, n)
    mov = rng.uniform(size=n) < 0.5
    ox1 = ox0 + mov * rng.uniform(-3, 3, n)
    oy1 = oy0 + mov * rng.uniform(-3, 3, n)
    oh1 = oh0 + mov * rng.uniform(-0.5, 0.5, n)
    olen, owid = rng.uniform(0.5, 6.0, n), rng.uniform(0.5, 2.5, n)
    args = (ex, ey, eh, np.full(n, L), np.full(n, W), ox0, oy0, oh0, ox1, oy1, oh1, olen, owid)
    from avp_sumo.safety import swept_apart

    for margin in (0.0, 0.3):
        apart = swept_apart(*args, margin=margin)
        full = swept_contacts(*args, margin=margin)
        assert not (apart & full.contact).any()
        assert 0.2 < apart.mean() < 0.95 and full.contact.sum() > 100  # both kinds are well represented
        keep = (~apart).nonzero()[0]
        sub = swept_contacts(*(v[keep] for v in args), margin=margin)
        assert np.array_equal(sub.contact, full.contact[keep])
        assert np.array_equal(sub.tau, full.tau[keep], equal_nan=True)
        assert np.array_equal(sub.min_clearance, full.min_clearance[keep])
        # near misses just outside the margin are kept for the exact search
        assert (~apart & ~full.contact & (full.min_clearance < margin + 0.05)).any()
