"""DGPS + IMU/odometry EKF (avp_sumo.behaviour.localisation)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.config import LocalisationConfig
from avp_sumo.behaviour.localisation import Localiser
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.errors import ConfigError

VEH = VehicleConfig()
TS = 0.5


def drive(cfg: LocalisationConfig, steps: int, seed: int = 1, vid: str = "ego", steer=lambda k: 0.0):
    """Drive at 10 km/h (accelerating from rest), steering as ``steer(k)`` (rad/s); (truth, estimate, σ) per step."""
    truth = VehicleState(0.0, 0.0, 0.3)
    loc = Localiser(cfg, truth, seed, vid)
    out = []
    for k in range(steps):
        a = 1.0 if truth.v < 2.7 else 0.0
        w = steer(k) if abs(truth.delta + steer(k) * TS) < VEH.max_steer else 0.0
        new = step_model(truth, a, w, TS, VEH)
        est = loc.step(TS * (k + 1), TS, new, a)
        truth = new
        out.append((truth, est, loc.sigma_pos))
    return out


def test_dgps_keeps_the_estimate_within_a_few_sigma() -> None:
    cfg = LocalisationConfig(enabled=True)
    out = drive(cfg, 120, steer=lambda k: 0.2 if 20 <= k < 30 else (-0.2 if 30 <= k < 40 else 0.0))
    err = [math.hypot(e.x - t.x, e.y - t.y) for t, e, _ in out]
    assert max(err) < 4 * cfg.gps_std
    assert all(s < cfg.gps_std for _, _, s in out[5:])
    herr = [abs((e.theta - t.theta + math.pi) % (2 * math.pi) - math.pi) for t, e, _ in out[20:]]
    assert max(herr) < math.radians(3.0)


def test_outage_grows_the_uncertainty_and_the_fix_brings_it_back() -> None:
    cfg = LocalisationConfig(enabled=True, gps_outages=((10.0, 40.0),), gyro_bias_deg=0.5)
    out = drive(cfg, 120)
    sig = np.array([s for _, _, s in out])
    t = TS * (np.arange(120) + 1)
    during = sig[(t > 15) & (t < 40)]
    assert np.all(np.diff(during) >= -1e-12)  # dead reckoning: σ only grows
    assert sig[(t > 38) & (t < 40)].max() > 3 * sig[t < 10].max()
    assert sig[t > 45].max() < 2 * sig[t < 10].max()
    # the error stays consistent with the reported σ during the outage (3σ + the fix noise)
    err = np.array([math.hypot(e.x - tr.x, e.y - tr.y) for tr, e, _ in out])
    assert np.all(err <= 3 * sig + 3 * cfg.gps_std)


def test_seeded_and_per_vehicle() -> None:
    cfg = LocalisationConfig(enabled=True)
    a = drive(cfg, 20, seed=3, vid="a")
    b = drive(cfg, 20, seed=3, vid="a")
    c = drive(cfg, 20, seed=3, vid="b")
    d = drive(cfg, 20, seed=4, vid="a")
    assert [e for _, e, _ in a] == [e for _, e, _ in b]
    assert [e for _, e, _ in a] != [e for _, e, _ in c]
    assert [e for _, e, _ in a] != [e for _, e, _ in d]


def test_low_gps_rate_fixes_only_when_due() -> None:
    cfg = LocalisationConfig(enabled=True, gps_rate=1.0)
    truth = VehicleState(0.0, 0.0, 0.0, 1.0)
    loc = Localiser(cfg, truth, 1, "x")
    fixes = []
    for k in range(8):
        truth = step_model(truth, 0.0, 0.0, TS, VEH)
        loc.step(TS * (k + 1), TS, truth, 0.0)
        fixes.append(loc.gps_fix)
    assert fixes == [True, False] * 4


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="gps_outages"):
        LocalisationConfig(gps_outages=((5.0, 2.0),))
    with pytest.raises(ConfigError, match="gps_outages"):
        LocalisationConfig(gps_outages=((5.0,),))
    with pytest.raises(ConfigError, match="sigma_resume"):
        LocalisationConfig(sigma_max=0.2, sigma_resume=0.3)
    assert not LocalisationConfig().enabled
