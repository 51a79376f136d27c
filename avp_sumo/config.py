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

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.behaviour.config import BehaviourConfig, LocalisationConfig, SensorConfig, TrackingConfig
from avp_sumo.configtools import check_bool, check_range, from_mapping
from avp_sumo.control.config import MpcConfig
from avp_sumo.errors import ConfigError
from avp_sumo.infrastructure.admission import AdmissionConfig
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.parking_config import ParkingConfig


@dataclass(frozen=True)
class SimConfig:
    """Co-simulation settings."""

    step_length: float = 0.5  # s; the MPC sample time Ts
    seed: int = 1
    end_time: float = 1800.0  # s of simulated time at most
    # SUMO cars stop before the corridor a manoeuvring AVP will sweep (SumoBridge.hold_traffic) and
    # the AVPs are told which cars are held (no jam); docs/traffic.md. Off: SUMO's cars drive on
    traffic_yield: bool = True
    # with traffic_yield: an AVP driving through a junction on its lanes also announces the crossing
    # (StepResult.crossing) and SUMO's cars are held before it (docs/parking.md, open points: the
    # entry-junction collisions of the throughput bench). Off by default: not yet evaluated beyond them
    crossing_yield: bool = False
    # sumo-gui draws each AVP's planned path and target bay and colours it by its FSM mode
    # (orchestrator, via the bridge's polygons / POIs); None: on with --gui, off otherwise
    draw_plans: bool | None = None

    def __post_init__(self) -> None:
        check_range(self, "step_length", 0.01, 5.0)
        check_range(self, "end_time", 0.0, 1e7, lo_open=True)
        check_bool(self, "traffic_yield")
        check_bool(self, "crossing_yield")
        if self.draw_plans is not None:
            check_bool(self, "draw_plans")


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
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    localisation: LocalisationConfig = field(default_factory=LocalisationConfig)
    admission: AdmissionConfig = field(default_factory=AdmissionConfig)  # the lot's, at the drop-off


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
