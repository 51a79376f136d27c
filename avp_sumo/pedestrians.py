"""Pedestrian safety bookkeeping of one AVP: clearance to persons and contact episodes (pure numpy).

Persons come as the ``person`` rows of a :class:`~avp_sumo.world.WorldSnapshot`
(SUMO persons read by the bridge); the geometry is :func:`avp_sumo.metrics.clearances`
(the ego's footprint polygon against the persons' small rectangles), so a
person counts exactly as a vehicle would, only in its own counters:
``summary.json`` reports ``pedestrian_collisions`` and
``min_pedestrian_clearance_m`` beside the vehicle figures.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from avp_sumo.metrics import clearances
from avp_sumo.world import WorldSnapshot


def pedestrian_clearances(ego_corners: np.ndarray, world: WorldSnapshot) -> tuple[tuple[str, ...], np.ndarray]:
    """Ids and distances (m; 0 where they overlap) from the ego polygon (4, 2) to every person of ``world``."""
    mask = world.person
    if not np.any(mask):
        return (), np.zeros(0)
    idx = mask.nonzero()[0]
    d = clearances(ego_corners, world.x[idx], world.y[idx], world.heading[idx], world.length[idx],
                   world.width[idx])
    return tuple(world.ids[i] for i in idx.tolist()), d


@dataclass
class PedestrianMetrics:
    """Counts pedestrian contacts (once per episode and person) and the smallest clearance (m).

    A contact is our footprint check (clearance 0) or a collision SUMO itself reports
    between the AVP and a person (:meth:`SumoBridge.person_collisions`): either source
    opens an episode, which lasts while the person stays in contact by either.
    """

    collisions: int = 0
    min_clearance: float = math.inf
    _contacts: set[str] = field(default_factory=set)

    @property
    def contacts(self) -> frozenset[str]:
        """The persons in contact now."""
        return frozenset(self._contacts)

    def update(self, ego_corners: np.ndarray, world: WorldSnapshot, sumo_contacts: Iterable[str] = ()) -> float:
        """One step: ``world`` (persons rows used), ``sumo_contacts`` the person ids SUMO reported in
        collision with this AVP. Returns this step's smallest clearance (inf without persons)."""
        ids, d = pedestrian_clearances(ego_corners, world)
        now = {ids[i] for i in (d <= 0.0).nonzero()[0].tolist()} | set(sumo_contacts)
        self.collisions += len(now - self._contacts)
        self._contacts = now
        step_min = float(d.min()) if d.size else math.inf
        if now:
            step_min = 0.0
        self.min_clearance = min(self.min_clearance, step_min)
        return step_min

    def clear(self) -> None:
        """One step without any person (nor SUMO contact): :meth:`update` on an empty world, without the arrays."""
        self._contacts = set()

    def summary(self) -> dict[str, object]:
        """``pedestrian_collisions`` and ``min_pedestrian_clearance_m`` (None: no person ever seen)."""
        return {"pedestrian_collisions": self.collisions,
                "min_pedestrian_clearance_m": None if not math.isfinite(self.min_clearance)
                else round(self.min_clearance, 3)}
