"""Batched sensor-health expectations (avp_sumo/behaviour/batch_tracking.py) against the per-AVP code.

Bit-identical is required: the same (S, N) expectations as ``SensorHealth.expected`` after
``Tracker.predict`` for every AVP, for more AVPs than one occlusion call takes (22), AVPs without
tracks, and AVPs of different sensor configurations in one call; and a pipeline stepped with
prepared expectations gives the same tracks, outputs and health as one stepped without.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.batch_tracking import expected_batch, prepare_tracking
from avp_sumo.behaviour.config import SensorConfig, TrackingConfig
from avp_sumo.behaviour.sensing import Perception, SensorModel
from avp_sumo.behaviour.tracking import PerceptionPipeline
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState

VEH = VehicleConfig()
CONFIGS = [
    SensorConfig(),
    SensorConfig(noise_std=0.2, heading_noise_std_deg=2.0, speed_noise_std=0.1),
    SensorConfig(occlusion=False),
    SensorConfig(blind=("camera",), noise_std=0.1),
]


def _perception(rng: np.random.Generator, t: float, ego: VehicleState, n: int) -> Perception:
    """``n`` objects around ``ego``: a row of parked cars (rays along their edges) and movers, some close."""
    k = n // 2
    x = np.concatenate([ego.x + np.round(rng.uniform(-30, 30, k) / 2.5) * 2.5, ego.x + rng.uniform(-40, 40, n - k)])
    y = np.concatenate([ego.y + np.round(rng.uniform(-12, 12, k) / 6.0) * 6.0, ego.y + rng.uniform(-20, 20, n - k)])
    h = np.concatenate([np.full(k, math.pi / 2), rng.uniform(-math.pi, math.pi, n - k)])
    speed = np.concatenate([np.zeros(k), rng.uniform(-1, 4, n - k)])
    return Perception(t, ego, np.arange(n), tuple(f"o{i}" for i in range(n)), x, y, h, rng.uniform(0.5, 5.5, n),
                      rng.uniform(0.5, 2.2, n), speed, np.arange(n) < k, rng.integers(1, 16, n).astype(np.uint8))


def _pipelines(rng: np.random.Generator, n_avp: int) -> tuple[list[PerceptionPipeline], list[VehicleState]]:
    """AVPs with tracks from two updates on random scenes (some with none), at t = 1.0 s."""
    pls, egos = [], []
    for a in range(n_avp):
        cfg = CONFIGS[a % len(CONFIGS)]
        model = SensorModel(cfg, VEH)
        pl = PerceptionPipeline(TrackingConfig(), cfg, VEH, model)
        ego = VehicleState(float(rng.uniform(-100, 100)), float(rng.uniform(-100, 100)),
                           float(rng.uniform(-math.pi, math.pi)), 2.0)
        n = 0 if a % 7 == 3 else int(rng.integers(1, 40))
        for t in (0.0, 0.5):
            pl.tracker.update(t, _perception(rng, t, ego, n))
        pls.append(pl)
        egos.append(VehicleState(ego.x + float(rng.normal(0, 1)), ego.y + float(rng.normal(0, 1)),
                                 ego.theta + float(rng.normal(0, 0.2)), 2.0))
    return pls, egos


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_expectations_are_bit_identical_to_per_avp(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pls, egos = _pipelines(rng, 57)  # more than two occlusion calls' worth of AVPs, four configurations
    ranges = [SensorModel(CONFIGS[a % len(CONFIGS)], VEH).coverage for a in range(len(pls))]
    t = 1.0
    preds = [pl.tracker.predicted(t) for pl in pls]
    got = expected_batch([pl.health for pl in pls], egos, preds, [pl.tracker.h for pl in pls],
                         [pl.tracker.length for pl in pls], [pl.tracker.width for pl in pls], ranges)
    # one AVP at a time (the single-AVP path) gives the same too
    alone = [expected_batch([pl.health], [e], [p], [pl.tracker.h], [pl.tracker.length], [pl.tracker.width], [r])[0]
             for pl, e, p, r in zip(pls[:8], egos[:8], preds[:8], ranges[:8], strict=True)]
    n_hidden = 0
    for k, (pl, ego, rng_k, g) in enumerate(zip(pls, egos, ranges, got, strict=True)):
        pl.tracker.predict(t)
        want = pl.health.expected(ego, pl.tracker, rng_k)
        assert g.dtype == want.dtype and g.shape == want.shape
        assert np.array_equal(g, want)
        if k < len(alone):
            assert alone[k].shape == want.shape and np.array_equal(alone[k], want)
        if pl.health.occlusion and len(pl.tracker):
            no_occ = pl.health.visible(ego, pl.tracker.X[:, 0], pl.tracker.X[:, 1], pl.tracker.h,
                                       pl.tracker.length, pl.tracker.width, rng_k, (np.zeros(0),) * 6)
            n_hidden += int((no_occ & ~want).sum())
    assert n_hidden > 50  # the occlusion path is exercised, not only the sector tests


def test_prediction_is_that_of_predict_and_does_not_change_the_tracks() -> None:
    rng = np.random.default_rng(5)
    pls, _ = _pipelines(rng, 8)
    for pl in pls:
        tr = pl.tracker
        X0, P0 = tr.X.copy(), tr.P.copy()
        pred = tr.predicted(1.3)
        assert np.array_equal(tr.X, X0) and np.array_equal(tr.P, P0) and tr._t == 0.5
        tr.predict(1.3)
        assert np.array_equal(pred.X, tr.X) and np.array_equal(pred.P, tr.P) and np.array_equal(pred.ph, tr.ph)
        with pytest.raises(ValueError):
            tr.adopt(pred)  # made for the tracks before the predict


def _state(pl: PerceptionPipeline) -> tuple[object, ...]:
    tr, h = pl.tracker, pl.health
    return (tr.X.tobytes(), tr.P.tobytes(), tr.h.tobytes(), tr.ph.tobytes(), tuple(tr.labels), tr.missed.tobytes(),
            h.total_expected, h.total_missed, h._sums.tobytes())


def test_a_prepared_step_equals_an_unprepared_one_and_a_stale_preparation_is_ignored() -> None:
    rng = np.random.default_rng(9)
    a, egos = _pipelines(np.random.default_rng(9), 30)
    b, _ = _pipelines(np.random.default_rng(9), 30)
    for step in range(6):
        t = 1.0 + 0.5 * step
        scenes = [_perception(rng, t, e, int(rng.integers(0, 30))) for e in egos]
        ranges = [pl._nominal for pl in a]  # what a step uses for a perception without coverage
        # stale ones for some: another time (step 2), another pose (step 4): they must not be used
        prep_t = t + 0.5 if step == 2 else t
        prep_egos = [VehicleState(e.x + 0.1, e.y, e.theta) for e in egos] if step == 4 else egos
        prepare_tracking(prep_t, a, prep_egos, ranges)
        for k in range(len(a)):
            calls: list[int] = []
            own = a[k].health.expected
            a[k].health.expected = lambda *args, own=own, calls=calls: calls.append(1) or own(*args)  # type: ignore
            ra = a[k].step(t, egos[k], scenes[k])
            assert len(calls) == (1 if step in (2, 4) else 0)  # the preparation is used when it is for this step
            rb = b[k].step(t, egos[k], scenes[k])
            assert _state(a[k]) == _state(b[k])
            pa, pb = ra[0].perception, rb[0].perception
            assert pa.ids == pb.ids and np.array_equal(pa.x, pb.x) and np.array_equal(pa.length, pb.length)
            assert ra[1] == rb[1]
            assert a[k]._prepared is None  # used (or dropped) once
