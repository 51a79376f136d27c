"""A small world simulator for the behavioural logic (no SUMO); part of :mod:`avp_sumo.testing`.

Scripted other vehicles (parked, constant speed along a polyline, stop-and-go)
on hand-built roads (straight, T and 4-way junction; straight lines and
circular arcs of radius ≥ 6 m), and a closed loop for the ego:

* :class:`ScriptedDriver` moves the ego exactly along the plan's path with a
  simple longitudinal law that honours the Decision (v_des, target pose,
  leader) — scripted ego motion for FSM tests;
* :class:`MpcDriver` closes the loop with the kinematic model and the MPC
  (``avp_sumo.control.model.step_model`` and ``avp_sumo.control.mpc``).

Frames: internal (m, x east, y north, heading rad CCW from east).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.behaviour.detections import path_pose_at
from avp_sumo.behaviour.fsm import BehaviourLogic, Decision, Mode
from avp_sumo.control.interface import VehicleState
from avp_sumo.infrastructure.v2i import Bay
from avp_sumo.planning.path import Path
from avp_sumo.planning.plan import JunctionCrossing, Plan
from avp_sumo.world import WorldSnapshot

__all__ = ["LANE", "Actor", "Driver", "JunctionScenario", "MpcDriver", "Mover", "Parked", "Replanner",
           "ScriptedDriver", "TestWorld", "Trace", "arc", "chain", "junction_scenario", "make_plan", "path_index_s",
           "run", "square", "straight"]

LANE = 3.2  # m, lane width of the test roads

# ----------------------------------------------------------------------------------------------
# paths


def straight(x0: float, y0: float, heading: float, length: float, spacing: float = 0.25,
             direction: int = 1) -> Path:
    """A straight rear-axle path of ``length`` m from (x0, y0); ``direction`` −1 drives it backwards."""
    n = max(2, int(math.ceil(length / spacing)) + 1)
    s = np.linspace(0.0, length, n)
    travel = heading if direction > 0 else heading + math.pi
    return Path(x0 + s * math.cos(travel), y0 + s * math.sin(travel), np.full(n, heading), np.zeros(n),
                np.full(n, float(direction)), s)


def arc(x0: float, y0: float, heading: float, radius: float, angle: float, spacing: float = 0.25) -> Path:
    """A forward circular arc: ``angle`` rad (> 0 left, < 0 right) of ``radius`` m from pose (x0, y0, heading)."""
    length = abs(angle) * radius
    n = max(2, int(math.ceil(length / spacing)) + 1)
    s = np.linspace(0.0, length, n)
    sign = 1.0 if angle > 0 else -1.0
    cx, cy = x0 - sign * radius * math.sin(heading), y0 + sign * radius * math.cos(heading)
    h = heading + sign * s / radius
    x = cx + sign * radius * np.sin(h)
    y = cy - sign * radius * np.cos(h)
    return Path(x, y, h, np.full(n, sign / radius), np.ones(n), s)


def chain(parts: list[Path]) -> Path:
    """Concatenate path pieces (each starting where the previous ended)."""
    return Path.concatenate(parts)


def make_plan(path: Path, junctions: tuple[JunctionCrossing, ...] = (), connection_s: float = 0.0,
              bay_id: str = "pa:0") -> Plan:
    """A Plan around a hand-built path; the bay sits 3 m to the right of the path end."""
    e = path.end
    bay = Bay(bay_id, e.x + 3.0 * math.sin(e.theta), e.y - 3.0 * math.cos(e.theta), e.theta - math.pi / 2,
              2.5, 5.0, 1)
    return Plan(bay, (0, 1), (0.0, path.length), path.length, path.length, path, junctions, connection_s)


def square(cx: float, cy: float, half: float) -> np.ndarray:
    """A counter-clockwise square polygon (4, 2)."""
    return np.array([[cx - half, cy - half], [cx + half, cy - half], [cx + half, cy + half],
                     [cx - half, cy + half]])


JunctionKind = Literal["four_way", "t"]


@dataclass(frozen=True, eq=False)
class JunctionScenario:
    """A junction at the origin: two-lane roads along x and y (lanes ``LANE`` wide), box ±``half``.

    The ego approaches from the west in the eastbound lane (y = −LANE/2) and
    turns ``turn``. ``plan`` holds the path and the crossing.
    """

    plan: Plan
    half: float
    kind: JunctionKind


def junction_scenario(turn: Literal["left", "straight", "right"] = "straight", stop: bool = False,
                      kind: JunctionKind = "four_way", approach: float = 40.0, radius: float = 6.0) -> JunctionScenario:
    """Build the ego's plan through a junction at the origin (see :class:`JunctionScenario`)."""
    lane_y = -0.5 * LANE
    if turn == "left":
        xs = 0.5 * LANE - radius
        half = max(abs(xs), LANE)
        p0 = straight(-approach, lane_y, 0.0, approach + xs)
        p1 = arc(xs, lane_y, 0.0, radius, math.pi / 2)
        e = p1.end
        p2 = straight(e.x, e.y, math.pi / 2, approach)
        s_entry = p0.length - (half + xs)
        s_exit = p0.length + p1.length + (half - e.y)
    elif turn == "right":
        xs = -0.5 * LANE - radius
        half = -xs  # the box is widened to contain the whole right-turn arc
        p0 = straight(-approach, lane_y, 0.0, approach + xs)
        p1 = arc(xs, lane_y, 0.0, radius, -math.pi / 2)
        e = p1.end
        p2 = straight(e.x, e.y, -math.pi / 2, approach)
        s_entry = p0.length
        s_exit = p0.length + p1.length
    else:
        half = LANE
        p0 = straight(-approach, lane_y, 0.0, approach - half)
        p1 = straight(-half, lane_y, 0.0, 2 * half)
        p2 = straight(half, lane_y, 0.0, approach)
        s_entry = p0.length
        s_exit = p0.length + p1.length
    path = chain([p0, p1, p2])
    jc = JunctionCrossing(s_entry, s_exit, 1, 2, turn, stop, kind == "four_way", square(0.0, 0.0, half))
    plan = Plan(make_plan(path).bay, (0, 1, 2, 3), (0.0, s_entry, s_exit, path.length), path.length, path.length,
                path, (jc,), 0.0)
    return JunctionScenario(plan, half, kind)


# ----------------------------------------------------------------------------------------------
# scripted actors


@dataclass(frozen=True, eq=False)
class Parked:
    """A standing vehicle (``parked`` True: in a bay; False: e.g. a car stuck in a jam)."""

    id: str
    x: float
    y: float
    heading: float
    parked: bool = True
    length: float = 4.5
    width: float = 1.8

    def state(self, t: float) -> tuple[float, float, float, float]:
        return self.x, self.y, self.heading, 0.0


@dataclass(frozen=True, eq=False)
class Mover:
    """A vehicle driving a polyline (its footprint centre) at ``speed`` m/s from ``t_start``.

    ``stops``: (t_from, t_to) windows in which it stands (stop-and-go). Before
    ``t_start`` it stands at the first point; at the end it stands at the last
    point, or leaves the world when ``vanish`` is set.
    """

    id: str
    points: np.ndarray
    speed: float
    t_start: float = 0.0
    stops: tuple[tuple[float, float], ...] = ()
    vanish: bool = False
    length: float = 4.5
    width: float = 1.8
    _cum: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        object.__setattr__(self, "points", pts)
        seg = np.hypot(*np.diff(pts, axis=0).T)
        object.__setattr__(self, "_cum", np.concatenate([[0.0], np.cumsum(seg)]))

    def _moving_time(self, t: float) -> float:
        m = max(0.0, t - self.t_start)
        for a, b in self.stops:
            a, b = max(a, self.t_start), max(b, self.t_start)
            m -= max(0.0, min(t, b) - a)
        return max(0.0, m)

    def state(self, t: float) -> tuple[float, float, float, float] | None:
        d = self.speed * self._moving_time(t)
        total = float(self._cum[-1])
        if d >= total and self.vanish and t > self.t_start:
            return None
        d = min(d, total)
        i = min(int(np.searchsorted(self._cum, d, side="right")) - 1, len(self.points) - 2)
        seg = self._cum[i + 1] - self._cum[i]
        f = 0.0 if seg <= 0 else (d - self._cum[i]) / seg
        p = self.points[i] + f * (self.points[i + 1] - self.points[i])
        dx, dy = self.points[i + 1] - self.points[i]
        standing = t < self.t_start or d >= total or any(a <= t < b for a, b in self.stops)
        return float(p[0]), float(p[1]), math.atan2(dy, dx), 0.0 if standing else self.speed


Actor = Parked | Mover


@dataclass
class TestWorld:
    """Scripted actors; :meth:`snapshot` gives the ground truth the sensor model sees."""

    __test__ = False  # not a pytest class
    actors: list[Actor] = field(default_factory=list)

    def snapshot(self, t: float) -> WorldSnapshot:
        rows, ids, size, parked = [], [], [], []
        for a in self.actors:
            st = a.state(t)
            if st is None:
                continue
            rows.append(st)
            ids.append(a.id)
            size.append((a.length, a.width))
            parked.append(isinstance(a, Parked) and a.parked)
        if not rows:
            return WorldSnapshot.empty(t)
        r = np.array(rows)
        sz = np.array(size)
        return WorldSnapshot(t, tuple(ids), r[:, 0], r[:, 1], r[:, 2], sz[:, 0], sz[:, 1], r[:, 3],
                             np.array(parked, dtype=bool))


# ----------------------------------------------------------------------------------------------
# ego drivers


class Driver(Protocol):
    def reset(self, path: Path, state: VehicleState) -> None: ...

    def advance(self, state: VehicleState, decision: Decision, dt: float) -> VehicleState: ...


class ScriptedDriver:
    """Moves the ego along the path (exactly on it) with a longitudinal law that honours the Decision.

    Speed command: min(|v_des| (or the cruise speed of the mode when Q4 = 0),
    stop profile to the target, ACC law behind the leader); acceleration
    limited to the vehicle's a_min/a_max. Not a controller model: it is the
    scripted ego motion of the FSM tests.
    """

    def __init__(self, vehicle: VehicleConfig, b: float = 1.5, acc_gap: float = 4.0, acc_tau: float = 1.5) -> None:
        self.vehicle = vehicle
        self.b = b
        self.acc_gap = acc_gap
        self.acc_tau = acc_tau
        self.path: Path | None = None
        self.s = 0.0

    def reset(self, path: Path, state: VehicleState) -> None:
        self.path = path
        self.s = float(path.s[path.project(state.x, state.y)])

    def advance(self, state: VehicleState, decision: Decision, dt: float) -> VehicleState:
        path = decision.path
        if self.path is not path:
            self.reset(path, state)
        v_cmd = abs(decision.v_des)
        if decision.target is not None:
            tx, ty, _ = decision.target
            s_t = float(path.s[path.project(tx, ty, hint=max(0, decision.path_index - 4), window=400)])
            v_cmd = min(v_cmd if decision.v_des != 0 else 10.0, math.sqrt(2 * self.b * max(0.0, s_t - self.s)))
            if s_t - self.s < 0.05:
                v_cmd = 0.0
        if decision.mode is Mode.ACC and decision.leader is not None:
            gap, vl = decision.leader
            v_cmd = min(v_cmd, max(0.0, vl + (gap - self.acc_gap) / self.acc_tau))
        if decision.mode is Mode.STOP:
            v_cmd = min(v_cmd, math.sqrt(2 * self.b * max(0.0, self._target_s(decision) - self.s)))
        i = path_index_s(path, self.s)
        sign = -1.0 if path.direction[i] < 0 else 1.0
        speed = abs(state.v)
        a = float(np.clip((v_cmd - speed) / max(dt, 1e-3), self.vehicle.a_min, self.vehicle.a_max))
        new_speed = max(0.0, speed + a * dt)
        s_new = self.s + 0.5 * (speed + new_speed) * dt
        if decision.target is not None and decision.mode is not Mode.NOMINAL and decision.mode is not Mode.ACC:
            s_t = self._target_s(decision)
            if s_new >= s_t:  # never roll past a stop target
                s_new, new_speed = max(self.s, s_t), 0.0
        self.s = min(path.length, s_new)
        x, y, h = path_pose_at(path, self.s)
        return VehicleState(x, y, h, sign * new_speed, 0.0, a)

    def _target_s(self, d: Decision) -> float:
        if d.target is None:
            return self.s
        tx, ty, _ = d.target
        return float(d.path.s[d.path.project(tx, ty, hint=max(0, d.path_index - 4), window=400)])


def path_index_s(path: Path, s: float) -> int:
    return int(min(max(np.searchsorted(path.s, s, side="right") - 1, 0), len(path) - 1))


class MpcDriver:
    """Closes the loop with the kinematic model and the MPC (imported lazily)."""

    def __init__(self, vehicle: VehicleConfig, mpc_cfg: object | None = None) -> None:
        from avp_sumo.control.config import MpcConfig
        from avp_sumo.control.mpc import build_controller

        self.vehicle = vehicle
        self.cfg = mpc_cfg if mpc_cfg is not None else MpcConfig()
        self.controller = build_controller(vehicle, self.cfg)
        self.results: list[object] = []

    def reset(self, path: Path, state: VehicleState) -> None:
        pass

    def advance(self, state: VehicleState, decision: Decision, dt: float) -> VehicleState:
        from avp_sumo.control.model import step_model

        res = self.controller.step(state, decision.to_mpc_reference())
        self.results.append(res)
        return step_model(state, res.a, res.w_delta, dt, self.vehicle)


# ----------------------------------------------------------------------------------------------
# the loop


@dataclass
class Trace:
    """What happened in a closed-loop run, one entry per step."""

    t: list[float] = field(default_factory=list)
    states: list[VehicleState] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)

    @property
    def modes(self) -> list[Mode]:
        return [d.mode for d in self.decisions]

    def mode_sequence(self) -> list[Mode]:
        """Modes with consecutive repeats collapsed."""
        out: list[Mode] = []
        for m in self.modes:
            if not out or out[-1] is not m:
                out.append(m)
        return out

    def speeds(self) -> np.ndarray:
        return np.array([s.v for s in self.states])


Replanner = Callable[[Decision, VehicleState], Plan | None]


def run(logic: BehaviourLogic, world: TestWorld, plan: Plan, ego: VehicleState, t_end: float, dt: float = 0.5,
        driver: Driver | None = None, replanner: Replanner | None = None,
        until: Callable[[Decision, VehicleState], bool] | None = None) -> Trace:
    """Run the closed loop from t = 0 to ``t_end`` (s) with step ``dt`` (s).

    ``replanner`` answers replan requests (global-in-the-loop stand-in): it gets
    the Decision and the ego state and returns a new Plan (or None = no route); the
    protocol is the agent's (each request asked once; no route, or a failure moments
    ago nearby: :meth:`BehaviourLogic.replan_failed`). ``until`` stops the run early
    when it returns True. (:mod:`avp_sumo.testing` drives the whole agent instead.)
    """
    drv = driver if driver is not None else ScriptedDriver(logic.vehicle)
    logic.set_plan(plan, 0.0)
    drv.reset(plan.path, ego)
    trace = Trace()
    t = 0.0
    asked: float | None = None  # time of the request last answered
    while t <= t_end + 1e-9:
        d = logic.step(t, ego, world.snapshot(t))
        trace.t.append(t)
        trace.states.append(ego)
        trace.decisions.append(d)
        if until is not None and until(d, ego):
            break
        req = d.replan_request
        if req is not None and replanner is not None and asked != req.t:
            asked = req.t
            if logic.recently_failed(t, req.jam_xy):
                logic.replan_failed(t, req.jam_xy, new=False)
            elif (new := replanner(d, ego)) is None:
                logic.replan_failed(t, req.jam_xy)
            else:
                logic.set_plan(new, t)
                drv.reset(new.path, ego)
        ego = drv.advance(ego, d, dt)
        t = round(t + dt, 9)
    return trace
