"""The sensor-health visibility test against its straightforward version (one test per sensor and origin).

:meth:`SensorHealth.visible` does every sensor at once and the lines of sight of both origins in one
call of the multi-scene occlusion routine, only for the sample points inside some sector; the
reference below is the per-sensor, per-origin code it replaced. They must agree bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.config import SensorConfig, TrackingConfig
from avp_sumo.behaviour.sensing import Sensor, SensorModel, footprint_samples, points_occluded
from avp_sumo.behaviour.tracking import SensorHealth
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState

VEH = VehicleConfig()


def reference_visible(h: SensorHealth, ego: VehicleState, x: np.ndarray, y: np.ndarray, hd: np.ndarray,
                      length: np.ndarray, width: np.ndarray, ranges: np.ndarray, occluders: tuple[np.ndarray, ...],
                      owned: bool = False) -> np.ndarray:
    """SensorHealth.visible as first written: per line-of-sight origin, then per sensor."""
    n = len(x)
    sensors: tuple[Sensor, ...] = h.sensors
    out = np.zeros((len(sensors), n), dtype=bool)
    if n == 0:
        return out
    cfg = h.cfg
    c, s = math.cos(ego.theta), math.sin(ego.theta)

    def to_ego(px: np.ndarray, py: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dx, dy = px - ego.x, py - ego.y
        return c * dx + s * dy, -s * dx + c * dy

    u, v = to_ego(x, y)
    px, py = footprint_samples(u, v, hd - ego.theta, length, width)
    ox, oy, oh, ol, ow, osig = occluders
    ou, ov = to_ego(ox, oy)
    grow = cfg.occlusion_margin + osig
    hl, hw = 0.5 * ol + grow, 0.5 * ow + grow
    owner = np.repeat(np.arange(n) if owned else np.full(n, -1), px.shape[1])
    hidden = {}
    for origin in {h.front_origin, h.vehicle.rear_to_centre}:
        if not h.occlusion or len(ox) == 0:
            hidden[origin] = np.zeros(px.shape, dtype=bool)
            continue
        hidden[origin] = points_occluded(px.ravel() - origin, py.ravel(), owner, ou - origin, ov, oh - ego.theta,
                                         hl, hw).reshape(px.shape)
    fov_m = math.radians(cfg.fov_margin_deg)
    for i, sen in enumerate(sensors):
        qx = px - sen.origin
        r = np.hypot(qx, py)
        inside = r < cfg.coverage_shrink * ranges[i]
        if sen.half_fov < math.pi:
            inside &= np.abs(np.arctan2(py, qx)) <= sen.half_fov - fov_m
            los = h.front_origin
        else:
            los = h.vehicle.rear_to_centre
        vis = inside & ~hidden[los]
        out[i] = vis.sum(axis=1) >= h.min_points
    return out


CONFIGS = [
    SensorConfig(),
    SensorConfig(occlusion=False),
    SensorConfig(min_visible_points=5),
    SensorConfig(camera_fov_deg=360.0),  # a second all-round sensor between the sectored ones
    SensorConfig(long_radar_fov_deg=360.0),  # the lines-of-sight groups interleaved in sensor order
    SensorConfig(long_radar_fov_deg=360.0, short_radar_fov_deg=360.0, camera_fov_deg=360.0),  # one origin
]


def _scene(rng: np.random.Generator, n: int, spread: float) -> tuple[np.ndarray, ...]:
    x = rng.uniform(-spread, spread, n)
    y = rng.uniform(-spread, spread, n)
    if n > 3:  # rows of parked cars side by side: the occlusion case that matters
        x[: n // 2] = np.round(x[: n // 2] / 2.5) * 2.5
        y[: n // 2] = 6.0
    return x, y, rng.uniform(-math.pi, math.pi, n), rng.uniform(3.5, 5.5, n), rng.uniform(1.6, 2.2, n)


@pytest.mark.parametrize("ci", range(len(CONFIGS)))
@pytest.mark.parametrize("seed", range(6))
def test_visible_is_bit_identical_to_the_per_sensor_reference(ci: int, seed: int) -> None:
    cfg = CONFIGS[ci]
    rng = np.random.default_rng(100 * ci + seed)
    h = SensorHealth(TrackingConfig(), cfg, VEH, SensorModel(cfg, VEH))
    nominal = SensorModel(cfg, VEH).coverage
    seen = hid = 0
    for _ in range(12):
        ego = VehicleState(float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)), float(rng.uniform(-4, 4)), 0.0)
        n = int(rng.integers(0, 45))
        x, y, hd, ln, wd = _scene(rng, n, float(rng.choice([8.0, 30.0, 80.0])))
        sig = rng.choice([0.0, 0.05, 0.5], n) * rng.uniform(0.0, 1.0, n)
        ranges = nominal * (rng.uniform(size=len(nominal)) < 0.8)  # some sensors blind
        occl = (x, y, hd, ln, wd, sig)
        got = h.visible(ego, x, y, hd, ln, wd, ranges, occl, owned=True)
        want = reference_visible(h, ego, x, y, hd, ln, wd, ranges, occl, owned=True)
        assert got.dtype == want.dtype and got.shape == want.shape
        assert np.array_equal(got, want)
        # footprints that are not the occluders (the births' test: previous tracks hide the new ones)
        k = int(rng.integers(0, 6))
        bx, by, bh, bl, bw = _scene(rng, k, 20.0)
        got_b = h.visible(ego, bx, by, bh, bl, bw, ranges, occl)
        want_b = reference_visible(h, ego, bx, by, bh, bl, bw, ranges, occl)
        assert got_b.shape == want_b.shape and np.array_equal(got_b, want_b)
        seen += int(want.sum())
        empty = tuple(a[:0] for a in occl)
        hid += int((reference_visible(h, ego, x, y, hd, ln, wd, ranges, empty, owned=True) & ~want).sum())
    assert seen > 0  # the scenes exercise visibility ...
    assert hid > 0 or not cfg.occlusion  # ... and occlusion
