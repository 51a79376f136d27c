"""The interface between the behavioural logic / agent and the MPC (Local Planner).

The agent builds one controller per vehicle (``build once``) and calls
``step`` every Ts with a :class:`MpcReference`; the controller returns a
:class:`ControlResult`. States use the rear-axle reference point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from avp_sumo.basetypes import Obstacle, VehicleState
from avp_sumo.control.config import ModeWeights
from avp_sumo.planning.path import Path

__all__ = ["ControlResult", "MpcReference", "Obstacle", "VehicleState"]


@dataclass(frozen=True, eq=False)
class MpcReference:
    """Everything that changes from step to step.

    ``path``: the reference path; ``path_index``: a hint for the projection;
    ``weights``: the Table II column of the current FSM mode; ``v_des``
    (m/s, signed); ``target``: (x_tar, y_tar, θ_tar) for the target-pose terms
    (used when the mode's Q1..Q3 are non-zero); ``leader``: for the ACC
    potential, (gap along the path in m, ego front bumper to leader rear bumper,
    leader speed along the path in m/s) or None (the leader must not also be in ``obstacles``);
    ``obstacles``: nearby obstacles for P_o; ``lane_width`` (m) for P_L.
    """

    path: Path
    weights: ModeWeights
    v_des: float
    lane_width: float
    target: tuple[float, float, float] | None = None
    leader: tuple[float, float] | None = None
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)
    path_index: int | None = None


@dataclass(frozen=True, eq=False)
class ControlResult:
    """The first control move and its diagnostics.

    ``a`` (m/s²) and ``w_delta`` (rad/s) are applied over the next Ts;
    ``predicted`` is the (Hp+1, 5) predicted state trajectory [x, y, θ, v, δ];
    ``fallback`` is True when the solve failed and comfortable braking was applied.
    """

    a: float
    w_delta: float
    predicted: np.ndarray
    solve_time_s: float
    fallback: bool = False
    status: str = "ok"
