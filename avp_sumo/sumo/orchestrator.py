"""The tick orchestrator: one fixed order per 0.5 s step, any number of AVP vehicles.

Order of one tick (after SUMO has advanced to time t):

1. membership — subscribe departed vehicles; AVP-tagged ones get their V2I
   message from the infrastructure (with SUMO's actual bay occupancy) and an
   :class:`~avp_sumo.agent.AvpAgent` of their own, and are taken over;
2. sense — one world snapshot for everyone (so no AVP sees another's
   future): the vehicles and SUMO's persons (``WorldSnapshot.person``);
3. decide → plan → control — each agent, in id order (deterministic);
4. yield — with ``SimConfig.traffic_yield``, SUMO cars heading for the
   corridor a manoeuvring AVP will sweep (``StepResult.corridor``) are held
   before it (:meth:`SumoBridge.hold_traffic`, docs/traffic.md); the next
   tick's snapshot names them (``WorldSnapshot.held``): no AVP takes them
   for a jam;
5. reposition — every controlled vehicle is moved (parked ones too: an
   off-net vehicle that is not moved disappears), and its SUMO route is
   kept in step with its plan;
Safety bookkeeping runs on the snapshot of step 2, before anyone moves:
our own footprint collision check of each AVP (as SUMO has it now) against
every vehicle, parked ones included (SUMO reports none with cars in bays),
and against every person (``pedestrian_collisions``, with SUMO's own
person collisions).

The contract with the agents is one-way (:mod:`avp_sumo.contract`): an agent's
step returns a :class:`~avp_sumo.contract.StepResult`; everything SUMO needs per
vehicle (route edges, whether the infrastructure was told, collisions,
clearances, hand-over) is kept here in a :class:`VehicleBook`, and nothing here
writes an agent's fields.

The plugin (:func:`avp_sumo.sumo.plugin.attach`) and ``avp-sumo run`` both
drive this class.
"""

from __future__ import annotations

import logging
import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from avp_sumo import events as E
from avp_sumo.agent import AvpAgent
from avp_sumo.basetypes import VehicleState
from avp_sumo.config import AvpConfig
from avp_sumo.contract import BayNotice, Clearance, StepResult
from avp_sumo.control.model import step_model
from avp_sumo.errors import AvpError
from avp_sumo.infrastructure.admission import AdmissionQueue
from avp_sumo.infrastructure.netreader import Scenario, build_message, drop_off_of
from avp_sumo.metrics import SafetyRecord, clearances_pairs, footprint
from avp_sumo.mission import Phase
from avp_sumo.pedestrians import PedestrianMetrics
from avp_sumo.planning.drivable import DrivableArea, off_road_each
from avp_sumo.planning.parking import entrance_bay
from avp_sumo.safety import swept_apart, swept_contacts
from avp_sumo.spatial import SnapshotGrid, clearance_pairs_near
from avp_sumo.sumo.batch_tick import BatchStepper
from avp_sumo.sumo.bridge import SumoBridge, occupied_spaces
from avp_sumo.sumo.drawing import PlanDrawer
from avp_sumo.world import WorldSnapshot

STEP_EPS = 1e-6
INSERTION_TOL = 0.5  # m: SUMO's insertion pose replaces the V2I estimate beyond this (see _inserted_at)
TICKS = ("per_vehicle", "batched", "batched_block")
log = logging.getLogger(__name__)
SWEEP_SUBSTEPS = 5  # poses of an AVP's move per Ts in the swept collision check


@dataclass
class TickCost:
    """Wall-clock cost split of the ticks so far (s); ``avp_ticks`` counts the AVP steps (the AVPs
    stepped at each control instant, summed: what a cost per AVP-tick divides by)."""

    sumo_step: float = 0.0
    membership: float = 0.0
    snapshot: float = 0.0
    agent_parts: dict[str, float] = field(default_factory=dict)  # the agents' own split (AvpAgent.cost)
    agents: float = 0.0
    reposition: float = 0.0
    safety: float = 0.0
    ticks: int = 0
    avp_ticks: int = 0

    def as_dict(self) -> dict[str, float]:
        d = {k: getattr(self, k) for k in ("sumo_step", "membership", "snapshot", "agents", "reposition",
                                             "safety")}
        d.update({f"agent.{k}": v for k, v in self.agent_parts.items()})
        return d


@dataclass
class VehicleBook:
    """The orchestrator's per-vehicle bookkeeping for SUMO (never part of the agent).

    ``route_dirty``: the SUMO route must be recomputed from the agent's plan; ``sumo_edges``:
    the route SUMO has; ``in_bay``/``off_lanes``: from the last step result; ``parked``: a
    notice the infrastructure has not been given yet; ``notified``: it has been told of
    the vehicle parking; ``bay_left``: to tell; ``handed_over``: removed after the pick-up;
    ``safety``: our footprint check's collisions and clearances.
    """

    route_dirty: bool = True
    sumo_edges: tuple[str, ...] = ()
    in_bay: bool = False
    off_lanes: bool = False
    parked: BayNotice | None = None
    notified: bool = False
    bay_left: str | None = None
    handed_over: bool = False
    safety: SafetyRecord = field(default_factory=SafetyRecord)
    pedestrians: PedestrianMetrics = field(default_factory=PedestrianMetrics)
    corridor: tuple[np.ndarray, float] | None = None
    crossing: tuple[np.ndarray, float] | None = None

    def take(self, res: StepResult) -> None:
        """Note what an agent step asks of SUMO."""
        self.route_dirty |= res.route_changed
        self.in_bay, self.off_lanes = res.in_bay, res.off_lanes
        self.corridor = res.corridor
        self.crossing = res.crossing
        if res.parked is not None and not self.notified:
            self.parked = res.parked
        if res.bay_left is not None:
            self.bay_left = res.bay_left


class Orchestrator:
    """Controls every AVP-tagged vehicle of one running SUMO simulation.

    Long class: by the contract the per-vehicle SUMO bookkeeping (id maps, reservations, safety checks) lives here,
    not in the agents.
    """

    def __init__(self, conn: Any, scenario: Scenario, config: AvpConfig | None = None,
                 on_event: Callable[[dict[str, object]], None] | None = None, tick: str = "batched") -> None:
        """``tick``: ``"batched"`` (default: one batched pass for all agents,
        :mod:`avp_sumo.sumo.batch_tick`; the same results as the per-vehicle tick, tested on the
        paper scenario, a generated lot and the golden runs), ``"per_vehicle"`` (each agent's
        ``step`` in turn) or
        ``"batched_block"`` (batched, the MPC's QPs as one block-diagonal OSQP problem: results
        within OSQP's tolerance)."""
        if tick not in TICKS:
            raise AvpError(f"unknown tick {tick!r} (known: {', '.join(TICKS)})")
        self.tick = tick
        self._stepper = BatchStepper("block" if tick == "batched_block" else "loop") if tick != "per_vehicle" else None
        self.cfg = config or AvpConfig()
        self.scenario = scenario
        self.bridge = SumoBridge(conn, self.cfg.vehicle.rear_to_front_bumper)
        self.agents: dict[str, AvpAgent] = {}
        self.books: dict[str, VehicleBook] = {}
        self._areas: dict[str, DrivableArea | None] = {}  # per AVP: drivable area + its bays (off-road check)
        # per AVP: the last off-road check (area, rear-axle pose, m): a car standing still is not measured again
        self._off_road_last: dict[str, tuple[DrivableArea, tuple[float, float, float], float]] = {}
        self._fp_last: dict[str, tuple[tuple[float, float, float], np.ndarray]] = {}  # likewise the footprint
        self.failed: dict[str, str] = {}  # AVP ids we could not take over, with the reason
        self.events: list[dict[str, object]] = []
        self.on_event = on_event
        self.cost = TickCost()
        self._spaces = {bid: (b.front_x, b.front_y) for bid, b in scenario.bays.items()}
        self._last_tick: float | None = None
        dt = self.bridge.step_length()
        self.ts = self.cfg.mpc.ts
        if abs(dt - self.ts) > STEP_EPS and abs((self.ts / dt) - round(self.ts / dt)) > 1e-6:
            raise AvpError(f"SUMO step length {dt} s does not divide the MPC sample time {self.ts} s")
        self.act_every = max(1, round(self.ts / dt))
        self._steps = 0
        self._held: dict[str, float] = {}  # SUMO cars held before AVP corridors → speed cap (m/s)
        self._prev_world: Any = None  # the snapshot of the last control instant (swept check)
        # a parked AVP is no longer stepped: its footprint and off-road distance are kept while it stands on
        # the same pose (_fp_last, _off_road_last) and its last move is swept once (the cost of a tick then
        # does not grow with the AVPs that have parked; identical values)
        self._swept_move: dict[str, object] = {}  # the last move swept (each move is swept once)
        # sumo-gui's picture of the plans and modes ([sim] draw_plans; the runner turns it on with --gui)
        self.drawer = PlanDrawer(self.bridge) if self.cfg.sim.draw_plans else None
        self.admission = AdmissionQueue(self.cfg.admission)  # in-bay AVPs waiting at the drop-off
        self._waited: dict[str, float] = {}  # s each admitted AVP waited at the drop-off
        self._now = 0.0  # s, SUMO's time at the last tick

    # -- events ---------------------------------------------------------------------
    def emit(self, vehicle: str, event: E.Event) -> None:
        """Record ``event`` about ``vehicle`` now (``events`` and the ``on_event`` callback get its dict)."""
        ev = E.record(self.bridge.time(), vehicle, event)
        self.events.append(ev)
        if self.on_event is not None:
            self.on_event(ev)

    # -- the tick ------------------------------------------------------------------------
    def after_sumo_step(self) -> None:
        """Run one tick; call it right after each ``simulationStep`` (the StepListener does).

        Long: it is the tick's fixed order (membership, snapshot, agents, reposition, safety,
        traffic hold), written out once with the cost timer around each part."""
        c = self.cost
        t0 = _time.perf_counter()
        departed = self.bridge.update_membership()
        self._now = self.bridge.time()
        for vid in departed:
            if self.bridge.is_avp(vid):
                self._arrive(vid)
        if self.admission.waiting and self._steps % self.act_every == 0:
            self._admit()
        if self.agents and self._steps % self.act_every == 0:
            self._guard_reservations()
        t1 = _time.perf_counter()
        c.membership += t1 - t0
        self._sumo_collisions()
        self._steps += 1
        if self._steps % self.act_every and not departed:
            # between control instants (SUMO step shorter than Ts) keep moving our vehicles
            self._reposition_all()
            return
        t = self.bridge.time()
        batched = self._stepper is not None
        world = self.bridge.snapshot_batched() if batched else self.bridge.snapshot()
        persons = self.bridge.persons()
        grid = SnapshotGrid(world.x, world.y) if batched and len(world) else None
        t2 = _time.perf_counter()
        c.snapshot += t2 - t1
        # the snapshot holds everyone where SUMO has them now, our vehicles included
        self._safety(world, grid)
        self._prev_world = world
        self._pedestrian_safety(persons)
        # the agents see vehicles and persons (their sensors decide what is visible)
        if len(persons):
            world = world.merged(persons)
            grid = SnapshotGrid(world.x, world.y) if batched else None
        if self.cfg.sim.traffic_yield:
            # V2I: the cars held (or queued) before a manoeuvring AVP's corridor stand only for a while
            world = world.with_held(self.bridge.waiting)
        t2b = _time.perf_counter()
        c.safety += t2b - t2
        t2 = t2b
        if self._stepper is not None:
            vids = [v for v in sorted(self.agents) if not self.agents[v].done]
            c.avp_ticks += len(vids)
            books = [self.books[v] for v in vids]
            results = self._stepper.step(t, world, grid, vids, [self.agents[v] for v in vids],
                                         [Clearance(b.safety.last_clearance, b.safety.min_clearance) for b in books])
            for vid, book, res in zip(vids, books, results, strict=True):
                book.take(res)
                for e in res.events:
                    self.emit(vid, e)
        else:
            for vid in sorted(self.agents):
                ag = self.agents[vid]
                if ag.done:
                    continue
                c.avp_ticks += 1
                book = self.books[vid]
                res = ag.step(t, world.without(vid),
                              Clearance(book.safety.last_clearance, book.safety.min_clearance))
                book.take(res)
                for e in res.events:
                    self.emit(vid, e)
        t3 = _time.perf_counter()
        c.agents += t3 - t2
        if self.cfg.sim.traffic_yield:
            self._hold_traffic()
        self._reposition_all()
        t4 = _time.perf_counter()
        c.reposition += t4 - t3
        c.ticks += 1
        for ag in self.agents.values():
            for k, v in ag.cost.items():
                c.agent_parts[k] = c.agent_parts.get(k, 0.0) + v
            ag.cost.clear()
        if self._stepper is not None:  # the batched stages outside the agents (perception of all)
            c.agent_parts["batch.perceive"] = self._stepper.cost["perceive"]

    def _active(self) -> int:
        """AVPs in the lot on their way: neither parked nor done (driving, parking, unparking, to the pick-up)."""
        return sum(1 for ag in self.agents.values() if not ag.done and not ag.parked)

    def _arrive(self, vid: str) -> None:
        """SUMO inserted AVP ``vid`` at its drop-off: take it over now, or let it wait there for admission
        (:mod:`avp_sumo.infrastructure.admission`; only AVPs that park in the bay wait)."""
        info = self.scenario.vehicles.get(vid)
        in_bay = self.cfg.parking.in_bay(info.parking if info is not None else "")
        active = self._active()
        if not (in_bay and self.admission.must_wait(active)):
            self._adopt(vid)
            return
        self.emit(vid, E.AdmissionWait(active=active, queue=len(self.admission.waiting)))
        self.admission.arrive(vid, self.bridge.time())
        self.bridge.hold_still(vid)  # SUMO's driver keeps it standing at the drop-off until admitted

    def _admit(self) -> None:
        t = self.bridge.time()
        for vid in [v for v in self.admission.waiting if not self.bridge.present(v)]:
            self.admission.drop(vid)
            self.failed[vid] = "left the SUMO simulation while waiting for admission at the drop-off"
            self.emit(vid, E.AvpLost(reason=self.failed[vid]))
        for vid, t_arr in self.admission.admit(self._active()):
            self._adopt(vid, waited=round(t - t_arr, 2))

    def _adopt(self, vid: str, waited: float | None = None) -> None:
        # every bay assigned to another AVP still in the lot is taken: the infrastructure assigns a
        # bay to one vehicle only, and a parked AVP keeps all its assigned bays claimed until it
        # leaves (conservative; the measured trade-off is in docs/parking.md)
        claimed = {b.id for ag in self.agents.values() if not ag.picked_up and ag.left_bay is None
                   for b in ag.msg.bays}
        occ = occupied_spaces(self.bridge.parked_front_positions(), self._spaces) | claimed
        try:
            rtf = self.cfg.vehicle.rear_to_front_bumper
            msg = build_message(self.scenario, vid, occupied=occ, rear_to_front=rtf,
                                drop_off=self._inserted_at(vid, rtf))
            agent = AvpAgent(msg, self.cfg, t0=self.bridge.time())
        except AvpError as exc:
            log.info("AVP %s not taken over: %s", vid, exc)
            self.failed[vid] = str(exc)
            self.emit(vid, E.AvpRejected(reason=str(exc)))
            return
        pickup = self.scenario.vehicles[vid].params.get("avp.pickup_at") if vid in self.scenario.vehicles else None
        if pickup:
            try:
                agent.request_pickup(float(pickup))
            except ValueError:
                log.warning("AVP %s: avp.pickup_at %r is not a time in s (ignored)", vid, pickup)
                self.emit(vid, E.AvpWarning(reason=f"avp.pickup_at {pickup!r} is not a time in s"))
        self.agents[vid] = agent
        self.books[vid] = VehicleBook()
        area = DrivableArea.from_message(msg)
        if area is not None:
            # the AVP may also stand in its assigned bays and on their access strips
            for b in msg.bays:
                w = msg.waypoints[b.access_node]
                area = area.with_bay(entrance_bay(b, w.x, w.y, w.heading), (w.x, w.y), msg.lane_width)
        self._areas[vid] = area
        self.bridge.take_over(vid)
        if waited is not None:
            self._waited[vid] = waited
        self.emit(vid, E.AvpTakenOver(assigned_bays=tuple(b.id for b in msg.bays), bay=agent.plan.bay.id,
                                      waited_s=waited))

    def reserved_bays(self) -> set[str]:
        """Bays AVPs are heading to or stand in (released once the vehicle has left it)."""
        out = {ag.plan.bay.id for ag in self.agents.values() if ag.left_bay is None and not ag.picked_up}
        # a summoned AVP still in its bay (unparking) holds it: plan.bay is the pick-up by then
        out |= {ag.left_bay for ag in self.agents.values() if ag.phase is Phase.UNPARKING and ag.left_bay}
        return out

    def _guard_reservations(self) -> None:
        """Keep SUMO's cars out of the AVPs' bays.

        SUMO 1.28 cannot reserve a space: an arriving car takes the lowest free index of its
        parkingArea, and an AVP's bay (driven to, or stood in, under remote control) counts as free.
        Whenever that lowest free space is an AVP's, every SUMO car still heading to the area is
        sent to the nearest area with a free space that nobody reserved (``rerouteParkingArea``).
        """
        reserved = self.reserved_bays()
        if not reserved or not self.bridge.heading_to:
            return
        areas = {self.scenario.bays[b].area for b in reserved if b in self.scenario.bays}
        for area in sorted(areas):
            cars = sorted(v for v, a in self.bridge.heading_to.items() if a == area and v not in self.agents)
            if not cars:
                continue
            # the spaces the cars heading there will take, in SUMO's order (lowest free index first)
            nxt = next((b for b in self._free_in_order(area)[:len(cars)] if b in reserved), None)
            if nxt is None:
                continue
            alt = self._alternative_area(area, reserved)
            for vid in cars:
                if alt is not None and self.bridge.reroute_parking(vid, alt):
                    self.emit(vid, E.BackgroundRerouted(area=area, to=alt, reserved_bay=nxt))
                else:
                    self.emit(vid, E.ReservationAtRisk(area=area, reserved_bay=nxt))
                    self.bridge.heading_to.pop(vid, None)  # reported once; SUMO may give it the bay

    def _free_in_order(self, area: str) -> list[str]:
        """The free bays of ``area`` in the order SUMO gives them to arriving cars (lowest index first)."""
        occ = occupied_spaces(self.bridge.parked_front_positions_in(area),
                              {b.id: (b.front_x, b.front_y) for b in self.scenario.areas.get(area, ())})
        return [b.id for b in sorted(self.scenario.areas.get(area, ()), key=lambda b: b.index) if b.id not in occ]

    def _lowest_free(self, area: str) -> str | None:
        """The bay SUMO gives the next car arriving at ``area`` (its lowest free space), or None."""
        free = self._free_in_order(area)
        return free[0] if free else None

    def _alternative_area(self, area: str, reserved: set[str]) -> str | None:
        """The nearest other parkingArea whose next free space is not reserved."""
        here = self.scenario.areas.get(area, ())
        if not here:
            return None
        x0, y0 = here[0].x, here[0].y
        areas = self.scenario.areas
        order = sorted((a for a in areas if a != area and areas[a]),
                       key=lambda a: (math.hypot(areas[a][0].x - x0, areas[a][0].y - y0), a))
        for a in order:
            nxt = self._lowest_free(a)
            if nxt is not None and nxt not in reserved:
                return a
        return None

    def _reposition_all(self) -> None:
        for vid in sorted(self.agents):
            ag, book = self.agents[vid], self.books[vid]
            if ag.picked_up:
                # handed back to its driver at the pick-up point: it leaves the simulation
                if not book.handed_over:
                    self.bridge.remove(vid)
                    book.handed_over = True
                    if self.drawer is not None:
                        self.drawer.erase(vid)
                continue
            if vid in self.bridge.lost:
                # SUMO took the vehicle out of the simulation itself: nothing left to control
                if not ag.done:
                    ag.mark_lost(self.bridge.time())
                    self.emit(vid, E.AvpLost(reason="the vehicle left the SUMO simulation"))
                continue
            self.bridge.reposition(vid, ag.state, in_bay=book.in_bay, manoeuvring=book.off_lanes)
            if self.drawer is not None:
                self.drawer.update(vid, ag)
            if book.route_dirty:
                p = ag.plan.path
                book.sumo_edges = self.bridge.edges_along(p.x[:: 8], p.y[:: 8])
                book.route_dirty = False
            if not ag.parked:
                self.bridge.sync_route(vid, book.sumo_edges)
                self.bridge.not_in_bay(vid)  # unparking (or never parked): not a parked car any more
            if book.parked is not None:
                self.bridge.notify_parked(vid, book.parked.bay, book.parked.parked_in)
                book.parked, book.notified = None, True
            if book.bay_left is not None:
                self.bridge.notify_left(vid, book.bay_left)
                book.bay_left = None

    def _inserted_at(self, vid: str, rear_to_front: float) -> tuple[str, float] | None:
        """(lane, rear-axle lane position m) where SUMO inserted ``vid``, when it differs from the
        estimate from departLane/departPos by more than INSERTION_TOL (else None: the estimate).

        SUMO's ``base`` departPos puts the front at the vehicle length + 0.1 m; the estimate says
        the length. Starting the paper scenario's AVPs from SUMO's exact pose (0.1 m further) changes
        ego1's run (a third re-plan, parked 18 s later): the V2I drop-off node is kept within
        INSERTION_TOL, beyond it (a departPos past the lane end, a departLane SUMO chose) the stack
        starts where SUMO put the car.
        """
        try:
            lane, front = self.bridge.lane_position(vid)
            est_lane, est_pos = drop_off_of(self.scenario, vid, rear_to_front)
        except (AvpError, KeyError):
            return None
        pos = max(front - rear_to_front, 0.0)
        if lane.startswith(":") or (lane == est_lane and abs(pos - est_pos) <= INSERTION_TOL):
            return None
        return lane, pos

    def _off_road(self) -> None:
        """Each AVP's footprint against its drivable area (summary.json max_off_road_m)."""
        todo: list[tuple[str, DrivableArea, tuple[float, float, float]]] = []
        for vid, ag in self.agents.items():
            area = self._areas.get(vid)
            if area is None or ag.picked_up:
                continue
            st = ag.state
            pose = (st.x, st.y, st.theta)
            hit = self._off_road_last.get(vid)
            if hit is not None and hit[0] is area and hit[1] == pose:  # standing (parked): the same value
                self.books[vid].safety.off_road(hit[2])
            else:
                todo.append((vid, area, pose))
        if not todo:
            return
        off = off_road_each([a for _, a, _ in todo], np.array([p[0] for _, _, p in todo]),
                            np.array([p[1] for _, _, p in todo]), np.array([p[2] for _, _, p in todo]),
                            self.cfg.vehicle)
        for (vid, area, pose), d in zip(todo, off.tolist(), strict=True):
            self._off_road_last[vid] = (area, pose, d)
            self.books[vid].safety.off_road(d)

    def _sumo_collisions(self) -> None:
        """SUMO's own collision reports (every SUMO step), counted per AVP and contact episode."""
        if not self.agents:
            return
        others: dict[str, list[str]] = {v: [] for v in self.agents}
        for a, b in self.bridge.collisions():
            if a in others:
                others[a].append(b)
            if b in others:
                others[b].append(a)
        for vid, oth in others.items():
            new = self.books[vid].safety.sumo_contact(oth)
            if new:
                self.emit(vid, E.SumoCollision(others=tuple(new)))

    def _swept(self, world: Any, vids: list[str], ids: np.ndarray) -> dict[str, set[str]]:
        """Contacts between the last two control instants (:func:`avp_sumo.safety.swept_contacts`).

        Each AVP's footprint follows the kinematic model through its last move (``SWEEP_SUBSTEPS``
        poses, from the state and controls of that step); every other vehicle in both snapshots
        moves linearly from where SUMO had it at the last instant to where it has it now. An AVP
        that did not drive (parked, placed in its bay) has nothing swept: the instant check covers it.
        """
        out: dict[str, set[str]] = {}
        prev = self._prev_world
        if prev is None or len(prev) == 0:
            return out
        veh, rc, m = self.cfg.vehicle, self.cfg.vehicle.rear_to_centre, SWEEP_SUBSTEPS
        movers: list[int] = []
        pose_x: list[np.ndarray] = []
        pose_y: list[np.ndarray] = []
        pose_h: list[np.ndarray] = []
        cxy: list[tuple[float, float]] = []
        for k, vid in enumerate(vids):
            mo = self.agents[vid].last_motion
            # a parked AVP is no longer stepped and keeps its last move in last_motion: that move is
            # swept once, in the interval after it, not again at every later instant (it stands still)
            if mo is None or self._swept_move.get(vid) is mo:
                continue
            self._swept_move[vid] = mo
            s0, a, w = mo
            poses = [s0] + [step_model(s0, a, w, self.ts * i / m, veh) for i in range(1, m + 1)]
            hs = np.array([p.theta for p in poses])
            xs = np.array([p.x for p in poses]) + rc * np.cos(hs)
            ys = np.array([p.y for p in poses]) + rc * np.sin(hs)
            movers.append(k)
            pose_x.append(xs)
            pose_y.append(ys)
            pose_h.append(hs)
            cxy.append((float(xs.mean()), float(ys.mean())))
        if not movers:
            return out
        # every vehicle within 15 m (box) of the mean centre of each moving AVP, in both snapshots
        c = np.array(cxy)
        mv = np.array(movers)
        near = (np.abs(world.x[None, :] - c[:, 0:1]) < 15.0) & (np.abs(world.y[None, :] - c[:, 1:2]) < 15.0) \
            & (ids[None, :] != np.array(vids)[mv][:, None])
        qk, jn = near.nonzero()  # grouped by AVP, as the per-AVP loop had them
        ip = [prev.index(world.ids[j]) for j in jn.tolist()]
        both = np.array([i is not None for i in ip], dtype=bool)
        if not both.any():
            return out
        qk, a_n = qk[both], jn[both]
        a_p = np.array([i for i in ip if i is not None], dtype=np.int64)
        ex, ey, eh = np.array(pose_x)[qk], np.array(pose_y)[qk], np.array(pose_h)[qk]
        n = qk.size
        args = (ex, ey, eh, np.full(n, veh.length), np.full(n, veh.width), prev.x[a_p], prev.y[a_p],
                prev.heading[a_p], world.x[a_n], world.y[a_n], world.heading[a_n], world.length[a_n],
                world.width[a_n])
        # the exact search only for the pairs whose circumscribed circles come near (the same contacts)
        sel = (~swept_apart(*args)).nonzero()[0]
        if sel.size == 0:
            return out
        res = swept_contacts(*(x[sel] for x in args))
        for q in sel[res.contact].tolist():
            out.setdefault(vids[movers[qk[q]]], set()).add(str(world.ids[a_n[q]]))
        return out

    def _safety(self, world: Any, grid: SnapshotGrid | None = None) -> None:
        """Our footprint collision check: every AVP against every vehicle within 15 m (parked ones too).

        With ``grid`` (the batched tick) the pairs come from the grid index: the same pairs in the
        same order as the dense box test (:func:`avp_sumo.spatial.clearance_pairs_near`)."""
        self._off_road()
        if not self.agents or len(world) == 0:
            return
        ids = np.array(world.ids)
        vids = [v for v in sorted(self.agents) if not self.agents[v].picked_up]
        if not vids:
            return
        ags = [self.agents[v] for v in vids]
        xs = np.array([ag.state.x for ag in ags])
        ys = np.array([ag.state.y for ag in ags])
        swept = self._swept(world, vids, ids)
        fp = np.array([self._footprint(v, ag.state) for v, ag in zip(vids, ags, strict=True)])
        if grid is not None:
            own = np.array([-1 if (i := world.index(v)) is None else i for v in vids], dtype=np.int64)
            ii, jj, d = clearance_pairs_near(grid, world, xs, ys, fp, own)
        else:
            near = (np.abs(world.x[None, :] - xs[:, None]) < 15.0) & (np.abs(world.y[None, :] - ys[:, None]) < 15.0) \
                & (ids[None, :] != np.array(vids)[:, None])
            ii, jj = near.nonzero()  # row-major: pairs grouped by AVP
            d = clearances_pairs(fp[ii, :, 0].T, fp[ii, :, 1].T, world.x[jj], world.y[jj], world.heading[jj],
                                 world.length[jj], world.width[jj])
        bounds = np.searchsorted(ii, np.arange(len(ags) + 1))
        for k, vid in enumerate(vids):
            lo, hi = bounds[k], bounds[k + 1]
            safety = self.books[vid].safety
            between = sorted(swept.get(vid, set()))
            if lo == hi:
                self._contact(vid, safety, [], between)
                safety.last_clearance = math.inf
                continue
            dk = d[lo:hi]
            hit = [str(ids[j]) for j in jj[lo:hi][dk <= 0.0].tolist()]
            self._contact(vid, safety, hit, [b for b in between if b not in hit])
            safety.clearance(float(dk.min()))

    def _footprint(self, vid: str, st: VehicleState) -> np.ndarray:
        """:func:`~avp_sumo.metrics.footprint` of AVP ``vid`` at ``st`` (kept while it stands on the same pose)."""
        pose = (st.x, st.y, st.theta)
        hit = self._fp_last.get(vid)
        if hit is not None and hit[0] == pose:
            return hit[1]
        fp = footprint(st.x, st.y, st.theta, self.cfg.vehicle)
        self._fp_last[vid] = (pose, fp)
        return fp

    def _pedestrian_safety(self, persons: WorldSnapshot) -> None:
        """Our footprint check against every SUMO person, plus SUMO's own person collisions (once per episode)."""
        if not len(persons):
            # no person in the lot (nor SUMO contacts with one): every AVP's check finds none
            for vid, ag in self.agents.items():
                if not ag.picked_up:
                    self.books[vid].pedestrians.clear()
            return
        hits = self.bridge.person_collisions()
        for vid in sorted(self.agents):
            ag = self.agents[vid]
            if ag.picked_up:
                continue
            sumo = [b if a == vid else a for a, b in hits if vid in (a, b)]
            pm = self.books[vid].pedestrians
            if not sumo and not len(persons) and not pm.contacts:
                continue  # no person and no contact to end: the update would change nothing
            before = set(pm.contacts)
            pm.update(self._footprint(vid, ag.state), persons, sumo)
            new = tuple(sorted(set(pm.contacts) - before))
            if new:
                self.emit(vid, E.PedestrianCollision(persons=new))

    def _hold_traffic(self) -> None:
        """SUMO cars stop before the corridors of the manoeuvring AVPs (SumoBridge.hold_traffic)."""
        # (a vehicle that stays where its manoeuvre timed out keeps its footprint's corridor for good)
        corridors = {vid: b.corridor for vid, b in sorted(self.books.items())
                     if b.corridor is not None and (not self.agents[vid].done
                                                    or self.agents[vid].parked_in == "manoeuvre_timeout")}
        crossings = {vid: b.crossing for vid, b in sorted(self.books.items())
                     if b.crossing is not None and not self.agents[vid].done}
        before = set(self._held)
        self._held = self.bridge.hold_traffic(corridors, crossings)
        for car in sorted(set(self._held) - before):
            self.emit(car, E.TrafficHeld(avps=tuple(sorted({*corridors, *crossings})),
                                         speed_cap=round(self._held[car], 3)))

    def _contact(self, vid: str, safety: SafetyRecord, hit: list[str], between: list[str]) -> None:
        """Count the contacts (``hit`` at this instant, ``between`` only in the swept interval before it)."""
        begun = sorted(set(hit + between) - safety._contacts)
        if safety.contact(hit + between):
            only = tuple(b for b in begun if b in between)
            safety.between_instants += len(only)
            self.emit(vid, E.Collision(others=tuple(begun) if only else tuple(hit), between_instants=only or None))

    # -- results ---------------------------------------------------------------------------
    def summaries(self) -> list[dict[str, object]]:
        t = self._now  # SUMO may be closed by now
        # an AVP not done at the end says why ("unfinished"; the runner copies it into not_handled)
        out = [{**self.agents[v].summary(self.books[v].safety), **self.books[v].pedestrians.summary(),
                **({"admission_wait_s": self._waited[v]} if v in self._waited else {}),
                **({"unfinished": u} if (u := self.agents[v].unfinished(t)) is not None else {})}
               for v in sorted(self.agents)]
        for vid, reason in sorted(self.failed.items()):
            out.append({"id": vid, "parked": False, "error": reason})
        for vid, t_arr in sorted(self.admission.waiting.items()):
            # not taken over yet: standing at the drop-off, the lot full of AVPs on their way
            out.append({"id": vid, "parked": False, "status": "waiting_admission",
                        "admission_wait_s": round(t - t_arr, 2)})
        return out
