"""Root configuration of avp_sumo: vehicle, planner, MPC, sensing, behaviour, simulation.

All values are SI (m, s, rad, m/s) unless the field name says otherwise
(``_deg``, ``_kmh``). Defaults are the paper's values where the paper gives
one. Load from TOML with :func:`load_config`; unknown keys and out-of-range
values raise :class:`~avp_sumo.errors.ConfigError`.

Example TOML::

    [vehicle]
    wheelbase = 2.7
    [mpc.weights.nominal]
    W_L = 1.0
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.configtools import check_range, from_mapping
from avp_sumo.control.config import MpcConfig
from avp_sumo.errors import ConfigError
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.parking_config import ParkingConfig


@dataclass(frozen=True)
class VehicleConfig:
    """Geometry and limits of an AVP vehicle.

    The model's reference point is the centre of the rear axle. Lengths in m,
    angles in degrees where the name says so, speeds in km/h where it says so.
    The ODD limits (speed −7…15 km/h, steering ±24.5°) are the paper's.
    """

    wheelbase: float = 2.7
    length: float = 4.5
    width: float = 1.8
    rear_overhang: float = 0.9
    max_steer_deg: float = 24.5
    v_min_kmh: float = -7.0
    v_max_kmh: float = 15.0
    a_min: float = -2.5  # m/s², comfortable braking
    a_max: float = 1.5  # m/s²
    jerk_min: float = -2.0  # m/s³
    jerk_max: float = 2.0  # m/s³
    steer_rate_max_deg_s: float = 25.0

    def __post_init__(self) -> None:
        check_range(self, "wheelbase", 0.5, 10.0)
        check_range(self, "length", 1.0, 20.0)
        check_range(self, "width", 0.5, 5.0)
        check_range(self, "rear_overhang", 0.0, 5.0)
        check_range(self, "max_steer_deg", 1.0, 60.0)
        check_range(self, "v_min_kmh", -30.0, 0.0, hi_open=True)
        check_range(self, "v_max_kmh", 0.0, 60.0, lo_open=True)
        check_range(self, "a_min", -10.0, 0.0, hi_open=True)
        check_range(self, "a_max", 0.0, 10.0, lo_open=True)
        check_range(self, "jerk_min", -50.0, 0.0, hi_open=True)
        check_range(self, "jerk_max", 0.0, 50.0, lo_open=True)
        check_range(self, "steer_rate_max_deg_s", 0.0, 180.0, lo_open=True)
        if self.rear_overhang + self.wheelbase > self.length:
            raise ConfigError(
                f"VehicleConfig: rear_overhang + wheelbase = {self.rear_overhang + self.wheelbase} "
                f"exceeds length = {self.length}")

    @property
    def max_steer(self) -> float:
        """Steering limit in rad."""
        return math.radians(self.max_steer_deg)

    @property
    def steer_rate_max(self) -> float:
        """Steering-rate limit in rad/s."""
        return math.radians(self.steer_rate_max_deg_s)

    @property
    def v_min(self) -> float:
        """Minimum (reverse) speed in m/s."""
        return self.v_min_kmh / 3.6

    @property
    def v_max(self) -> float:
        """Maximum speed in m/s."""
        return self.v_max_kmh / 3.6

    @property
    def r_min(self) -> float:
        """Minimum turning radius of the rear-axle centre (m): wheelbase / tan(max steer)."""
        return self.wheelbase / math.tan(self.max_steer)

    @property
    def front_overhang(self) -> float:
        """Distance from the front axle to the front bumper (m)."""
        return self.length - self.wheelbase - self.rear_overhang

    @property
    def rear_to_front_bumper(self) -> float:
        """Distance from the rear-axle reference point to the front bumper (m)."""
        return self.length - self.rear_overhang

    @property
    def rear_to_centre(self) -> float:
        """Distance from the rear-axle reference point to the footprint centre (m)."""
        return 0.5 * self.length - self.rear_overhang


@dataclass(frozen=True)
class SimConfig:
    """Co-simulation settings."""

    step_length: float = 0.5  # s; the MPC sample time Ts
    seed: int = 1
    end_time: float = 1800.0  # s of simulated time at most

    def __post_init__(self) -> None:
        check_range(self, "step_length", 0.01, 5.0)
        check_range(self, "end_time", 0.0, 1e7, lo_open=True)


@dataclass(frozen=True)
class AvpConfig:
    """Everything that parameterises one AVP stack and the co-simulation."""

    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    mpc: MpcConfig = field(default_factory=MpcConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    behaviour: BehaviourConfig = field(default_factory=BehaviourConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    parking: ParkingConfig = field(default_factory=ParkingConfig)


def load_config(path: str | Path | None) -> AvpConfig:
    """Load an :class:`AvpConfig` from a TOML file; ``None`` gives the defaults."""
    if path is None:
        return AvpConfig()
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"configuration file not found: {p}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"configuration file {p} is not UTF-8 text") from None
    except OSError as exc:
        raise ConfigError(f"cannot read configuration file {p}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"malformed TOML in {p}: {exc}") from None
    try:
        return from_mapping(AvpConfig, data)
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc}") from None
