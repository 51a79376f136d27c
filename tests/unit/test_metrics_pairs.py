"""clearances_pairs (one call for many (ego, other) pairs) equals clearances pair by pair."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from avp_sumo.config import VehicleConfig
from avp_sumo.metrics import clearances, clearances_pairs, footprint

VEH = VehicleConfig()


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(1, 6), st.integers(0, 25))
def test_pairs_match_one_ego_at_a_time(seed: int, n_ego: int, n_other: int) -> None:
    rng = np.random.default_rng(seed)
    egos = [footprint(*rng.uniform(-8, 8, 2), rng.uniform(-np.pi, np.pi), VEH) for _ in range(n_ego)]
    cx, cy = rng.uniform(-10, 10, n_other), rng.uniform(-10, 10, n_other)
    h = rng.uniform(-np.pi, np.pi, n_other)
    ln, wd = rng.uniform(3.5, 5.5, n_other), rng.uniform(1.6, 2.1, n_other)
    ii = np.repeat(np.arange(n_ego), n_other)
    jj = np.tile(np.arange(n_other), n_ego)
    fp = np.array(egos)
    got = clearances_pairs(fp[ii, :, 0].T, fp[ii, :, 1].T, cx[jj], cy[jj], h[jj], ln[jj], wd[jj])
    want = np.concatenate([clearances(e, cx, cy, h, ln, wd) for e in egos]) if n_other else np.zeros(0)
    assert got.shape == want.shape
    np.testing.assert_array_equal(got == 0.0, want == 0.0)  # the same overlaps
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
