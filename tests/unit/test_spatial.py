"""The grid index (avp_sumo/spatial.py): candidate pairs and the collision-check pairs."""

from __future__ import annotations

import numpy as np

from avp_sumo.config import VehicleConfig
from avp_sumo.metrics import clearances_pairs, footprint
from avp_sumo.spatial import SnapshotGrid, clearance_pairs_near, near_pairs
from avp_sumo.world import WorldSnapshot

VEH = VehicleConfig()


def test_grid_pairs_contain_every_object_within_the_radius() -> None:
    rng = np.random.default_rng(9)
    x, y = rng.uniform(-200, 300, 2000), rng.uniform(-50, 80, 2000)
    xq, yq = rng.uniform(-260, 360, 300), rng.uniform(-100, 130, 300)
    for cell, radius in ((20.0, 15.0), (7.0, 40.0), (50.0, 3.0)):
        qa, oi = SnapshotGrid(x, y, cell).pairs(xq, yq, radius)
        got = set(zip(qa.tolist(), oi.tolist(), strict=True))
        near = (np.abs(x[None, :] - xq[:, None]) <= radius) & (np.abs(y[None, :] - yq[:, None]) <= radius)
        want = set(zip(*[a.tolist() for a in near.nonzero()], strict=True))
        assert want <= got
        key = qa * 2000 + oi
        assert np.all(np.diff(key) > 0)  # sorted by query, then object, no duplicates


def test_near_pairs_equal_the_dense_box_test_of_the_collision_check() -> None:
    """The orchestrator's check: every AVP against every vehicle within a 15 m box, itself excluded."""
    rng = np.random.default_rng(3)
    n = 1500
    x, y = rng.uniform(0, 400, n), rng.uniform(0, 300, n)
    x[:50] = np.round(x[:50])  # some exactly on cell borders and at exactly 15 m
    y[:50] = 20.0 * np.round(y[:50] / 20.0)
    avp = rng.choice(n, 200, replace=False)
    xq, yq = x[avp].copy(), y[avp].copy()
    xq[:5] = x[avp[:5]] + 15.0  # boxes ending exactly on an object
    own = avp.copy()
    own[-10:] = -1  # queries that are not vehicles of the snapshot
    near = (np.abs(x[None, :] - xq[:, None]) < 15.0) & (np.abs(y[None, :] - yq[:, None]) < 15.0) \
        & (np.arange(n)[None, :] != own[:, None])
    ii, jj = near.nonzero()
    for cell in (20.0, 6.0, 100.0):
        qa, oi = near_pairs(SnapshotGrid(x, y, cell), x, y, xq, yq, 15.0, own)
        assert np.array_equal(qa, ii) and np.array_equal(oi, jj)
    assert ii.size > 200


def test_clearance_pairs_near_equal_the_orchestrators_dense_check() -> None:
    rng = np.random.default_rng(4)
    n = 600
    x, y = rng.uniform(0, 200, n), rng.uniform(0, 120, n)
    h = rng.uniform(-np.pi, np.pi, n)
    world = WorldSnapshot(0.0, tuple(f"v{i:03d}" for i in range(n)), x, y, h, np.full(n, 4.5), np.full(n, 1.8),
                          np.zeros(n), np.zeros(n, dtype=bool))
    avp = rng.choice(n, 60, replace=False)
    states = [(float(x[i]) - VEH.rear_to_centre * np.cos(h[i]), float(y[i]) - VEH.rear_to_centre * np.sin(h[i]),
               float(h[i])) for i in avp]
    xs = np.array([s[0] for s in states])
    ys = np.array([s[1] for s in states])
    fp = np.array([footprint(sx, sy, th, VEH) for sx, sy, th in states])
    ids = np.array(world.ids)
    vids = np.array([world.ids[i] for i in avp])
    near = (np.abs(world.x[None, :] - xs[:, None]) < 15.0) & (np.abs(world.y[None, :] - ys[:, None]) < 15.0) \
        & (ids[None, :] != vids[:, None])
    ii, jj = near.nonzero()
    d = clearances_pairs(fp[ii, :, 0].T, fp[ii, :, 1].T, world.x[jj], world.y[jj], world.heading[jj],
                         world.length[jj], world.width[jj])
    gi, gj, gd = clearance_pairs_near(SnapshotGrid(world.x, world.y), world, xs, ys, fp, avp.astype(np.int64))
    assert np.array_equal(gi, ii) and np.array_equal(gj, jj) and np.array_equal(gd, d)
    assert (d <= 0.0).any() and ii.size > 100  # overlaps and plenty of pairs: not vacuous
