"""One AVP vehicle's stack: sense → decide → plan → control (no SUMO here).

Built once per vehicle at the drop-off from its V2I message: Global Planner
(graph + first plan), behavioural logic (sensors, detections, FSM) and the
MPC. Each :meth:`AvpAgent.step` takes the world snapshot at time t and
advances the vehicle's model state by Ts; the orchestrator then writes that
state to SUMO.

Stopped at the chosen bay's proximity pose on the aisle (within 0.3 m and 5°)
the vehicle enters the *parking* phase: the Parking Planner
(:mod:`avp_sumo.planning.parking`) plans the manoeuvre into the bay against the
parked cars around it and the MPC tracks it in the parking mode; at its end
``parked_in`` is ``"bay"``. With ``ParkingConfig.enabled = False`` (or when no
manoeuvre exists into any assigned bay) the old behaviour remains: placed in
the bay instantly, as SUMO parks its cars, ``parked_in = "proximity"``. When
the manoeuvre into a bay fails, that bay is dropped and the Global Planner
connects to the next assigned one (event ``parking_failed``).

Summon (:meth:`AvpAgent.request_pickup`, or the vehicle param
``avp.pickup_at``): the parked vehicle leaves its bay (the reverse of a
parking manoeuvre, to the bay's proximity pose), the Global Planner routes it
from there to the pick-up node (:attr:`AvpAgent.pickup_node`) with the normal
behavioural logic (jams, precedence, re-planning) and it stops there
(``picked_up``).
"""

from __future__ import annotations

import math
import time as _time
from collections import Counter
from dataclasses import replace

import numpy as np

from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.config import AvpConfig
from avp_sumo.control.interface import MpcReference, Obstacle, VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.control.mpc import build_controller
from avp_sumo.geometry import Pose, wrap_angle
from avp_sumo.infrastructure.v2i import Bay, V2IMessage
from avp_sumo.metrics import AgentMetrics, clearances, footprint
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.parking import (
    ParkingFailure,
    ParkingManoeuvre,
    ParkingScene,
    ParkingTracker,
    bay_pose_error,
    footprints_hit,
    plan_parking,
    plan_unpark,
)
from avp_sumo.planning.plan import Plan, Unreachable
from avp_sumo.world import WorldSnapshot

PARK_POS_TOL = 0.3  # m
PARK_ANGLE_TOL = math.radians(5.0)
PARK_SPEED_TOL = 0.05  # m/s


class AvpAgent:
    """The AVP stack of one vehicle, from the drop-off until it is parked."""

    def __init__(self, msg: V2IMessage, cfg: AvpConfig, t0: float = 0.0, solver: str | None = None) -> None:
        self.msg = msg
        self.cfg = cfg
        self.id = msg.vehicle_id
        self.t0 = t0
        self.planner = GlobalPlanner(msg, cfg.vehicle, cfg.planner)
        self.plan: Plan = self.planner.plan_or_raise()
        self.first_bay = self.plan.bay.id
        self.behaviour = BehaviourLogic(cfg.behaviour, cfg.sensors, cfg.vehicle, cfg.mpc.weights,
                                        lane_width=msg.lane_width)
        self.behaviour.set_plan(self.plan, t0)
        self.controller = build_controller(cfg.vehicle, cfg.mpc, solver)
        d = msg.drop_off
        self.state = VehicleState(d.x, d.y, d.theta)
        self.metrics = AgentMetrics(cfg.vehicle, cfg.mpc.ts)
        self.parked = False
        self.parked_in: str = ""
        self.time_parked: float | None = None
        self.notified = False
        self.done = False
        self.status = "driving"
        self.route_dirty = True  # the bridge must (re)compute SUMO edges of the plan
        self.sumo_edges: tuple[str, ...] = ()
        self.jams: list[tuple[float, float]] = []
        self.modes_time: Counter[str] = Counter()
        self.cost: dict[str, float] = {}
        self._n_transitions = 0
        self._replan_t: float | None = None
        self._failed_at: tuple[float, float, float] | None = None  # time, jam x, y of the last failure
        self.last_mode = Mode.NOMINAL
        self.last_decision = None
        # parking / summon (see the module docstring)
        self.phase = "driving"  # driving | parking | parked | unparking | to_pickup | picked_up | no_bay
        self.tracker: ParkingTracker | None = None
        self.manoeuvre: ParkingManoeuvre | None = None
        self.parking_failures: list[dict[str, object]] = []
        self.park_error: tuple[float, float, float] | None = None
        self._man_steps = 0
        self._man_t0 = 0.0
        self.pickup_at: float | None = None  # requested pick-up time (s of simulation time)
        self.pickup_requested_t: float | None = None
        self.picked_up = False
        self.time_picked_up: float | None = None
        self.left_bay: str | None = None  # set when the vehicle has left its bay (the infrastructure is told)
        self.left_notified = False
        self._parked_bay: Bay | None = None
        self._pickup_node = -1
        self._held = 0.0
        self._summon_retry_t = -math.inf
        self.handed_over = False  # removed from SUMO after the pick-up (the orchestrator does it)
        self._held_events = 0
        self._summon_waits = 0
        self.last_clearance = float("inf")  # m to the nearest other footprint (set by the orchestrator)

    @property
    def off_lanes(self) -> bool:
        """Whether the vehicle may be off its lanes now: a parking/unparking manoeuvre or a
        connection manoeuvre (path re-computation)."""
        return self.phase in ("parking", "unparking") or (not self.parked and (
            self.last_mode is Mode.PATH_RECOMPUTATION or self.behaviour.s_ego < self.plan.connection_s))

    @property
    def bay_id(self) -> str:
        return self.plan.bay.id

    def _tick(self, key: str, t0: float) -> float:
        t1 = _time.perf_counter()
        self.cost[key] = self.cost.get(key, 0.0) + (t1 - t0)
        return t1

    # -- the step ------------------------------------------------------------------------
    def step(self, t: float, world: WorldSnapshot) -> list[dict[str, object]]:
        """Sense, decide, (re)plan, control and integrate over Ts; returns events."""
        events: list[dict[str, object]] = []
        if self.phase == "no_bay":
            return events
        if self.phase in ("parking", "unparking"):
            return self._step_manoeuvre(t, world)
        if self.parked:
            if (self.pickup_at is not None and t + 1e-9 >= max(self.pickup_at, self._summon_retry_t)
                    and self.phase == "parked" and self.status != "summon_failed"):
                return self._start_summon(t, world)
            return events
        c0 = _time.perf_counter()
        dec = self.behaviour.step(t, self.state, world)
        c1 = self._tick("sense_decide", c0)
        for tr in self.behaviour.transitions[self._n_transitions:]:
            events.append({"event": "transition", "from": tr.src.value, "to": tr.dst.value, "number": tr.number,
                           "reason": tr.reason})
        self._n_transitions = len(self.behaviour.transitions)
        req = dec.replan_request
        if req is not None and self._replan_t != req.t:
            self._replan_t = req.t
            self.jams.append(req.jam_xy)
            pose = Pose(self.state.x, self.state.y, self.state.theta)
            recent = self._failed_at is not None and t - self._failed_at[0] < self.cfg.behaviour.replan_retry_time \
                and math.hypot(req.x_jam - self._failed_at[1], req.y_jam - self._failed_at[2]) < 3.0
            res = Unreachable("re-planning failed here moments ago") if recent else self.planner.replan(pose,
                                                                                                      req.jam_xy)
            if isinstance(res, Unreachable) and self.phase == "to_pickup" and "pickup" in self.planner.excluded_bays:
                # summon: a jam at the pick-up point does not cancel the pick-up, route there around it
                self.planner.excluded_bays.discard("pickup")
                res = self.planner.connect(pose, req.jam_xy)
            if isinstance(res, Unreachable):
                # nowhere else to go (the planner has undone its block): keep the current route and
                # wait in it (the FSM leaves path re-computation by transition 8 with no connection;
                # if the obstacle stays, the jam is detected again and re-planning is retried)
                if not recent:
                    self._failed_at = (t, req.x_jam, req.y_jam)
                    events.append({"event": "replan_failed", "reason": res.reason, "jam": list(req.jam_xy)})
                self.behaviour.set_plan(self.plan, t)
            else:
                old = self.plan.bay.id
                self.plan = res
                self.behaviour.set_plan(res, t)
                self.metrics.replans += 1
                self.route_dirty = True
                events.append({"event": "replan", "from_bay": old, "to_bay": res.bay.id,
                               "jam": [round(req.x_jam, 2), round(req.y_jam, 2)],
                               "connection_m": round(res.connection_s, 2),
                               "reverse": bool((res.path.direction[res.path.s <= res.connection_s] < 0).any())})
            dec = self.behaviour.step(t, self.state, world)
        c2 = self._tick("plan", c1)
        self.last_decision = dec
        res_c = self.controller.step(self.state, dec.to_mpc_reference())
        c3 = self._tick("mpc", c2)
        new = step_model(self.state, res_c.a, res_c.w_delta, self.cfg.mpc.ts, self.cfg.vehicle)
        new = VehicleState(new.x, new.y, wrap_angle(new.theta), new.v, new.delta, new.a)
        p = self.plan.path
        i = dec.path_index
        lat = -(new.x - p.x[i]) * math.sin(p.heading[i]) + (new.y - p.y[i]) * math.cos(p.heading[i])
        self.metrics.record(t + self.cfg.mpc.ts, new.x, new.y, new.theta, new.v, res_c.a,
                            new.delta, res_c.w_delta, self.state.a, dec.mode.value, dec.precedence_type,
                            self.plan.bay.id, dec.v_des, self.behaviour.s_ego, float(lat),
                            self.last_clearance, res_c.solve_time_s * 1e3, res_c.fallback)
        self.modes_time[dec.mode.value] += 1
        self.last_mode = dec.mode
        self.state = new
        self._tick("model", c3)
        if self._at_proximity():
            t1 = t + self.cfg.mpc.ts
            if self.phase == "to_pickup":
                events += self._arrive_pickup(t1)
            elif self.cfg.parking.enabled:
                events += self._begin_parking(t1, world)
            else:
                self._park(t1)
                events.append({"event": "parked", "bay": self.plan.bay.id, "parked_in": self.parked_in,
                               "time_to_park_s": round(self.time_parked - self.t0, 2)})  # type: ignore[operator]
        return events

    def _at_proximity(self) -> bool:
        end = self.plan.path.end
        s = self.state
        return (math.hypot(s.x - end.x, s.y - end.y) <= PARK_POS_TOL
                and abs(wrap_angle(s.theta - end.theta)) <= PARK_ANGLE_TOL and abs(s.v) <= PARK_SPEED_TOL)

    def _park(self, t: float, in_bay: bool = False) -> None:
        self.parked = True
        self.done = self.pickup_at is None
        self.phase = "parked"
        self.time_parked = t
        self.status = "parked"
        b = self.plan.bay
        self._parked_bay = b
        if in_bay:
            self.parked_in = "bay"
            s = self.state
            self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
            return
        self.parked_in = "proximity"
        # instant placement in the bay (as SUMO parks): rear axle so the footprint centre is the bay centre
        rc = self.cfg.vehicle.rear_to_centre
        self.state = VehicleState(b.x - rc * math.cos(b.heading), b.y - rc * math.sin(b.heading), b.heading)

    # -- parking phase ----------------------------------------------------------------------
    def parking_scene(self, bay: Bay, world: WorldSnapshot) -> ParkingScene:
        """The bay's surroundings: parked cars within ``scene_radius`` of the bay centre; the aisle
        from the bay line across both lanes (the access node lies on the near lane's centre line)."""
        pc = self.cfg.parking
        acc = self.msg.waypoints[bay.access_node]
        ex = bay.x - 0.5 * bay.length * math.cos(bay.heading)
        ey = bay.y - 0.5 * bay.length * math.sin(bay.heading)
        d_lane = abs((ex - acc.x) * math.cos(bay.heading) + (ey - acc.y) * math.sin(bay.heading))
        aisle = d_lane + 1.5 * self.msg.lane_width
        obs = []
        c, s = math.cos(bay.heading), math.sin(bay.heading)
        for i in range(len(world)):
            if math.hypot(world.x[i] - bay.x, world.y[i] - bay.y) > pc.scene_radius:
                continue
            # cars in bays (SUMO's parked ones, and stopped ones standing in the bay row, e.g.
            # other AVPs); a car standing in the aisle is transient: the run-time check waits for it
            u = (world.x[i] - ex) * c + (world.y[i] - ey) * s
            if not world.parked[i] and (abs(world.speed[i]) > pc.v_stopped or u < 0.0):
                continue
            obs.append(Obstacle(float(world.x[i]), float(world.y[i]), float(world.heading[i]),
                                float(world.length[i]), float(world.width[i])))
        return ParkingScene(bay, aisle, tuple(obs))

    def _begin_parking(self, t: float, world: WorldSnapshot) -> list[dict[str, object]]:
        """At the proximity pose: plan the manoeuvre into the bay; on failure try the next bay."""
        bay = self.plan.bay
        base = self.parking_scene(bay, world)
        # cars standing on the aisle right now (e.g. one queued behind us) are obstacles of this plan
        extra = tuple(o for o in self._standing_near(world, exclude=base.obstacles)
                      if abs(world.speed[int(np.argmin(np.hypot(world.x - o.x, world.y - o.y)))])
                      <= self.cfg.parking.v_stopped)
        scene = ParkingScene(base.bay, base.aisle_width, base.obstacles + extra, base.back_clearance)
        start = Pose(self.state.x, self.state.y, self.state.theta)
        m = plan_parking(start, scene, self.cfg.vehicle, self.cfg.parking, bay_mode(self.msg, bay, self.cfg))
        if isinstance(m, ParkingFailure):
            return self._parking_failed(t, bay, m.reason, start)
        self.manoeuvre = m
        self.tracker = ParkingTracker(m, self.cfg.vehicle, self.cfg.parking)
        self.phase = "parking"
        self.status = "parking"
        self._man_steps = 0
        self._man_t0 = t
        self.controller.reset()
        return [{"event": "parking_manoeuvre", "bay": bay.id, "direction": m.direction, "method": m.method,
                 "cusps": m.cusps, "length_m": round(m.curve.length, 2), "word": m.curve.word,
                 "plan_ms": round(m.plan_time_s * 1e3, 2), "neighbours": len(scene.obstacles)}]

    def _parking_failed(self, t: float, bay: Bay, reason: str, pose: Pose) -> list[dict[str, object]]:
        self.parking_failures.append({"t": round(t, 2), "bay": bay.id, "reason": reason})
        ev: dict[str, object] = {"event": "parking_failed", "bay": bay.id, "reason": reason}
        self.planner.excluded_bays.add(bay.id)
        res = self.planner.connect(pose)
        if isinstance(res, Unreachable):
            # no other bay: never placed into a bay it could not get into (another car may stand
            # there); it drives back to the pick-up point and is handed back (reported)
            ev["next_bay"] = None
            return [ev, *self._return_to_pickup(t, pose)]
        self._take_plan(res, t)
        ev["next_bay"] = res.bay.id
        return [ev]

    def _standing_near(self, world: WorldSnapshot, exclude: tuple[Obstacle, ...] = ()) -> tuple[Obstacle, ...]:
        """Every other vehicle within 15 m as an obstacle (minus those at the positions of ``exclude``)."""
        s = self.state
        ex = {(round(o.x, 2), round(o.y, 2)) for o in exclude}
        near = np.nonzero((np.abs(world.x - s.x) < 15.0) & (np.abs(world.y - s.y) < 15.0))[0]
        return tuple(Obstacle(float(world.x[i]), float(world.y[i]), float(world.heading[i]), float(world.length[i]),
                              float(world.width[i])) for i in near
                     if (round(float(world.x[i]), 2), round(float(world.y[i]), 2)) not in ex)

    def _moving_too_close(self, world: WorldSnapshot, clearance: float | None = None) -> bool:
        """A moving vehicle within ``hold_clearance`` (or ``clearance``) m of the ego: the manoeuvre waits."""
        pc = self.cfg.parking
        lim = pc.hold_clearance if clearance is None else clearance
        s = self.state
        mv = np.nonzero((np.abs(world.speed) > pc.v_stopped) & ~world.parked
                        & (np.abs(world.x - s.x) < 12.0) & (np.abs(world.y - s.y) < 12.0))[0]
        if len(mv) == 0:
            return False
        ego = footprint(s.x, s.y, s.theta, self.cfg.vehicle)
        d = clearances(ego, world.x[mv], world.y[mv], world.heading[mv], world.length[mv], world.width[mv])
        if d.min() < lim:
            return True
        # where they will be in hold_horizon s at their present speed (a car driving up behind a
        # reversing AVP was within the 1 m only when it was too late)
        h = pc.hold_horizon
        px = world.x[mv] + world.speed[mv] * h * np.cos(world.heading[mv])
        py = world.y[mv] + world.speed[mv] * h * np.sin(world.heading[mv])
        d2 = clearances(ego, px, py, world.heading[mv], world.length[mv], world.width[mv])
        return bool(d2.min() < lim)

    def _path_blocked(self, world: WorldSnapshot) -> bool:
        """Another vehicle (one that arrived after planning, e.g. stopped in the aisle) stands on the
        next ``block_lookahead`` m of the current manoeuvre segment."""
        tr = self.tracker
        assert tr is not None
        pc = self.cfg.parking
        seg = tr.segment
        i0 = tr._hint or 0
        i1 = min(len(seg), i0 + 1 + int(pc.block_lookahead / pc.spacing))
        obs = self._standing_near(world)
        if not obs:
            return False
        step = max(1, int(0.3 / pc.spacing))
        return bool(footprints_hit(seg.x[i0:i1:step], seg.y[i0:i1:step], seg.heading[i0:i1:step], obs,
                                   self.cfg.vehicle, pc.block_margin).any())

    def _replan_manoeuvre(self, t: float, world: WorldSnapshot) -> dict[str, object] | None:
        """Held too long by a blocker: plan the manoeuvre again from here around everything standing."""
        bay = self.plan.bay
        base = self.parking_scene(bay, world)
        # this time around everything that stands, in the aisle too (the blocker)
        extra = self._standing_near(world, exclude=base.obstacles)
        extra = tuple(o for o in extra if abs(world.speed[int(np.argmin(np.hypot(world.x - o.x, world.y - o.y)))])
                      <= self.cfg.parking.v_stopped)
        scene = ParkingScene(base.bay, base.aisle_width, base.obstacles + extra, base.back_clearance)
        here = Pose(self.state.x, self.state.y, self.state.theta)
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
            return {"event": "parking_held", "bay": bay.id, "reason": m.reason} if self._held_events == 1 else None
        self.manoeuvre = m
        self.tracker = ParkingTracker(m, self.cfg.vehicle, self.cfg.parking)
        self.controller.reset()
        self._held_events = 0
        return {"event": "parking_replanned", "bay": bay.id, "direction": m.direction, "cusps": m.cusps,
                "length_m": round(m.curve.length, 2), "plan_ms": round(m.plan_time_s * 1e3, 2)}

    def _step_manoeuvre(self, t: float, world: WorldSnapshot) -> list[dict[str, object]]:
        """One MPC step of the parking (into the bay) or unparking (out of it) manoeuvre."""
        tr = self.tracker
        assert tr is not None
        pc = self.cfg.parking
        c0 = _time.perf_counter()
        ref = tr.reference(self.state)
        events: list[dict[str, object]] = []
        if tr.done:
            return self._end_manoeuvre(t)
        if tr.switched:
            self.controller.reset()
        blocked = self._moving_too_close(world) or self._path_blocked(world)
        if blocked:
            ref = MpcReference(path=ref.path, weights=ref.weights, v_des=0.0, lane_width=ref.lane_width,
                               target=None, path_index=ref.path_index)
            self._held += self.cfg.mpc.ts
            # a re-plan may need the full search (up to ~1 s): failed ones back off exponentially and
            # stop after max_replans, so a car blocked for good costs a bounded amount of planning
            wait = pc.replan_after * (2.0 ** min(self._held_events, 10))
            if (self.phase == "parking" and self._held >= wait and abs(self.state.v) <= pc.v_stopped
                    and self._held_events < pc.max_replans):
                self._held = 0.0
                ev = self._replan_manoeuvre(t, world)
                if ev is not None:
                    return [ev]
            if (self.phase == "parking" and self._held_events >= pc.max_replans and self._held >= pc.abandon_after
                    and abs(self.state.v) <= pc.v_stopped):
                # blocked for good (e.g. a queue behind it leaves no room): the next assigned bay
                ev2 = self._abandon_bay(t)
                if ev2:
                    return ev2
        else:
            self._held = 0.0
        c1 = self._tick("plan", c0)
        res_c = self.controller.step(self.state, ref)
        c2 = self._tick("mpc", c1)
        new = step_model(self.state, res_c.a, res_c.w_delta, self.cfg.mpc.ts, self.cfg.vehicle)
        new = VehicleState(new.x, new.y, wrap_angle(new.theta), new.v, new.delta, new.a)
        p = ref.path
        i = p.project(new.x, new.y, ref.path_index)
        lat = -(new.x - p.x[i]) * math.sin(p.heading[i]) + (new.y - p.y[i]) * math.cos(p.heading[i])
        self.metrics.record(t + self.cfg.mpc.ts, new.x, new.y, new.theta, new.v, res_c.a, new.delta,
                            res_c.w_delta, self.state.a, self.phase, None, self.plan.bay.id, ref.v_des,
                            float(p.s[i]), float(lat), self.metrics.min_clearance, res_c.solve_time_s * 1e3,
                            res_c.fallback)
        self.modes_time[self.phase] += 1
        self.state = new
        self._tick("model", c2)
        self._man_steps += 1
        if self._man_steps * self.cfg.mpc.ts > pc.max_manoeuvre_time:
            events += self._manoeuvre_timeout(t + self.cfg.mpc.ts)
        return events

    def _return_to_pickup(self, t: float, pose: Pose) -> list[dict[str, object]]:
        """No bay is left: route from ``pose`` to the pick-up point (else stop where it is)."""
        pk = self._pickup_node = self.pickup_node
        w = self.msg.waypoints
        res: Plan | Unreachable = Unreachable("no pick-up node")
        if pk >= 0:
            target = Bay("pickup", w[pk].x, w[pk].y, w[pk].heading, self.msg.bay_width, self.msg.bay_length, pk)
            self.planner.msg = replace(self.msg, bays=(target,))
            self.planner.excluded_bays.clear()
            res = self.planner.connect(pose)
        if isinstance(res, Unreachable):
            self.planner.msg = self.msg
            self.status = "no_bay"
            self.done = True  # terminal: it stands where it is (step() does nothing more)
            self.tracker = None
            self.phase = "no_bay"
            s = self.state
            self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
            return [{"event": "no_bay", "reason": f"no assigned bay left and no way to the pick-up: {res.reason}"}]
        self.tracker = None
        self.phase = "to_pickup"
        self.status = "returning_no_bay"
        self.pickup_requested_t = t
        self._take_plan(res, t, replan=False)
        return [{"event": "return_to_pickup", "reason": "no assigned bay left", "pickup_node": pk}]

    def _abandon_bay(self, t: float) -> list[dict[str, object]]:
        """Give the current bay up mid-manoeuvre and connect to the next assigned one (none: keep waiting)."""
        bay = self.plan.bay
        reason = f"manoeuvre blocked for {self._held:.0f} s"
        self.planner.excluded_bays.add(bay.id)
        res = self.planner.connect(Pose(self.state.x, self.state.y, self.state.theta))
        if isinstance(res, Unreachable):
            self.planner.excluded_bays.discard(bay.id)
            self._held = 0.0  # ask again after another abandon_after
            return []
        self.parking_failures.append({"t": round(t, 2), "bay": bay.id, "reason": reason})
        self.tracker = None
        self.phase = "driving"
        self.status = "driving"
        self._held = 0.0
        self._held_events = 0
        self._take_plan(res, t)
        return [{"event": "parking_failed", "bay": bay.id, "reason": reason, "next_bay": res.bay.id}]

    def _take_plan(self, plan: Plan, t: float, replan: bool = True) -> None:
        """Drive ``plan`` from now on (a new bay or the pick-up): FSM, SUMO route and a cold MPC start."""
        self.plan = plan
        self.behaviour.set_plan(plan, t)
        self.route_dirty = True
        self.metrics.replans += int(replan)
        self.controller.reset()

    def _manoeuvre_timeout(self, t: float) -> list[dict[str, object]]:
        reason = f"manoeuvre not completed within {self.cfg.parking.max_manoeuvre_time:g} s"
        self.tracker = None
        if self.phase == "parking":
            # stop where it is: report, and count it as parked at the proximity (not in the bay)
            self.phase = "driving"
            self.parking_failures.append({"t": round(t, 2), "bay": self.plan.bay.id, "reason": reason})
            self.parked = True
            self.done = self.pickup_at is None
            self.parked_in = "manoeuvre_timeout"
            self.time_parked = t
            self.status = "parked"
            self.phase = "parked"
            self._parked_bay = self.plan.bay
            return [{"event": "parking_failed", "bay": self.plan.bay.id, "reason": reason, "next_bay": None}]
        self.phase = "parked"
        self.status = "summon_failed"
        self.done = True
        return [{"event": "summon_failed", "bay": self.plan.bay.id, "reason": reason}]

    def _end_manoeuvre(self, t: float) -> list[dict[str, object]]:
        self.tracker = None
        s = self.state
        self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
        if self.phase == "parking":
            b = self.plan.bay
            self.park_error = bay_pose_error(s.x, s.y, s.theta, b, self.cfg.vehicle)
            self._park(t, in_bay=True)
            lat, lon, dh = self.park_error
            return [{"event": "parked", "bay": b.id, "parked_in": self.parked_in,
                     "time_to_park_s": round(t - self.t0, 2), "manoeuvre_s": round(t - self._man_t0, 2),
                     "lateral_m": round(lat, 3), "longitudinal_m": round(lon, 3),
                     "heading_deg": round(math.degrees(dh), 2)}]
        # out of the bay, on the aisle: drive to the pick-up point
        self.phase = "to_pickup"
        self.status = "to_pickup"
        self.behaviour.set_plan(self.plan, t)
        self.controller.reset()
        return [{"event": "left_bay", "bay": self.left_bay}]

    # -- summon -------------------------------------------------------------------------
    def request_pickup(self, t: float) -> None:
        """Summon the vehicle at time ``t`` (s): it leaves its bay once parked (or right away)."""
        self.pickup_at = t if self.pickup_at is None else min(self.pickup_at, t)
        if self.parked and self.phase == "parked":
            self.done = False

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
        dist = dijkstra(self.planner.graph.csr(self.planner.blocked), directed=True, indices=b.access_node)
        d = self.msg.drop_off
        best, best_d = -1, math.inf
        for w in self.msg.waypoints:
            if not math.isfinite(dist[w.id]) or w.id == b.access_node:
                continue
            e = math.hypot(w.x - d.x, w.y - d.y)
            if e < best_d - 1e-9:
                best, best_d = w.id, e
        return best

    def _summon_wait(self, t: float, ev0: dict[str, object], reason: str) -> list[dict[str, object]]:
        """The way out is blocked now: try again in ``summon_retry`` s (give up after ``summon_patience``)."""
        pc = self.cfg.parking
        if t - (self.pickup_at or t) >= pc.summon_patience:
            self.status = "summon_failed"
            self.done = True
            return [ev0, {"event": "summon_failed", "bay": ev0.get("bay"), "reason": reason}]
        self._summon_retry_t = t + pc.summon_retry
        self._summon_waits += 1
        if self._summon_waits == 1:
            return [{**ev0, "event": "summon_wait", "reason": reason}]
        return []

    def _start_summon(self, t: float, world: WorldSnapshot) -> list[dict[str, object]]:
        """Leave the bay: plan the way out (to the proximity pose) and the route to the pick-up.

        The Global Planner's bay list becomes the pick-up point (a pseudo bay whose access node is
        the pick-up node), so that its re-planning after a jam leads there too.
        """
        if self.pickup_requested_t is None:
            self.pickup_requested_t = t
        bay = self._parked_bay or self.plan.bay
        pk = self._pickup_node = self.pickup_node
        ev0: dict[str, object] = {"event": "summon", "bay": bay.id, "pickup_node": pk}
        w = self.msg.waypoints
        if pk < 0:
            self.status = "summon_failed"
            self.done = True
            return [ev0, {"event": "summon_failed", "bay": bay.id, "reason": "no pick-up node reachable from the bay"}]
        pkw = w[pk]
        target = Bay("pickup", pkw.x, pkw.y, pkw.heading, self.msg.bay_width, self.msg.bay_length, pk)
        here = Pose(self.state.x, self.state.y, self.state.theta)
        m: ParkingManoeuvre | ParkingFailure | None = None
        if self.parked_in == "bay":
            scene = self.parking_scene(bay, world)
            m = plan_unpark(here, w[bay.access_node].pose, scene, self.cfg.vehicle, self.cfg.parking)
            if isinstance(m, ParkingFailure):
                return self._summon_wait(t, ev0, m.reason)
            # start only when nothing moves close by and nothing stands on the way out
            obs = self._standing_near(world, exclude=scene.obstacles)
            if self._moving_too_close(world, self.cfg.parking.summon_clearance) or footprints_hit(
                    m.path.x[::3], m.path.y[::3], m.path.heading[::3], obs, self.cfg.vehicle,
                    self.cfg.parking.block_margin).any():
                return self._summon_wait(t, ev0, "the way out is blocked by a vehicle on the aisle")
            start_node: int | None = bay.access_node
        else:
            start_node = None
        self.planner.msg = replace(self.msg, bays=(target,))
        self.planner.excluded_bays.clear()
        if start_node is not None:
            route = self.planner.plan(start_node=start_node)
        elif self.parked_in == "proximity":
            # placed in the bay instantly (no manoeuvre): leave it the same way, to the proximity pose
            a = w[bay.access_node]
            self.state = VehicleState(a.x, a.y, a.heading)
            route = self.planner.plan(start_node=bay.access_node)
        else:
            # an abandoned manoeuvre left the car between bay and aisle: no collision-checked way
            # from an arbitrary pose back onto the route exists yet (reported, not guessed)
            self.planner.msg = self.msg
            self.status = "summon_failed"
            self.done = True
            return [ev0, {"event": "summon_failed", "bay": bay.id,
                          "reason": "the vehicle stands where an abandoned parking manoeuvre left it"}]
        if isinstance(route, Unreachable):
            self.planner.msg = self.msg
            return self._summon_wait(t, ev0, route.reason)
        if isinstance(m, ParkingManoeuvre):
            self.manoeuvre = m
            self.tracker = ParkingTracker(m, self.cfg.vehicle, self.cfg.parking)
            self.phase = "unparking"
            ev0.update({"direction": m.direction, "cusps": m.cusps, "length_m": round(m.curve.length, 2),
                        "plan_ms": round(m.plan_time_s * 1e3, 2)})
        else:
            self.phase = "to_pickup"
        self.status = "unparking" if self.phase == "unparking" else "to_pickup"
        self.parked = False
        self.done = False
        self.left_bay = bay.id
        self.plan = route
        self.behaviour.set_plan(route, t)
        self.route_dirty = True
        self._man_steps = 0
        self._man_t0 = t
        self._held = 0.0
        self.controller.reset()
        return [ev0]

    def _arrive_pickup(self, t: float) -> list[dict[str, object]]:
        self.picked_up = True
        self.time_picked_up = t
        self.phase = "picked_up"
        self.status = "picked_up"
        self.done = True
        self.parked = False
        s = self.state
        self.state = VehicleState(s.x, s.y, s.theta, 0.0, s.delta, 0.0)
        req = self.pickup_requested_t if self.pickup_requested_t is not None else t
        return [{"event": "picked_up", "node": self._pickup_node, "time_to_pickup_s": round(t - req, 2)}]

    # -- results ----------------------------------------------------------------------------
    def summary(self) -> dict[str, object]:
        m = self.metrics.summary()
        tr = [{"t": round(r.t, 2), "from": r.src.value, "to": r.dst.value, "number": r.number, "reason": r.reason}
              for r in self.behaviour.transitions]
        visited = sorted({"nominal", *(r["to"] for r in tr)})  # type: ignore[misc]
        return {
            "id": self.id,
            "assigned_bays": [b.id for b in self.msg.bays],
            "first_bay": self.first_bay,
            "parked": self.time_parked is not None,
            "parked_in": self.parked_in or None,
            "bay": (self._parked_bay.id if self._parked_bay is not None else None) if self.parked or self.picked_up
            else None,
            "target_bay": self.plan.bay.id,
            "status": self.status,
            "time_to_park_s": None if self.time_parked is None else round(self.time_parked - self.t0, 2),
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
            **m,
        }


def bay_mode(msg: V2IMessage, bay: Bay, cfg: AvpConfig) -> str:
    """Forward-in, reverse-in or automatic for ``bay``: the bay's own ``avp.parking`` choice when the
    message carries one (``Bay.parking``), else ``ParkingConfig.mode``."""
    return bay.parking if bay.parking in ("forward", "reverse", "auto") else cfg.parking.mode
