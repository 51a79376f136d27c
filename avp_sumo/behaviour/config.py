"""Sensor-model and behavioural-logic configuration (paper sections II and V).

Every value has a documented default and is range-checked in ``__post_init__``
(:func:`~avp_sumo.configtools.check_range`). Units: m, s, m/s, m/s², degrees
where the name says ``_deg``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from avp_sumo.behaviour.watchdog import WatchdogConfig
from avp_sumo.configtools import check_range
from avp_sumo.errors import ConfigError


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
        if not isinstance(self.occlusion, bool):
            raise ConfigError(f"SensorConfig.occlusion must be true or false, got {self.occlusion!r}")


@dataclass(frozen=True)
class BehaviourConfig:
    """FSM thresholds, distances, times and reference speeds of the behavioural logic (section V).

    Distances ahead ("gaps") are measured along the path from the ego's front
    bumper to the nearest point of the other footprint. "On the path" means the
    footprint's lateral interval w.r.t. the path intersects
    ±(lane_width/2 + ``path_margin``).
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
    # -- bay / connection --------------------------------------------------------------------------
    near_bay_distance: float = 8.0  # m before the path end where v_des -> 0 and target weights on
    step_preview: float = 0.5  # s of travel subtracted from remaining distances in approach profiles
    connection_end_distance: float = 1.0  # m before the connection end where v_ref -> 0
    replan_retry_time: float = 5.0  # s after a failed re-plan before the request is repeated
    stall_time: float = 6.0  # s a connection run may stand still (v_des > 0) before it is re-planned
    connection_q4: float = 8.0  # speed-tracking weight Q4 on connection runs (Table II's Jam retro has 0)
    restart_time: float = 2.0  # s standing in Nominal (v_des > 0, nothing ahead) before Q4 = connection_q4
    connection_blocked_time: float = 15.0  # s a connection run may be held by what stands on it
    mpc_obstacle_range: float = 25.0  # m around the ego within which obstacles go to the MPC
    mpc_max_obstacles: int = 8
    # -- watchdog (issue 15): no silent standstill, no endless re-plan loop ([behaviour.watchdog]) --
    watchdog: WatchdogConfig = field(default_factory=WatchdogConfig)

    def __post_init__(self) -> None:
        check_range(self, "v_cruise", 0.0, 10.0, lo_open=True)
        check_range(self, "v_turn", 0.0, 10.0, lo_open=True)
        check_range(self, "v_reverse", -5.0, 0.0, hi_open=True)
        check_range(self, "v_connect", 0.0, 10.0, lo_open=True)
        check_range(self, "v_obstacle", 0.0, 10.0, lo_open=True)
        check_range(self, "v_scan", 0.0, 10.0, lo_open=True)
        check_range(self, "b_comf", 0.05, 10.0)
        check_range(self, "turn_curvature", 0.0, 1.0, lo_open=True)
        check_range(self, "turn_preview", 0.0, 100.0)
        check_range(self, "lane_width", 1.0, 10.0)
        check_range(self, "path_margin", -1.0, 2.0)
        check_range(self, "path_horizon", 5.0, 500.0)
        check_range(self, "v_still", 0.0, 5.0, lo_open=True)
        check_range(self, "v_stopped", 0.0, 2.0, lo_open=True)
        check_range(self, "acc_range", 1.0, 500.0)
        check_range(self, "leader_heading_tol_deg", 1.0, 90.0)
        check_range(self, "leader_lost_time", 0.0, 60.0)
        check_range(self, "leader_min_gap", 0.0, 50.0)
        check_range(self, "close_range", 0.0, 100.0)
        check_range(self, "long_range", 0.0, 500.0)
        check_range(self, "stop_standoff", 0.0, 20.0)
        check_range(self, "parking_standoff", 0.0, 30.0)
        check_range(self, "parking_heading_deg", 1.0, 90.0)
        check_range(self, "parking_lateral", 0.0, 5.0)
        check_range(self, "parking_range", 0.0, 100.0)
        check_range(self, "v_parking", 0.0, 10.0)
        check_range(self, "stop_clear_time", 0.0, 60.0)
        check_range(self, "jam_time", 0.0, 120.0)
        check_range(self, "jam_time_leader", 0.0, 600.0)
        check_range(self, "jam_range", 1.0, 500.0)
        check_range(self, "jam_cluster", 0.0, 100.0)
        check_range(self, "track_timeout", 0.0, 60.0)
        check_range(self, "precedence_approach", 0.0, 200.0)
        check_range(self, "stop_line_margin", 0.0, 5.0)
        check_range(self, "crossing_margin", 0.0, 10.0)
        check_range(self, "crossing_clear_time", 0.0, 60.0)
        check_range(self, "crossing_lookahead", 0.0, 30.0)
        check_range(self, "mandatory_stop_time", 0.0, 60.0)
        check_range(self, "target_lead_time", 0.0, 60.0)
        check_range(self, "release_distance", 0.0, 50.0)
        check_range(self, "opposite_range", 0.0, 500.0)
        check_range(self, "oncoming_time_gap", 0.0, 120.0)
        check_range(self, "near_bay_distance", 0.0, 100.0)
        check_range(self, "step_preview", 0.0, 5.0)
        check_range(self, "connection_end_distance", 0.0, 20.0)
        check_range(self, "replan_retry_time", 0.0, 600.0)
        check_range(self, "stall_time", 0.5, 600.0)
        check_range(self, "connection_q4", 0.0, 1e4)
        check_range(self, "restart_time", 0.0, 600.0)
        check_range(self, "connection_blocked_time", 0.5, 600.0)
        check_range(self, "mpc_obstacle_range", 0.0, 500.0)
        check_range(self, "mpc_max_obstacles", 0, 64)
        if not isinstance(self.jam_both_lanes, bool):
            raise ConfigError(f"BehaviourConfig.jam_both_lanes must be true or false, got {self.jam_both_lanes!r}")
        if self.v_stopped > self.v_still:
            raise ConfigError(f"BehaviourConfig.v_stopped = {self.v_stopped} exceeds v_still = {self.v_still}")
