"""The tick orchestrator: one fixed order per 0.5 s step, any number of AVP vehicles.

Order of one tick (after SUMO has advanced to time t):

1. membership — subscribe departed vehicles; AVP-tagged ones get their V2I
   message from the infrastructure (with SUMO's actual bay occupancy) and an
   :class:`~avp_sumo.agent.AvpAgent` of their own, and are taken over;
2. sense — one world snapshot for everyone (so no AVP sees another's
   future);
3. decide → plan → control — each agent, in id order (deterministic);
4. reposition — every controlled vehicle is moved (parked ones too: an
   off-net vehicle that is not moved disappears), and its SUMO route is
   kept in step with its plan;
Safety bookkeeping runs on the snapshot of step 2, before anyone moves:
our own footprint collision check of each AVP (as SUMO has it now) against
every vehicle, parked ones included (SUMO reports none with cars in bays).

The contract with the agents is one-way (:mod:`avp_sumo.contract`): an agent's
step returns a :class:`~avp_sumo.contract.StepResult`; everything SUMO needs per
vehicle (route edges, whether the infrastructure was told, collisions,
clearances, hand-over) is kept here in a :class:`VehicleBook`, and nothing here
writes an agent's fields.

The plugin (:func:`avp_sumo.sumo.plugin.attach`) and ``avp-sumo run`` both
drive this class.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from avp_sumo import events as E
from avp_sumo.agent import AvpAgent
from avp_sumo.config import AvpConfig
from avp_sumo.contract import BayNotice, Clearance, StepResult
from avp_sumo.errors import AvpError
from avp_sumo.infrastructure.netreader import Scenario, build_message
from avp_sumo.metrics import SafetyRecord, clearances_pairs, footprint
from avp_sumo.mission import Phase
from avp_sumo.sumo.bridge import SumoBridge, occupied_spaces

STEP_EPS = 1e-6


@dataclass
class TickCost:
    """Wall-clock cost split of the ticks so far (s)."""

    sumo_step: float = 0.0
    membership: float = 0.0
    snapshot: float = 0.0
    agents: float = 0.0
    reposition: float = 0.0
    safety: float = 0.0
    ticks: int = 0
    agent_parts: dict[str, float] = field(default_factory=dict)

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

    def take(self, res: StepResult) -> None:
        """Note what an agent step asks of SUMO."""
        self.route_dirty |= res.route_changed
        self.in_bay, self.off_lanes = res.in_bay, res.off_lanes
        if res.parked is not None and not self.notified:
            self.parked = res.parked
        if res.bay_left is not None:
            self.bay_left = res.bay_left


class Orchestrator:
    """Controls every AVP-tagged vehicle of one running SUMO simulation."""

    def __init__(self, conn: Any, scenario: Scenario, config: AvpConfig | None = None,
                 on_event: Callable[[dict[str, object]], None] | None = None) -> None:
        self.cfg = config or AvpConfig()
        self.scenario = scenario
        self.bridge = SumoBridge(conn, self.cfg.vehicle.rear_to_front_bumper)
        self.agents: dict[str, AvpAgent] = {}
        self.books: dict[str, VehicleBook] = {}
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

    # -- events ---------------------------------------------------------------------
    def emit(self, vehicle: str, event: E.Event) -> None:
        """Record ``event`` about ``vehicle`` now (``events`` and the ``on_event`` callback get its dict)."""
        ev = E.record(self.bridge.time(), vehicle, event)
        self.events.append(ev)
        if self.on_event is not None:
            self.on_event(ev)

    # -- the tick ------------------------------------------------------------------------
    def after_sumo_step(self) -> None:
        """Run one tick; call it right after each ``simulationStep`` (the StepListener does)."""
        c = self.cost
        t0 = _time.perf_counter()
        departed = self.bridge.update_membership()
        for vid in departed:
            if self.bridge.is_avp(vid):
                self._adopt(vid)
        if self.agents and self._steps % self.act_every == 0:
            self._guard_reservations()
        t1 = _time.perf_counter()
        c.membership += t1 - t0
        self._steps += 1
        if self._steps % self.act_every and not departed:
            # between control instants (SUMO step shorter than Ts) keep moving our vehicles
            self._reposition_all()
            return
        t = self.bridge.time()
        world = self.bridge.snapshot()
        t2 = _time.perf_counter()
        c.snapshot += t2 - t1
        # the snapshot holds everyone where SUMO has them now, our vehicles included
        self._safety(world)
        t2b = _time.perf_counter()
        c.safety += t2b - t2
        t2 = t2b
        for vid in sorted(self.agents):
            ag = self.agents[vid]
            if ag.done:
                continue
            book = self.books[vid]
            res = ag.step(t, world.without(vid),
                          Clearance(book.safety.last_clearance, book.safety.min_clearance))
            book.take(res)
            for e in res.events:
                self.emit(vid, e)
        t3 = _time.perf_counter()
        c.agents += t3 - t2
        self._reposition_all()
        t4 = _time.perf_counter()
        c.reposition += t4 - t3
        c.ticks += 1
        for ag in self.agents.values():
            for k, v in ag.cost.items():
                c.agent_parts[k] = c.agent_parts.get(k, 0.0) + v
            ag.cost.clear()

    def _adopt(self, vid: str) -> None:
        # every bay assigned to another AVP still in the lot is taken: the infrastructure assigns a
        # bay to one vehicle only (two AVPs re-planned onto the same bay and one was placed onto the other)
        # (a parked AVP keeps all its assigned bays claimed until it leaves: conservative, it costs
        # capacity on small lots; claiming only its own bay parked fewer AVPs in their bays in the
        # parking traffic benchmark, 26/30 against 29/30; docs/parking.md)
        claimed = {b.id for ag in self.agents.values() if not ag.picked_up and ag.left_bay is None
                   for b in ag.msg.bays}
        occ = occupied_spaces(self.bridge.parked_front_positions(), self._spaces) | claimed
        try:
            msg = build_message(self.scenario, vid, occupied=occ, rear_to_front=self.cfg.vehicle.rear_to_front_bumper)
            agent = AvpAgent(msg, self.cfg, t0=self.bridge.time())
        except AvpError as exc:
            self.failed[vid] = str(exc)
            self.emit(vid, E.AvpRejected(str(exc)))
            return
        pickup = self.scenario.vehicles[vid].params.get("avp.pickup_at") if vid in self.scenario.vehicles else None
        if pickup:
            try:
                agent.request_pickup(float(pickup))
            except ValueError:
                self.emit(vid, E.AvpWarning(f"avp.pickup_at {pickup!r} is not a time in s"))
        self.agents[vid] = agent
        self.books[vid] = VehicleBook()
        self.bridge.take_over(vid)
        self.emit(vid, E.AvpTakenOver(tuple(b.id for b in msg.bays), agent.plan.bay.id))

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
                    self.emit(vid, E.BackgroundRerouted(area, alt, nxt))
                else:
                    self.emit(vid, E.ReservationAtRisk(area, nxt))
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
                continue
            if vid in self.bridge.lost:
                # SUMO took the vehicle out of the simulation itself: nothing left to control
                if not ag.done:
                    ag.mark_lost(self.bridge.time())
                    self.emit(vid, E.AvpLost("the vehicle left the SUMO simulation"))
                continue
            self.bridge.reposition(vid, ag.state, in_bay=book.in_bay, manoeuvring=book.off_lanes)
            if book.route_dirty:
                p = ag.plan.path
                book.sumo_edges = self.bridge.edges_along(p.x[:: 8], p.y[:: 8])
                book.route_dirty = False
            if not ag.parked:
                self.bridge.sync_route(vid, book.sumo_edges)
            if book.parked is not None:
                self.bridge.notify_parked(vid, book.parked.bay, book.parked.parked_in)
                book.parked, book.notified = None, True
            if book.bay_left is not None:
                self.bridge.notify_left(vid, book.bay_left)
                book.bay_left = None

    def _safety(self, world: Any) -> None:
        """Our footprint collision check: every AVP against every vehicle within 15 m (parked ones too)."""
        if not self.agents or len(world) == 0:
            return
        ids = np.array(world.ids)
        vids = [v for v in sorted(self.agents) if not self.agents[v].picked_up]
        if not vids:
            return
        ags = [self.agents[v] for v in vids]
        xs = np.array([ag.state.x for ag in ags])
        ys = np.array([ag.state.y for ag in ags])
        near = (np.abs(world.x[None, :] - xs[:, None]) < 15.0) & (np.abs(world.y[None, :] - ys[:, None]) < 15.0) \
            & (ids[None, :] != np.array(vids)[:, None])
        ii, jj = near.nonzero()  # row-major: pairs grouped by AVP
        fp = np.array([footprint(ag.state.x, ag.state.y, ag.state.theta, self.cfg.vehicle) for ag in ags])
        d = clearances_pairs(fp[ii, :, 0].T, fp[ii, :, 1].T, world.x[jj], world.y[jj], world.heading[jj],
                             world.length[jj], world.width[jj])
        bounds = np.searchsorted(ii, np.arange(len(ags) + 1))
        for k, vid in enumerate(vids):
            lo, hi = bounds[k], bounds[k + 1]
            safety = self.books[vid].safety
            if lo == hi:
                safety.contact([])
                safety.last_clearance = math.inf
                continue
            dk = d[lo:hi]
            hit = [str(ids[j]) for j, di in zip(jj[lo:hi], dk, strict=True) if di <= 0.0]
            if safety.contact(hit):
                self.emit(vid, E.Collision(tuple(hit)))
            safety.clearance(float(dk.min()))

    # -- results ---------------------------------------------------------------------------
    def summaries(self) -> list[dict[str, object]]:
        out = [self.agents[v].summary(self.books[v].safety) for v in sorted(self.agents)]
        for vid, reason in sorted(self.failed.items()):
            out.append({"id": vid, "parked": False, "error": reason})
        return out
