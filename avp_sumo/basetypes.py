"""The ground floor: the basic types every layer shares, importing nothing else of avp_sumo.

* errors — :class:`AvpError` and its subclasses (also importable from :mod:`avp_sumo.errors`);
* :func:`check_range`, :func:`check_bool`, :func:`check_int` — the value checks of every frozen
  configuration dataclass (also in :mod:`avp_sumo.configtools`);
* :class:`Pose`, :func:`wrap_angle` (also in :mod:`avp_sumo.geometry`);
* :class:`VehicleState`, :class:`Obstacle` (also in :mod:`avp_sumo.control.interface`);
* :class:`VehicleConfig` (also in :mod:`avp_sumo.config`);
* :class:`ModeWeights` (also in :mod:`avp_sumo.control.config`): the cost weights of one MPC mode,
  here because the parking configuration (planning) holds one too.

Internal frame everywhere: SI units, x east, y north, heading in rad counter-clockwise from east.
Sub-modules import these from here; the composed :class:`~avp_sumo.config.AvpConfig` sits at the
top (:mod:`avp_sumo.config`), so that no layer has to import the others' configurations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

__all__ = ["AvpError", "ConfigError", "ModeWeights", "NoFreeBayError", "Obstacle", "Pose", "ScenarioError",
           "UnknownIdError",
           "UnreachableError", "VehicleConfig", "VehicleState", "check_bool", "check_int", "check_range", "wrap_angle",
           "wrap_angles"]


# -- errors ------------------------------------------------------------------------------------
class AvpError(Exception):
    """Base class of every user-facing error of avp_sumo."""


class ConfigError(AvpError):
    """An invalid configuration: unknown key, wrong type or out-of-range value."""


class ScenarioError(AvpError):
    """A missing or malformed scenario file, or inconsistent scenario content."""


class UnknownIdError(ScenarioError):
    """A vehicle, parkingArea, lane or space id that the scenario does not have."""


class NoFreeBayError(ScenarioError):
    """An AVP vehicle for which the infrastructure cannot assign any free bay."""


class UnreachableError(AvpError):
    """No assigned bay can be reached on the waypoint graph."""


# -- configuration helpers ---------------------------------------------------------------------
def check_range(obj: object, name: str | tuple[str, ...], lo: float | None = None, hi: float | None = None,
                *, lo_open: bool = False, hi_open: bool = False) -> None:
    """Raise ConfigError unless ``lo <= obj.name <= hi`` (open bounds on request); ``name`` may be
    a tuple of fields that share the bounds, checked in order."""
    if isinstance(name, tuple):
        for n in name:
            check_range(obj, n, lo, hi, lo_open=lo_open, hi_open=hi_open)
        return
    value = getattr(obj, name)
    label = f"{type(obj).__name__}.{name}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{label} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"{label} must be finite, got {value!r}")
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(f"{label} = {value} is out of range (must be {'>' if lo_open else '>='} {lo})")
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise ConfigError(f"{label} = {value} is out of range (must be {'<' if hi_open else '<='} {hi})")


def check_bool(obj: object, name: str) -> None:
    """Raise ConfigError unless ``obj.name`` is a bool (``true`` or ``false`` in TOML)."""
    value = getattr(obj, name)
    if not isinstance(value, bool):
        raise ConfigError(f"{type(obj).__name__}.{name} must be true or false, got {value!r}")


def check_int(obj: object, name: str) -> None:
    """Raise ConfigError unless ``obj.name`` is an integer (a bool is not one)."""
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{type(obj).__name__}.{name} must be an integer, got {value!r}")


# -- geometry ----------------------------------------------------------------------------------
def make_bay_id(area: str, index: int) -> str:
    """The id of space ``index`` (0-based, file order) of parkingArea ``area``: ``"area:index"``,
    as the V2I message, ``avp.bays`` and the summaries write it."""
    return f"{area}:{index}"


def wrap_angle(a: float) -> float:
    """Wrap an angle in rad to [-pi, pi)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def wrap_angles(a: np.ndarray) -> np.ndarray:
    """Vectorised :func:`wrap_angle`."""
    # numpy imported here, not at the top: the exceptions live on this floor, and processes that
    # only schedule runs (the sweep's pool workers) import them without any array code (0.15 s each)
    import numpy as np

    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose: position in m, heading in rad (CCW from east)."""

    x: float
    y: float
    theta: float

    def to_local(self, x: float, y: float) -> tuple[float, float]:
        """Coordinates of the world point (x, y) in this pose's frame (m)."""
        dx, dy = x - self.x, y - self.y
        c, s = math.cos(self.theta), math.sin(self.theta)
        return c * dx + s * dy, -s * dx + c * dy

    def to_world(self, u: float, v: float) -> tuple[float, float]:
        """World coordinates of the point (u ahead, v left) of this pose (m)."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return self.x + c * u - s * v, self.y + s * u + c * v

    def distance(self, other: Pose) -> float:
        """Euclidean distance between the two positions (m)."""
        return math.hypot(other.x - self.x, other.y - self.y)


# -- MPC weights (a Table II column; the parking mode has one too) -----------------------------
@dataclass(frozen=True)
class ModeWeights:
    """One column of Table II: the weights of cost (2) for one FSM mode."""

    W_L: float
    W_ACC: float
    Q1: float
    Q2: float
    Q3: float
    Q4: float
    Q5: float
    R1: float
    R2: float

    def __post_init__(self) -> None:
        for name in ("W_L", "W_ACC", "Q1", "Q2", "Q3", "Q4", "Q5", "R1", "R2"):
            check_range(self, name, 0.0, 1e6)


# -- vehicle -----------------------------------------------------------------------------------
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


@dataclass(frozen=True, slots=True)
class VehicleState:
    """State of the kinematic single-track model.

    x, y: rear-axle centre (m); theta: heading (rad, CCW from east);
    v: speed (m/s, negative when reversing); delta: front-wheel steering angle
    (rad, positive = left); a: current longitudinal acceleration (m/s², kept for
    the jerk constraint).
    """

    x: float
    y: float
    theta: float
    v: float = 0.0
    delta: float = 0.0
    a: float = 0.0


@dataclass(frozen=True, eq=False)
class Obstacle:
    """An obstacle as the MPC sees it: footprint centre (m), heading (rad), size (m), speed (m/s)."""

    x: float
    y: float
    heading: float
    length: float
    width: float
    speed: float = 0.0
