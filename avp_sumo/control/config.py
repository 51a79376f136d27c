"""Local Planner (MPC) configuration: horizons, Table II weights, APF shapes."""

from __future__ import annotations

from dataclasses import dataclass, field

from avp_sumo.basetypes import ModeWeights
from avp_sumo.configtools import check_range
from avp_sumo.errors import ConfigError

#: the only C compiler flags ``MpcConfig.jit_flags`` may hold: optimisation levels and tuning for
#: this CPU. Anything else (``-o FILE``, ``-fplugin=…``, ``@file``, ``-B DIR``, shell syntax) could
#: write files or run code, and the flags come from a user's configuration file.
ALLOWED_JIT_FLAGS: tuple[str, ...] = ("-O0", "-O1", "-O2", "-O3", "-Os", "-march=native", "-mtune=native")


def check_jit_flags(flags: object) -> tuple[str, ...]:
    """The whitespace-separated flags of ``flags`` if each is in :data:`ALLOWED_JIT_FLAGS`, else ConfigError."""
    if not isinstance(flags, str):
        raise ConfigError(f"MpcConfig.jit_flags must be a string, got {flags!r}")
    toks = tuple(flags.split())
    bad = [t for t in toks if t not in ALLOWED_JIT_FLAGS]
    if bad:
        raise ConfigError(f"MpcConfig.jit_flags: compiler flag {bad[0]!r} is not allowed "
                          f"(allowed: {' '.join(ALLOWED_JIT_FLAGS)})")
    return toks

__all__ = ["ModeWeights", "MpcConfig", "WeightTable"]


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
    """MPC horizons and solver choice. Ts = 0.5 s, Hp = 6, Hc = 2 (paper section IV).

    Long because it is a flat list of parameters, each with its range check; a split would change the keys users
    write.
    """

    ts: float = 0.5
    hp: int = 6
    hc: int = 2
    W_o: float = 10.0  # obstacle APF weight; not in Table II
    weights: WeightTable = field(default_factory=WeightTable)
    solver: str = "osqp"  # "osqp" (RTI/SQP on OSQP, production) or "ipopt" (reference NLP)
    # --- model ---
    rk4_substeps: int = 2  # RK4 sub-intervals per Ts inside the MPC
    # --- Nominal drive (Table II gives Q4 = 0 and W_ACC = 0): see docs/mpc.md ---
    q4_floor: float = 1.0  # Q4 used when the mode's Q4 is lower and no ACC potential is active
    target_sat: float = 1.5  # m; target position errors saturate smoothly (E·tanh(e/E)) beyond this
    steer_feedforward: bool = True  # Q5 penalises δ − atan(L·κ_path) instead of δ
    # --- APF shapes (docs/mpc.md, docs/apf.png) ---
    lane_k_border: float = 4.0  # P_L = r(1 + k r⁴), r = offset / (lane_width/2 − half width)
    lane_min_half_free: float = 0.15  # m, floor of lane_width/2 − half width
    obs_power: int = 4  # even exponent of the obstacle superellipse
    obs_decay: float = 6.0  # P_o = exp(−decay (ρ − 1))
    obs_margin: float = 0.3  # m added to the obstacle semi-axes besides the ego half width
    obs_ego_points: int = 3  # evaluation points along the ego's centre line
    max_obstacles: int = 4  # obstacle slots in the MPC (nearest ones are used)
    acc_d0: float = 3.0  # m, standstill gap (bumper to bumper)
    acc_time_headway: float = 1.0  # s, T_h of the safe gap d0 + T_h·v
    acc_sigma: float = 2.0  # m, scale of P_ACC
    acc_sat: float = 3.0  # m, P_ACC's attraction saturates beyond this gap surplus
    acc_fade_gap: float = 3.0  # m of gap surplus where the speed term is half faded in
    acc_overspeed_weight: float = 30.0  # one-sided penalty on v beyond v_des behind a leader
    acc_fade_width: float = 1.0  # m, width of that fade
    acc_k_close: float = 3.0  # extra factor on P_ACC when the gap is below the safe gap
    sink_sigma: float = 5.0  # m, scale of P_sink
    # --- solvers ---
    jit: bool = True  # compile the QP-data function with the C compiler (falls back to the VM)
    jit_flags: str = "-O1"  # whitespace-separated, each one of ALLOWED_JIT_FLAGS
    sqp_iterations: int = 3  # Gauss–Newton SQP iterations per step on OSQP (1 = RTI)
    gn_regularisation: float = 1e-6  # proximal term added to the Gauss–Newton Hessian
    osqp_eps: float = 1e-5  # OSQP eps_abs = eps_rel
    osqp_max_iter: int = 400
    ipopt_tol: float = 1e-8
    ipopt_max_iter: int = 200
    fallback_decel: float = 1.5  # m/s², comfortable braking of the fallback control
    # m/s below v_des (< 0) that a reverse run may reach: a hard floor in (3) instead of v_min, so an
    # obstacle's repulsion cannot push the car back faster than the paper's −1 m/s (negative: off,
    # v_min only; docs/traffic.md)
    reverse_speed_margin: float = 0.05

    def __post_init__(self) -> None:
        check_range(self, "ts", 0.01, 5.0)
        check_range(self, "hp", 1, 100)
        check_range(self, "hc", 1, 100)
        check_range(self, "W_o", 0.0, 1e6)
        check_range(self, "rk4_substeps", 1, 50)
        check_range(self, "q4_floor", 0.0, 1e6)
        check_range(self, "target_sat", 0.05, 1e3)
        check_range(self, "lane_k_border", 0.0, 1e4)
        check_range(self, "lane_min_half_free", 0.01, 10.0)
        check_range(self, "obs_power", 2, 16)
        check_range(self, "obs_decay", 0.1, 100.0)
        check_range(self, "obs_margin", 0.0, 5.0)
        check_range(self, "obs_ego_points", 1, 10)
        check_range(self, "max_obstacles", 0, 32)
        check_range(self, "acc_d0", 0.0, 50.0)
        check_range(self, "acc_time_headway", 0.0, 10.0)
        check_range(self, "acc_sigma", 0.01, 100.0)
        check_range(self, "acc_k_close", 0.0, 100.0)
        check_range(self, "acc_sat", 0.1, 100.0)
        check_range(self, "acc_overspeed_weight", 0.0, 1e6)
        check_range(self, "acc_fade_gap", -50.0, 100.0)
        check_range(self, "acc_fade_width", 0.01, 100.0)
        check_range(self, "sink_sigma", 0.01, 1000.0)
        check_range(self, "sqp_iterations", 1, 50)
        check_range(self, "gn_regularisation", 0.0, 1e3)
        check_range(self, "osqp_eps", 1e-10, 1e-1)
        check_range(self, "osqp_max_iter", 1, 100000)
        check_range(self, "ipopt_tol", 1e-12, 1e-1)
        check_range(self, "ipopt_max_iter", 1, 100000)
        check_range(self, "fallback_decel", 0.01, 10.0)
        check_range(self, "reverse_speed_margin", -1.0, 10.0)
        check_jit_flags(self.jit_flags)
        if self.obs_power % 2:
            raise ConfigError(f"MpcConfig.obs_power must be even, got {self.obs_power}")
        if self.hc > self.hp:
            raise ConfigError(f"MpcConfig.hc = {self.hc} exceeds hp = {self.hp}")
        if self.solver not in ("osqp", "ipopt"):
            raise ConfigError(f"MpcConfig.solver must be 'osqp' or 'ipopt', got {self.solver!r}")
