"""Sensor-model and behavioural-logic configuration (paper sections II and V).

Every value has a documented default and is range-checked in ``__post_init__``
(:func:`~avp_sumo.configtools.check_range`). Units: m, s, m/s, m/s², degrees
where the name says ``_deg``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from avp_sumo.behaviour.watchdog import WatchdogConfig
from avp_sumo.configtools import check_bool, check_range
from avp_sumo.errors import ConfigError

#: The sensors of :class:`SensorConfig` (the keys of ``avp_sumo.behaviour.sensing.SENSOR_BITS``).
SENSOR_NAMES = ("long_radar", "short_radar", "camera", "surround")


@dataclass(frozen=True)
class SensorConfig:
    """On-board sensor set of the paper (section II): ranges in m, fields of view in degrees.

    Mountings (all on the vehicle's longitudinal axis, facing forward):

    * front long-range radar (``long_radar_*``): narrow beam, at the front bumper
      minus ``long_radar_setback``;
    * front short-range radar (``short_radar_*``): wide beam, at the front bumper
      minus ``short_radar_setback``;
    * front camera (``camera_*``): behind the windscreen, ``camera_setback`` behind
      the front bumper;
    * surround-view cameras (``surround_range``): 360° around the footprint centre.

    Defaults: long-range radar 80 m / 18°, short-range radar 30 m / 120°, camera
    40 m / 60° mounted 1.8 m behind the bumper, surround view 15 m (the range at
    which fisheye surround cameras still detect a car; it is what lets the ego,
    stopped at a stop line, see traffic coming along the crossing road).

    An object is seen by a sensor when at least ``min_visible_points`` of its nine
    sample points (centre, 4 corners, 4 edge midpoints) lie inside the sensor's
    range and field of view with a line of sight not blocked by another
    vehicle's footprint (``occlusion``). Measurement noise: Gaussian on the
    footprint centre (``noise_std``, m), heading (``heading_noise_std_deg``) and
    speed (``speed_noise_std``, m/s); ``dropout`` is the per-step probability that
    a visible object is lost. Noise and dropout draw from a numpy Generator
    seeded with ``seed``.

    Fault injection (addition to the paper, issue 15): the sensors named in
    ``blind`` (``long_radar``, ``short_radar``, ``camera``, ``surround``) run
    but return no detections, silently; their free-space output reports 0 m.
    """

    long_radar_range: float = 80.0
    long_radar_fov_deg: float = 18.0
    long_radar_setback: float = 0.0
    short_radar_range: float = 30.0
    short_radar_fov_deg: float = 120.0
    short_radar_setback: float = 0.0
    camera_range: float = 40.0
    camera_fov_deg: float = 60.0
    camera_setback: float = 1.8
    surround_range: float = 15.0
    min_visible_points: int = 1
    occlusion: bool = True
    noise_std: float = 0.0  # m, Gaussian position noise; 0 disables
    heading_noise_std_deg: float = 0.0
    speed_noise_std: float = 0.0  # m/s
    dropout: float = 0.0  # probability a detection is lost in a step
    seed: int = 0
    blind: tuple[str, ...] = ()  # sensors that see nothing (fault injection)

    def __post_init__(self) -> None:
        for name in ("long_radar_range", "short_radar_range", "camera_range", "surround_range"):
            check_range(self, name, 0.0, 500.0, lo_open=True)
        for name in ("long_radar_fov_deg", "short_radar_fov_deg", "camera_fov_deg"):
            check_range(self, name, 0.0, 360.0, lo_open=True)
        for name in ("long_radar_setback", "short_radar_setback", "camera_setback"):
            check_range(self, name, 0.0, 10.0)
        check_range(self, "min_visible_points", 1, 9)
        check_range(self, "noise_std", 0.0, 10.0)
        check_range(self, "heading_noise_std_deg", 0.0, 90.0)
        check_range(self, "speed_noise_std", 0.0, 10.0)
        check_range(self, "dropout", 0.0, 1.0, hi_open=True)
        check_range(self, "seed", 0, 2**63 - 1)
        check_bool(self, "occlusion")
        if not isinstance(self.blind, tuple):
            raise ConfigError(f"SensorConfig.blind must be a list of sensor names, got {self.blind!r}")
        for name in self.blind:
            if name not in SENSOR_NAMES:
                raise ConfigError(f"SensorConfig.blind: unknown sensor {name!r} (known: {', '.join(SENSOR_NAMES)})")


@dataclass(frozen=True)
class BehaviourConfig:
    """FSM thresholds, distances, times and reference speeds of the behavioural logic (section V).

    Distances ahead ("gaps") are measured along the path from the ego's front
    bumper to the nearest point of the other footprint. "On the path" means the
    footprint's lateral interval w.r.t. the path intersects
    ±(lane_width/2 + ``path_margin``).

    Long because it is a flat list of parameters, each with its range check; a split would change the
    ``[behaviour]`` keys users write.
    """

    # -- reference speeds --------------------------------------------------------------------------
    v_cruise: float = 10.0 / 3.6  # m/s nominal reference speed on aisles
    v_turn: float = 6.0 / 3.6  # m/s in junction turns (|curvature| > turn_curvature ahead)
    v_reverse: float = -1.0  # m/s when tracking a backward connection (paper V-E)
    v_connect: float = 1.0  # m/s when tracking a forward connection manoeuvre
    v_obstacle: float = 1.5  # m/s cap while a standing obstacle is on the path at long range (V-A)
    v_scan: float = 1.0  # m/s while scanning a left-turn junction (precedence type 2, V-D)
    b_comf: float = 1.0  # m/s², comfortable deceleration of the approach speed profiles
    turn_curvature: float = 1.0 / 30.0  # 1/m; path curvature above which v_turn applies
    turn_preview: float = 6.0  # m ahead of the front bumper scanned for curvature
    # -- geometry ----------------------------------------------------------------------------------
    lane_width: float = 3.2  # m; used when no V2I lane width is given
    path_margin: float = 0.0  # m added to lane_width/2 for the on-path test
    path_horizon: float = 60.0  # m of path ahead examined by the detections
    # -- leader / obstacles ------------------------------------------------------------------------
    v_still: float = 0.3  # m/s; an object slower than this is standing
    v_stopped: float = 0.1  # m/s; the ego is stopped below this
    acc_range: float = 40.0  # m; farthest gap at which a leading vehicle engages ACC
    leader_heading_tol_deg: float = 35.0  # a leader faces within this of the path tangent
    leader_lost_time: float = 1.0  # s without a leader before transition 4
    leader_min_gap: float = 1.5  # m; a stopped leader closer than this is a close-range obstacle
    close_range: float = 8.0  # m; gap below which a non-leader on-path object stops the ego
    long_range: float = 60.0  # m; gap up to which a standing obstacle lowers v_des
    stop_standoff: float = 2.0  # m left between the front bumper and an obstacle when stopping
    parking_standoff: float = 6.0  # m left behind a leader that is parking (room for its manoeuvre)
    parking_heading_deg: float = 15.0  # leader misaligned by more than this is parking
    # a car facing the ego more than this is not turning into a bay ahead of it (it never waits for one
    # that faces it: an AVP manoeuvring across its path, seen as a "parking leader" for good)
    parking_heading_max_deg: float = 135.0
    parking_lateral: float = 0.6  # m; leader centre this far off the path is parking
    parking_range: float = 15.0  # m; gap up to which a parking leader stops the ego
    v_parking: float = 1.5  # m/s; a misaligned former leader slower than this is parking
    stop_clear_time: float = 1.0  # s without any stop cause before transition 6
    # -- jam ---------------------------------------------------------------------------------------
    jam_time: float = 3.0  # s an obstacle must stand still before it counts as a jam
    jam_time_leader: float = 10.0  # s a stopped former leader must stand before it counts as a jam
    jam_range: float = 30.0  # m; farthest gap of a jam obstacle
    jam_both_lanes: bool = False  # require the opposite lane to be blocked as well (Fig. 5)
    jam_cluster: float = 8.0  # m; standing obstacles closer than this along the path form one jam
    track_timeout: float = 1.5  # s an unseen object's track is kept
    # -- junctions / precedence --------------------------------------------------------------------
    precedence_approach: float = 15.0  # m before the stop pose where transition 2 fires
    stop_line_margin: float = 0.3  # m kept between the front bumper and the crossing area
    crossing_margin: float = 1.0  # m by which the crossing area is inflated for detections
    crossing_clear_time: float = 1.0  # s the crossing area must be free before transition 1
    crossing_lookahead: float = 3.0  # s; a moving vehicle that will enter the area within this counts as in it
    mandatory_stop_time: float = 0.5  # s standing at a mandatory stop before it may be released
    target_lead_time: float = 3.0  # s; precedence target ≤ this × v_cap ahead (0: the stop pose itself)
    release_distance: float = 4.0  # m from the yield pose within which a left turn may be released
    opposite_range: float = 40.0  # m beyond the junction entry scanned in the opposite lane
    oncoming_time_gap: float = 15.0  # s; oncoming vehicles arriving later than this are ignored
    # a link that gives way (V2I ``yields``): a vehicle on a foe's way counts when it is inside the
    # junction on the foe link, or its front reaches the junction within this many s
    yield_time_gap: float = 6.0
    # ... or it stands with its front within this many m of the junction (the head of the foe link's queue: it
    # may start at any moment, and SUMO lets it go; seen: 240/h proximity seed 1, a car standing 0.9 m before
    # the entry junction started its left turn while the AVP crossed in front of it)
    yield_standing_m: float = 3.0
    yield_heading_deg: float = 60.0  # ° between a vehicle's heading and the foe line's for it to be on it
    # -- bay / connection --------------------------------------------------------------------------
    near_bay_distance: float = 8.0  # m before the path end where v_des -> 0 and target weights on
    step_preview: float = 0.5  # s of travel subtracted from remaining distances in approach profiles
    connection_end_distance: float = 1.0  # m before the connection end where v_ref -> 0
    replan_retry_time: float = 5.0  # s after a failed re-plan before the request is repeated
    stall_time: float = 6.0  # s a connection run may stand still (v_des > 0) before it is re-planned
    connection_q4: float = 8.0  # speed-tracking weight Q4 on connection runs (Table II's Jam retro has 0)
    restart_time: float = 2.0  # s standing in Nominal (v_des > 0, nothing ahead) before Q4 = connection_q4
    connection_blocked_time: float = 15.0  # s a connection run may be held by what stands on it
    # -- pedestrians (not in the paper: persons in the lot) -----------------------------------------
    pedestrian_stop_range: float = 10.0  # m; a person on or stepping into the path within this gap stops the ego
    pedestrian_lookahead: float = 2.0  # s; a walking person on the path within this time counts as on it
    pedestrian_margin: float = 0.5  # m added to the corridor half width for persons
    pedestrian_mpc_margin: float = 0.5  # m added on every side of a person's footprint in the MPC's obstacle field
    mpc_obstacle_range: float = 25.0  # m around the ego within which obstacles go to the MPC
    mpc_max_obstacles: int = 8
    # -- watchdog (issue 15): no silent standstill, no endless re-plan loop ([behaviour.watchdog]) --
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)

    def __post_init__(self) -> None:
        check_range(self, ("v_cruise", "v_turn", "v_connect", "v_obstacle", "v_scan"), 0.0, 10.0, lo_open=True)
        check_range(self, "v_reverse", -5.0, 0.0, hi_open=True)
        check_range(self, "b_comf", 0.05, 10.0)
        check_range(self, "turn_curvature", 0.0, 1.0, lo_open=True)
        check_range(self, ("turn_preview", "close_range", "parking_range", "jam_cluster"), 0.0, 100.0)
        check_range(self, "lane_width", 1.0, 10.0)
        check_range(self, "path_margin", -1.0, 2.0)
        check_range(self, "path_horizon", 5.0, 500.0)
        check_range(self, "v_still", 0.0, 5.0, lo_open=True)
        check_range(self, "v_stopped", 0.0, 2.0, lo_open=True)
        check_range(self, ("acc_range", "jam_range"), 1.0, 500.0)
        check_range(self, ("leader_heading_tol_deg", "parking_heading_deg"), 1.0, 90.0)
        check_range(self, ("parking_heading_max_deg",), 90.0, 180.0)
        check_range(self, ("leader_lost_time", "stop_clear_time", "track_timeout", "crossing_clear_time",
                           "mandatory_stop_time", "target_lead_time"), 0.0, 60.0)
        check_range(self, ("leader_min_gap", "release_distance"), 0.0, 50.0)
        check_range(self, ("long_range", "opposite_range"), 0.0, 500.0)
        check_range(self, "stop_standoff", 0.0, 20.0)
        check_range(self, ("parking_standoff", "crossing_lookahead"), 0.0, 30.0)
        check_range(self, ("parking_lateral", "stop_line_margin"), 0.0, 5.0)
        check_range(self, ("v_parking", "crossing_margin"), 0.0, 10.0)
        check_range(self, "jam_time", 0.0, 120.0)
        check_range(self, "jam_time_leader", 0.0, 600.0)
        check_range(self, "precedence_approach", 0.0, 200.0)
        check_range(self, "oncoming_time_gap", 0.0, 120.0)
        check_range(self, "yield_time_gap", 0.0, 60.0)
        check_range(self, "yield_standing_m", 0.0, 50.0)
        check_range(self, "yield_heading_deg", 0.0, 90.0)
        check_range(self, "near_bay_distance", 0.0, 100.0)
        check_range(self, "step_preview", 0.0, 5.0)
        check_range(self, "connection_end_distance", 0.0, 20.0)
        check_range(self, "replan_retry_time", 0.0, 600.0)
        check_range(self, "stall_time", 0.5, 600.0)
        check_range(self, "connection_q4", 0.0, 1e4)
        check_range(self, "restart_time", 0.0, 600.0)
        check_range(self, "connection_blocked_time", 0.5, 600.0)
        check_range(self, "pedestrian_stop_range", 0.0, 100.0)
        check_range(self, "pedestrian_lookahead", 0.0, 10.0)
        check_range(self, "pedestrian_margin", 0.0, 5.0)
        check_range(self, "pedestrian_mpc_margin", 0.0, 5.0)
        check_range(self, "mpc_obstacle_range", 0.0, 500.0)
        check_range(self, "mpc_max_obstacles", 0, 64)
        check_bool(self, "jam_both_lanes")
        if self.v_stopped > self.v_still:
            raise ConfigError(f"BehaviourConfig.v_stopped = {self.v_stopped} exceeds v_still = {self.v_still}")


@dataclass(frozen=True)
class TrackingConfig:
    """Object tracking, sensor-health monitoring and the minimal-risk stop (addition to the paper, issue 15).

    Tracking: one constant-velocity Kalman filter per object (state x, y, vx, vy
    in m and m/s, internal frame), white-acceleration process noise
    ``accel_std`` (m/s²); heading is filtered separately (random walk,
    ``heading_rate_std_deg`` °/s). Measurements are associated to tracks by
    minimum total Mahalanobis distance (Hungarian method); a pair is admissible
    within ``gate_sigma`` σ or within ``gate_min`` m. The measurement noise is
    the sensor configuration's (``SensorConfig.noise_std`` …): with noise-free
    sensors the filter passes measurements through unchanged. A track unseen
    while it should be visible (dropout) for ``coast_time`` s is dropped;
    until then it is reported at its predicted pose (with its grown margins),
    whatever the fused health. A missed track with a new
    measurement of its size within ``jump_gate`` m (SUMO places a parking car
    into its bay in one step) does not count as a miss and is reported at its
    prediction for that step only; one that duplicates an updated track is
    dropped without counting as a miss. A track out of view
    (occluded, out of range) is not reported but kept, for ``hold_time`` s if
    it stands (so that it is recognised when it reappears), else ``coast_time``.

    Margins: a track's footprint is grown by ``margin_sigma`` × its position σ
    on each side (at most ``margin_max`` m); its speed is shrunk towards 0 by
    ``speed_margin_sigma`` × its velocity σ.

    Sensor health: a track is *expected* by a sensor when at least
    ``min(9, min_visible_points + 2)`` of its sample points lie inside the
    sensor's sector shrunk to ``coverage_shrink`` of its range and by
    ``fov_margin_deg``, with lines of sight clear of the other tracks grown by
    ``occlusion_margin`` m; it is evidence only if it was expected at every
    step since it was last seen (a track back in view may have moved meanwhile).
    A new track that the sensor should already have seen at the previous step
    (it appeared inside its view) counts as a miss. Over the last
    ``health_window`` s, with at least
    ``health_min_expected`` expectations, a hit ratio below ``health_min`` makes
    the sensor *degraded* (0 hits: *blind*); the same ratio over all sensors
    together (a track expected by some sensor, seen by any) is the fused health.

    Minimal-risk stop: when the fused health is degraded, or the healthy
    sensors see less than ``seen_min`` m beyond the bumper in the direction of
    travel, the AVP brakes to a stop (v_des = 0, stop pose on a braking profile
    of ``mrs_decel`` m/s²) and resumes after ``resume_time`` s of healthy
    perception. In every mode |v_des| ≤ √(2·b_comf·(seen − stop_standoff)).
    Start-up check: from its second perception step until some track has been
    seen again where it was expected (at most ``startup_time`` s while nothing
    at all has been seen: a scene with nothing in view cannot confirm anything)
    the AVP holds too, unless the infrastructure reports nothing within the
    sensors' reach and nothing has been seen; healthy
    sensors confirm at the second step, before the car has moved 5 cm.

    Long because it is a flat list of parameters, each with its range check; a split would change the keys users
    write.
    """

    enabled: bool = True
    accel_std: float = 1.0  # m/s²
    heading_rate_std_deg: float = 30.0  # °/s
    gate_sigma: float = 3.5
    gate_min: float = 1.5  # m
    jump_gate: float = 10.0  # m
    coast_time: float = 1.5  # s
    hold_time: float = 10.0  # s
    margin_sigma: float = 2.0
    margin_max: float = 2.0  # m
    speed_margin_sigma: float = 1.0
    coverage_shrink: float = 0.9
    fov_margin_deg: float = 5.0
    occlusion_margin: float = 0.3  # m
    health_window: float = 4.0  # s
    health_min_expected: int = 3
    health_min: float = 0.6
    seen_min: float = 4.0  # m
    resume_time: float = 2.0  # s
    startup_time: float = 120.0  # s
    mrs_decel: float = 2.0  # m/s²

    def __post_init__(self) -> None:
        check_bool(self, "enabled")
        check_range(self, "accel_std", 0.0, 20.0, lo_open=True)
        check_range(self, "heading_rate_std_deg", 0.0, 360.0, lo_open=True)
        check_range(self, "gate_sigma", 0.5, 20.0)
        check_range(self, ("gate_min", "margin_sigma", "margin_max", "speed_margin_sigma"), 0.0, 10.0)
        check_range(self, "jump_gate", 0.0, 50.0)
        check_range(self, "coast_time", 0.0, 30.0)
        check_range(self, ("hold_time", "resume_time", "startup_time"), 0.0, 600.0)
        check_range(self, "coverage_shrink", 0.1, 1.0)
        check_range(self, "fov_margin_deg", 0.0, 45.0)
        check_range(self, "occlusion_margin", 0.0, 5.0)
        check_range(self, "health_window", 0.1, 60.0)
        check_range(self, "health_min_expected", 1, 1000)
        check_range(self, "health_min", 0.0, 1.0)
        check_range(self, "seen_min", 0.0, 100.0)
        check_range(self, "mrs_decel", 0.1, 10.0)


@dataclass(frozen=True)
class LocalisationConfig:
    """Ego localisation as the paper lists it: DGPS plus IMU/odometry, fused by an EKF (issue 15).

    Off by default (``enabled = false``): the stack then uses the exact model
    state, as the paper's scenario does. On, the stack (behavioural logic,
    MPC, parking) uses the EKF's estimate, never the true state.

    Sensors (simulated from the true motion, seeded from ``SensorConfig.seed``
    and the vehicle id): DGPS fixes of the rear-axle position at ``gps_rate``
    Hz with Gaussian noise ``gps_std`` (m), none during the ``gps_outages``
    intervals ([start, end] pairs, s of simulation time); wheel odometry (speed,
    noise ``odo_std`` m/s, scale error ``odo_scale``); a yaw-rate gyro (noise
    ``gyro_std_deg`` °/s, constant bias ``gyro_bias_deg`` °/s that the filter
    estimates). The EKF state is (x, y, θ, v, gyro bias).

    When the estimate's position σ exceeds ``sigma_max`` (m) the AVP makes a
    minimal-risk stop until it is back below ``sigma_resume``; the ego's σ also
    grows the safety margins like a track's.
    """

    enabled: bool = False
    gps_std: float = 0.05  # m
    gps_rate: float = 5.0  # Hz
    gps_outages: tuple[tuple[float, ...], ...] = ()
    odo_std: float = 0.02  # m/s
    odo_scale: float = 0.0  # fraction
    gyro_std_deg: float = 0.2  # °/s
    gyro_bias_deg: float = 0.1  # °/s
    gyro_bias_walk_deg: float = 0.01  # °/s per √s (filter's model)
    init_std: float = 0.05  # m, position σ at the drop-off (the V2I pose)
    sigma_max: float = 0.5  # m
    sigma_resume: float = 0.25  # m

    def __post_init__(self) -> None:
        check_bool(self, "enabled")
        check_range(self, "gps_std", 0.0, 50.0, lo_open=True)
        check_range(self, "gps_rate", 0.01, 100.0)
        check_range(self, "odo_std", 0.0, 5.0, lo_open=True)
        check_range(self, "odo_scale", -0.5, 0.5)
        check_range(self, "gyro_std_deg", 0.0, 90.0, lo_open=True)
        check_range(self, "gyro_bias_deg", -90.0, 90.0)
        check_range(self, "gyro_bias_walk_deg", 0.0, 10.0)
        check_range(self, "init_std", 0.0, 50.0, lo_open=True)
        check_range(self, "sigma_max", 0.0, 100.0, lo_open=True)
        check_range(self, "sigma_resume", 0.0, 100.0, lo_open=True)
        if self.sigma_resume > self.sigma_max:
            raise ConfigError(f"LocalisationConfig.sigma_resume = {self.sigma_resume} exceeds "
                              f"sigma_max = {self.sigma_max}")
        if not isinstance(self.gps_outages, tuple):
            raise ConfigError(f"LocalisationConfig.gps_outages must be a list of [start, end] pairs, "
                              f"got {self.gps_outages!r}")
        for iv in self.gps_outages:
            if (not isinstance(iv, tuple) or len(iv) != 2 or not all(isinstance(v, (int, float)) for v in iv)
                    or not all(math.isfinite(v) for v in iv) or not 0.0 <= iv[0] < iv[1]):
                raise ConfigError(f"LocalisationConfig.gps_outages: {list(iv) if isinstance(iv, tuple) else iv!r} "
                                  f"is not a [start, end] pair with 0 <= start < end (s)")
