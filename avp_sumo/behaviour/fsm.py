"""The behavioural logic's finite-state machine (paper section V, Fig. 3, Tables I and II).

States: Nominal, Stop&Go ACC, Stop, Precedence (type 1: mandatory stop, type 2:
left turn) and Path re-computation. The transitions are the data table
:data:`TRANSITIONS` — ``(from, to, number, guard, label)`` rows with the numbers
of Fig. 3 and the conditions of Table I; rows of the same source state are
tried in table order (first true guard wins, at most one transition per step):

== ================== ================== =================================================================
 #  from               to                 condition (Table I)
== ================== ================== =================================================================
 1  Precedence         Nominal            no further detection in the crossing area (and opposite lane, type 2)
 5  Nominal            Stop               jam detection / parking leading vehicle / close-range obstacle
 2  Nominal            Precedence         a LH turn must be performed / next route node is a precedence node
 3  Nominal            Stop&Go ACC        leading vehicle detection
 5  Stop&Go ACC        Stop               jam detection / parking leading vehicle / close-range obstacle
 4  Stop&Go ACC        Nominal            absence of leading vehicle detection (for ``leader_lost_time``)
 7  Stop               Path re-comp.      jam detection confirmed AND vehicle has stopped
 6  Stop               Nominal            no further on-path detection (no stop cause for ``stop_clear_time``)
 8  Path re-comp.      Nominal            connection manoeuvre tracked, if present
== ================== ================== =================================================================

Each state selects its Table II column (:class:`~avp_sumo.control.config.WeightTable`):
Nominal → ``nominal``, ACC → ``acc``, Stop → ``stop``, Precedence →
``precedence``, Path re-computation → ``jam_retro``. Near the bay (the last
``near_bay_distance`` of the path) Nominal and ACC bring v_des down to 0 along a
comfortable braking profile (b_comf) ending at the path's end pose, set the
target to that pose and switch Q1..Q3 to the Stop column's values (the
target-pose terms of section V-A/B).

State outputs (v_des, target):

* Nominal: v_cruise (v_turn where |κ| > turn_curvature just ahead), capped at
  v_obstacle while a standing obstacle is on the path at long range; near the bay
  v_des = min(that, √(2·b_comf·remaining)) → 0 and target = the path's end pose.
* Stop&Go ACC: as Nominal, plus ``leader`` = (gap, speed along the path).
* Stop: v_des = 0, target = the path pose where a comfortable stop (b_comf)
  ends, but no later than ``stop_standoff`` before the stop cause; the target only
  ever moves back while in Stop.
* Precedence at a link that gives way (an addition; V2I ``yields``: SUMO's junction logic ranks
  the ego's link below a foe link's, e.g. a straight link against a car turning left out of the
  lot): transition 2 fires there under the same distance conditions, but only while the ego's
  sensors see a vehicle on a foe link (``Detections.foes``); it is handled as type 2 (v_scan,
  release near the yield pose) with the foe links, not the whole crossing area, as the scan.
  A stop node stays a stop node (type 1). Without such a vehicle nothing changes.
* Precedence: target = the stop/yield pose of :func:`junction_stop_s`
  (front bumper ``stop_line_margin`` outside the crossing area, the most forward
  pose that does not invade it, i.e. best visibility), or nearer: no more than
  ``target_lead_time`` × v_cap ahead, so that the target-pose terms do not
  accelerate the car; v_des = min(v_cap, √(2·b_comf·distance to the stop pose))
  with v_cap = v_turn (type 1) or v_scan (type 2). Type 1 is released (1) only
  after a continuous standstill of ``mandatory_stop_time`` at the stop pose and
  ``crossing_clear_time`` without detections in the crossing area; type 2 as soon
  as the ego is within ``release_distance`` of the yield pose and the crossing
  area and the opposite lane have been clear for ``crossing_clear_time``.
* Path re-computation: until a new Plan arrives v_des = 0, target = the current
  pose and ``replan_request`` is set; then v_des = v_reverse on backward samples
  of the connection (v_connect forward), braking (``b_comf``) to 0 at the end of
  the current direction run (the next cusp, or ``plan.connection_s``),
  target = that run's end pose; stopped there at an inner cusp, the ego is
  localised on the next run.

A route with a multi-point turn (a U-turn arc, issue 13) is driven the same way in
Nominal/ACC: brake to 0 at each *route stop* (its cusps, and just inside its first
arc), steer at standstill to the next run's steering, runs at |v_reverse|, the MPC
given the current run only (:func:`route_stops`; docs/behaviour.md, design note 10).

Usage (one instance per vehicle)::

    logic = BehaviourLogic(cfg.behaviour, cfg.sensors, cfg.vehicle, cfg.mpc.weights)
    logic.set_plan(plan, t)
    d = logic.step(t, ego_state, world.without(ego_id))
    if d.replan_request: logic.set_plan(planner.replan(...), t)   # global-in-the-loop
    ref = d.to_mpc_reference()
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig, TrackingConfig
from avp_sumo.behaviour.detections import (
    Detections,
    Detector,
    JamDetection,
    PathObject,
    path_pose_at,
    points_in_polygon,
)
from avp_sumo.behaviour.sensing import Perception, SensorModel
from avp_sumo.behaviour.tracking import PerceptionHealth, PerceptionPipeline
from avp_sumo.control.config import ModeWeights, WeightTable
from avp_sumo.control.interface import MpcReference, Obstacle, VehicleState
from avp_sumo.planning.path import Path
from avp_sumo.planning.plan import JunctionCrossing, Plan
from avp_sumo.world import WorldSnapshot


class Mode(Enum):
    """The FSM states of Fig. 3."""

    NOMINAL = "nominal"
    ACC = "acc"
    STOP = "stop"
    PRECEDENCE = "precedence"
    PATH_RECOMPUTATION = "path_recomputation"
    MINIMAL_RISK = "minimal_risk"  # addition to the paper (issue 15): perception or localisation degraded


@dataclass(frozen=True, slots=True)
class TransitionRecord:
    """One transition taken: time (s), source, destination, Fig. 3 number, the condition that held."""

    t: float
    src: Mode
    dst: Mode
    number: int
    reason: str


@dataclass(frozen=True, slots=True)
class ReplanRequest:
    """Global-in-the-loop request (section III-C): jam position (m), time (s), ego state, last route node.
    ``stalled``: asked again because the connection run stood still (``stall_time``); ``jam`` is then
    the one of the earlier request and may have gone since (a queue that moved on)."""

    x_jam: float
    y_jam: float
    t: float
    ego: VehicleState
    last_node: int | None
    jam: JamDetection
    stalled: bool = False

    @property
    def jam_xy(self) -> tuple[float, float]:
        return self.x_jam, self.y_jam


@dataclass(frozen=True, eq=False)
class Decision:
    """The behavioural logic's output for one step.

    ``mode``/``precedence_type`` (None, 1 or 2); ``weights``: the Table II column
    in force; ``v_des`` (m/s, signed); ``target``: (x, y, θ) of the target-pose
    terms or None; ``leader``: (gap m, speed m/s) or None; ``obstacles`` for the
    obstacle APF; ``replan_request``: set on the steps where the FSM waits for a
    new Plan; ``detections`` used; ``path``/``path_index``/``lane_width`` for the
    MPC reference. ``hold``: +1 / −1 when the car must stand (v_des = 0) and has no room in its
    direction of travel (forward / reverse): a car that stands then may not be set in motion that
    way (design notes 8; applied by the agent, ``AvpAgent._hold_clip``); 0 otherwise.
    ``brake``: +1 / −1 (the direction of travel) whenever v_des = 0: the car may then not be
    accelerated that way beyond what the jerk bound forces (applied by the agent,
    ``AvpAgent._brake_clip``; design notes 9); 0 otherwise.
    """

    t: float
    mode: Mode
    precedence_type: int | None
    weights: ModeWeights
    v_des: float
    target: tuple[float, float, float] | None
    leader: tuple[float, float] | None
    obstacles: tuple[Obstacle, ...]
    replan_request: ReplanRequest | None
    detections: Detections
    path: Path
    path_index: int
    lane_width: float
    mpc_hint: int | None = None
    hold: int = 0
    brake: int = 0
    mpc_run: tuple[int, Path] | None = None  # within a multi-point turn: (first sample, the current run alone)

    def to_mpc_reference(self) -> MpcReference:
        """The :class:`MpcReference` for the Local Planner.

        Its ``path_index`` hint is ``mpc_hint`` when set: right after a tracked backward
        connection the hint is moved 4 samples past the cusp, because ``Path.project``
        searches from hint − 4 and must not land on the finished backward samples
        (the car stops a little short of the cusp).
        """
        hint = self.path_index if self.mpc_hint is None else self.mpc_hint
        path = self.path
        if self.mpc_run is not None:
            # a multi-point turn's runs cross: the MPC gets the current run only (it projects onto its own path)
            lo, path = self.mpc_run
            hint = min(max(hint - lo, 0), len(path) - 1)
        return MpcReference(path=path, weights=self.weights, v_des=self.v_des, lane_width=self.lane_width,
                            target=self.target, leader=self.leader, obstacles=self.obstacles,
                            path_index=hint)


@dataclass(frozen=True, slots=True)
class _Ctx:
    t: float
    ego: VehicleState
    det: Detections


Guard = Callable[["BehaviourLogic", _Ctx], "str | None"]


@dataclass(frozen=True, slots=True)
class Transition:
    """A row of the transition table: the guard returns the reason (str) when it holds, else None."""

    src: Mode
    dst: Mode
    number: int
    guard: Guard
    label: str


# ----------------------------------------------------------------------------------------------
# guards (side-effect free; they read the logic's timers)


def _g1_crossing_free(bl: BehaviourLogic, c: _Ctx) -> str | None:
    if bl._clear_since is None or c.t - bl._clear_since < bl.cfg.crossing_clear_time - 1e-9:
        return None
    if bl._remaining_to_stop(c) > bl.cfg.release_distance:
        return None
    if bl.precedence_type == 1 and bl._stood_at_stop < bl.cfg.mandatory_stop_time - 1e-9:
        return None
    return "no further detection in the crossing area"


def _g5_stop_cause(bl: BehaviourLogic, c: _Ctx) -> str | None:
    return c.det.stop_cause


def _g2_precedence(bl: BehaviourLogic, c: _Ctx) -> str | None:
    hit = bl._precedence_due(c)
    return None if hit is None else hit[1]


def _g3_leader(bl: BehaviourLogic, c: _Ctx) -> str | None:
    return "leading vehicle detection" if c.det.leader is not None else None


def _g4_no_leader(bl: BehaviourLogic, c: _Ctx) -> str | None:
    if bl._leader_absent_since is not None and c.t - bl._leader_absent_since >= bl.cfg.leader_lost_time - 1e-9:
        return "absence of leading vehicle detection"
    return None


def _g7_jam_confirmed(bl: BehaviourLogic, c: _Ctx) -> str | None:
    if c.det.jam is not None and abs(c.ego.v) < bl.cfg.v_stopped:
        return "jam detection confirmed and vehicle has stopped"
    return None


def _g6_no_on_path(bl: BehaviourLogic, c: _Ctx) -> str | None:
    if bl._no_cause_since is not None and c.t - bl._no_cause_since >= bl.cfg.stop_clear_time - 1e-9:
        return "no further on-path detection"
    return None


def _g8_connection_tracked(bl: BehaviourLogic, c: _Ctx) -> str | None:
    if not bl._plan_received:
        return None
    cs = bl.plan.connection_s
    if cs <= 0.0:
        return "no connection manoeuvre"
    if bl.s_ego >= cs - bl.cfg.connection_end_distance - 0.5 and abs(c.ego.v) < bl.cfg.v_stopped:
        return "connection manoeuvre tracked"
    if bl.s_ego >= cs:
        return "connection manoeuvre tracked"
    return None


def _g9_degraded(bl: BehaviourLogic, c: _Ctx) -> str | None:
    return bl._fault


def _g10_healthy(bl: BehaviourLogic, c: _Ctx) -> str | None:
    if bl._healthy_since is None or c.t - bl._healthy_since < bl.tracking.resume_time - 1e-9:
        return None
    return "perception and localisation healthy again"


def _resume_to(mode: Mode) -> Guard:
    """Transition 10 back to ``mode``: the mode the minimal-risk stop interrupted."""
    def guard(bl: BehaviourLogic, c: _Ctx) -> str | None:
        return _g10_healthy(bl, c) if bl._mrs_from is mode else None
    return guard


CUSP_TOL = 0.15  # m before a cusp / the connection end where v_des becomes 0 in path re-computation
ROUTE_PRESTEER_TOL = math.radians(3.0)  # rad: at a route cusp the wheels steer at standstill until this close
MANOEUVRE_WINDOW = 8  # samples ahead localisation searches within a multi-point turn
TURN_GAP = 40.0  # m: route cusps further apart than this belong to two multi-point turns
ENTRY_STOP = 3  # samples into a multi-point turn's first arc where the car stops to steer to lock


def route_stops(path: Path, connection_s: float) -> tuple[list[int], list[tuple[int, int]]]:
    """The samples where the car stops and steers at standstill on a route with multi-point turns (U-turn
    arcs), and each turn's sample range.

    The route's cusps after the connection manoeuvre, grouped into turns (cusps within TURN_GAP m); per
    turn, also a sample just after the full-lock arc that ends at its first cusp begins (ENTRY_STOP samples
    past the straight lead's end: the car stops there and steers to lock, else the steering-rate limit
    cuts the arc's corner).
    Returns (sorted stop indices, [(first sample of the turn, its last cusp)]).
    """
    cusps = [int(i) for i in path.cusps() if path.s[i] > connection_s + 1e-6]
    stops: list[int] = []
    zones: list[tuple[int, int]] = []
    for c in cusps:
        if not zones or path.s[c] - path.s[zones[-1][1]] > TURN_GAP:
            k = path.curvature[c]
            i = c
            while i > 0 and abs(path.curvature[i - 1] - k) < 1e-9 and path.direction[i - 1] == path.direction[c]:
                i -= 1
            # the stop ENTRY_STOP samples into the arc (sample i is its first): the MPC's feedforward steering
            # at a standing car comes from the sample at its arc length, which must be one of the arc's
            start = min(i + ENTRY_STOP, c - 1)
            if path.s[start] > connection_s + 1e-6 and start > i - 1:
                stops.append(start)
            zones.append((max(i - 1, 0), c))
        zones[-1] = (zones[-1][0], c)
        stops.append(c)
    return stops, zones

STALL_V_DES = 0.3  # m/s; a connection run asking at least this much is expected to move

N, A, S, P, R = Mode.NOMINAL, Mode.ACC, Mode.STOP, Mode.PRECEDENCE, Mode.PATH_RECOMPUTATION
M = Mode.MINIMAL_RISK
_MRS_LABEL = "the path in the direction of travel cannot be seen as free / localisation uncertain"

#: The transition table of Fig. 3 / Table I (priority = order within a source state). Rows 9 and 10,
#: the minimal-risk stop, are an addition to the paper (docs/behaviour.md) and come first.
TRANSITIONS: tuple[Transition, ...] = (
    *(Transition(src, M, 9, _g9_degraded, _MRS_LABEL) for src in (N, A, S, P, R)),
    *(Transition(M, dst, 10, _resume_to(dst), "perception and localisation healthy again")
      for dst in (N, A, S, P, R)),
    Transition(P, N, 1, _g1_crossing_free, "no further detection in the crossing area"),
    Transition(N, S, 5, _g5_stop_cause, "jam detection / parking leading vehicle / close-range obstacle"),
    Transition(N, P, 2, _g2_precedence, "LH turn must be performed / next route node is a precedence node"),
    Transition(N, A, 3, _g3_leader, "leading vehicle detection"),
    Transition(A, S, 5, _g5_stop_cause, "jam detection / parking leading vehicle / close-range obstacle"),
    Transition(A, N, 4, _g4_no_leader, "absence of leading vehicle detection"),
    Transition(S, R, 7, _g7_jam_confirmed, "jam detection confirmed AND vehicle has stopped"),
    Transition(S, N, 6, _g6_no_on_path, "no further on-path detection"),
    Transition(R, N, 8, _g8_connection_tracked, "connection manoeuvre tracked, if present"),
)


def junction_stop_s(path: Path, jc: JunctionCrossing, vehicle: VehicleConfig, margin: float) -> float:
    """Rear-axle arc length (m) of the stop/yield pose before a junction.

    The pose maximises visibility into the crossing area without invading it:
    the front sensors are as far forward as possible while the ego's front
    (bumper corners and centre) stays ``margin`` outside the area polygon. Falls
    back to "front bumper ``margin`` before ``s_entry``" when the polygon is unusable.
    """
    fallback = jc.s_entry - vehicle.rear_to_front_bumper - margin
    area = None if jc.area is None else np.asarray(jc.area, dtype=float)
    if area is None or area.ndim != 2 or len(area) < 3:
        return max(0.0, fallback)
    lo, hi = jc.s_entry - vehicle.rear_to_front_bumper - 10.0, jc.s_exit
    sel = np.nonzero((path.s >= lo) & (path.s <= hi))[0]
    if sel.size == 0:
        return max(0.0, fallback)
    c, s = np.cos(path.heading[sel]), np.sin(path.heading[sel])
    f, hw = vehicle.rear_to_front_bumper, 0.5 * vehicle.width
    pts_x = np.stack([path.x[sel] + c * f - s * v for v in (-hw, 0.0, hw)], axis=1)
    pts_y = np.stack([path.y[sel] + s * f + c * v for v in (-hw, 0.0, hw)], axis=1)
    inside = points_in_polygon(pts_x, pts_y, area, margin).reshape(pts_x.shape).any(axis=1)
    hit = np.nonzero(inside)[0]
    if hit.size == 0:
        return max(0.0, fallback)
    first = hit[0]
    s_touch = float(path.s[sel[max(first - 1, 0)]])  # last sample still outside
    return max(0.0, min(s_touch, jc.s_entry))


class BehaviourLogic:
    """Sensing, detections and FSM of one AVP vehicle; build once, then :meth:`set_plan` / :meth:`step`.

    ``lane_width`` (m) overrides ``cfg.lane_width`` (pass the V2I message's value); ``lefthand`` (the
    message's): a left-hand net, precedence type 2 and the opposite lane mirrored. ``tracking``:
    the tracker, sensor-health monitor and minimal-risk stop (:class:`TrackingConfig`, issue 15);
    None (the default) runs the paper's FSM on the raw perception, as the unit tests of Table I do.
    With it, :meth:`step` tracks what the sensor model perceives; callers of :meth:`decide` pass
    it through :meth:`track` first. Long class: the guards of :data:`TRANSITIONS` read its timers,
    so the FSM's state, timers and per-mode outputs stay together (the guards and the table are
    module-level data). ``vehicle_id`` names the sensor model's own noise stream
    (:func:`~avp_sumo.behaviour.sensing.noise_stream`).
    """

    def __init__(self, cfg: BehaviourConfig, sensors: SensorConfig, vehicle: VehicleConfig,
                 weights: WeightTable, lane_width: float | None = None,
                 tracking: TrackingConfig | None = None, vehicle_id: str = "",
                 lefthand: bool = False) -> None:
        self.cfg = cfg
        self.vehicle = vehicle
        self.weights = weights
        self.lane_width = cfg.lane_width if lane_width is None else lane_width
        self.sensor_model = SensorModel(sensors, vehicle, vehicle_id)  # its own noise stream
        # a left-hand net (the V2I message's ``lefthand``) mirrors precedence type 2: the right turn
        # crosses the oncoming lane, which lies right of the path
        self.across_turn = "right" if lefthand else "left"
        self.detector = Detector(cfg, vehicle, self.lane_width, lefthand)
        # centres (k, 2) (m) of the cars the infrastructure holds before a manoeuvring AVP
        # (WorldSnapshot.held, a V2I notice): set by the agent each step; their queue waits for a
        # while and is never a jam
        self.held: np.ndarray = np.zeros((0, 2))
        # tracking, sensor health and the minimal-risk stop (issue 15): off when ``tracking`` is None
        # (the paper's FSM on the raw perception) or disabled
        self.tracking = tracking if tracking is not None else TrackingConfig(enabled=False)
        self.pipeline = PerceptionPipeline(self.tracking, sensors, vehicle, self.sensor_model) \
            if self.tracking.enabled else None
        self.health: PerceptionHealth | None = None
        self.localisation_fault: str | None = None  # set by the agent from its localiser
        self.ego_sigma = 0.0  # m, the ego's own position σ (localisation): grows the margins
        self._fault: str | None = None
        self._healthy_since: float | None = 0.0
        self._mrs_from: Mode | None = None
        self._mrs_prec: int | None = None
        self._mrs_target_s: float | None = None
        self.mode = Mode.NOMINAL
        self.precedence_type: int | None = None
        self._records: list[TransitionRecord] = []
        self._plan: Plan | None = None
        self.s_ego = 0.0
        self.path_index = 0
        self._reset_plan_state()
        self._leader_absent_since: float | None = None
        self._no_cause_since: float | None = None
        self._clear_since: float | None = None
        self._stood_at_stop = 0.0
        self._was_stopped = False
        self._last_t: float | None = None
        self._v_now = 0.0
        self._stop_target_s: float | None = None
        self._request: ReplanRequest | None = None
        self._plan_received = False
        self._failed_at: tuple[float, float, float] | None = None  # time, jam x, y of the last failed re-plan
        self._last_jam: JamDetection | None = None
        self.last_perception: Perception | None = None

    # -- public API ---------------------------------------------------------------------------
    @property
    def plan(self) -> Plan:
        if self._plan is None:
            from avp_sumo.errors import AvpError
            raise AvpError("BehaviourLogic: set_plan() must be called before step()")
        return self._plan

    @property
    def transitions(self) -> tuple[TransitionRecord, ...]:
        """Every transition taken so far, in order."""
        return tuple(self._records)

    def set_plan(self, plan: Plan, t: float) -> None:
        """Adopt ``plan`` at time ``t`` (s): the initial route, or the answer to a replan request."""
        self._plan = plan
        self._reset_plan_state()
        self._route_stops, self._zones = route_stops(plan.path, plan.connection_s)
        self._spans = self._turn_spans()
        # a precedence manoeuvre belongs to the plan it was entered on (its junction is an index into that
        # plan's junctions, cleared just now): leave it, also when a minimal-risk stop interrupted it; from
        # Nominal, transition 2 enters it again on the new plan while the junction is still ahead
        if self.mode is Mode.PRECEDENCE:
            self._records.append(TransitionRecord(t, Mode.PRECEDENCE, Mode.NOMINAL, 1,
                                                  "new plan: the precedence manoeuvre is taken up on it again"))
            self.mode, self.precedence_type = Mode.NOMINAL, None
        elif self._mrs_from is Mode.PRECEDENCE:
            self._mrs_from, self._mrs_prec = Mode.NOMINAL, None
        # (the answer path re-computation waits for, also when it arrives during a minimal-risk stop)
        if self.mode is Mode.PATH_RECOMPUTATION or self._mrs_from is Mode.PATH_RECOMPUTATION:
            self._plan_received = True
            self._request = None

    def recently_failed(self, t: float, jam_xy: tuple[float, float]) -> bool:
        """A re-plan for a jam within 3 m of ``jam_xy`` failed less than ``replan_retry_time`` s before
        ``t``: the planner need not be asked again (answer with :meth:`replan_failed`, ``new=False``)."""
        f = self._failed_at
        return f is not None and t - f[0] < self.cfg.replan_retry_time \
            and math.hypot(jam_xy[0] - f[1], jam_xy[1] - f[2]) < 3.0

    def replan_failed(self, t: float, jam_xy: tuple[float, float], new: bool = True) -> None:
        """The re-plan request found no route (``new``: the planner said so now, else it was not
        asked again, :meth:`recently_failed`): keep the current route. Path re-computation ends by
        transition 8 (no connection manoeuvre); while the obstacle stays, the jam is detected again
        and the request repeated."""
        if new:
            self._failed_at = (t, jam_xy[0], jam_xy[1])
        self.set_plan(self.plan, t)

    def step(self, t: float, ego: VehicleState, world: WorldSnapshot) -> Decision:
        """One behavioural-logic step at time ``t`` (s) for the ego state and the world without the ego
        (the sensor model perceives it, then :meth:`decide`)."""
        return self.decide(t, ego, self.track(t, ego, self.sensor_model.perceive(ego, world),
                                              not self.sensor_model.anything_within_reach(ego, world)))

    def track(self, t: float, ego: VehicleState, perception: Perception, scene_clear: bool | None = None
              ) -> Perception:
        """The tracker's view of ``perception`` (raw sensor model output, perceived from ``ego`` at
        ``t``) and this step's sensor health; ``perception`` itself when tracking is off.
        ``scene_clear``: the infrastructure reports nothing within the sensors' reach (ends the
        start-up check on an empty scene; None: not known)."""
        if self.pipeline is None:
            return perception
        tp, self.health = self.pipeline.step(t, ego, perception, self.ego_sigma, scene_clear)
        return tp.perception

    def reference(self, t: float, state: VehicleState, perception: Perception) -> MpcReference:
        """:class:`~avp_sumo.behaviour.reference.ReferenceSource`: the MPC reference of :meth:`decide`."""
        return self.decide(t, state, perception).to_mpc_reference()

    def decide(self, t: float, ego: VehicleState, perception: Perception) -> Decision:
        """One behavioural-logic step at time ``t`` (s) for the ego state and what it perceives."""
        plan = self.plan
        dt = 0.0 if self._last_t is None else max(0.0, t - self._last_t)
        self._last_t = t
        self._localise(ego)
        if self.mode is Mode.PATH_RECOMPUTATION and self._plan_received:
            self._pass_cusp(ego)
        elif self.mode is Mode.NOMINAL or self.mode is Mode.ACC:
            self._pass_route_cusp(ego)
        self._v_now = ego.v
        self._update_junctions()
        self.last_perception = perception
        self._update_fault(t)
        scan = self._prec_junction if self.mode is Mode.PRECEDENCE else self._pending
        limit = None if self._pending is None else plan.junctions[self._pending].s_entry
        # the foes of a link that gives way: looked at from precedence_approach before its stop pose,
        # and while yielding there
        yj = self._prec_junction if self.mode is Mode.PRECEDENCE and self._prec_yield else self._yield_pending
        if yj is not None and self.mode is not Mode.PRECEDENCE \
                and self._stop_s(yj) - self.s_ego > self.cfg.precedence_approach:
            yj = None
        det = self.detector.detect(t, ego, perception, plan.path, self.s_ego, self.path_index, plan.junctions,
                                   scan, limit, self.held, yj)
        self._update_timers(t, dt, ego, det)
        ctx = _Ctx(t, ego, det)
        for tr in TRANSITIONS:
            if tr.src is not self.mode:
                continue
            reason = tr.guard(self, ctx)
            if reason is not None:
                self._take(tr, reason, ctx)
                break
        return self._output(ctx)

    # -- internals ------------------------------------------------------------------------------
    def _direction(self) -> int:
        path = self.plan.path
        return 1 if path.direction[min(self.path_index, len(path) - 1)] >= 0 else -1

    def _update_fault(self, t: float) -> None:
        """Why the AVP must make a minimal-risk stop now (None: perception and localisation healthy)."""
        fault = None
        if self.health is not None:
            fault = self.health.fault(self._direction(), self.tracking.seen_min)
        if fault is None:
            fault = self.localisation_fault
        self._fault = fault
        if fault is None:
            if self._healthy_since is None:
                self._healthy_since = t
        else:
            self._healthy_since = None

    def _seen_speed(self) -> float:
        """Highest speed (m/s) from which the car stops within what its usable sensors see, less the standoff."""
        h = self.health
        if h is None:
            return math.inf
        seen = h.seen_ahead if self._direction() > 0 else h.seen_behind
        return math.sqrt(2.0 * self.cfg.b_comf * max(0.0, seen - self.cfg.stop_standoff))

    def _reset_plan_state(self) -> None:
        self._stalled = 0.0  # s standing still although v_des asks for motion (connection runs)
        self._blocked = 0.0  # s a connection run has been held by something standing on it
        self._standstill = 0.0  # s standing in Nominal although v_des asks for motion
        self._blocker: PathObject | None = None
        self._last_v_des = 0.0
        self._handled: set[int] = set()
        self._pending: int | None = None
        self._yield_pending: int | None = None  # the next crossing whose link gives way (V2I yields)
        self._prec_junction: int | None = None
        self._prec_yield = False  # the precedence manoeuvre is at a link that gives way
        self._stop_cache: dict[int, float] = {}
        self._need_global_projection = True
        self._floor_index = 0  # localisation never goes back before this sample (past a tracked connection)
        self._route_stops: list[int] = []  # samples where the car stops and steers: U-turn arcs' (set_plan)
        self._zones: list[tuple[int, int]] = []  # sample ranges of those multi-point turns (first, last cusp)
        self._spans: tuple[tuple[float, float], ...] = ()  # their arc-length spans (turn_spans)
        self._runs: dict[tuple[int, int], Path] = {}  # their direction runs as Paths of their own (the MPC's)
        self._presteer = False  # stopped at a route stop: steering at standstill before the next run

    def _localise(self, ego: VehicleState) -> None:
        path = self.plan.path
        if self._need_global_projection:
            self.path_index = path.project(ego.x, ego.y)
            self._need_global_projection = False
        else:
            # within a multi-point turn its runs cross: a short window (the car moves < 2 m per step at 1 m/s)
            window = MANOEUVRE_WINDOW if any(a <= self.path_index <= b for a, b in self._zones) else 120
            self.path_index = path.project(ego.x, ego.y, hint=max(self.path_index, self._floor_index), window=window)
        self.path_index = max(self.path_index, self._floor_index)
        c = self._next_stop()
        if c is not None and self.path_index > c:
            # never onto the next run before the car has stopped at the cusp (the two runs touch there)
            self.path_index = c
        i = self.path_index
        # refine within the segment for a continuous s
        j = min(i, len(path) - 2)
        ex, ey = path.x[j + 1] - path.x[j], path.y[j + 1] - path.y[j]
        l2 = ex * ex + ey * ey
        f = 0.0 if l2 <= 0 else float(np.clip(((ego.x - path.x[j]) * ex + (ego.y - path.y[j]) * ey) / l2, 0.0, 1.0))
        self.s_ego = float(path.s[j] + f * (path.s[j + 1] - path.s[j]))

    def _is_precedence(self, jc: JunctionCrossing) -> bool:
        return jc.stop or jc.turn == self.across_turn

    def turn_spans(self) -> tuple[tuple[float, float], ...]:
        """Rear-axle arc-length spans (m) of the plan's multi-point turns (U-turn arcs): from the sample
        before the full-lock arc that ends at the turn's first cusp to the U-turn arc's end node (the first
        route node after its last cusp: the join onto the return lane ends there). Empty: none. Set with
        the plan (the agent asks every step)."""
        return self._spans

    def _turn_spans(self) -> tuple[tuple[float, float], ...]:
        path, plan = self.plan.path, self.plan
        out = []
        for a, c in self._zones:
            s_c = float(path.s[c])
            end = min((ns for ns in plan.node_s if ns > s_c + 1e-6), default=float(path.s[-1]))
            out.append((float(path.s[a]), end))
        return tuple(out)

    def precedence_open(self, j: int) -> bool:
        """Whether junction crossing ``j`` of the plan still needs its precedence manoeuvre (a stop
        node or the across turn not yet handled, or the one handled now)."""
        return (self._is_precedence(self.plan.junctions[j]) and j not in self._handled) or j == self._prec_junction

    def _crossing_clear(self, det: Detections) -> bool:
        """The release condition's scan: on a link that gives way, no vehicle on its foe links;
        else (stop node, across turn) nothing in the crossing area and nothing oncoming."""
        return not det.foes if self._prec_yield else det.crossing_clear

    def _precedence_due(self, c: _Ctx) -> tuple[int, str] | None:
        """The junction transition 2 enters Precedence for now, and the reason; None if none.

        A precedence node (stop node, across turn) when the stop pose is within
        ``precedence_approach`` and the ego's front not yet in the junction (behind a leader
        entering first, ACC). A link that gives way (V2I ``yields``, SUMO's junction logic) under
        the same conditions, but only while a vehicle is on one of its foe links (``det.foes``):
        without one the ego drives on as before."""
        s_front = self.s_ego + self.vehicle.rear_to_front_bumper
        cands = [j for j in (self._pending, self._yield_pending) if j is not None]
        for j in sorted(cands, key=lambda k: self.plan.junctions[k].s_entry):
            jc = self.plan.junctions[j]
            if self._stop_s(j) - self.s_ego > self.cfg.precedence_approach or s_front > jc.s_entry + 0.5:
                continue
            ld = c.det.leader
            if ld is not None and ld.s_near < jc.s_entry:  # queue behind the leader first (ACC)
                continue
            if j == self._pending:
                return j, "next route node is a precedence node" if jc.stop else "LH turn must be performed"
            if c.det.foes:
                return j, "next route node is a precedence node (its link gives way)"
        return None

    def _update_junctions(self) -> None:
        s_front = self.s_ego + self.vehicle.rear_to_front_bumper
        self._pending = None
        self._yield_pending = None
        for j, jc in enumerate(self.plan.junctions):
            if j in self._handled or not (self._is_precedence(jc) or jc.foes):
                continue
            if j != self._prec_junction and s_front > jc.s_entry + 0.5:
                self._handled.add(j)  # passed without a precedence manoeuvre (e.g. while in ACC)
                continue
            if j == self._prec_junction:
                continue
            if self._is_precedence(jc):
                self._pending = j
                break
            if self._yield_pending is None:
                self._yield_pending = j  # the first link that gives way before the next precedence node

    def _stop_s(self, j: int) -> float:
        if j not in self._stop_cache:
            self._stop_cache[j] = junction_stop_s(self.plan.path, self.plan.junctions[j], self.vehicle,
                                                  self.cfg.stop_line_margin)
        return self._stop_cache[j]

    def _remaining_to_stop(self, c: _Ctx) -> float:
        if self._prec_junction is None:
            return 0.0
        return self._stop_s(self._prec_junction) - self.s_ego

    def _update_timers(self, t: float, dt: float, ego: VehicleState, det: Detections) -> None:
        """Advance every timer the guards read, once per step (one function: they share the
        step's detections and must all see the same instant)."""
        if det.leader is None:
            if self._leader_absent_since is None:
                self._leader_absent_since = t
        else:
            self._leader_absent_since = None
        if det.stop_cause is None:
            if self._no_cause_since is None:
                self._no_cause_since = t
        else:
            self._no_cause_since = None
        if self.mode is Mode.PRECEDENCE:
            if self._crossing_clear(det):
                if self._clear_since is None:
                    self._clear_since = t
            else:
                self._clear_since = None
            near = self._prec_junction is not None and \
                self._stop_s(self._prec_junction) - self.s_ego <= self.cfg.release_distance
            stopped = abs(ego.v) < self.cfg.v_stopped
            if stopped and near and self._was_stopped:
                self._stood_at_stop += dt  # only whole intervals spent standing count
            elif self._stood_at_stop < self.cfg.mandatory_stop_time:
                self._stood_at_stop = 0.0  # the mandatory stop must be one continuous standstill
        self._was_stopped = abs(ego.v) < self.cfg.v_stopped
        # Nominal standing still with nothing ahead to wait for (v_des well above 0): after
        # restart_time the speed-tracking weight goes up (docs/behaviour.md, design notes 1)
        if self.mode is Mode.NOMINAL and det.leader is None and abs(self._last_v_des) > STALL_V_DES \
                and abs(ego.v) < self.cfg.v_stopped:
            self._standstill += dt
        elif abs(ego.v) >= STALL_V_DES or self.mode is not Mode.NOMINAL:
            self._standstill = 0.0
        # a connection run the MPC does not drive (off its path after a cusp, the remaining turn
        # tighter than the car can follow from there): re-plan from where the car stands
        if self.mode is Mode.PATH_RECOMPUTATION and self._plan_received and self._request is None \
                and abs(self._last_v_des) > STALL_V_DES and abs(ego.v) < self.cfg.v_stopped \
                and self._last_jam is not None:
            self._stalled += dt
            if self._stalled >= self.cfg.stall_time:
                self._stalled = 0.0
                self._plan_received = False
                self._request = replace(self._make_request(t, ego, self._last_jam), stalled=True)
        else:
            self._stalled = 0.0
        # a connection run blocked by something standing on it (e.g. cars queued behind a
        # reversing AVP): after connection_blocked_time that is a jam too, re-plan around it
        if det.on_path and self._free_speed(det) < STALL_V_DES:
            self._blocker = min(det.on_path, key=lambda o: self._free_speed_of(o))  # the binding one
        if self.mode is Mode.PATH_RECOMPUTATION and self._plan_received and self._request is None \
                and abs(ego.v) < self.cfg.v_stopped and abs(self._last_v_des) < STALL_V_DES \
                and self._blocker is not None:
            # (a step without the blocker in view, sensor dropout, does not restart the count)
            self._blocked += dt
            if self._blocked >= self.cfg.connection_blocked_time:
                self._blocked = 0.0
                o = self._blocker
                self._last_jam = JamDetection(o.x, o.y, o.gap, (o.id,), False)
                self._plan_received = False
                self._request = self._make_request(t, ego, self._last_jam)
        elif abs(ego.v) >= self.cfg.v_stopped:
            self._blocked = 0.0
            self._blocker = None

    def _take(self, tr: Transition, reason: str, c: _Ctx) -> None:
        self._records.append(TransitionRecord(c.t, tr.src, tr.dst, tr.number, reason))
        if tr.dst is Mode.MINIMAL_RISK:  # (9) keep the interrupted mode's state for the way back
            self._mrs_from, self._mrs_prec, self._mrs_target_s = tr.src, self.precedence_type, None
            self.mode, self.precedence_type = tr.dst, None
            return
        if tr.src is Mode.MINIMAL_RISK:  # (10) back to the interrupted mode
            self.mode, self._mrs_from = tr.dst, None
            self.precedence_type = self._mrs_prec if tr.dst is Mode.PRECEDENCE else None
            if tr.dst is Mode.STOP:
                self._stop_target_s = None
            return
        if tr.src is Mode.PRECEDENCE and self._prec_junction is not None:
            self._handled.add(self._prec_junction)
            self._prec_junction = None
        self.mode = tr.dst
        self.precedence_type = None
        if tr.dst is Mode.PRECEDENCE:
            due = self._precedence_due(c)
            assert due is not None
            j = due[0]
            self._prec_junction = j
            self._prec_yield = not self._is_precedence(self.plan.junctions[j])
            self._pending = self._yield_pending = None
            self.precedence_type = 1 if self.plan.junctions[j].stop else 2
            self._clear_since = c.t if self._crossing_clear(c.det) else None
            self._stood_at_stop = 0.0
        elif tr.dst is Mode.STOP:
            self._stop_target_s = None
            self._no_cause_since = None
        elif tr.dst is Mode.ACC:
            self._leader_absent_since = None
        elif tr.dst is Mode.PATH_RECOMPUTATION:
            assert c.det.jam is not None
            self._last_jam = c.det.jam
            self._plan_received = False
            self._request = self._make_request(c.t, c.ego, c.det.jam)
        elif tr.dst is Mode.NOMINAL and tr.src is Mode.PATH_RECOMPUTATION:
            self._plan_received = False
            path = self.plan.path
            cs = self.plan.connection_s
            if cs > 0.0:
                # the connection is done: continue from its end (the cusp), not on its backward samples
                j = int(np.searchsorted(path.s, cs - 1e-6))
                while j < len(path) - 1 and path.direction[j] < 0 and path.direction[j + 1] > 0 or \
                        (j < len(path) - 1 and path.direction[j] < 0 and path.s[j] < cs + 0.5):
                    j += 1
                self._floor_index = min(j, len(path) - 1)
                self.path_index = max(self.path_index, self._floor_index)
                self.s_ego = max(self.s_ego, float(path.s[self.path_index]))

    def _make_request(self, t: float, ego: VehicleState, jam: JamDetection) -> ReplanRequest:
        plan = self.plan
        last = None
        for node, s in zip(plan.route_nodes, plan.node_s, strict=False):
            if s <= self.s_ego + 1e-6:
                last = node
        return ReplanRequest(jam.x, jam.y, t, ego, last, jam)

    def _base_speed(self) -> float:
        """Cruise or turn speed from the curvature just ahead, signed by the path direction."""
        path = self.plan.path
        i = self.path_index
        s_hi = self.s_ego + self.vehicle.rear_to_front_bumper + self.cfg.turn_preview
        j = int(np.searchsorted(path.s, s_hi, side="right"))
        kmax = float(np.max(np.abs(path.curvature[i:max(j, i + 1)])))
        v = self.cfg.v_turn if kmax > self.cfg.turn_curvature else self.cfg.v_cruise
        if path.direction[min(i, len(path) - 1)] < 0:
            return max(self.cfg.v_reverse, -v)
        return v

    def _obstacles(self, ego: VehicleState) -> tuple[Obstacle, ...]:
        p = self.last_perception
        if p is None or len(p) == 0 or self.cfg.mpc_max_obstacles == 0:
            return ()
        d = np.hypot(p.x - ego.x, p.y - ego.y)
        # only obstacles on the side the car travels towards: a car waiting behind the ego must not
        # push it forward through the repulsive potential (design notes 2)
        i = min(self.path_index, len(self.plan.path) - 1)
        sgn = float(self.plan.path.direction[i]) or 1.0
        along = (p.x - ego.x) * math.cos(ego.theta) + (p.y - ego.y) * math.sin(ego.theta)
        ahead = sgn * along > -(self.vehicle.rear_overhang if sgn > 0 else self.vehicle.rear_to_front_bumper)
        by_d = np.argsort(d)  # nearest first; the selection keeps that order (one pass, no per-object indexing)
        order = by_d[(d[by_d] <= self.cfg.mpc_obstacle_range) & ahead[by_d]][: self.cfg.mpc_max_obstacles]
        # a person is given a wider berth: its footprint grows by pedestrian_mpc_margin on every side
        grow = np.where(p.person, 2.0 * self.cfg.pedestrian_mpc_margin, 0.0)[order]
        cols = zip(p.x[order].tolist(), p.y[order].tolist(), p.heading[order].tolist(),
                   (p.length[order] + grow).tolist(), (p.width[order] + grow).tolist(), p.speed[order].tolist(),
                   strict=True)
        return tuple(Obstacle(*c) for c in cols)

    def _near_bay(self, weights: ModeWeights) -> tuple[ModeWeights, float, tuple[float, float, float]] | None:
        path = self.plan.path
        if path.length - self.s_ego > self.cfg.near_bay_distance:
            return None
        st = self.weights.stop
        # v_des falls along a comfortable braking profile to 0 at the proximity pose (design notes 3);
        # the target-pose terms do the final metre
        # (the remaining distance is measured before this step's motion: subtract one step of travel)
        rem = max(0.0, path.length - self.s_ego - abs(self._v_now) * self.cfg.step_preview)
        v_des = min(abs(self._base_speed()), math.sqrt(2.0 * self.cfg.b_comf * rem))
        return replace(weights, Q1=st.Q1, Q2=st.Q2, Q3=st.Q3), v_des, path_pose_at(path, path.length)

    def _output(self, c: _Ctx) -> Decision:
        """The state outputs of the module docstring (v_des, target, weights), one branch per mode
        (kept in one function so that the modes' outputs can be read side by side)."""
        cfg, det, path = self.cfg, c.det, self.plan.path
        target: tuple[float, float, float] | None = None
        leader = None if det.leader is None else (det.leader.gap, det.leader.v_along)
        request = None
        mode = self.mode
        if mode is Mode.NOMINAL or mode is Mode.ACC:
            weights = self.weights.nominal if mode is Mode.NOMINAL else self.weights.acc
            v_des = self._base_speed()
            if det.long_range_obstacle is not None and v_des > 0:
                v_des = min(v_des, cfg.v_obstacle)
            if v_des > 0:
                v_des = min(v_des, self._free_speed(det))
            if self._standstill >= cfg.restart_time and weights.Q4 < cfg.connection_q4:
                weights = replace(weights, Q4=cfg.connection_q4)
            nb = self._near_bay(weights)
            if nb is not None:
                weights, v_des, target = nb
                target = path_pose_at(path, min(path.length, self._free_s(det)))
            rc = self._route_cusp_output(c.ego, weights, v_des)
            if rc is not None:  # (target: None while steering at standstill; inf: unchanged)
                weights, v_des, s_cusp = rc
                if s_cusp is None:
                    target = None
                elif math.isfinite(s_cusp):
                    target = path_pose_at(path, min(s_cusp, self._free_s(det)))
            # (after the near-bay profile, and on reverse segments too)
            v_des = math.copysign(min(abs(v_des), self._free_speed(det)), v_des)
        elif mode is Mode.STOP:
            weights, v_des = self.weights.stop, 0.0
            s_t = self._stop_target(c)
            target = path_pose_at(path, s_t)
        elif mode is Mode.MINIMAL_RISK:
            # brake to a stop on a profile of mrs_decel (constraints (3) hold: the MPC enforces them),
            # never beyond what stands on the path; the stop pose only moves back (arc length grows in
            # the direction of travel, reverse runs included)
            weights, v_des = self.weights.stop, 0.0
            s_t = min(self.s_ego + c.ego.v * c.ego.v / (2.0 * self.tracking.mrs_decel), self._free_s(det))
            if self._mrs_target_s is not None:
                s_t = min(s_t, self._mrs_target_s)
            s_t = max(s_t, self.s_ego)
            self._mrs_target_s = s_t
            target = path_pose_at(path, s_t)
        elif mode is Mode.PRECEDENCE:
            weights = self.weights.precedence
            assert self._prec_junction is not None
            s_stop = self._stop_s(self._prec_junction)
            rem = max(0.0, s_stop - self.s_ego)
            v_cap = cfg.v_turn if self.precedence_type == 1 else cfg.v_scan
            v_des = min(v_cap, math.sqrt(2.0 * cfg.b_comf * rem), self._free_speed(det))
            s_tar = s_stop
            if cfg.target_lead_time > 0.0:  # a reachable target: no faster than v_cap towards the stop
                s_tar = min(s_stop, self.s_ego + v_cap * cfg.target_lead_time)
            # a target beyond what stands on the path pulled the car into a car queued at the stop
            target = path_pose_at(path, min(s_tar, self._free_s(det)))
        else:  # path re-computation
            weights = self.weights.jam_retro
            request = self._request
            if not self._plan_received:
                v_des = 0.0
                target = path_pose_at(path, self.s_ego)
            else:
                i = min(self.path_index, len(path) - 1)
                backward = path.direction[i] < 0
                v_des = cfg.v_reverse if backward else cfg.v_connect
                if not backward and weights.Q4 < cfg.connection_q4:
                    # Table II's column has Q4 = 0: forward connection runs track their speed with
                    # connection_q4, reverse runs keep the column (design notes 4)
                    weights = replace(weights, Q4=cfg.connection_q4)
                # the end of the current direction run: the next cusp or the connection's end, on a
                # braking profile that stops the car at it, so that the next run starts on its path
                _, s_end = self._run_end(i)
                rem = s_end - self.s_ego - abs(c.ego.v) * cfg.step_preview
                if rem <= CUSP_TOL:
                    v_des = 0.0
                else:
                    v_des = math.copysign(min(abs(v_des), math.sqrt(2.0 * cfg.b_comf * rem)), v_des)
                # both ways: on a reverse run the detections look along the path too (behind the car)
                v_des = math.copysign(min(abs(v_des), self._free_speed(det)), v_des)
                # the run's end bounded by what stands on it, as in Precedence: the target-pose terms
                # pulled a car into one standing on a forward connection (docs/behaviour.md, design notes 7)
                target = path_pose_at(path, min(s_end, self._free_s(det)))
        # what the usable sensors see bounds the speed in every mode (issue 15; unbounded without tracking)
        v_des = math.copysign(min(abs(v_des), self._seen_speed()), v_des)
        self._last_v_des = float(v_des)
        # told to stand with no room ahead: the MPC's potential terms (noisy tracks beside the car) must
        # not set a standing car in motion towards what stands within stop_standoff (design notes 8)
        hold = self._direction() if v_des == 0.0 and self._no_room(det) else 0
        # told to stop: whatever the MPC's terms say, never accelerate towards the stop (design notes 9:
        # after a resume into Nominal the MPC kept accelerating in Stop into the car it had stopped for)
        brake = self._direction() if v_des == 0.0 else 0
        return Decision(c.t, mode, self.precedence_type, weights, float(v_des), target, leader,
                        self._obstacles(c.ego), request, det, path, self.path_index, self.lane_width,
                        self._mpc_hint(), hold, brake, self._mpc_run())

    def _mpc_run(self) -> tuple[int, Path] | None:
        """(first sample, the run as its own Path) of the direction run the car is on, inside a multi-point turn
        (from its first arc to the run after its last cusp); None elsewhere. Cached per run."""
        i = self.path_index
        if not any(a <= i <= b for a, b in self._zones) and not any(b < i <= self._run_end_index(b + 1)
                                                                     for _a, b in self._zones):
            return None
        path = self.plan.path
        lo = max([a for a, _b in self._zones if a <= i] + [c + 1 for c in self._route_stops
                                                             if c < i and path.direction[c] != path.direction[c + 1]])
        hi = self._run_end_index(lo)
        key = (lo, hi)
        run = self._runs.get(key)
        if run is None:
            sl = slice(lo, hi + 1)
            run = self._runs[key] = Path(path.x[sl], path.y[sl], path.heading[sl], path.curvature[sl],
                                         path.direction[sl], path.s[sl] - path.s[lo])
        return lo, run

    def _run_end_index(self, i: int) -> int:
        """Last sample of the direction run at sample ``i`` (the next cusp, or the path's end)."""
        path = self.plan.path
        i = min(i, len(path) - 1)
        k = np.nonzero(path.direction[i:] != path.direction[i])[0]
        return i + int(k[0]) - 1 if k.size else len(path) - 1

    def _no_room(self, det: Detections) -> bool:
        """Nothing may be approached in the direction of travel: an object on the path is within
        ``stop_standoff``, or the usable sensors see no farther than that."""
        if det.on_path and det.on_path[0].gap <= self.cfg.stop_standoff:
            return True
        h = self.health
        if h is None:
            return False
        return (h.seen_ahead if self._direction() > 0 else h.seen_behind) <= self.cfg.stop_standoff

    def _free_speed(self, det: Detections) -> float:
        """Highest speed (m/s) from which the car still stops ``stop_standoff`` m behind what is on its path.

        Bounds v_des in Nominal, ACC, Precedence and on connection runs.

        v = sqrt(v_obj² + 2·b_comf·(gap − standoff)) over the objects ahead on the path: the jerk
        limit leaves the MPC no stop short of a queue it approaches faster (design notes 5).
        """
        return min((self._free_speed_of(o) for o in det.on_path), default=math.inf)

    def _free_speed_of(self, o: PathObject) -> float:
        vo = max(0.0, o.v_along)
        return math.sqrt(vo * vo + 2.0 * self.cfg.b_comf * max(0.0, o.gap - self.cfg.stop_standoff))

    def _free_s(self, det: Detections) -> float:
        """Rear-axle arc length (m) the car may reach: ``stop_standoff`` behind the first object on its path."""
        if not det.on_path:
            return math.inf
        return self.s_ego + max(0.0, det.on_path[0].gap - self.cfg.stop_standoff)

    def _run_end(self, i: int) -> tuple[int, float]:
        """Last sample index and arc length (capped at the connection's end) of the direction run at ``i``."""
        path = self.plan.path
        d = path.direction
        k = np.nonzero(d[i:] != d[i])[0]
        j = i + int(k[0]) - 1 if k.size else len(path) - 1
        return j, min(float(path.s[j]), self.plan.connection_s)

    def _pass_cusp(self, ego: VehicleState) -> None:
        """Stopped at a cusp inside the connection manoeuvre: localise on the next run from now on.

        Otherwise localisation keeps the first run's direction and the car drives on past the cusp
        (design notes 6).
        """
        i = min(self.path_index, len(self.plan.path) - 1)
        j, s_end = self._run_end(i)
        cs = self.plan.connection_s
        if s_end < cs - 1e-6 and abs(ego.v) < self.cfg.v_stopped and s_end - self.s_ego <= CUSP_TOL + 0.5:
            self._floor_index = min(j + 1, len(self.plan.path) - 1)
            self.path_index = self._floor_index
            self.s_ego = float(self.plan.path.s[self.path_index])

    def _next_stop(self) -> int | None:
        """Sample index of the next route stop (a cusp, or where a multi-point turn begins) not yet passed."""
        for c in self._route_stops:
            if c >= self._floor_index:
                return c
        return None

    def _pass_route_cusp(self, ego: VehicleState) -> None:
        """Stopped at a route stop (a U-turn arc's multi-point turn: its start or a cusp): localise on the next
        run from now on and steer at standstill first (:meth:`_route_cusp_output`), as at a connection's cusp."""
        c = self._next_stop()
        if c is None or abs(ego.v) >= self.cfg.v_stopped:
            return
        if float(self.plan.path.s[c]) - self.s_ego <= CUSP_TOL + 0.5:
            self._floor_index = min(c + 1, len(self.plan.path) - 1)
            self.path_index = self._floor_index
            self.s_ego = float(self.plan.path.s[self.path_index])
            self._presteer = True

    def _route_cusp_output(self, ego: VehicleState, weights: ModeWeights, v_des: float
                           ) -> tuple[ModeWeights, float, float | None] | None:
        """(weights, v_des, target arc length: None no target, inf unchanged) at a multi-point turn, None elsewhere.

        Just past a cusp the car first steers at standstill (v_des 0, no target) until the wheels are
        within ROUTE_PRESTEER_TOL of the next run's steering (the steering-rate limit would otherwise
        cost the run its curvature at full lock). Within ``near_bay_distance`` before a cusp v_des falls
        on a comfortable braking profile (b_comf) to 0 at it and the target-pose terms (the Stop column's
        Q1..Q3) pull to it, as near the bay. On reverse runs v_des is the base speed's, ``v_reverse``.
        """
        path = self.plan.path
        if self._presteer:
            i = min(self.path_index + 1, len(path) - 1)
            ff = math.atan(self.vehicle.wheelbase * float(path.direction[i] * path.curvature[i]))
            if abs(ego.delta - ff) > ROUTE_PRESTEER_TOL:
                return weights, 0.0, None
            self._presteer = False
        in_turn = any(a <= self.path_index <= b for a, b in self._zones)
        if in_turn:  # inside the multi-point turn: at manoeuvring speed, |v_reverse| both ways
            v_des = math.copysign(min(abs(v_des), abs(self.cfg.v_reverse)), v_des)
        c = self._next_stop()
        if c is None or float(path.s[c]) - self.s_ego > self.cfg.near_bay_distance:
            return (weights, v_des, math.inf) if in_turn else None
        s_c = float(path.s[c])
        st = self.weights.stop
        rem = s_c - self.s_ego - abs(self._v_now) * self.cfg.step_preview
        v = 0.0 if rem <= CUSP_TOL else min(abs(v_des), math.sqrt(2.0 * self.cfg.b_comf * rem))
        return replace(weights, Q1=st.Q1, Q2=st.Q2, Q3=st.Q3), math.copysign(v, v_des), s_c

    def _mpc_hint(self) -> int | None:
        if self._floor_index <= 0 or (self.mode is Mode.PATH_RECOMPUTATION and not self._plan_received):
            return None
        return min(max(self.path_index, self._floor_index + 4), len(self.plan.path) - 1)

    def _stop_target(self, c: _Ctx) -> float:
        """Rear-axle arc length of the stop pose: before the stop cause, no later than comfortable braking."""
        det = c.det
        cause_s = None
        if det.jam is not None:
            cause_s = det.jam.gap
        if det.close_obstacle is not None:
            cause_s = det.close_obstacle.gap if cause_s is None else min(cause_s, det.close_obstacle.gap)
        if det.jam is not None or det.close_obstacle is not None:
            cause_s = None if cause_s is None else cause_s - self.cfg.stop_standoff
        if det.parking_leader is not None:
            # a car manoeuvring into a bay needs the aisle behind it: wait further back
            s_p = det.parking_leader.gap - max(self.cfg.stop_standoff, self.cfg.parking_standoff)
            cause_s = s_p if cause_s is None else min(cause_s, s_p)
        s_brake = self.s_ego + c.ego.v * c.ego.v / (2.0 * self.cfg.b_comf)
        s_t = s_brake if cause_s is None else min(s_brake, self.s_ego + cause_s)
        if self._stop_target_s is not None:
            s_t = min(s_t, self._stop_target_s)
        s_t = max(s_t, self.s_ego)
        self._stop_target_s = s_t
        return s_t
