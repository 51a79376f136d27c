"""One AVP vehicle's stack: sense → decide → plan → control (no SUMO here).

Built once per vehicle at the drop-off from its V2I message: Global Planner
(graph + first plan), behavioural logic (sensors, detections, FSM) and the
MPC. Each :meth:`AvpAgent.step` takes the world snapshot at time t and
advances the vehicle's model state by Ts; the orchestrator then writes that
state to SUMO.

"Parked" (issue: co-simulation) means stopped at the chosen bay's proximity
pose on the aisle within 0.3 m and 5°. The final manoeuvre into the bay
belongs to the Parking Planner, which the paper leaves out of scope; until it
exists the vehicle is then placed in the bay instantly, as SUMO itself parks
its cars, and ``parked_in`` says ``"proximity"``.
"""

from __future__ import annotations

import math
import time as _time
from collections import Counter

from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.config import AvpConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.control.mpc import build_controller
from avp_sumo.geometry import Pose, wrap_angle
from avp_sumo.infrastructure.v2i import V2IMessage
from avp_sumo.metrics import AgentMetrics
from avp_sumo.planning.global_planner import GlobalPlanner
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
        self.last_clearance = float("inf")  # m to the nearest other footprint (set by the orchestrator)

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
        if self.parked:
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
            saved = (set(self.planner.blocked), set(self.planner.excluded_bays))
            recent = self._failed_at is not None and t - self._failed_at[0] < self.cfg.behaviour.replan_retry_time \
                and math.hypot(req.x_jam - self._failed_at[1], req.y_jam - self._failed_at[2]) < 3.0
            res = Unreachable("re-planning failed here moments ago") if recent else self.planner.replan(pose,
                                                                                                      req.jam_xy)
            if isinstance(res, Unreachable):
                # nowhere else to go: forget the block, keep the current route and wait in it (the
                # FSM leaves path re-computation by transition 8 with no connection; if the
                # obstacle stays, the jam is detected again and re-planning is retried)
                self.planner.blocked, self.planner.excluded_bays = saved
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
            self._park(t + self.cfg.mpc.ts)
            events.append({"event": "parked", "bay": self.plan.bay.id, "parked_in": self.parked_in,
                           "time_to_park_s": round(self.time_parked - self.t0, 2)})  # type: ignore[operator]
        return events

    def _at_proximity(self) -> bool:
        end = self.plan.path.end
        s = self.state
        return (math.hypot(s.x - end.x, s.y - end.y) <= PARK_POS_TOL
                and abs(wrap_angle(s.theta - end.theta)) <= PARK_ANGLE_TOL and abs(s.v) <= PARK_SPEED_TOL)

    def _park(self, t: float) -> None:
        self.parked = True
        self.done = True
        self.parked_in = "proximity"
        self.time_parked = t
        self.status = "parked"
        b = self.plan.bay
        # instant placement in the bay (as SUMO parks): rear axle so the footprint centre is the bay centre
        rc = self.cfg.vehicle.rear_to_centre
        self.state = VehicleState(b.x - rc * math.cos(b.heading), b.y - rc * math.sin(b.heading), b.heading)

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
            "parked": self.parked,
            "parked_in": self.parked_in or None,
            "bay": self.plan.bay.id if self.parked else None,
            "target_bay": self.plan.bay.id,
            "status": self.status,
            "time_to_park_s": None if self.time_parked is None else round(self.time_parked - self.t0, 2),
            "replans": self.metrics.replans,
            "jams": [[round(x, 2), round(y, 2)] for x, y in self.jams],
            "modes_visited": visited,
            "transitions": tr,
            **m,
        }
