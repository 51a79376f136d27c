"""Sensor-model and behavioural-logic configuration (paper sections II and V)."""

from __future__ import annotations

from dataclasses import dataclass

from avp_sumo.configtools import check_range


@dataclass(frozen=True)
class SensorConfig:
    """On-board sensor set of the paper: ranges in m, fields of view in degrees."""

    long_radar_range: float = 80.0
    long_radar_fov_deg: float = 18.0
    short_radar_range: float = 30.0
    short_radar_fov_deg: float = 90.0
    camera_range: float = 40.0
    camera_fov_deg: float = 60.0
    surround_range: float = 8.0
    noise_std: float = 0.0  # m, Gaussian position noise; 0 disables
    dropout: float = 0.0  # probability a detection is lost in a step
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("long_radar_range", "short_radar_range", "camera_range", "surround_range"):
            check_range(self, name, 0.0, 500.0, lo_open=True)
        for name in ("long_radar_fov_deg", "short_radar_fov_deg", "camera_fov_deg"):
            check_range(self, name, 0.0, 360.0, lo_open=True)
        check_range(self, "noise_std", 0.0, 10.0)
        check_range(self, "dropout", 0.0, 1.0, hi_open=True)


@dataclass(frozen=True)
class BehaviourConfig:
    """FSM thresholds and reference speeds (m, s, m/s)."""

    v_cruise: float = 10.0 / 3.6  # m/s nominal reference speed on aisles
    v_turn: float = 6.0 / 3.6  # m/s in junction turns
    v_reverse: float = -1.0  # m/s when tracking a backward connection (paper V-E)
    jam_time: float = 3.0  # s an obstacle must stand still before it counts as a jam

    def __post_init__(self) -> None:
        check_range(self, "v_cruise", 0.0, 10.0, lo_open=True)
        check_range(self, "v_turn", 0.0, 10.0, lo_open=True)
        check_range(self, "v_reverse", -5.0, 0.0, hi_open=True)
        check_range(self, "jam_time", 0.0, 120.0)
