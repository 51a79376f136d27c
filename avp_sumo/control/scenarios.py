"""Closed-loop MPC scenarios without SUMO, shared by tests/unit/test_mpc.py and benchmarks/mpc_bench.py.

Paths are built from straight lines and circular arcs (no dependency on the Global Planner). The
plant is :func:`avp_sumo.control.model.step_model`; a leader, when present, drives at constant
speed along the same path. Units SI, internal frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.control.config import ModeWeights, WeightTable
from avp_sumo.control.interface import ControlResult, MpcReference, Obstacle, VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.geometry import Pose, rectangle_corners, rectangles_overlap
from avp_sumo.planning.path import Path


def straight_path(start: Pose, length: float, ds: float = 0.1, direction: int = 1) -> Path:
    """A straight path from ``start``; ``direction`` −1 = reversing (the car faces start.theta)."""
    n = max(2, int(round(length / ds)) + 1)
    s = np.linspace(0.0, length, n)
    c, sn = math.cos(start.theta), math.sin(start.theta)
    return Path(start.x + direction * c * s, start.y + direction * sn * s, np.full(n, start.theta),
                np.zeros(n), np.full(n, float(direction)), s)


def arc_path(start: Pose, radius: float, angle: float, ds: float = 0.1) -> Path:
    """A forward circular arc from ``start``: ``angle`` > 0 turns left (rad), radius in m."""
    length = abs(angle) * radius
    n = max(2, int(round(length / ds)) + 1)
    s = np.linspace(0.0, length, n)
    k = math.copysign(1.0 / radius, angle)
    th = start.theta + k * s
    cx, cy = start.x - math.sin(start.theta) / k, start.y + math.cos(start.theta) / k
    return Path(cx + np.sin(th) / k, cy - np.cos(th) / k, th, np.full(n, k), np.ones(n), s)


def turn_path(radius: float = 8.0, before: float = 20.0, after: float = 25.0) -> Path:
    """Straight ``before`` m east, a 90° left arc of ``radius``, straight ``after`` m north."""
    a = straight_path(Pose(0.0, 0.0, 0.0), before)
    b = arc_path(a.end, radius, math.pi / 2)
    c = straight_path(b.end, after)
    return Path.concatenate([a, b, c])


def arc_length(path: Path, x: float, y: float, hint: int | None = None) -> float:
    """Arc length (m) of the projection of (x, y) on the path, refined along the sample's tangent."""
    i = path.project(x, y, hint)
    h = path.heading[i]
    return float(path.s[i] + path.direction[i] * (math.cos(h) * (x - path.x[i]) + math.sin(h) * (y - path.y[i])))


def lateral_offset(path: Path, x: float, y: float) -> float:
    """Signed offset (m, left positive) of (x, y) from the nearest path sample's tangent line."""
    i = path.project(x, y)
    h = path.heading[i]
    return -math.sin(h) * (x - path.x[i]) + math.cos(h) * (y - path.y[i])


@dataclass
class Scenario:
    """A closed-loop case: a path, an initial state and a per-step reference policy."""

    name: str
    path: Path
    start: VehicleState
    steps: int
    lane_width: float = 3.5
    obstacles: tuple[Obstacle, ...] = ()
    leader: tuple[float, float] | None = None  # (initial gap bumper to bumper m, speed m/s)
    policy: Callable[[VehicleState, float], tuple[ModeWeights, float, tuple[float, float, float] | None]] | None = None
    weights: ModeWeights | None = None
    v_des: float = 10.0 / 3.6
    target: tuple[float, float, float] | None = None


@dataclass
class Trace:
    """What a closed-loop run recorded: states[k] is the state before control k."""

    states: list[VehicleState] = field(default_factory=list)
    results: list[ControlResult] = field(default_factory=list)
    gaps: list[float] = field(default_factory=list)  # leader gap at states[k]

    def xy(self) -> np.ndarray:
        return np.array([[s.x, s.y] for s in self.states])


def run(controller, sc: Scenario, vehicle: VehicleConfig, ts: float = 0.5) -> Trace:  # noqa: ANN001
    """Simulate ``sc`` in closed loop with ``controller`` (anything with ``step(state, ref)``)."""
    tr = Trace()
    st = sc.start
    s_lead = None
    if sc.leader is not None:
        # leader rear bumper, as arc length along the path
        s_lead = arc_length(sc.path, st.x, st.y) + vehicle.rear_to_front_bumper + sc.leader[0]
    hint = None
    for k in range(sc.steps):
        t = k * ts
        if sc.policy is not None:
            w, v_des, target = sc.policy(st, t)
        else:
            w, v_des, target = sc.weights or WeightTable().nominal, sc.v_des, sc.target
        leader = None
        if s_lead is not None:
            s_ego = arc_length(sc.path, st.x, st.y, hint)
            gap = s_lead + sc.leader[1] * t - (s_ego + vehicle.rear_to_front_bumper)  # type: ignore[index]
            leader = (gap, sc.leader[1])  # type: ignore[index]
            tr.gaps.append(gap)
        ref = MpcReference(path=sc.path, weights=w, v_des=v_des, lane_width=sc.lane_width, target=target,
                           leader=leader, obstacles=sc.obstacles, path_index=hint)
        res = controller.step(st, ref)
        hint = sc.path.project(st.x, st.y, hint)
        tr.states.append(st)
        tr.results.append(res)
        st = step_model(st, res.a, res.w_delta, ts, vehicle)
    tr.states.append(st)
    return tr


def constraint_violations(tr: Trace, vehicle: VehicleConfig, ts: float, tol: float = 1e-6) -> list[str]:
    """Every breach of constraints (3) in a trace (absolute tolerance ``tol``), as messages."""
    out: list[str] = []
    a_prev = tr.states[0].a
    for k, res in enumerate(tr.results):
        a, w = res.a, res.w_delta
        nxt = tr.states[k + 1]
        checks = [
            ("a", vehicle.a_min - tol <= a <= vehicle.a_max + tol, a),
            ("w_delta", abs(w) <= vehicle.steer_rate_max + tol, w),
            ("jerk", vehicle.jerk_min * ts - tol <= a - a_prev <= vehicle.jerk_max * ts + tol, (a - a_prev) / ts),
            ("v", vehicle.v_min - tol <= nxt.v <= vehicle.v_max + tol, nxt.v),
            ("delta", abs(nxt.delta) <= vehicle.max_steer + tol, nxt.delta),
            ("dv", vehicle.a_min * ts - tol <= nxt.v - tr.states[k].v <= vehicle.a_max * ts + tol,
             nxt.v - tr.states[k].v),
        ]
        out += [f"step {k}: {name} = {val:.6g}" for name, ok, val in checks if not ok]
        a_prev = a
    return out


def touches(tr: Trace, vehicle: VehicleConfig, obstacles: tuple[Obstacle, ...]) -> bool:
    """True when the ego footprint overlaps any obstacle footprint at any recorded state."""
    rects = [rectangle_corners(o.x, o.y, o.heading, o.length, o.width) for o in obstacles]
    for s in tr.states:
        c = vehicle.rear_to_centre
        ego = rectangle_corners(s.x + c * math.cos(s.theta), s.y + c * math.sin(s.theta), s.theta,
                                vehicle.length, vehicle.width)
        if any(rectangles_overlap(ego, r) for r in rects):
            return True
    return False


def standard_scenarios(vehicle: VehicleConfig, seed: int = 0) -> list[Scenario]:
    """The closed-loop cases of the tests and the benchmark; ``seed`` varies the initial offsets."""
    rng = np.random.default_rng(seed)
    W = WeightTable()

    def off() -> tuple[float, float]:
        return float(rng.uniform(-0.3, 0.3)), math.radians(float(rng.uniform(-3.0, 3.0)))

    out = []
    dy, dth = off()
    out.append(Scenario("straight", straight_path(Pose(0, 0, 0), 70.0), VehicleState(0.0, dy, dth), steps=50))
    dy, dth = off()
    out.append(Scenario("turn90", turn_path(), VehicleState(0.0, dy, dth), steps=60, v_des=2.5))
    dy, _ = off()
    parked = Obstacle(x=30.0, y=-2.0, heading=0.0, length=4.5, width=1.8)  # left edge 0.35 m into the lane
    out.append(Scenario("parked_car", straight_path(Pose(0, 0, 0), 70.0), VehicleState(0.0, 0.5 * dy, 0.0),
                        steps=50, obstacles=(parked,), v_des=2.0))
    tx = 25.0 + float(rng.uniform(-1.0, 1.0))
    target = (tx, 0.0, 0.0)

    def stop_policy(st: VehicleState, t: float) -> tuple[ModeWeights, float, tuple[float, float, float] | None]:
        if tx - st.x > 10.0:
            return W.nominal, 10.0 / 3.6, None
        return W.stop, 0.0, target

    dy, dth = off()
    out.append(Scenario("stop_target", straight_path(Pose(0, 0, 0), 40.0), VehicleState(0.0, dy, dth), steps=50,
                        policy=stop_policy, target=target))
    out.append(Scenario("acc", straight_path(Pose(0, 0, 0), 120.0), VehicleState(0.0, 0.0, 0.0, v=2.5), steps=60,
                        leader=(12.0, 1.2), weights=W.acc, v_des=10.0 / 3.6))
    dy, dth = off()
    out.append(Scenario("reverse", straight_path(Pose(0, 0, 0), 20.0, direction=-1),
                        VehicleState(0.0, dy, dth), steps=30, weights=W.jam_retro, v_des=-1.0))
    return out
