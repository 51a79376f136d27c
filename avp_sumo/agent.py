"""One AVP vehicle's stack: sense → decide → plan → control (no SUMO here).

Built once per vehicle at the drop-off from its V2I message: Global Planner
(graph + first plan), behavioural logic (sensors, detections, FSM) and the
MPC. Each :meth:`AvpAgent.step` takes the world snapshot at time t, advances
the vehicle's model state by Ts and returns a :class:`~avp_sumo.contract.StepResult`
(new state, typed events, what the simulator must do); the runner applies it.

What the vehicle is doing is its *mission* (:mod:`avp_sumo.mission`): driving,
parking, parked, unparking, to the pick-up, picked up (or no bay, lost, failed).
One handler per live phase computes the step's MPC reference (or decides that the
vehicle does not move this step); :meth:`AvpAgent.step` then runs controller →
model → metrics for it, the same for every phase.

Stopped at the chosen bay's proximity pose on the aisle (within 0.3 m and 5°)
the vehicle starts *parking*: the Parking Planner
(:mod:`avp_sumo.planning.parking`) plans the manoeuvre into the bay against the
parked cars around it and the MPC tracks it in the parking mode; at its end
``parked_in`` is ``"bay"``. When ``ParkingConfig.in_bay`` says no (``enabled = false``, or
left unset on a scenario whose ``avp.parking`` param says ``proximity``, as the paper lot's; or
when no manoeuvre exists into any assigned bay) the vehicle is placed in the bay
instantly, as SUMO parks its cars, ``parked_in = "proximity"``. When the
manoeuvre into a bay fails, that bay is dropped and the Global Planner
connects to the next assigned one (event ``parking_failed``).

Summon (:meth:`AvpAgent.request_pickup`, or the vehicle param
``avp.pickup_at``): the parked vehicle leaves its bay (the reverse of a
parking manoeuvre, to the bay's proximity pose), the Global Planner routes it
from there to the pick-up node (:attr:`AvpAgent.pickup_node`) with the normal
behavioural logic (jams, precedence, re-planning) and it stops there
(``picked_up``).

The agent asks the Global Planner questions (:class:`~avp_sumo.planning.plan.PlanRequest`)
and keeps the answers' context itself: the arcs blocked by jams, the bays given up and the
current targets (the assigned bays, or the pick-up point as a pseudo bay).
"""

from __future__ import annotations

import math
import time as _time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from avp_sumo import events as E
from avp_sumo.basetypes import Pose, VehicleConfig, VehicleState, wrap_angle
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode, ReplanRequest
from avp_sumo.behaviour.localisation import Localiser, reexpress
from avp_sumo.behaviour.parking import (
    Objects,
    ParkingReference,
    moving_too_close,
    parking_scene,
    standing_near,
    with_standing,
)
from avp_sumo.behaviour.sensing import Perception
from avp_sumo.behaviour.watchdog import Action, Watchdog
from avp_sumo.config import AvpConfig
from avp_sumo.contract import BayNotice, Clearance, StepResult
from avp_sumo.control.interface import ControlResult, MpcReference
from avp_sumo.control.model import step_model
from avp_sumo.control.mpc import build_controller
from avp_sumo.corridor import corridor_half_width, corridor_points
from avp_sumo.infrastructure.v2i import Bay, V2IMessage
from avp_sumo.metrics import AgentMetrics, SafetyRecord, StepRecord
from avp_sumo.mission import Mission, Phase
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.parking import (
    ParkingFailure,
    ParkingManoeuvre,
    ParkingScene,
    bay_pose_error,
    entrance_bay,
    footprints_hit,
    plan_parking,
    plan_unpark,
)
from avp_sumo.planning.path import Path
from avp_sumo.planning.plan import Plan, PlanRequest, Unreachable
from avp_sumo.world import WorldSnapshot

PARK_POS_TOL = 0.3  # m
BRAKE_V_EPS = 1e-6  # m/s below which the brake clip takes the path's direction as the car's motion
HOLD_SLACK = 0.05  # m a held car may still roll from where it stood (a standstill, not a clamp on noise)
PARK_ANGLE_TOL = math.radians(5.0)
# the pick-up point is a handover to the driver, not a bay: the heading need only be roughly the lane's (a car
# braked at the end of a turn stood 0.00 m from its goal, 6.0 deg off, for good: paper lot with summon, seed 1)
PICKUP_ANGLE_TOL = math.radians(15.0)
END_S_TOL = 1.0  # m of path left: at its end, whatever the heading (the manoeuvre is planned from the pose)
PARK_SPEED_TOL = 0.05  # m/s
PICKUP_ID = "pickup"  # the pseudo bay of the pick-up point
JAM_SAME_M = 3.0  # m; jams closer than this are the same one (as BehaviourLogic.recently_failed)
NO_CLEARANCE = Clearance()  # nothing measured
# m before a junction's entry (front bumper) from which a car driving through it on its lanes announces
# its crossing to the simulator's traffic: 3.6 s at the lot's 2.78 m/s, room for a 4.17 m/s car to
# brake (docs/traffic.md, "SUMO cars yield to an AVP crossing a junction")
CROSSING_ANNOUNCE_M = 10.0


@dataclass(frozen=True, eq=False)
class _Move:
    """What a phase handler asks the controller to do this step, and how the step is recorded.

    ``label``: the telemetry mode (FSM mode, or the phase during a manoeuvre); ``where``: the
    new state's (arc length, path index) on ``ref.path``; ``then``: called after the move at the
    end of the step's time (arrival checks).
    """

    ref: MpcReference
    label: str
    precedence: int | None
    fsm_mode: bool
    where: Callable[[VehicleState], tuple[float, int]]
    then: Callable[[float, WorldSnapshot], None] | None = None
    hold: int = 0  # the FSM's Decision.hold: no motion in this direction (+1 forward, -1 reverse)
    brake: int = 0  # the FSM's Decision.brake: no acceleration in this direction (v_des = 0)
    stand: bool = False  # a manoeuvre's v_des = 0 (held or presteering): no motion in either direction
    path: Path | None = None  # the path ``where`` indexes when not ``ref.path`` (a multi-point turn's run to the MPC)



def accel_window(veh: VehicleConfig, ts: float, a: float) -> tuple[float, float]:
    """The accelerations (m/s²) reachable from ``a`` in one step of ``ts`` s within the jerk and
    acceleration bounds of (3)."""
    a_p = min(max(a, veh.a_min), veh.a_max)
    return max(veh.a_min, a_p + veh.jerk_min * ts), min(veh.a_max, a_p + veh.jerk_max * ts)

class AvpAgent:
    """The AVP stack of one vehicle, from the drop-off until it is parked (or picked up).

    Long class, on purpose: it owns the vehicle's mission and one handler per phase (driving,
    manoeuvring, parked); the pieces it coordinates (FSM, planners, MPC, metrics) live in
    their own modules.
    """

    def __init__(self, msg: V2IMessage, cfg: AvpConfig, t0: float = 0.0, solver: str | None = None) -> None:
        """Build the vehicle's whole stack once (planner and first plan, FSM, MPC, perception,
        localisation, watchdog, mission); ``t0``: the take-over time (s); ``solver``: the MPC's QP
        solver override. Long: it only wires the parts together, one attribute each."""
        self.msg = msg
        self.cfg = cfg
        self.id = msg.vehicle_id
        self.t0 = t0
        self.planner = GlobalPlanner(msg, cfg.vehicle, cfg.planner)
        self.plan: Plan = self.planner.plan_or_raise()
        self.first_bay = self.plan.bay.id
        self.behaviour = BehaviourLogic(cfg.behaviour, cfg.sensors, cfg.vehicle, cfg.mpc.weights,
                                        lane_width=msg.lane_width, tracking=cfg.tracking, vehicle_id=self.id,
                                        lefthand=msg.lefthand)
        self.behaviour.set_plan(self.plan, t0)
        self.controller = build_controller(cfg.vehicle, cfg.mpc, solver)
        d = msg.drop_off
        self.state = VehicleState(d.x, d.y, d.theta)  # the true state (the plant); the stack uses `sensed`
        # localisation (issue 15): DGPS + IMU/odometry EKF, seeded like the sensors; None = exact state
        self.localiser = Localiser(cfg.localisation, self.state, cfg.sensors.seed, self.id) \
            if cfg.localisation.enabled else None
        self.loc_error_max = 0.0  # m, largest true error of the estimate (metrics only)
        self.proximity_error: float | None = None  # m, true distance from the proximity pose on arrival
        self.last_motion: tuple[VehicleState, float, float] | None = None  # (state, a, w_delta) of the last Ts
        self.minimal_risk_stops = 0
        self._hold_anchor: tuple[float, float, int] | None = None  # where a held car stood (x, y, direction; 2 both)
        self._mrs_t: float | None = None
        self._mrs_reason = ""  # why the current (or last) minimal-risk stop began
        self._seen: tuple[float, Perception] | None = None
        self.metrics = AgentMetrics(cfg.vehicle, cfg.mpc.ts)
        self.mission = Mission(t0)
        self.watchdog = Watchdog(cfg.behaviour.watchdog)  # no silent standstill (issue 15)
        self._watched_plan: Plan | None = None
        # what the Global Planner is asked against (the agent's, never the planner's)
        self._targets: tuple[Bay, ...] = msg.bays
        self._blocked: frozenset[tuple[int, int]] = frozenset()
        self._excluded: frozenset[str] = frozenset()
        # what each jam added to them: (jam (x, y) m, arcs, bays), so that a jam that has gone can be lifted
        self._jam_blocks: list[tuple[tuple[float, float], frozenset[tuple[int, int]], frozenset[str]]] = []
        self.parked_in: str = ""
        self.time_parked: float | None = None
        self.jams: list[tuple[float, float]] = []
        self.modes_time: Counter[str] = Counter()  # control steps per FSM mode (driving)
        self.phases_time: Counter[str] = Counter()  # control steps per manoeuvre phase
        self.cost: dict[str, float] = {}
        self._n_transitions = 0
        self._replan_t: float | None = None
        self.last_mode = Mode.NOMINAL
        self.last_decision = None
        # parking / summon (see the module docstring)
        self.tracker: ParkingReference | None = None  # the manoeuvre's reference source
        self.manoeuvre: ParkingManoeuvre | None = None
        self.parking_failures: list[dict[str, object]] = []
        self.park_error: tuple[float, float, float] | None = None
        self._man_steps = 0
        self._man_t0 = 0.0
        self.pickup_at: float | None = None  # requested pick-up time (s of simulation time)
        self.pickup_requested_t: float | None = None
        self.time_picked_up: float | None = None
        self.left_bay: str | None = None  # the bay it has left (summon)
        self._parked_bay: Bay | None = None
        self._pickup_node = -1
        self._bay_areas: dict[str, object] = {}  # the last bay's drivable area (parking_scene)
        self._held = 0.0
        self._summon_retry_t = -math.inf
        self._held_events = 0
        self._summon_waits = 0
        # this step's output (reset by step())
        self._events: list[E.Event] = []
        self._route_changed = False
        self._notice: BayNotice | None = None
        self._bay_left: str | None = None
        self._handlers: dict[Phase, Callable[[float, WorldSnapshot], _Move | None]] = {
            Phase.DRIVING: self._drive, Phase.TO_PICKUP: self._drive,
            Phase.PARKING: self._manoeuvre_step, Phase.UNPARKING: self._manoeuvre_step,
            Phase.PARKED: self._wait_parked,
        }

    # -- derived state -----------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        return self.mission.phase

    @property
    def status(self) -> str:
        return self.mission.status

    @property
    def parked(self) -> bool:
        return self.mission.parked

    @property
    def done(self) -> bool:
        """Nothing more to do (the runner stops stepping it): terminal, or parked with no pick-up asked."""
        return self.mission.done(self.pickup_at is not None)

    @property
    def picked_up(self) -> bool:
        return self.mission.phase is Phase.PICKED_UP

    @property
    def in_bay(self) -> bool:
        """Standing in its bay (the simulator shows it parked there)."""
        return self.parked and self.parked_in in ("bay", "proximity")

    @property
    def off_lanes(self) -> bool:
        """Whether the vehicle may be off its lanes now: a parking/unparking manoeuvre or a
        connection manoeuvre (path re-computation)."""
        return self.phase in (Phase.PARKING, Phase.UNPARKING) or (not self.parked and (
            self.last_mode is Mode.PATH_RECOMPUTATION or self.behaviour.s_ego < self._connection_until()
            or self._turn_span() is not None))

    def _turn_span(self) -> tuple[float, float] | None:
        """The rear-axle arc-length span (m) of the route's multi-point turn (a U-turn arc) the vehicle is
        in or about to begin: from when its front is ``CROSSING_ANNOUNCE_M`` before the turn until its rear
        bumper has passed the turn's end (None: none).

        Why: the turn sweeps both lanes and reverses over its own lane; SUMO's cars, oncoming or following,
        must stop before it (seen: a follower queued 2.5 m behind the turn's start left the reverse run no
        room, and the AVP re-planned to the same turn for 30 minutes)."""
        if self.phase not in (Phase.DRIVING, Phase.TO_PICKUP) or self.parked:
            return None
        veh, s = self.cfg.vehicle, self.behaviour.s_ego
        front, rear = s + veh.rear_to_front_bumper, s - veh.rear_overhang
        for a, b in self.behaviour.turn_spans():
            if front >= a - CROSSING_ANNOUNCE_M and rear < b:
                return a, b
        return None

    def _connection_until(self) -> float:
        """Rear-axle arc length (m) on the plan up to which the vehicle is still off its lanes after a
        connection manoeuvre: the connection's end, or, when the car ends it with its body inside a
        junction crossing, where its rear bumper leaves that junction (0: no connection).

        Why: ended inside a junction, the car restarts from standstill on its route's link, but SUMO
        has it on the junction lane nearest its pose (a right turn's, in the soak's
        ``small_noise_0.5_a480_o0.5_s5``), with that lane's route (synced again only on a normal edge):
        no foe for the cars crossing the junction. There the corridor hold ended with the connection and
        bg4, released, drove at 4.2 m/s across ego1's crossing into it. So the corridor (and the
        manoeuvring placement) lasts until the car has crossed."""
        cs = self.plan.connection_s
        if cs <= 0.0:
            return 0.0
        veh = self.cfg.vehicle
        for jc in self.plan.junctions:
            if cs + veh.rear_to_front_bumper > jc.s_entry and cs - veh.rear_overhang < jc.s_exit:
                return max(cs, jc.s_exit + veh.rear_overhang)
        return cs

    @property
    def bay_id(self) -> str:
        return self.plan.bay.id

    @property
    def sensed(self) -> VehicleState:
        """The state the stack uses: the EKF's estimate with localisation on, else the exact state."""
        return self.state if self.localiser is None else self.localiser.estimate

    def _perceive(self, world: WorldSnapshot) -> Perception:
        """What the stack perceives of ``world``: the sensors sit on the real car; with localisation on
        their data are placed with the estimated pose; then the tracker (once per snapshot)."""
        if self._seen is not None and self._seen[0] == world.t:
            return self._seen[1]
        p = self.behaviour.sensor_model.perceive(self.state, world)
        if self.localiser is not None:
            p = reexpress(p, self.state, self.localiser.estimate)
        # the lot's infrastructure knows where every road user is: it vouches for an empty scene
        # (nothing within the sensors' reach of the real car), which no sensor check can confirm
        clear = not self.behaviour.sensor_model.anything_within_reach(self.state, world)
        p = self.behaviour.track(world.t, self.sensed, p, clear)
        self._seen = (world.t, p)
        return p

    def tracks_at(self, t: float) -> bool:
        """Whether this agent's step at ``t`` (s, the snapshot's time) runs its tracker, as far as can be
        told before it: a tracker on, not yet run at ``t``, and a phase whose handler perceives (driving;
        a manoeuvre watching through the sensors). The batched tick prepares the tracking of these."""
        if self.behaviour.pipeline is None or (self._seen is not None and self._seen[0] == t):
            return False
        ph = self.mission.phase
        return ph in (Phase.DRIVING, Phase.TO_PICKUP) or (
            ph in (Phase.PARKING, Phase.UNPARKING) and self.cfg.parking.perception != "ground_truth")

    def _place(self, state: VehicleState) -> None:
        """Put the car at ``state`` without driving there (placed in / taken out of a bay, as SUMO
        parks its cars): the localiser starts again from the known pose."""
        self.state = state
        self.last_motion = None
        if self.localiser is not None:
            self.localiser.reset(state)

    def _tick(self, key: str, t0: float) -> float:
        t1 = _time.perf_counter()
        self.cost[key] = self.cost.get(key, 0.0) + (t1 - t0)
        return t1

    # -- the step ------------------------------------------------------------------------
    def step(self, t: float, world: WorldSnapshot, clearance: Clearance = NO_CLEARANCE) -> StepResult:
        """One control step at time ``t`` (s): the phase's reference → controller → model → metrics.

        ``world``: every other vehicle (not this one); ``clearance``: what the runner measured
        for this vehicle (telemetry only). The same as :meth:`begin_step`, the controller's
        ``step`` on its reference, then :meth:`finish_step` (how the batched tick runs it).
        """
        move = self.begin_step(t, world)
        res_c = None
        if move is not None:
            c0 = _time.perf_counter()
            res_c = self.controller.step(self.sensed, move.ref)
            self._tick("mpc", c0)
        return self.finish_step(t, world, clearance, move, res_c)

    def begin_step(self, t: float, world: WorldSnapshot) -> _Move | None:
        """First half of :meth:`step`: the mission phase's handler (sense, decide, plan). Returns the
        move whose ``ref`` the controller must track this step, or None when the vehicle does not
        move. The batched tick (:mod:`avp_sumo.sumo.batch_tick`) solves every agent's move at once."""
        self._events, self._route_changed, self._notice, self._bay_left = [], False, None, None
        self.last_motion = None  # set by a move of this step (the runner's swept check reads it)
        self.behaviour.held = world.held_positions()  # the infrastructure's notice of the cars it holds
        handler = self._handlers.get(self.mission.phase)
        return handler(t, world) if handler is not None else None

    def finish_step(self, t: float, world: WorldSnapshot, clearance: Clearance, move: _Move | None,
                    res_c: ControlResult | None) -> StepResult:
        """Second half of :meth:`step`: ``res_c`` (the controller's result for ``move.ref``, from
        this agent's own controller) → model → metrics → the phase's follow-up; the step result."""
        if move is not None and res_c is not None:
            self._apply(t, move, clearance, res_c)
            if move.then is not None:
                move.then(t + self.cfg.mpc.ts, world)
        off = self.off_lanes
        stays = self.parked and self.parked_in == "manoeuvre_timeout"  # where its manoeuvre timed out
        return StepResult(self.state, self.mission.phase, tuple(self._events), self._route_changed, self.in_bay,
                          off, self._notice, self._bay_left, self._corridor() if off or stays else None,
                          None if off or not self.cfg.sim.crossing_yield else self._crossing_corridor())

    def _hold(self, move: _Move, res_c: ControlResult) -> ControlResult:
        """The FSM holds the car (``move.hold``, docs/behaviour.md design notes 8): from the pose where
        it stood when the hold began, it may roll at most HOLD_SLACK in the held direction. A
        manoeuvre that must stand (``move.stand``) is held so in both directions."""
        st = self.sensed
        key = 2 if move.stand else move.hold  # 2: both directions
        if not key:
            self._hold_anchor = None
            return res_c
        if self._hold_anchor is not None and self._hold_anchor[2] != key:
            self._hold_anchor = None
        if self._hold_anchor is None:
            if abs(st.v) >= self.cfg.behaviour.v_stopped:
                return res_c  # a moving car is braked by the MPC's stop reference (and the brake clip), not here
            self._hold_anchor = (st.x, st.y, key)
        for d in ((1, -1) if key == 2 else (key,)):
            res_c = self._hold_clip(res_c, d, self._hold_anchor)
        return res_c

    def _hold_clip(self, res_c: ControlResult, direction: int, anchor: tuple[float, float, int]) -> ControlResult:
        """``res_c`` with its acceleration clipped so that the car ends the step no more than
        HOLD_SLACK beyond ``anchor`` (x, y, where it stood) in ``direction`` (+1 forward, -1 reverse),
        within the jerk and acceleration bounds of (3); unchanged when it stays within that."""
        ts, st = self.cfg.mpc.ts, self.sensed
        u = st.v * direction  # speed along the direction of travel
        moved = ((st.x - anchor[0]) * math.cos(st.theta) + (st.y - anchor[1]) * math.sin(st.theta)) * direction
        room = max(0.0, HOLD_SLACK - moved)
        u_cap = max(0.0, 2.0 * room / ts - u)  # (u + u_next) / 2 * ts <= room
        cap = (u_cap - u) / ts  # largest acceleration along the direction of travel
        if res_c.a * direction <= cap:
            return res_c
        lo, hi = accel_window(self.cfg.vehicle, ts, st.a)
        a = min(max(cap * direction, lo), hi)
        return replace(res_c, a=a)

    def _brake_clip(self, res_c: ControlResult, direction: int) -> ControlResult:
        """``res_c`` unless it accelerates the car away from standstill although v_des = 0: then a
        braking at up to b_comf, within the jerk and acceleration bounds of (3) (docs/behaviour.md,
        design notes 9). "Away" is along the car's motion, or along ``direction`` (+1 forward, -1 reverse:
        the path's direction of travel) when it stands; braking and coasting pass."""
        ts, st = self.cfg.mpc.ts, self.sensed
        u = (1 if st.v > 0.0 else -1) if abs(st.v) > BRAKE_V_EPS else direction
        lo, hi = accel_window(self.cfg.vehicle, ts, st.a)
        if res_c.a * u <= max(0.0, lo * u if u > 0 else hi * u):
            return res_c
        # braked at up to b_comf (the FSM's stop target lies within that braking distance) along its
        # motion: a car still rolling forward on a reverse run is braked, not held at its speed
        b = math.copysign(min(abs(st.v) / ts, self.cfg.behaviour.b_comf), st.v)
        return replace(res_c, a=min(max(-b, lo), hi))

    def _corridor(self) -> tuple[np.ndarray, float] | None:
        """What the vehicle will sweep while it manoeuvres (for the simulator's traffic to stop before):
        the rest of a parking / unparking manoeuvre, or the rest of a connection manoeuvre (at least
        its footprint now, e.g. standing across a lane in path re-computation)."""
        veh = self.cfg.vehicle
        hw = corridor_half_width(veh)
        tr = self.tracker
        if self.phase in (Phase.PARKING, Phase.UNPARKING) and tr is not None:
            mt = tr.tracker
            parts = []
            for k in range(mt.k, len(mt.segs)):
                seg = mt.segs[k]
                s0 = float(seg.s[seg.project(self.state.x, self.state.y)]) if k == mt.k else 0.0
                parts.append(corridor_points(seg, s0, float(seg.s[-1]), veh))
            return (np.concatenate(parts), hw) if parts else None
        if self.parked:
            if self.parked_in != "manoeuvre_timeout":
                return None
            # it stays where its manoeuvre timed out, maybe across a lane, for good: its footprint (240/h
            # bay seed 7 on the yields' branch: avp012 stood across the entry row, 8 SUMO cars drove into it)
            st = self.state
            c, sn = math.cos(st.theta), math.sin(st.theta)
            here = Path(np.array([st.x, st.x + 0.01 * c]), np.array([st.y, st.y + 0.01 * sn]), np.full(2, st.theta),
                        np.zeros(2), np.ones(2), np.array([0.0, 0.01]))
            return corridor_points(here, 0.0, 0.0, veh), hw
        s = self.behaviour.s_ego
        span = self._turn_span()
        if span is not None and self.last_mode is not Mode.PATH_RECOMPUTATION:
            # from the rear axle now (the turn's reverse runs come back over it) to the turn's end
            return corridor_points(self.plan.path, min(s, span[0]), max(s, span[1]), veh), hw
        return corridor_points(self.plan.path, s, max(s, self._connection_until()), veh), hw

    def _crossing_corridor(self) -> tuple[np.ndarray, float] | None:
        """What the vehicle will sweep in the junctions it drives through on its lanes: for each crossing
        of the plan from when its front is ``CROSSING_ANNOUNCE_M`` before the entry (moving; standing,
        only once inside) until its rear bumper has left, the rest of the crossing (None: none).

        Why: the FSM yields only at a precedence node (stop node, across turn; Table I), and SUMO's cars
        do not yield to an AVP whose link SUMO ranks below theirs (at the 6 x 6 lot's entry junction the
        entering straight link yields to the exiting left turn): four collisions in the throughput bench
        at 240/h, the SUMO car turning into the AVP's flank or the AVP's nose. A crossing whose precedence
        manoeuvre is still open is not announced: there the FSM waits for the crossing area itself."""
        if self.phase not in (Phase.DRIVING, Phase.TO_PICKUP) or self.parked:
            return None
        bl, veh = self.behaviour, self.cfg.vehicle
        s = bl.s_ego
        front, rear = s + veh.rear_to_front_bumper, s - veh.rear_overhang
        moving = abs(self.state.v) >= self.cfg.behaviour.v_stopped
        parts = []
        for j, jc in enumerate(bl.plan.junctions):
            if rear >= jc.s_exit or front < jc.s_entry - CROSSING_ANNOUNCE_M:
                continue
            if (front < jc.s_entry and not moving) or bl.precedence_open(j):
                continue
            s_from = max(s, jc.s_entry - veh.rear_to_front_bumper)
            parts.append(corridor_points(bl.plan.path, s_from, jc.s_exit + veh.rear_overhang, veh))
        return (np.concatenate(parts), corridor_half_width(veh)) if parts else None

    def _apply(self, t: float, move: _Move, clearance: Clearance, res_c: ControlResult) -> None:
        """Model → metrics for one Ts, with the controller's result ``res_c`` for ``move.ref``."""
        c1 = _time.perf_counter()
        ref = move.ref
        res_c = self._hold(move, res_c)
        if move.brake:
            res_c = self._brake_clip(res_c, move.brake)
        elif move.stand and abs(self.sensed.v) >= self.cfg.behaviour.v_stopped:
            # a manoeuvre told to stand while it still moves: not set faster (once it stands, the hold)
            res_c = self._brake_clip(res_c, 1 if self.sensed.v > 0.0 else -1)
        # the plant moves the true state with the controls computed from the sensed one
        new = step_model(self.state, res_c.a, res_c.w_delta, self.cfg.mpc.ts, self.cfg.vehicle)
        self.last_motion = (self.state, res_c.a, res_c.w_delta)
        new = VehicleState(new.x, new.y, wrap_angle(new.theta), new.v, new.delta, new.a)
        s, i = move.where(new)
        p = ref.path if move.path is None else move.path
        lat = -(new.x - p.x[i]) * math.sin(p.heading[i]) + (new.y - p.y[i]) * math.cos(p.heading[i])
        # stamped on SUMO's clock: the state integrated to t + Ts is written to SUMO at this tick, and
        # SUMO shows it (FCD, other vehicles) from time t on (docs/reliability.md, "Telemetry clock")
        self.metrics.record(StepRecord(
            t, new.x, new.y, new.theta, new.v, res_c.a, new.delta, res_c.w_delta, self.state.a,
            move.label, move.precedence, self.plan.bay.id, ref.v_des, s, float(lat),
            clearance.last if move.fsm_mode else clearance.least, res_c.solve_time_s * 1e3, res_c.fallback))
        (self.modes_time if move.fsm_mode else self.phases_time)[move.label] += 1
        self.state = new
        if self.localiser is not None:
            self._localise(t + self.cfg.mpc.ts, res_c.a)
        self._tick("model", c1)

    def _localise(self, t: float, a_cmd: float) -> None:
        """The EKF after the car moved to ``self.state`` over Ts; its σ feeds the FSM (margins, stop)."""
        loc = self.localiser
        assert loc is not None
        lc = self.cfg.localisation
        loc.step(t, self.cfg.mpc.ts, self.state, a_cmd)
        sig = loc.sigma_pos
        if sig > lc.sigma_max:
            self.behaviour.localisation_fault = f"localisation uncertain: position sigma {sig:.2f} m"
        elif sig <= lc.sigma_resume:
            self.behaviour.localisation_fault = None
        self.behaviour.ego_sigma = sig
        self.loc_error_max = max(self.loc_error_max, loc.error()[0])

    def _emit(self, *evs: E.Event) -> None:
        self._events.extend(evs)

    # -- driving (to a bay, or to the pick-up) --------------------------------------------
    def _drive(self, t: float, world: WorldSnapshot) -> _Move | None:
        """Behavioural logic (and global-in-the-loop when it asks) → the FSM's MPC reference
        (None: the watchdog gave up, the mission has failed)."""
        if self._watch(t):
            return None
        c0 = _time.perf_counter()
        perception = self._perceive(world)
        dec = self.behaviour.decide(t, self.sensed, perception)
        c1 = self._tick("sense_decide", c0)
        for tr in self.behaviour.transitions[self._n_transitions:]:
            self._emit(E.Transition(from_=tr.src.value, to=tr.dst.value, number=tr.number, reason=tr.reason))
            if tr.dst is Mode.MINIMAL_RISK:
                self.minimal_risk_stops += 1
                self._mrs_t, self._mrs_reason = tr.t, tr.reason
                self._emit(E.MinimalRiskStop(from_=tr.src.value, reason=tr.reason))
            elif tr.src is Mode.MINIMAL_RISK:
                self._emit(E.MinimalRiskResume(to=tr.dst.value, stopped_s=round(tr.t - (self._mrs_t or tr.t), 2)))
        self._n_transitions = len(self.behaviour.transitions)
        req = dec.replan_request
        if req is not None and self._replan_t != req.t:
            self._replan_t = req.t
            self._replan(t, req, perception)
            dec = self.behaviour.decide(t, self.sensed, perception)
        self._tick("plan", c1)
        self.last_decision = dec
        self.last_mode = dec.mode
        s_ego, i = self.behaviour.s_ego, dec.path_index
        return _Move(dec.to_mpc_reference(), dec.mode.value, dec.precedence_type, True, lambda _new: (s_ego, i),
                     self._arrived, dec.hold, dec.brake, path=dec.path)

    def _watch(self, t: float) -> bool:
        """Feed the watchdog one driving step (before it is taken); True when it gave up.

        Progress is the remaining path length to the plan's end; a new plan starts a new
        window. A recovery re-plans from where the vehicle stands (the current blocked arcs and
        excluded bays); a give-up (only while standing) ends the mission ``failed`` with the reason.
        """
        wd = self.watchdog
        if self._watched_plan is not self.plan:
            self._watched_plan = self.plan
            wd.new_plan(t)
        remaining = max(0.0, float(self.plan.path.s[-1]) - self.behaviour.s_ego)
        # a minimal-risk hold is deliberate and reported: not a stall, but bounded (max_hold_time)
        hold = (self._mrs_reason or "minimal-risk stop") if self.behaviour.mode is Mode.MINIMAL_RISK else None
        verdict = wd.step(t, remaining, abs(self.state.v) <= self.cfg.behaviour.v_stopped, hold)
        if verdict.action is Action.NONE:
            return False
        if verdict.action is Action.RECOVER:
            res = self._ask(Pose(self.state.x, self.state.y, self.state.theta))
            if isinstance(res, Unreachable):
                outcome = f"re-plan from here failed: {res.reason}"
            else:
                self._take_plan(res, t)
                self._watched_plan = self.plan
                outcome = f"re-planned from here to {res.bay.id}"
            self._emit(E.Watchdog(action="recover", reason=verdict.reason, recoveries=verdict.recoveries,
                                  outcome=outcome))
            return False
        s = self.state
        self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
        self.mission.go(Phase.FAILED, t, verdict.reason)
        self._emit(E.Watchdog(action="give_up", reason=verdict.reason, recoveries=verdict.recoveries))
        return True

    def _replan(self, t: float, req: ReplanRequest, perception: Perception) -> None:
        """Global-in-the-loop (section III-C) for the FSM's request; a failure is the FSM's to handle
        (:meth:`BehaviourLogic.replan_failed`), and one within ``replan_retry_time`` s and 3 m of the
        last is not asked again (:meth:`BehaviourLogic.recently_failed`).

        A request for a stalled connection (``req.stalled``) whose jam has gone (:meth:`_jam_gone`)
        lifts that jam's blocks instead of adding them: the re-plan may lead through it again. Else
        a queue that once stood ahead (AVPs waiting for a manoeuvre) would block its arc for good,
        and a connection the MPC cannot drive (seen: a reverse run whose swing would touch a car
        parked beside it) would be re-planned to the same answer every ``stall_time`` s for ever."""
        self.jams.append(req.jam_xy)
        if self.behaviour.recently_failed(t, req.jam_xy):
            self.behaviour.replan_failed(t, req.jam_xy, new=False)
            return
        pose = Pose(self.sensed.x, self.sensed.y, self.sensed.theta)
        cleared = req.stalled and self._jam_gone(req.jam_xy, perception)
        if cleared:
            gone = [jb for jb in self._jam_blocks if math.dist(jb[0], req.jam_xy) < JAM_SAME_M]
            kept = [jb for jb in self._jam_blocks if jb not in gone]
            keep_arcs = frozenset().union(*(jb[1] for jb in kept))
            keep_bays = frozenset().union(*(jb[2] for jb in kept))
            arcs = frozenset().union(*(jb[1] for jb in gone)) - keep_arcs
            bays = frozenset().union(*(jb[2] for jb in gone)) - keep_bays
            blocked, excluded = self._blocked - arcs, self._excluded - bays
            res = self.planner.plan(PlanRequest(pose, self._targets, blocked, excluded, None))
        else:
            arcs, bays = self.planner.jam_blocks(req.jam_xy, self._targets)
            blocked, excluded = self._blocked | arcs, self._excluded | bays
            res = self.planner.plan(PlanRequest(pose, self._targets, blocked, excluded, req.jam_xy))
        if isinstance(res, Unreachable):
            self._emit(E.ReplanFailed(reason=res.reason, jam=req.jam_xy))
            self.behaviour.replan_failed(t, req.jam_xy)
            self.watchdog.replan_failed(res.reason, req.jam_xy)
            return
        self._blocked, self._excluded = blocked, excluded
        if cleared:
            self._jam_blocks = kept
        else:
            self._jam_blocks.append((req.jam_xy, arcs, bays))
        old = self.plan.bay.id
        self.plan = res
        self.behaviour.set_plan(res, t)
        self.metrics.replans += 1
        self._route_changed = True
        self._emit(E.Replan(from_bay=old, to_bay=res.bay.id, jam=(round(req.x_jam, 2), round(req.y_jam, 2)),
                            connection_m=round(res.connection_s, 2),
                            reverse=bool((res.path.direction[res.path.s <= res.connection_s] < 0).any()),
                            jam_cleared=True if cleared else None))

    def _jam_gone(self, jam: tuple[float, float], perception: Perception) -> bool:
        """Whether the jam at ``jam`` (m) has gone: the sensors cover it (within the longest free-space
        range they report) and perceive no object within ``JAM_SAME_M`` of it (centre distance less
        half the object's length, so that a long vehicle standing over the point counts) that is not
        parked in a bay (the cars beside the aisle never made the jam)."""
        cov = perception.coverage
        e = self.sensed
        if cov is None or not len(cov) or math.hypot(jam[0] - e.x, jam[1] - e.y) + JAM_SAME_M > float(np.max(cov)):
            return False
        d = np.hypot(perception.x - jam[0], perception.y - jam[1]) - 0.5 * perception.length
        return not bool(((d <= JAM_SAME_M) & ~perception.parked.astype(bool)).any())

    def _arrived(self, t: float, world: WorldSnapshot) -> None:
        """After a driving step (``t`` = its end): at the proximity pose, park; at the pick-up point, stop."""
        if not self._at_proximity():
            return
        end = self.plan.path.end
        self.proximity_error = math.hypot(self.state.x - end.x, self.state.y - end.y)  # the true one
        if self.phase is Phase.TO_PICKUP:
            self._arrive_pickup(t)
        elif self.cfg.parking.in_bay(self.msg.parking):
            self._begin_parking(t, self._view(world))
        else:
            self._park(t, "at the proximity pose: placed in the bay")
            assert self.time_parked is not None
            self._emit(E.Parked(bay=self.plan.bay.id, parked_in=self.parked_in,
                                 time_to_park_s=round(self.time_parked - self.t0, 2)))

    def _at_proximity(self) -> bool:
        """Stopped at the path's end: within PARK_POS_TOL of its end pose, and either within PARK_ANGLE_TOL
        (PICKUP_ANGLE_TOL at the pick-up point) of its heading or with at most END_S_TOL of the path left.
        A car the MPC left a few degrees off the heading at the end (seen: 7.4° after a tight turn just
        before the bay) is not asked for more by the FSM, so the heading test alone let it stand there for
        good; the manoeuvre is planned from the pose it stands in (a failure is reported and the next bay
        tried), a placement or a hand-over at the pick-up does not need the heading. The heading test
        stays for the rest of the path, which may pass near its own end (a loop round a block)."""
        p = self.plan.path
        end = p.end
        s = self.sensed
        if math.hypot(s.x - end.x, s.y - end.y) > PARK_POS_TOL or abs(s.v) > PARK_SPEED_TOL:
            return False
        tol = PICKUP_ANGLE_TOL if self.phase is Phase.TO_PICKUP else PARK_ANGLE_TOL
        return abs(wrap_angle(s.theta - end.theta)) <= tol or float(p.s[-1]) - self.behaviour.s_ego <= END_S_TOL

    def _park(self, t: float, reason: str, how: str = "proximity") -> None:
        """Parked at ``t``: ``how`` is ``"proximity"`` (placed in the bay), ``"bay"`` (manoeuvre done) or
        ``"manoeuvre_timeout"`` (stopped where the manoeuvre timed out)."""
        self.mission.go(Phase.PARKED, t, reason)
        self.time_parked = t
        b = self.plan.bay
        self._parked_bay = b
        self.parked_in = how
        self._notice = BayNotice(b.id, how)
        s = self.state
        if how == "bay":
            self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
        elif how == "proximity":
            # instant placement in the bay (as SUMO parks): rear axle so the footprint centre is the bay centre
            rc = self.cfg.vehicle.rear_to_centre
            self._place(VehicleState(b.x - rc * math.cos(b.heading), b.y - rc * math.sin(b.heading), b.heading))

    def _take_plan(self, plan: Plan, t: float, replan: bool = True) -> None:
        """Drive ``plan`` from now on (a new bay or the pick-up): FSM, simulator route and a cold MPC start."""
        self.plan = plan
        self.behaviour.set_plan(plan, t)
        self._route_changed = True
        self.metrics.replans += int(replan)
        self.controller.reset()

    # -- parking: into the bay ----------------------------------------------------------------
    def _view(self, world: WorldSnapshot) -> Objects:
        """What the parking behaviour watches: the sensor model's perception from the current state
        (``ParkingConfig.perception = "sensors"``), or the ground-truth snapshot."""
        if self.cfg.parking.perception == "ground_truth":
            return world
        return self._perceive(world)

    def parking_scene(self, bay: Bay, objects: Objects) -> ParkingScene:
        """The bay's surroundings (:func:`avp_sumo.behaviour.parking.parking_scene`), bounded by the
        drivable area with the bay and its access strip when the message has one."""
        acc = self.msg.waypoints[bay.access_node]
        area = self.planner.graph.drivable
        if area is not None:
            key = (bay.id, bay.x, bay.y)
            if self._bay_areas.get("key") != key:
                self._bay_areas = {"key": key, "area": area.with_bay(entrance_bay(bay, acc.x, acc.y, acc.heading),
                                                                      (acc.x, acc.y), self.msg.lane_width)}
            area = self._bay_areas["area"]
        return parking_scene(bay, acc, self.msg.lane_width, objects, self.cfg.parking, area)

    def _begin_parking(self, t: float, view: Objects) -> None:
        """At the proximity pose: plan the manoeuvre into the bay (around everything standing near,
        e.g. a car queued behind); on failure try the next bay."""
        bay = self.plan.bay
        scene, _ = with_standing(self.sensed, self.parking_scene(bay, view), view, self.cfg.parking)
        start = Pose(self.sensed.x, self.sensed.y, self.sensed.theta)
        m = plan_parking(start, scene, self.cfg.vehicle, self.cfg.parking, bay_mode(self.msg, bay, self.cfg))
        if isinstance(m, ParkingFailure):
            self._parking_failed(t, bay, m.reason, start)
            return
        self._start_manoeuvre(m, t)
        self.mission.go(Phase.PARKING, t, "at the proximity pose: manoeuvre into the bay planned")
        off = wrap_angle(start.theta - self.plan.path.end.theta)
        self._emit(E.ParkingManoeuvre(bay=bay.id, direction=m.direction, method=m.method, cusps=m.cusps,
                                      length_m=round(m.curve.length, 2), word=m.curve.word,
                                      plan_ms=round(m.plan_time_s * 1e3, 2), neighbours=len(scene.obstacles),
                                      heading_off_deg=round(math.degrees(off), 2)
                                      if abs(off) > PARK_ANGLE_TOL else None))

    def _start_manoeuvre(self, m: ParkingManoeuvre, t: float) -> None:
        self.manoeuvre = m
        self.tracker = ParkingReference(m, self.cfg.vehicle, self.cfg.parking)
        self._man_steps = 0
        self._man_t0 = t
        self.controller.reset()

    def _ask(self, start: int | Pose, targets: tuple[Bay, ...] | None = None,
             excluded: frozenset[str] | None = None) -> Plan | Unreachable:
        """The Global Planner's answer from ``start`` to ``targets`` (default: the current ones)."""
        return self.planner.plan(PlanRequest(start, self._targets if targets is None else targets, self._blocked,
                                             self._excluded if excluded is None else excluded))

    def _parking_failed(self, t: float, bay: Bay, reason: str, pose: Pose) -> None:
        self.parking_failures.append({"t": round(t, 2), "bay": bay.id, "reason": reason})
        self._excluded |= {bay.id}
        res = self._ask(pose)
        if isinstance(res, Unreachable):
            # no other bay: never placed into a bay it could not get into (another car may stand
            # there); it drives back to the pick-up point and is handed back (reported)
            self._emit(E.ParkingFailed(bay=bay.id, reason=reason, next_bay=None))
            self._return_to_pickup(t, pose)
            return
        self._take_plan(res, t)
        self._emit(E.ParkingFailed(bay=bay.id, reason=reason, next_bay=res.bay.id))

    def _pickup_target(self, pk: int) -> Bay:
        w = self.msg.waypoints[pk]
        return Bay(PICKUP_ID, w.x, w.y, w.heading, self.msg.bay_width, self.msg.bay_length, pk)

    def _return_to_pickup(self, t: float, pose: Pose) -> None:
        """No bay is left: route from ``pose`` to the pick-up point (else stop where it is)."""
        pk = self._pickup_node = self.pickup_node
        res: Plan | Unreachable = Unreachable("no pick-up node")
        self._excluded = frozenset()
        if pk >= 0:
            target = (self._pickup_target(pk),)
            res = self._ask(pose, target)
            if not isinstance(res, Unreachable):
                self._targets = target
        self.tracker = None
        if isinstance(res, Unreachable):
            # terminal: it stands where it is (step() does nothing more)
            self.mission.go(Phase.NO_BAY, t, res.reason)
            s = self.state
            self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
            self._emit(E.NoBay(reason=f"no assigned bay left and no way to the pick-up: {res.reason}"))
            return
        self.mission.go(Phase.TO_PICKUP, t, "no assigned bay left")
        self.pickup_requested_t = t
        self._take_plan(res, t, replan=False)
        self._emit(E.ReturnToPickup(reason="no assigned bay left", pickup_node=pk))

    # -- manoeuvres: into the bay (parking) and out of it (unparking) ---------------------------
    def _replan_manoeuvre(self, t: float, view: Objects) -> E.Event | None:
        """Held too long by a blocker: plan the manoeuvre again from here around everything standing."""
        bay = self.plan.bay
        base = self.parking_scene(bay, view)
        scene, extra = with_standing(self.sensed, base, view, self.cfg.parking)
        here = Pose(self.sensed.x, self.sensed.y, self.sensed.theta)
        # with the run-time margin: the blocker stands close, and the neighbours' exact boxes are known
        pc = replace(self.cfg.parking, margin=min(self.cfg.parking.margin, self.cfg.parking.block_margin),
                     max_cusps=self.cfg.parking.max_cusps + 2)
        m = plan_parking(here, scene, self.cfg.vehicle, pc, bay_mode(self.msg, bay, self.cfg))
        if isinstance(m, ParkingFailure) and extra:
            # no way around the blocker with the margins: a way that merely does not touch it (margin
            # 0.02 m) is taken too; the car behind waits for us, so waiting alone would not end
            m2 = plan_parking(here, base, self.cfg.vehicle, pc, bay_mode(self.msg, bay, self.cfg))
            if isinstance(m2, ParkingManoeuvre) and not footprints_hit(
                    m2.path.x, m2.path.y, m2.path.heading, extra, self.cfg.vehicle, 0.02).any():
                m = m2
        if isinstance(m, ParkingFailure):
            self._held_events += 1
            return E.ParkingHeld(bay=bay.id, reason=m.reason) if self._held_events == 1 else None
        self.manoeuvre = m
        self.tracker = ParkingReference(m, self.cfg.vehicle, self.cfg.parking)
        self.controller.reset()
        self._held_events = 0
        return E.ParkingReplanned(bay=bay.id, direction=m.direction, cusps=m.cusps, length_m=round(m.curve.length, 2),
                                  plan_ms=round(m.plan_time_s * 1e3, 2))

    def _manoeuvre_step(self, t: float, world: WorldSnapshot) -> _Move | None:
        """One step of the parking (into the bay) or unparking (out of it) manoeuvre: the tracker's
        reference, held at standstill while something is in the way (re-planned, finally the bay
        abandoned, when that lasts)."""
        tr = self.tracker
        assert tr is not None
        c0 = _time.perf_counter()
        view = self._view(world)
        ref = tr.reference(t, self.sensed, view)  # type: ignore[arg-type]
        if tr.done:
            self._end_manoeuvre(t)
            return None
        if tr.switched:
            self.controller.reset()
        if tr.held:
            self._held += self.cfg.mpc.ts
            if self._blocked_for_long(t, view):
                return None
        else:
            self._held = 0.0
        self._tick("plan", c0)
        p, hint, label = ref.path, ref.path_index, self.phase.value

        def where(new: VehicleState) -> tuple[float, int]:
            i = p.project(new.x, new.y, hint)
            return float(p.s[i]), i

        # v_des = 0 (presteering at standstill, or held for what is in the way) means standing: the
        # MPC alone does not stand (design notes 8, 9; in the soak, noise 0.1 seed 6, ego1 held on its
        # reverse segment crept on at -0.07 m/s for 14 s into ego2 standing behind it)
        return _Move(ref, label, None, False, where, self._after_manoeuvre_step, stand=ref.v_des == 0.0)

    def _blocked_for_long(self, t: float, view: Objects) -> bool:
        """Held (parking only): re-plan the manoeuvre after ``replan_after`` s (backing off), give the
        bay up after ``max_replans`` and ``abandon_after`` s; True when the step ends here."""
        pc = self.cfg.parking
        if self.phase is not Phase.PARKING or abs(self.sensed.v) > pc.v_stopped:
            return False
        # a re-plan may need the full search (up to ~1 s): failed ones back off exponentially and
        # stop after max_replans, so a car blocked for good costs a bounded amount of planning
        wait = pc.replan_after * (2.0 ** min(self._held_events, 10))
        if self._held >= wait and self._held_events < pc.max_replans:
            self._held = 0.0
            ev = self._replan_manoeuvre(t, view)
            if ev is not None:
                self._emit(ev)
                return True
        if self._held_events >= pc.max_replans and self._held >= pc.abandon_after:
            return self._abandon_bay(t)  # blocked for good (e.g. a queue behind it leaves no room)
        return False

    def _after_manoeuvre_step(self, t: float, world: WorldSnapshot) -> None:
        self._man_steps += 1
        if self._man_steps * self.cfg.mpc.ts > self.cfg.parking.max_manoeuvre_time:
            self._manoeuvre_timeout(t)

    def _abandon_bay(self, t: float) -> bool:
        """Give the current bay up mid-manoeuvre and connect to the next assigned one (none: keep
        waiting; False)."""
        bay = self.plan.bay
        reason = f"manoeuvre blocked for {self._held:.0f} s"
        res = self._ask(Pose(self.sensed.x, self.sensed.y, self.sensed.theta), excluded=self._excluded | {bay.id})
        if isinstance(res, Unreachable):
            self._held = 0.0  # ask again after another abandon_after
            return False
        self._excluded |= {bay.id}
        self.parking_failures.append({"t": round(t, 2), "bay": bay.id, "reason": reason})
        self.tracker = None
        self.mission.go(Phase.DRIVING, t, reason)
        self._held = 0.0
        self._held_events = 0
        self._take_plan(res, t)
        self._emit(E.ParkingFailed(bay=bay.id, reason=reason, next_bay=res.bay.id))
        return True

    def _manoeuvre_timeout(self, t: float) -> None:
        reason = f"manoeuvre not completed within {self.cfg.parking.max_manoeuvre_time:g} s"
        self.tracker = None
        if self.phase is Phase.PARKING:
            # stop where it is: report, and count it as parked at the proximity (not in the bay)
            self.parking_failures.append({"t": round(t, 2), "bay": self.plan.bay.id, "reason": reason})
            self._park(t, reason, how="manoeuvre_timeout")
            self._emit(E.ParkingFailed(bay=self.plan.bay.id, reason=reason, next_bay=None))
            return
        self.mission.go(Phase.FAILED, t, reason)
        self._emit(E.SummonFailed(bay=self.plan.bay.id, reason=reason))

    def _end_manoeuvre(self, t: float) -> None:
        self.tracker = None
        s = self.state
        self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
        if self.phase is Phase.PARKING:
            b = self.plan.bay
            self.park_error = bay_pose_error(s.x, s.y, s.theta, b, self.cfg.vehicle)
            self._park(t, "manoeuvre done", how="bay")
            lat, lon, dh = self.park_error
            self._emit(E.Parked(bay=b.id, parked_in=self.parked_in, time_to_park_s=round(t - self.t0, 2),
                                manoeuvre_s=round(t - self._man_t0, 2), lateral_m=round(lat, 3),
                                longitudinal_m=round(lon, 3), heading_deg=round(math.degrees(dh), 2)))
            return
        # out of the bay, on the aisle: drive to the pick-up point
        self.mission.go(Phase.TO_PICKUP, t, "out of the bay")
        self.behaviour.set_plan(self.plan, t)
        self.controller.reset()
        self._emit(E.LeftBay(bay=self.left_bay))

    # -- summon -------------------------------------------------------------------------
    def request_pickup(self, t: float) -> None:
        """Summon the vehicle at time ``t`` (s): it leaves its bay once parked (or right away)."""
        self.pickup_at = t if self.pickup_at is None else min(self.pickup_at, t)

    def mark_lost(self, t: float, reason: str = "the vehicle left the SUMO simulation") -> None:
        """The simulator no longer has the vehicle (nothing left to control); no-op once done."""
        if not self.done:
            self.mission.go(Phase.LOST, t, reason)

    @property
    def pickup_node(self) -> int:
        """The waypoint where the vehicle is handed back.

        The V2I message's ``pickup_node`` when it has one; else the node nearest to the drop-off
        that can be reached from the bay's access node (the drop-off itself when reachable; on a
        lot whose entry lane leads only inwards that is the exit lane beside it).
        """
        if self.msg.pickup_node >= 0:
            return self.msg.pickup_node
        from scipy.sparse.csgraph import dijkstra

        b = self._parked_bay or self.plan.bay
        dist = dijkstra(self.planner.graph.csr(self._blocked), directed=True, indices=b.access_node)
        d = self.msg.drop_off
        best, best_d = -1, math.inf
        wp = self.msg.waypoints
        # a node where the car would stick out of the drivable area (a dead-end lane's end: the
        # rear axle on the last metre, the nose past the net) is no place to stop
        area = self.planner.graph.drivable
        inside = (np.ones(len(wp), dtype=bool) if area is None else area.contains_each_fast(
            np.array([w.x for w in wp]), np.array([w.y for w in wp]), np.array([w.heading for w in wp]),
            self.cfg.vehicle))
        for w in wp:
            if not math.isfinite(dist[w.id]) or w.id == b.access_node or not inside[w.id]:
                continue
            e = math.hypot(w.x - d.x, w.y - d.y)
            if e < best_d - 1e-9:
                best, best_d = w.id, e
        return best

    def _wait_parked(self, t: float, world: WorldSnapshot) -> None:
        """Parked: leave the bay once the pick-up time has come (and any retry delay has passed)."""
        if self.pickup_at is not None and t + 1e-9 >= max(self.pickup_at, self._summon_retry_t):
            self._start_summon(t, world)

    def _summon_failed(self, t: float, ev0: E.Summon, reason: str) -> None:
        self.mission.go(Phase.FAILED, t, reason)
        self._emit(ev0, E.SummonFailed(bay=ev0.bay, reason=reason))

    def _summon_wait(self, t: float, ev0: E.Summon, reason: str) -> None:
        """The way out is blocked now: try again in ``summon_retry`` s (give up after ``summon_patience``)."""
        pc = self.cfg.parking
        if t - (self.pickup_at or t) >= pc.summon_patience:
            self._summon_failed(t, ev0, reason)
            return
        self._summon_retry_t = t + pc.summon_retry
        self._summon_waits += 1
        if self._summon_waits == 1:
            self._emit(E.SummonWait(bay=ev0.bay, pickup_node=ev0.pickup_node, reason=reason))

    def _way_out(self, t: float, bay: Bay, world: WorldSnapshot) -> ParkingManoeuvre | str:
        """The manoeuvre out of the bay to its proximity pose, or why it cannot start now."""
        here = Pose(self.sensed.x, self.sensed.y, self.sensed.theta)
        view = self._view(world)
        pc = self.cfg.parking
        scene = self.parking_scene(bay, view)
        m = plan_unpark(here, self.msg.waypoints[bay.access_node].pose, scene, self.cfg.vehicle, pc)
        if isinstance(m, ParkingFailure):
            return m.reason
        # start only when nothing moves close by and nothing stands on the way out
        obs = standing_near(self.sensed, view, exclude=scene.obstacles)
        if moving_too_close(self.sensed, view, self.cfg.vehicle, pc, pc.summon_clearance) or footprints_hit(
                m.path.x[::3], m.path.y[::3], m.path.heading[::3], obs, self.cfg.vehicle,
                self.cfg.parking.block_margin).any():
            return "the way out is blocked by a vehicle on the aisle"
        return m

    def _start_summon(self, t: float, world: WorldSnapshot) -> None:
        """Leave the bay: plan the way out (to the proximity pose) and the route to the pick-up.

        The targets of the Global Planner become the pick-up point (a pseudo bay whose access node
        is the pick-up node), so that its re-planning after a jam leads there too.
        """
        if self.pickup_requested_t is None:
            self.pickup_requested_t = t
        bay = self._parked_bay or self.plan.bay
        pk = self._pickup_node = self.pickup_node
        ev0 = E.Summon(bay=bay.id, pickup_node=pk)
        if pk < 0:
            self._summon_failed(t, ev0, "no pick-up node reachable from the bay")
            return
        target = (self._pickup_target(pk),)
        m: ParkingManoeuvre | None = None
        if self.parked_in == "bay":
            out = self._way_out(t, bay, world)
            if isinstance(out, str):
                self._summon_wait(t, ev0, out)
                return
            m = out
        elif self.parked_in == "proximity":
            # placed in the bay instantly (no manoeuvre): leave it the same way, to the proximity pose
            a = self.msg.waypoints[bay.access_node]
            self._place(VehicleState(a.x, a.y, a.heading))
        self._excluded = frozenset()
        if self.parked_in not in ("bay", "proximity"):
            # an abandoned manoeuvre left the car between bay and aisle: no collision-checked way
            # from an arbitrary pose back onto the route exists yet (reported, not guessed)
            self._summon_failed(t, ev0, "the vehicle stands where an abandoned parking manoeuvre left it")
            return
        route = self._ask(bay.access_node, target)
        if isinstance(route, Unreachable):
            self._summon_wait(t, ev0, route.reason)
            return
        self._targets = target
        if m is not None:
            self._start_manoeuvre(m, t)
            self.mission.go(Phase.UNPARKING, t, "summoned: way out planned")
            ev0 = replace(ev0, direction=m.direction, cusps=m.cusps, length_m=round(m.curve.length, 2),
                          plan_ms=round(m.plan_time_s * 1e3, 2))
        else:
            self.controller.reset()
            self.mission.go(Phase.TO_PICKUP, t, "summoned: placed on the aisle")
        self.left_bay = self._bay_left = bay.id
        self.plan = route
        self.behaviour.set_plan(route, t)
        self._route_changed = True
        self._held = 0.0
        self._emit(ev0)

    def _arrive_pickup(self, t: float) -> None:
        self.time_picked_up = t
        self.mission.go(Phase.PICKED_UP, t, "at the pick-up point")
        s = self.state
        self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
        req = self.pickup_requested_t if self.pickup_requested_t is not None else t
        self._emit(E.PickedUp(node=self._pickup_node, time_to_pickup_s=round(t - req, 2)))

    # -- results ----------------------------------------------------------------------------
    def unfinished(self, t: float) -> str | None:
        """Why the vehicle is not done at ``t`` (s, the run's end), in one line; None when it is done.

        So that an AVP still on its way at the horizon is reported with what it does and what holds
        it, not only as ``driving``: the FSM mode, the time without progress (the watchdog's), the stop
        cause and the object behind it, the watchdog's recoveries; or the manoeuvre and how long it is
        held."""
        if self.done:
            return None
        ph = self.phase
        if ph in (Phase.PARKING, Phase.UNPARKING):
            held = f", held {self._held:.0f} s" if self.tracker is not None and self.tracker.held else ""
            where = f"into {self.plan.bay.id}" if ph is Phase.PARKING else \
                f"out of {self._parked_bay.id if self._parked_bay is not None else self.bay_id}"
            return f"{ph.value} {where} for {t - self._man_t0:.0f} s{held}"
        if ph not in (Phase.DRIVING, Phase.TO_PICKUP):
            return f"{ph.value}"
        parts = [f"{self.behaviour.mode.value}, {self.watchdog.no_progress_s(t):.0f} s without progress"]
        dec = self.last_decision
        if dec is not None:
            d = dec.detections
            cause = d.stop_cause
            if cause is not None:
                parts.append(f"{cause} ({', '.join(d.stop_by)})")
            elif d.crossing or d.oncoming:
                parts.append(f"giving way ({', '.join(d.crossing + d.oncoming)})")
        if self.watchdog.trips:
            parts.append(f"watchdog: {self.watchdog.recoveries} recoveries, last: {self.watchdog.trips[-1][1]}")
        return "; ".join(parts)

    def _fault_summary(self) -> dict[str, object]:
        """Issue 15's figures: minimal-risk stops, the tracker's expected / missed returns, localisation."""
        h = self.behaviour.pipeline.health if self.behaviour.pipeline is not None else None
        return {
            "minimal_risk_stops": self.minimal_risk_stops,
            "perception_expected": None if h is None else h.total_expected,
            "perception_missed": None if h is None else h.total_missed,
            "localisation_error_max_m": None if self.localiser is None else round(self.loc_error_max, 3),
            "proximity_error_m": None if self.proximity_error is None else round(self.proximity_error, 3),
        }

    def summary(self, safety: SafetyRecord | None = None) -> dict[str, object]:
        """The vehicle's entry of ``summary.json``; collisions and clearance from ``safety`` (the runner's)."""
        m = self.metrics.summary(safety)
        tr = [{"t": round(r.t, 2), "from": r.src.value, "to": r.dst.value, "number": r.number, "reason": r.reason}
              for r in self.behaviour.transitions]
        visited = sorted({"nominal", *(r["to"] for r in tr)})  # type: ignore[misc]
        # parked only in its bay (or placed there from the proximity pose): a manoeuvre that timed
        # out left the car short of it (issue 15)
        in_bay = self.time_parked is not None and self.parked_in in ("bay", "proximity")
        status = "manoeuvre_timeout" if self.parked_in == "manoeuvre_timeout" and self.status == "parked" \
            else self.status
        return {
            "id": self.id,
            "assigned_bays": [b.id for b in self.msg.bays],
            "first_bay": self.first_bay,
            "parked": in_bay,
            "parked_in": self.parked_in or None,
            # the bay it came to stand in, also after the summon (then status/picked_up say where it is now)
            "bay": self._parked_bay.id if self._parked_bay is not None else None,
            "target_bay": self.plan.bay.id,
            "status": status,
            "time_to_park_s": None if not in_bay or self.time_parked is None else round(self.time_parked - self.t0, 2),
            "replans": self.metrics.replans,
            "parking": None if self.manoeuvre is None and not self.parking_failures else {
                "failures": self.parking_failures,
                "pose_error": None if self.park_error is None else {
                    "lateral_m": round(self.park_error[0], 3), "longitudinal_m": round(self.park_error[1], 3),
                    "heading_deg": round(math.degrees(self.park_error[2]), 2)},
            },
            "picked_up": self.picked_up,
            "time_to_pickup_s": (None if self.time_picked_up is None or self.pickup_requested_t is None
                                 else round(self.time_picked_up - self.pickup_requested_t, 2)),
            "jams": [[round(x, 2), round(y, 2)] for x, y in self.jams],
            "modes_visited": visited,
            "transitions": tr,
            **self._fault_summary(),
            **m,
        }


def bay_mode(msg: V2IMessage, bay: Bay, cfg: AvpConfig) -> str:
    """Forward-in, reverse-in or automatic for ``bay``: the bay's own ``avp.parking`` choice when the
    message carries one (``Bay.parking``), else ``ParkingConfig.mode``."""
    return bay.parking if bay.parking in ("forward", "reverse", "auto") else cfg.parking.mode
