"""The batched tick (issue 17): every agent's step of one tick as one pass over all AVPs.

:class:`BatchStepper` runs what ``agent.step(t, world.without(vid), clearance)`` runs for each
agent, in three batched stages instead of agent by agent:

1. perception of every agent in one pass over (AVP, object) pairs
   (:func:`avp_sumo.behaviour.batch_sensing.perceive_batch` on the tick's grid index), handed to
   each agent's sensor model with :meth:`SensorModel.prepare` — only for sensor models that draw
   no noise or dropout (their streams must be consumed exactly as in the per-vehicle tick); then
   the tracks' prediction and the sensor-health expectations of every agent that tracks this tick
   in one pass (:func:`avp_sumo.behaviour.batch_tracking.prepare_tracking`, handed to each
   agent's pipeline with :meth:`PerceptionPipeline.prepare`; no randomness there);
2. each agent's :meth:`~avp_sumo.agent.AvpAgent.begin_step` (its mission phase's handler: decide,
   plan; it perceives through the prepared result) gives the move to track, then **one** batched
   MPC step for all of them (:class:`avp_sumo.control.batch.BatchMpc`);
3. each agent's :meth:`~avp_sumo.agent.AvpAgent.finish_step` (model, metrics, follow-up).

Agents do not read each other within a tick (each sees the tick's snapshot), so the order of the
stages does not change what any agent computes: with the ``"loop"`` MPC solver the results are
those of the per-vehicle tick (``tests/integration/test_batch_tick.py``).
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from avp_sumo.agent import AvpAgent
from avp_sumo.behaviour.batch_sensing import perceive_batch, within_reach_batch
from avp_sumo.behaviour.batch_tracking import prepare_tracking
from avp_sumo.contract import Clearance, StepResult
from avp_sumo.control.batch import BatchMpc
from avp_sumo.control.interface import ControlResult
from avp_sumo.spatial import SnapshotGrid
from avp_sumo.world import WorldSnapshot


def _noise_free(agent: AvpAgent) -> bool:
    c = agent.behaviour.sensor_model.cfg
    return c.noise_std == 0.0 and c.heading_noise_std_deg == 0.0 and c.speed_noise_std == 0.0 and c.dropout == 0.0


class BatchStepper:
    """One tick of many agents, batched; ``solver``: the batched MPC's QP solver (``"loop"``, ``"block"``).

    ``cost``: cumulative wall time (s) of the stages: ``perceive`` (the batched perception and
    tracking expectations),
    ``agents`` (the handlers and follow-ups, i.e. decisions, planning, model, metrics), ``mpc``.
    """

    def __init__(self, solver: str = "loop") -> None:
        self.mpc = BatchMpc(solver)
        self.cost: dict[str, float] = {"perceive": 0.0, "agents": 0.0, "mpc": 0.0}

    def step(self, t: float, world: WorldSnapshot, grid: SnapshotGrid | None, vids: Sequence[str],
             agents: Sequence[AvpAgent], clearances: Sequence[Clearance]) -> list[StepResult]:
        """Step ``agents[k]`` (vehicle id ``vids[k]``) at time ``t`` on the tick's ``world``."""
        c = self.cost
        t0 = time.perf_counter()
        worlds = [world.without(v) for v in vids]
        pre = [k for k, ag in enumerate(agents) if _noise_free(ag)]
        if pre and len(world):
            own = [world.index(vids[k]) for k in pre]
            percs = perceive_batch([agents[k].behaviour.sensor_model for k in pre],
                                   [agents[k].state for k in pre], world, own, grid)
            for k, p in zip(pre, percs, strict=True):
                agents[k].behaviour.sensor_model.prepare(agents[k].state, worlds[k], p)
        trk = [k for k, ag in enumerate(agents) if ag.tracks_at(world.t)]
        if trk:
            ags = [agents[k] for k in trk]
            prepare_tracking(world.t, [ag.behaviour.pipeline for ag in ags],  # type: ignore[misc]
                             [ag.sensed for ag in ags], [ag.behaviour.sensor_model.coverage for ag in ags])
            # the infrastructure's "nothing within the sensors' reach" of each (ground truth, no randomness)
            near = within_reach_batch([ag.behaviour.sensor_model for ag in ags], [ag.state for ag in ags], world,
                                      [world.index(vids[k]) for k in trk])
            for k, ag, within in zip(trk, ags, near, strict=True):
                ag.behaviour.sensor_model.prepare_reach(ag.state, worlds[k], within)
        t1 = time.perf_counter()
        c["perceive"] += t1 - t0
        moves = [ag.begin_step(t, w) for ag, w in zip(agents, worlds, strict=True)]
        t2 = time.perf_counter()
        act = [k for k, m in enumerate(moves) if m is not None]
        res: list[ControlResult | None] = [None] * len(agents)
        if act:
            out = self.mpc.step([agents[k].controller for k in act], [agents[k].sensed for k in act],
                                [moves[k].ref for k in act])  # type: ignore[union-attr]
            for k, r in zip(act, out, strict=True):
                res[k] = r
        t3 = time.perf_counter()
        if act:  # the agents' own cost split keeps its "mpc" part: each gets its share
            share = (t3 - t2) / len(act)
            for k in act:
                agents[k].cost["mpc"] = agents[k].cost.get("mpc", 0.0) + share
        results = [ag.finish_step(t, w, cl, m, r)
                   for ag, w, cl, m, r in zip(agents, worlds, clearances, moves, res, strict=True)]
        t4 = time.perf_counter()
        c["mpc"] += t3 - t2
        c["agents"] += (t2 - t1) + (t4 - t3)
        return results


def own_rows(world: WorldSnapshot, vids: Sequence[str]) -> np.ndarray:
    """Row of each vehicle id in ``world`` (−1: not in it)."""
    return np.array([-1 if (i := world.index(v)) is None else i for v in vids], dtype=np.int64)
