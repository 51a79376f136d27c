"""Batched perception (avp_sumo/behaviour/batch_sensing.py) against the per-ego SensorModel.perceive.

Bit-identical is required: same visible objects, sensor masks, indices (in the snapshot without
the ego) and the same noise / dropout draws, for many egos in one pass, some of them vehicles of
the snapshot and some not, with more egos than one occlusion call takes (22).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.batch_sensing import perceive_batch, within_reach_batch
from avp_sumo.behaviour.sensing import SensorModel
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.spatial import SnapshotGrid
from avp_sumo.world import WorldSnapshot
from tests.unit.test_sensing_reference import CONFIGS, assert_same_perception

VEH = VehicleConfig()


def _lot(rng: np.random.Generator, n_parked: int, n_moving: int) -> WorldSnapshot:
    """A lot: rows of axis-aligned parked cars (rays along bay edges) plus cars driving anywhere."""
    xs = np.round(rng.uniform(-120, 120, n_parked) / 2.5) * 2.5
    ys = np.round(rng.uniform(-120, 120, n_parked) / 8.0) * 8.0
    hs = np.where(rng.random(n_parked) < 0.5, math.pi / 2, -math.pi / 2)
    x = np.concatenate([xs, rng.uniform(-130, 130, n_moving)])
    y = np.concatenate([ys, rng.uniform(-130, 130, n_moving)])
    h = np.concatenate([hs, rng.uniform(-math.pi, math.pi, n_moving)])
    n = x.size
    length = np.concatenate([np.full(n_parked, 4.5), rng.uniform(0.5, 6.0, n_moving)])
    width = np.concatenate([np.full(n_parked, 1.8), rng.uniform(0.5, 2.5, n_moving)])
    speed = np.concatenate([np.zeros(n_parked), rng.uniform(-2, 5, n_moving)])
    parked = np.concatenate([np.ones(n_parked, dtype=bool), np.zeros(n_moving, dtype=bool)])
    return WorldSnapshot(3.0, tuple(f"v{i:04d}" for i in range(n)), x, y, h, length, width, speed, parked)


def _egos(rng: np.random.Generator, world: WorldSnapshot, n_in: int, n_out: int):
    """Egos that are rows of ``world`` (their rear axle from the footprint centre) and egos that are not."""
    rows = rng.choice(len(world), size=n_in, replace=False)
    egos, own = [], []
    for i in rows.tolist():
        th = float(world.heading[i])
        c = VEH.rear_to_centre
        egos.append(VehicleState(float(world.x[i]) - c * math.cos(th), float(world.y[i]) - c * math.sin(th), th,
                                 float(world.speed[i])))
        own.append(i)
    for _ in range(n_out):
        egos.append(VehicleState(float(rng.uniform(-140, 140)), float(rng.uniform(-140, 140)),
                                 float(rng.choice([0.0, math.pi / 2, -math.pi, 0.3])), 1.0))
        own.append(None)
    return egos, own


@pytest.mark.parametrize("ci", range(len(CONFIGS)))
@pytest.mark.parametrize("seed", [0, 1])
def test_batched_perception_is_bit_identical_to_per_ego(ci: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    world = _lot(rng, 300, 60)
    egos, own = _egos(rng, world, 40, 10)
    cfg = CONFIGS[ci]
    single = [SensorModel(cfg, VEH) for _ in egos]
    batched = [SensorModel(cfg, VEH) for _ in egos]
    grid = SnapshotGrid(world.x, world.y)
    seen = 0
    for _ in range(2):  # twice: the noise / dropout streams must stay in step
        got = perceive_batch(batched, egos, world, own, grid)
        for m, ego, o, p in zip(single, egos, own, got, strict=True):
            w = world if o is None else world.without(world.ids[o])
            assert_same_perception(p, m.perceive(ego, w))
            seen += len(p)
    assert seen > 100  # the case is not vacuous


def test_mixed_configurations_and_empty_world() -> None:
    rng = np.random.default_rng(5)
    world = _lot(rng, 80, 20)
    egos, own = _egos(rng, world, 6, 2)
    cfgs = [CONFIGS[k % len(CONFIGS)] for k in range(len(egos))]
    single = [SensorModel(c, VEH) for c in cfgs]
    got = perceive_batch([SensorModel(c, VEH) for c in cfgs], egos, world, own)
    for m, ego, o, p in zip(single, egos, own, got, strict=True):
        assert_same_perception(p, m.perceive(ego, world.without(world.ids[o]) if o is not None else world))
    empty = WorldSnapshot.empty(1.0)
    assert [len(p) for p in perceive_batch(single[:2], egos[:2], empty, [None, None])] == [0, 0]


def test_a_prepared_perception_is_used_once_and_only_for_its_own_call() -> None:
    rng = np.random.default_rng(8)
    world = _lot(rng, 60, 10)
    egos, own = _egos(rng, world, 2, 0)
    m = SensorModel(CONFIGS[0], VEH)
    w0 = world.without(world.ids[own[0]])
    fake = perceive_batch([SensorModel(CONFIGS[0], VEH)], [egos[1]], world, [own[1]])[0]
    m.prepare(egos[0], w0, fake)
    assert m.perceive(egos[0], w0) is fake
    assert_same_perception(m.perceive(egos[0], w0), SensorModel(CONFIGS[0], VEH).perceive(egos[0], w0))
    m.prepare(egos[0], w0, fake)
    other = world.without(world.ids[own[0]])  # an equal snapshot, but not the object it was prepared for
    assert m.perceive(egos[0], other) is not fake
    assert m.perceive(egos[0], w0) is not fake  # dropped by the call it did not match


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_within_reach_of_all_egos_in_one_pass_equals_the_per_ego_answer(seed: int) -> None:
    rng = np.random.default_rng(seed)
    world = _lot(rng, 40, 8)
    # egos in the lot, out of it and far from everything (both answers occur), two vehicle sizes
    egos, own = _egos(rng, world, 15, 15)
    egos += [VehicleState(500.0, 500.0, 0.3), VehicleState(-300.0, 40.0, 2.0)]
    own += [None, None]
    models = [SensorModel(CONFIGS[k % len(CONFIGS)], VEH if k % 3 else VehicleConfig(width=2.2))
              for k in range(len(egos))]
    got = within_reach_batch(models, egos, world, own)
    want = [m.anything_within_reach(e, world if i is None else world.without(world.ids[i]))
            for m, e, i in zip(models, egos, own, strict=True)]
    assert got == want
    assert True in got and False in got
    one = world.select(np.arange(len(world)) == int(own[0]))  # the ego is the only object: nothing near
    assert within_reach_batch(models[:1], egos[:1], one, [0]) == [False]
    assert within_reach_batch([], [], world, []) == []


def test_a_prepared_reach_is_used_once_and_only_for_its_own_call() -> None:
    rng = np.random.default_rng(8)
    world = _lot(rng, 60, 10)
    egos, own = _egos(rng, world, 1, 0)
    m = SensorModel(CONFIGS[0], VEH)
    w0 = world.without(world.ids[own[0]])
    truth = m.anything_within_reach(egos[0], w0)
    m.prepare_reach(egos[0], w0, not truth)
    assert m.anything_within_reach(egos[0], w0) is (not truth)
    assert m.anything_within_reach(egos[0], w0) is truth  # only once
    m.prepare_reach(egos[0], w0, not truth)
    assert m.anything_within_reach(egos[0], world.without(world.ids[own[0]])) is truth  # another object
    assert m.anything_within_reach(egos[0], w0) is truth  # dropped by the call it did not match
