"""A SUMO-free world that drives the real :class:`~avp_sumo.agent.AvpAgent` (the orchestrator's role).

Scripted vehicles (:class:`~avp_sumo.testing.world.Parked`, :class:`~avp_sumo.testing.world.Mover`)
and the agents themselves make up each tick's :class:`~avp_sumo.world.WorldSnapshot`; every agent
steps on it in id order through the same contract as under SUMO
(``agent.step(t, world.without(id), clearance) -> StepResult``), and the footprint check the
orchestrator runs counts collisions and clearances. Typical use::

    msg, names = grid_message(2, 3, bays=[((0, 0), (0, 1), 0.6, "pa:0")], drop=((0, 0), (0, 1), 0.05))
    w = AgentWorld([msg], cfg, actors=[Parked("p1", 30.0, -5.0, -math.pi / 2)])
    w.run(120.0, until=lambda w: w.agents["ego"].parked)
    assert w.agents["ego"].phase is Phase.PARKED and w.safety["ego"].collisions == 0
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from avp_sumo.agent import AvpAgent
from avp_sumo.config import AvpConfig
from avp_sumo.contract import Clearance, StepResult
from avp_sumo.events import record
from avp_sumo.infrastructure.v2i import V2IMessage
from avp_sumo.metrics import SafetyRecord, clearances, footprint
from avp_sumo.testing.world import Actor
from avp_sumo.world import WorldSnapshot

__all__ = ["AgentWorld"]


@dataclass
class AgentWorld:
    """Agents built from ``messages`` (all start at ``t0``) among scripted ``actors``.

    ``results``: every StepResult per agent; ``events``: the ``events.jsonl`` lines;
    ``safety``: collisions and clearances per agent; ``t``: the time of the next tick (s).

    Just over the limit: the agents and the scripted vehicles share one clock and one snapshot.
    """

    messages: Sequence[V2IMessage]
    cfg: AvpConfig = field(default_factory=AvpConfig)
    actors: Iterable[Actor] = ()
    t0: float = 0.0
    agents: dict[str, AvpAgent] = field(init=False)
    safety: dict[str, SafetyRecord] = field(init=False)
    results: dict[str, list[StepResult]] = field(init=False)
    events: list[dict[str, object]] = field(init=False)
    t: float = field(init=False)

    def __post_init__(self) -> None:
        self.actors = list(self.actors)
        self.agents = {m.vehicle_id: AvpAgent(m, self.cfg, t0=self.t0) for m in self.messages}
        self.safety = {v: SafetyRecord() for v in self.agents}
        self.results = {v: [] for v in self.agents}
        self.events = []
        self.t = self.t0

    def snapshot(self, t: float) -> WorldSnapshot:
        """Every scripted vehicle and every agent (footprint centre, as the bridge reports them)."""
        veh = self.cfg.vehicle
        rows: list[tuple[str, float, float, float, float, float, float, bool]] = []
        for a in self.actors:
            st = a.state(t)
            if st is not None:
                rows.append((a.id, st[0], st[1], st[2], a.length, a.width, st[3], bool(getattr(a, "parked", False))))
        for vid, ag in sorted(self.agents.items()):
            if ag.picked_up:
                continue  # handed back: it leaves the world
            s, rc = ag.state, veh.rear_to_centre
            rows.append((vid, s.x + rc * math.cos(s.theta), s.y + rc * math.sin(s.theta), s.theta, veh.length,
                         veh.width, s.v, ag.in_bay))
        if not rows:
            return WorldSnapshot.empty(t)
        cols = list(zip(*rows, strict=True))
        return WorldSnapshot(t, tuple(cols[0]), *(np.array(c, dtype=float) for c in cols[1:7]),
                             np.array(cols[7], dtype=bool))

    def _check(self, world: WorldSnapshot) -> None:
        """The orchestrator's footprint check: each agent against every other vehicle."""
        for vid, ag in self.agents.items():
            if ag.picked_up:
                continue
            others = world.without(vid)
            if len(others) == 0:
                self.safety[vid].contact([])
                continue
            ego = footprint(ag.state.x, ag.state.y, ag.state.theta, self.cfg.vehicle)
            d = clearances(ego, others.x, others.y, others.heading, others.length, others.width)
            self.safety[vid].contact([others.ids[i] for i in np.nonzero(d <= 0.0)[0]])
            self.safety[vid].clearance(float(d.min()))

    def tick(self) -> None:
        """One control step of every live agent at :attr:`t`, then ``t`` advances by Ts."""
        t = self.t
        world = self.snapshot(t)
        self._check(world)
        for vid in sorted(self.agents):
            ag = self.agents[vid]
            if ag.done:
                continue
            sf = self.safety[vid]
            res = ag.step(t, world.without(vid), Clearance(sf.last_clearance, sf.min_clearance))
            self.results[vid].append(res)
            self.events.extend(record(t, vid, e) for e in res.events)
        self.t = round(t + self.cfg.mpc.ts, 9)

    def run(self, t_end: float, until: Callable[[AgentWorld], bool] | None = None) -> AgentWorld:
        """Tick until ``t_end`` (s), every agent is done, or ``until(self)`` holds."""
        while self.t <= t_end + 1e-9 and not all(a.done for a in self.agents.values()):
            self.tick()
            if until is not None and until(self):
                break
        return self

    def kinds(self, vid: str) -> list[str]:
        """The event kinds of ``vid`` so far, in order."""
        return [str(e["event"]) for e in self.events if e["vehicle"] == vid]
