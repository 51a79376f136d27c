"""Sensor model: sectors, occlusion by footprints, noise and dropout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.config import SensorConfig
from avp_sumo.behaviour.sensing import (
    CAMERA,
    LONG_RADAR,
    SHORT_RADAR,
    SURROUND,
    SensorModel,
    footprint_samples,
    segments_blocked,
)
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.errors import ConfigError
from avp_sumo.world import WorldSnapshot

VEH = VehicleConfig()
EGO = VehicleState(0.0, 0.0, 0.0, 2.0)
FRONT = VEH.rear_to_front_bumper


def snap(rows: list[tuple[float, float, float]], speed: float = 0.0, t: float = 0.0) -> WorldSnapshot:
    n = len(rows)
    a = np.array(rows, dtype=float).reshape(n, 3)
    return WorldSnapshot(t, tuple(f"o{i}" for i in range(n)), a[:, 0], a[:, 1], a[:, 2],
                         np.full(n, 4.5), np.full(n, 1.8), np.full(n, speed), np.zeros(n, dtype=bool))


def mask_of(p, obj_id: str) -> int:
    k = p.find(obj_id)
    return 0 if k is None else int(p.sensors[k])


def test_sector_coverage_per_sensor() -> None:
    m = SensorModel(SensorConfig(), VEH)
    far = (FRONT + 60.0, 4.0, 0.0)  # only the long-range radar reaches 60 m (and sees past `mid`)
    mid = (FRONT + 25.0, 0.0, 0.0)  # all three front sensors
    side = (1.0, 5.0, 0.0)  # 5 m to the left: surround view only
    behind = (-20.0, 0.0, 0.0)  # nothing
    p = m.perceive(EGO, snap([far, mid, side, behind]))
    assert mask_of(p, "o0") == LONG_RADAR
    assert mask_of(p, "o1") == LONG_RADAR | SHORT_RADAR | CAMERA
    assert mask_of(p, "o2") == SURROUND
    assert p.find("o3") is None
    assert p.sensor_names(p.find("o1")) == ("long_radar", "short_radar", "camera")


def test_sensors_rotate_with_the_ego() -> None:
    m = SensorModel(SensorConfig(), VEH)
    ego = VehicleState(10.0, 5.0, math.pi / 2)
    p = m.perceive(ego, snap([(10.0, 5.0 + FRONT + 50.0, math.pi / 2), (10.0 + 50.0, 5.0, 0.0)]))
    assert p.find("o0") is not None and p.seen_by("long_radar")[p.find("o0")]
    assert p.find("o1") is None


def test_object_behind_a_car_is_hidden_and_reappears_when_the_line_of_sight_clears() -> None:
    m = SensorModel(SensorConfig(), VEH)
    target = (FRONT + 30.0, 0.0, 0.0)
    blocker = (FRONT + 12.0, 0.0, math.pi / 2)  # crosswise: covers ±2.25 m laterally
    p = m.perceive(EGO, snap([target, blocker]))
    assert p.find("o1") is not None
    assert p.find("o0") is None
    # move the blocker aside by 4 m: the target is back in sight
    p = m.perceive(EGO, snap([target, (FRONT + 12.0, 4.5, math.pi / 2)]))
    assert p.find("o0") is not None
    # occlusion switched off: always seen
    p = SensorModel(SensorConfig(occlusion=False), VEH).perceive(EGO, snap([target, blocker]))
    assert p.find("o0") is not None


def test_partly_visible_object_depends_on_min_visible_points() -> None:
    target = (FRONT + 30.0, 0.0, math.pi / 2)  # crosswise: 4.5 m wide as seen from the ego
    blocker = (FRONT + 10.0, -0.8, 0.0)  # hides the right part of it
    w = snap([target, blocker])
    assert SensorModel(SensorConfig(min_visible_points=1), VEH).perceive(EGO, w).find("o0") is not None
    assert SensorModel(SensorConfig(min_visible_points=9), VEH).perceive(EGO, w).find("o0") is None


def test_row_of_parked_cars_hides_the_road_behind_it() -> None:
    """Fig. 5: cars parked side by side along a corner hide a jam on the crossing road."""
    m = SensorModel(SensorConfig(), VEH)
    parked = [(2.5 * i, -5.0, -math.pi / 2) for i in range(17)]  # nose-in bays south of the aisle
    jam = (30.0, -14.0, -math.pi / 2)  # on a road behind the bays
    p = m.perceive(EGO, snap(parked + [jam]))
    assert p.find(f"o{len(parked)}") is None
    p = m.perceive(EGO, snap([jam]))
    assert p.find("o0") is not None


def test_the_ego_itself_is_ignored() -> None:
    m = SensorModel(SensorConfig(), VEH)
    p = m.perceive(EGO, snap([(VEH.rear_to_centre, 0.0, 0.0), (FRONT + 10.0, 0.0, 0.0)]))
    assert p.find("o0") is None and p.find("o1") is not None


def test_empty_world() -> None:
    p = SensorModel(SensorConfig(), VEH).perceive(EGO, WorldSnapshot.empty(1.0))
    assert len(p) == 0 and p.t == 1.0


def test_noise_is_seeded_and_dropout_loses_about_the_right_share() -> None:
    rows = [(FRONT + 5.0 + 1.0 * i, 3.0 * (i % 3 - 1), 0.0) for i in range(20)]
    w = snap(rows)
    cfg = SensorConfig(noise_std=0.2, speed_noise_std=0.1, heading_noise_std_deg=2.0, seed=7,
                       occlusion=False)
    p1 = SensorModel(cfg, VEH).perceive(EGO, w)
    p2 = SensorModel(cfg, VEH).perceive(EGO, w)
    assert np.array_equal(p1.x, p2.x) and np.array_equal(p1.speed, p2.speed)
    err = p1.x - w.x[p1.index]
    assert 0.05 < np.std(err) < 0.5
    m = SensorModel(SensorConfig(dropout=0.3, seed=3, occlusion=False), VEH)
    seen = sum(len(m.perceive(EGO, w)) for _ in range(200))
    assert 0.6 < seen / (200 * 20) < 0.8


def test_each_avp_has_its_own_noise_stream() -> None:
    """AVP a's draws do not depend on whether AVP b exists (or perceives before it, in the same
    batch); the same seed and id give the same draws, another seed or another id others."""
    from avp_sumo.behaviour.batch_sensing import perceive_batch

    cfg = SensorConfig(noise_std=0.5, heading_noise_std_deg=10.0, speed_noise_std=1.0, dropout=0.2, seed=5,
                       occlusion=False)
    rows = [(FRONT + 5.0 + 1.0 * i, 3.0 * (i % 3 - 1), 0.0) for i in range(12)]
    ego_b = VehicleState(900.0, 0.0, 0.0, 0.0)  # far outside a's reach: b changes nothing a could see
    alone = snap([(EGO.x, EGO.y, EGO.theta), *rows])
    both = snap([(EGO.x, EGO.y, EGO.theta), (ego_b.x, ego_b.y, ego_b.theta), *rows])

    def draws(world: WorldSnapshot, with_b: bool, seed: int = 5, vid: str = "a") -> list[np.ndarray]:
        c = SensorConfig(**{**cfg.__dict__, "seed": seed})
        ma = SensorModel(c, VEH, vid)
        models, egos, own = [ma], [EGO], [0]
        if with_b:  # b perceives first in the batch, from the same configuration
            models, egos, own = [SensorModel(c, VEH, "b"), ma], [ego_b, EGO], [1, 0]
        out = []
        for _ in range(5):
            p = perceive_batch(models, egos, world, own)[-1]
            out.append(np.concatenate([p.x, p.y, p.heading, p.speed]))
        return out

    ref = draws(alone, False)
    assert all(np.array_equal(r, q) for r, q in zip(ref, draws(both, True), strict=True))
    assert all(np.array_equal(r, q) for r, q in zip(ref, draws(alone, False), strict=True))  # reproducible
    for other in (draws(alone, False, seed=6), draws(alone, False, vid="c")):
        assert not all(r.shape == q.shape and np.array_equal(r, q) for r, q in zip(ref, other, strict=True))


def test_segments_blocked_matches_dense_sampling() -> None:
    rng = np.random.default_rng(0)
    px, py = rng.uniform(-20, 20, 200), rng.uniform(-20, 20, 200)
    cx, cy = rng.uniform(-15, 15, 30), rng.uniform(-15, 15, 30)
    ch = rng.uniform(-math.pi, math.pi, 30)
    hl, hw = np.full(30, 2.25), np.full(30, 0.9)
    got = segments_blocked(px, py, cx, cy, ch, hl, hw)
    t = np.linspace(0.0, 1.0, 2001)
    for k in range(0, 200, 7):
        sx, sy = t * px[k], t * py[k]
        for j in range(30):
            c, s = math.cos(ch[j]), math.sin(ch[j])
            lu = c * (sx - cx[j]) + s * (sy - cy[j])
            lv = -s * (sx - cx[j]) + c * (sy - cy[j])
            dense = bool(np.any((np.abs(lu) < hl[j]) & (np.abs(lv) < hw[j])))
            if dense:  # dense sampling can miss grazing hits, never invent them
                assert got[k, j]


def test_footprint_samples_are_inside_the_rectangle() -> None:
    x, y = footprint_samples(np.array([1.0]), np.array([2.0]), np.array([0.3]), np.array([4.0]), np.array([2.0]))
    assert x.shape == (1, 9)
    assert x[0, 0] == pytest.approx(1.0) and y[0, 0] == pytest.approx(2.0)
    d = np.hypot(x[0] - 1.0, y[0] - 2.0)
    assert d.max() < math.hypot(2.0, 1.0)


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="camera_fov_deg"):
        SensorConfig(camera_fov_deg=0.0)
    with pytest.raises(ConfigError, match="min_visible_points"):
        SensorConfig(min_visible_points=10)
    with pytest.raises(ConfigError, match="dropout"):
        SensorConfig(dropout=1.0)


def test_bucketed_occlusion_matches_the_exhaustive_test() -> None:
    from avp_sumo.behaviour.sensing import points_occluded

    rng = np.random.default_rng(5)
    for _ in range(20):
        m = 40
        cx, cy = rng.uniform(-30, 30, m), rng.uniform(-30, 30, m)
        ch = rng.uniform(-math.pi, math.pi, m)
        hl, hw = rng.uniform(1.5, 3.0, m), rng.uniform(0.7, 1.2, m)
        px, py = footprint_samples(cx, cy, ch, 2 * hl, 2 * hw)
        owner = np.repeat(np.arange(m), px.shape[1])
        px, py = px.ravel(), py.ravel()
        full = segments_blocked(px, py, cx, cy, ch, hl, hw)
        full[np.arange(px.size), owner] = False
        got = points_occluded(px, py, owner, cx, cy, ch, hl, hw)
        assert np.array_equal(got, full.any(axis=1))
