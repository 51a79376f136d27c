"""The one-way contract between an AVP agent and whatever runs it (the SUMO orchestrator, a test world).

Each tick the runner calls ``result = agent.step(t, world, clearance)``:

* in: the simulation time ``t`` (s), the :class:`~avp_sumo.world.WorldSnapshot` of every other
  vehicle (ground truth; the agent's sensor model decides what it perceives) and the
  :class:`Clearance` the runner measured for this vehicle (telemetry only);
* out: a :class:`StepResult` — the vehicle's new state, its typed events
  (:mod:`avp_sumo.events`) and what the runner must do in the simulator.

Nothing outside the agent writes the agent's fields; the runner keeps its own per-vehicle
bookkeeping (SUMO route, notifications, collisions, clearances).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avp_sumo.basetypes import VehicleState
from avp_sumo.events import Event
from avp_sumo.mission import Phase


@dataclass(frozen=True, slots=True)
class Clearance:
    """Distances (m) from this vehicle's footprint to the nearest other one: now and the least so far."""

    last: float = math.inf
    least: float = math.inf


@dataclass(frozen=True, slots=True)
class BayNotice:
    """The vehicle has come to stand in ``bay`` (how: ``"bay"``, ``"proximity"``, ``"manoeuvre_timeout"``)."""

    bay: str
    parked_in: str


@dataclass(frozen=True, eq=False)
class StepResult:
    """What one agent step produced and what the simulator must do about it.

    ``state``: the vehicle's state after the step (rear axle, internal frame); ``phase``: its
    mission phase; ``events``: in order; ``route_changed``: the plan changed, recompute the
    simulator's route from ``agent.plan``; ``in_bay``: it stands in its bay (the simulator shows
    it parked there); ``off_lanes``: it may be off its lanes (a manoeuvre); ``parked``: set on the
    step it came to stand in a bay (tell the infrastructure); ``bay_left``: set on the step it
    left its bay (tell the infrastructure); ``corridor``: while it manoeuvres, the centre-line
    points (N, 2) (m) of the footprints it will sweep and their half width (m)
    (:mod:`avp_sumo.corridor`), for the simulator's traffic to stop before; ``crossing``: the same
    for the junction it is about to cross or crossing on its lanes (``AvpAgent._crossing_corridor``).
    """

    state: VehicleState
    phase: Phase
    events: tuple[Event, ...] = ()
    route_changed: bool = False
    in_bay: bool = False
    off_lanes: bool = False
    parked: BayNotice | None = None
    bay_left: str | None = None
    corridor: tuple[np.ndarray, float] | None = None
    crossing: tuple[np.ndarray, float] | None = None
