"""Tracker (association + constant-velocity Kalman filter) and sensor-health monitor."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from avp_sumo.behaviour.config import SensorConfig, TrackingConfig
from avp_sumo.behaviour.sensing import Perception, SensorModel
from avp_sumo.behaviour.tracking import PerceptionPipeline, Tracker
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.errors import ConfigError
from avp_sumo.world import WorldSnapshot

VEH = VehicleConfig()


def world(t: float, rows: list[tuple[float, float, float, float]], parked: bool = False) -> WorldSnapshot:
    """Objects (x, y, heading, speed) with ids o0, o1, …"""
    a = np.array(rows, dtype=float).reshape(len(rows), 4)
    n = len(rows)
    return WorldSnapshot(t, tuple(f"o{i}" for i in range(n)), a[:, 0], a[:, 1], a[:, 2], np.full(n, 4.5),
                         np.full(n, 1.8), a[:, 3], np.full(n, parked))


def parked_row(n: int = 8) -> list[tuple[float, float, float, float]]:
    """Cars standing side by side 6 m to the left of the ego's lane, 2.6 m apart."""
    return [(8.0 + 2.6 * i, 6.0, math.pi / 2, 0.0) for i in range(n)]


def meas(t: float, xy: list[tuple[float, float]], speed=0.0, heading=0.0) -> Perception:
    """Measurements at (x, y) with speed(s) and heading(s) (scalars or one per row)."""
    n = len(xy)
    a = np.array(xy, dtype=float).reshape(n, 2)
    return Perception(t, VehicleState(0, 0, 0), np.arange(n), tuple(f"m{i}" for i in range(n)), a[:, 0], a[:, 1],
                      np.broadcast_to(np.asarray(heading, dtype=float), n).copy(), np.full(n, 4.5), np.full(n, 1.8),
                      np.broadcast_to(np.asarray(speed, dtype=float), n).copy(), np.zeros(n, dtype=bool),
                      np.full(n, 15, dtype=np.uint8))


def run(sensors: SensorConfig, steps: int, rows=None, ego_v: float = 0.0, tracking: TrackingConfig | None = None):
    model = SensorModel(sensors, VEH)
    pipe = PerceptionPipeline(tracking or TrackingConfig(), sensors, VEH, model)
    out = []
    for k in range(steps):
        t = 0.5 * k
        ego = VehicleState(ego_v * t, 0.0, 0.0, ego_v)
        raw = model.perceive(ego, world(t, rows if rows is not None else parked_row()))
        out.append((raw, *pipe.step(t, ego, raw)))
    return out


def test_noise_free_sensors_pass_through_unchanged() -> None:
    # moving ego, moving and standing objects: the tracked perception is the raw one, row by row
    rows = parked_row() + [(30.0, 3.2, math.pi, 2.0), (20.0, -3.2, 0.0, 3.0), (40.0, 0.0, 0.0, 1.0)]
    sensors = SensorConfig()
    model = SensorModel(sensors, VEH)
    pipe = PerceptionPipeline(TrackingConfig(), sensors, VEH, model)
    for k in range(20):
        t = 0.5 * k
        ego = VehicleState(1.5 * t, 0.0, 0.0, 1.5)
        w = world(t, [(x + v * math.cos(h) * t, y + v * math.sin(h) * t, h, v) for x, y, h, v in rows])
        raw = model.perceive(ego, w)
        tp, health = pipe.step(t, ego, raw)
        p = tp.perception
        assert p.ids == raw.ids
        for name in ("x", "y", "heading", "length", "width", "speed", "parked", "sensors"):
            np.testing.assert_array_equal(getattr(p, name), getattr(raw, name), err_msg=name)
        assert not tp.coasted.any()
        assert health.fused.state in ("ok", "unknown")
        assert health.fault(1, TrackingConfig().seen_min) is None


def test_dropout_0_99_is_reported_and_stops() -> None:
    out = run(SensorConfig(dropout=0.99, seed=4), 40)
    states = [h.fused.state for _, _, h in out]
    assert states[-1] in ("degraded", "blind")
    # the car stops either way: no track was seen twice where expected (start-up check pending), or returns missing
    fault = out[-1][2].fault(1, 4.0)
    assert fault is not None and ("detections missing" in fault or "start-up check" in fault)


def test_dropout_0_9_coasts_tracks_and_degrades() -> None:
    out = run(SensorConfig(dropout=0.9, seed=2), 40)
    assert any(tp.coasted.any() for _, tp, _ in out)
    assert out[-1][2].fused.state in ("degraded", "blind")


def test_one_blind_sensor_is_found_by_the_others() -> None:
    # the camera sees nothing; the radars and the surround view see the car ahead
    out = run(SensorConfig(blind=("camera",)), 12, rows=[(15.0, 0.0, 0.0, 0.0), (12.0, 3.2, 0.0, 0.0)])
    h = out[-1][2]
    st_ = {s.name: s.state for s in h.sensors}
    assert st_["camera"] == "blind"
    assert st_["short_radar"] == "ok"
    assert h.fused.state == "ok"
    assert h.fault(1, 4.0) is None  # the radars still see the path ahead


def test_all_sensors_blind_or_tiny_ranges_cannot_see_the_path() -> None:
    blind = SensorConfig(blind=("long_radar", "short_radar", "camera", "surround"))
    h = run(blind, 8, tracking=TrackingConfig(startup_time=3.0))[-1][2]  # past the start-up check
    assert h.seen_ahead == 0.0 and "visible for 0.0 m" in h.fault(1, 4.0)
    tiny = SensorConfig(long_radar_range=0.01, short_radar_range=0.01, camera_range=0.01, surround_range=0.01)
    h = run(tiny, 8, tracking=TrackingConfig(startup_time=3.0))[-1][2]
    assert h.fault(1, 4.0) is not None and h.fault(-1, 4.0) is not None


def test_start_up_check_holds_until_a_track_is_confirmed() -> None:
    # healthy sensors confirm at the second step; none of the first step is held
    out = run(SensorConfig(), 3)
    assert [h.starting for _, _, h in out] == [False, False, False]
    # nothing in view: held from the second step for startup_time, then no evidence against the sensors
    out = run(SensorConfig(), 10, rows=[(300.0, 300.0, 0.0, 0.0)], tracking=TrackingConfig(startup_time=3.0))
    starting = [h.starting for _, _, h in out]
    assert starting[0] is False and all(starting[1:6]) and not any(starting[6:])
    assert "start-up check" in out[1][2].fault(1, 4.0)
    assert out[-1][2].fault(1, 4.0) is None


def run_vouched(sensors: SensorConfig, steps: int, rows):
    """As :func:`run`, with the infrastructure's "nothing within reach" passed to the pipeline."""
    model = SensorModel(sensors, VEH)
    pipe = PerceptionPipeline(TrackingConfig(), sensors, VEH, model)
    out = []
    for k in range(steps):
        t = 0.5 * k
        ego = VehicleState(0.0, 0.0, 0.0)
        w = world(t, rows)
        out.append(pipe.step(t, ego, model.perceive(ego, w), scene_clear=not model.anything_within_reach(ego, w))[1])
    return out


def test_start_up_check_on_an_empty_scene_the_infrastructure_vouches_for() -> None:
    model = SensorModel(SensorConfig(), VEH)
    far = [(300.0, 300.0, 0.0, 0.0)]
    assert not model.anything_within_reach(VehicleState(0.0, 0.0, 0.0), world(0.0, far))
    # behind the ego, out of every front sensor's view but within the surround view's reach
    assert model.anything_within_reach(VehicleState(0.0, 0.0, 0.0), world(0.0, [(-8.0, 0.0, 0.0, 0.0)]))
    # nothing within reach (the default startup_time, 120 s, would hold it): no hold at all
    assert not any(h.starting for h in run_vouched(SensorConfig(), 10, far))
    # all sensors blind, a car standing ahead: the empty perception is not vouched for, still held
    blind = SensorConfig(blind=("long_radar", "short_radar", "camera", "surround"))
    held = run_vouched(blind, 10, [(12.0, 0.0, 0.0, 0.0)])
    assert all(h.starting for h in held[1:])


def test_new_tracks_inside_the_view_count_as_misses() -> None:
    # dropout 0.99 with many cars in view: tracks keep being born in the middle of the view; the
    # births alone (few tracks survive to be expected) show the sensors are missing returns
    rows = [(10.0 + 3.0 * i, y, 0.0, 0.0) for i in range(10) for y in (-3.5, 3.5)]
    out = run(SensorConfig(dropout=0.99, seed=1), 60, rows=rows)
    pipe_exp = sum(h.fused.expected for _, _, h in out)
    assert pipe_exp > 0
    assert out[-1][2].fused.state in ("degraded", "blind")


def test_noise_is_filtered_and_margins_grow_with_uncertainty() -> None:
    sensors = SensorConfig(noise_std=0.5, heading_noise_std_deg=10.0, speed_noise_std=1.0, seed=9)
    out = run(sensors, 30, rows=[(15.0, 0.0, 0.0, 0.0)])
    errs_raw = [math.hypot(r.x[0] - 15.0, r.y[0]) for r, _, _ in out[10:] if len(r)]
    errs_trk = [math.hypot(tp.perception.x[0] - 15.0, tp.perception.y[0]) for _, tp, _ in out[10:]]
    assert np.mean(errs_trk) < 0.7 * np.mean(errs_raw)
    tp = out[-1][1]
    assert tp.margin[0] > 0.0 and tp.perception.length[0] > 4.5 + 2 * 0.9 * tp.margin[0]
    # the standing car's speed is shrunk towards 0 by its uncertainty
    assert abs(np.mean([tp.perception.speed[0] for _, tp, _ in out[10:]])) < 0.3
    # one track only, all along
    assert len({tp.perception.ids[0] for _, tp, _ in out}) == 1


def test_association_follows_crossing_objects_by_kinematics_not_ids() -> None:
    tr = Tracker(TrackingConfig(), SensorConfig(noise_std=0.05))
    # two cars driving towards each other along y = 0 and y = 1.5; the measurement order swaps each step
    labels = {}
    for k in range(12):
        t = 0.5 * k
        a = (2.0 * t, 0.0)
        b = (20.0 - 2.0 * t, 1.5)
        xy, sp, hd = ([a, b], [2.0, 2.0], [0.0, math.pi]) if k % 2 == 0 else ([b, a], [2.0, 2.0], [math.pi, 0.0])
        p = meas(t, xy, sp, hd)
        row_of, hit, _ = tr.update(t, p)
        ia, ib = (0, 1) if k % 2 == 0 else (1, 0)
        labels.setdefault("a", row_of[ia])
        labels.setdefault("b", row_of[ib])
        assert row_of[ia] == labels["a"] and row_of[ib] == labels["b"]
    assert len(tr) == 2


@settings(max_examples=40, deadline=None)
@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(-3, 3), st.floats(-3, 3), st.floats(0.05, 1.0))
def test_kalman_filter_tracks_constant_velocity_and_stays_psd(x0, y0, vx, vy, sigma) -> None:
    cfg = TrackingConfig()
    tr = Tracker(cfg, SensorConfig(noise_std=sigma, speed_noise_std=0.3, seed=1))
    rng = np.random.default_rng(5)
    for k in range(30):
        t = 0.5 * k
        x, y = x0 + vx * t, y0 + vy * t
        sp = math.hypot(vx, vy)
        h = math.atan2(vy, vx) if sp > 0 else 0.0
        p = meas(t, [(x + rng.normal(0, sigma), y + rng.normal(0, sigma))], speed=sp + rng.normal(0, 0.3),
                 heading=h)
        tr.update(t, p)
        assert len(tr) == 1
        ev = np.linalg.eigvalsh(0.5 * (tr.P[0] + tr.P[0].T))
        assert ev.min() > -1e-9
    assert math.hypot(tr.X[0, 0] - x, tr.X[0, 1] - y) < 4.0 * tr.sigma_pos()[0] + 0.05
    assert tr.sigma_pos()[0] < sigma  # averaging beats a single measurement


def test_missed_tracks_are_dropped_after_coast_time_occluded_ones_after_hold_time() -> None:
    tr = Tracker(TrackingConfig(coast_time=1.0, hold_time=3.0), SensorConfig())
    tr.update(0.0, meas(0.0, [(5.0, 0.0)]))
    for t in (0.5, 1.0):  # should have been seen, was not (dropout)
        tr.update(t, meas(t, []), np.array([True]))
        assert len(tr) == 1
    tr.update(1.5, meas(1.5, []), np.array([True]))
    assert len(tr) == 0
    # out of view (not expected): a standing track is kept for hold_time, then dropped
    tr.update(2.0, meas(2.0, [(5.0, 0.0)]))
    for t in (2.5, 3.5, 4.5, 5.0):
        tr.update(t, meas(t, []), np.array([False]))
        assert len(tr) == 1
    tr.update(5.5, meas(5.5, []), np.array([False]))
    assert len(tr) == 0


def test_config_validation() -> None:
    with pytest.raises(ConfigError, match="blind"):
        SensorConfig(blind=("lidar",))
    with pytest.raises(ConfigError, match="health_min"):
        TrackingConfig(health_min=1.5)
    with pytest.raises(ConfigError, match="enabled"):
        TrackingConfig(enabled=1)  # type: ignore[arg-type]


def test_a_confirmed_track_missed_once_by_healthy_sensors_coasts() -> None:
    """A car standing 8 m ahead, seen by every sensor for 3 s (health ok), missed at one step: it is
    reported at its predicted pose with grown margins, whatever the fused health (dropout hid the car
    standing ahead right after a minimal-risk stop resumed to healthy, and the AVP drove into it)."""
    sensors = SensorConfig()
    pipe = PerceptionPipeline(TrackingConfig(), sensors, VEH, SensorModel(sensors, VEH))
    ego = VehicleState(0.0, 0.0, 0.0, 0.0)
    health = None
    for k in range(7):
        t = 0.5 * k
        tp, health = pipe.step(t, ego, meas(t, [(8.0, 0.0)]))
        assert len(tp.perception) == 1 and not tp.coasted.any()
    assert health is not None and health.fused.state not in ("degraded", "blind")
    tp, health = pipe.step(3.5, ego, meas(3.5, []))
    p = tp.perception
    assert len(p) == 1 and tp.coasted.all()
    assert p.x[0] == pytest.approx(8.0, abs=0.05) and p.y[0] == pytest.approx(0.0, abs=0.05)
    assert p.length[0] >= 4.5 and p.width[0] >= 1.8


def test_the_pipeline_drops_a_track_missed_for_coast_time() -> None:
    """The pipeline predicts the tracks to t before it updates them: the miss clock must still advance
    (it stayed at 0, so a standing track missed where it should be seen was kept and coasted for
    hold_time instead of coast_time)."""
    sensors = SensorConfig()
    cfg = TrackingConfig(coast_time=1.0, hold_time=10.0)
    pipe = PerceptionPipeline(cfg, sensors, VEH, SensorModel(sensors, VEH))
    ego = VehicleState(0.0, 0.0, 0.0, 0.0)
    for k in range(7):
        pipe.step(0.5 * k, ego, meas(0.5 * k, [(8.0, 0.0)]))
    for t in (3.5, 4.0):
        tp, _ = pipe.step(t, ego, meas(t, []))
        assert len(pipe.tracker) == 1 and tp.coasted.all()
    tp, _ = pipe.step(4.5, ego, meas(4.5, []))
    assert len(pipe.tracker) == 0 and len(tp.perception) == 0


def test_a_track_taken_for_a_jump_is_still_reported_at_that_step() -> None:
    """A car standing 8 m ahead, missed (dropout) at the step where a parked car of its size is first
    seen 4.5 m beside it: the jump rule (SUMO places a parking car into its bay in one step) took the
    pair for one car that jumped and dropped the track, so the car ahead vanished from the detections
    (soak, dropout 0.5: ego2 drove into ego1 standing in the aisle). It is reported at its predicted
    pose for that step, and seen again it continues the same track."""
    sensors = SensorConfig()
    pipe = PerceptionPipeline(TrackingConfig(), sensors, VEH, SensorModel(sensors, VEH))
    ego = VehicleState(0.0, 0.0, 0.0, 0.0)
    for k in range(4):
        pipe.step(0.5 * k, ego, meas(0.5 * k, [(8.0, 0.0)]))
    tp, _ = pipe.step(2.0, ego, meas(2.0, [(8.0, 4.5)], heading=math.pi / 2))
    p = tp.perception
    ahead = [i for i in range(len(p)) if abs(p.y[i]) < 0.5]
    assert len(ahead) == 1 and tp.coasted[ahead[0]] and p.x[ahead[0]] == pytest.approx(8.0, abs=0.05)
    pipe.step(2.5, ego, meas(2.5, [(8.0, 0.0), (8.0, 4.5)], heading=[0.0, math.pi / 2]))
    tr = pipe.tracker
    assert len(tr) == 2 and max(tr.hits) == 5  # the track ahead: 4 hits before, 1 now
