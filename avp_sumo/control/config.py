"""Local Planner (MPC) configuration: horizons, Table II weights, APF shapes."""

from __future__ import annotations

from dataclasses import dataclass, field

from avp_sumo.configtools import check_range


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


def _w(wl: float, wacc: float, q123: tuple[float, float, float], q45: tuple[float, float],
       r12: tuple[float, float]) -> ModeWeights:
    return ModeWeights(wl, wacc, *q123, *q45, *r12)


@dataclass(frozen=True)
class WeightTable:
    """Table II of the paper, one :class:`ModeWeights` per mode."""

    nominal: ModeWeights = field(default_factory=lambda: _w(1, 0, (0, 0, 0), (0, 16), (0.1, 10)))
    acc: ModeWeights = field(default_factory=lambda: _w(5, 1.3, (0, 0, 0), (0, 3), (0.1, 10)))
    stop: ModeWeights = field(default_factory=lambda: _w(12, 0, (15, 15, 20), (1, 14.8), (1, 5)))
    precedence: ModeWeights = field(default_factory=lambda: _w(10, 0, (15, 15, 20), (1, 15), (1, 5)))
    jam_retro: ModeWeights = field(default_factory=lambda: _w(2, 0, (0, 0, 0), (0, 16), (0.1, 10)))


@dataclass(frozen=True)
class MpcConfig:
    """MPC horizons and solver choice. Ts = 0.5 s, Hp = 6, Hc = 2 (paper section IV)."""

    ts: float = 0.5
    hp: int = 6
    hc: int = 2
    W_o: float = 10.0  # obstacle APF weight; not in Table II
    weights: WeightTable = field(default_factory=WeightTable)
    solver: str = "osqp"  # "osqp" (RTI/SQP on OSQP, production) or "ipopt" (reference NLP)

    def __post_init__(self) -> None:
        check_range(self, "ts", 0.01, 5.0)
        check_range(self, "hp", 1, 100)
        check_range(self, "hc", 1, 100)
        check_range(self, "W_o", 0.0, 1e6)
        if self.hc > self.hp:
            from avp_sumo.errors import ConfigError
            raise ConfigError(f"MpcConfig.hc = {self.hc} exceeds hp = {self.hp}")
        if self.solver not in ("osqp", "ipopt"):
            from avp_sumo.errors import ConfigError
            raise ConfigError(f"MpcConfig.solver must be 'osqp' or 'ipopt', got {self.solver!r}")
