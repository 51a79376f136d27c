"""The Global Planner's output: the chosen bay, the node route and the geometric path.

This is what the behavioural logic and the Local Planner consume.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from avp_sumo.basetypes import Pose
from avp_sumo.infrastructure.v2i import Bay
from avp_sumo.planning.path import Path

TurnKind = Literal["left", "right", "straight"]


@dataclass(frozen=True, eq=False)
class JunctionCrossing:
    """One junction traversal along the route.

    ``s_entry``/``s_exit``: path arc length (m) at the junction-entry node (the
    stop line) and at the exit node; ``entry_node``/``exit_node``: waypoint ids;
    ``turn``: the manoeuvre; ``stop``: the entry node carries the mandatory-stop
    flag; ``four_way``: the junction is a 4-way intersection; ``area``: (k, 2)
    polygon (m) of the crossing area (the junction box, counter-clockwise).
    """

    s_entry: float
    s_exit: float
    entry_node: int
    exit_node: int
    turn: TurnKind
    stop: bool
    four_way: bool
    area: np.ndarray
    # the ways onto the foe links this crossing must give way to (V2I ``yields``, SUMO's junction
    # logic): per foe (k, 2) centre line (m) in driving direction and the arc length (m) along it
    # where it enters the junction; () where the link yields to nobody
    foes: tuple[np.ndarray, ...] = ()
    foe_box: tuple[float, ...] = ()


@dataclass(frozen=True, eq=False)
class Plan:
    """A route from the vehicle to a bay's access (proximity) node.

    ``route_nodes``: waypoint ids from the first route node to the bay's access
    node; ``node_s``: path arc length (m) at each of those nodes; ``cost``: the
    Dijkstra cost of eq. (1); ``length``: geometric path length (m);
    ``connection_s``: the path starts with a connection manoeuvre that ends at
    this arc length (0 when there is none); ``junctions``: the junction
    crossings in path order.
    """

    bay: Bay
    route_nodes: tuple[int, ...]
    node_s: tuple[float, ...]
    cost: float
    length: float
    path: Path
    junctions: tuple[JunctionCrossing, ...] = field(default_factory=tuple)
    connection_s: float = 0.0

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary, as printed by ``avp-sumo plan``."""
        return {
            "bay": self.bay.id,
            "route_nodes": list(self.route_nodes),
            "cost": self.cost,
            "length_m": self.length,
            "path": self.path.as_rows(),
        }


@dataclass(frozen=True)
class Unreachable:
    """No assigned bay can be reached; ``reason`` says why (one line)."""

    reason: str
    blocked_arcs: tuple[tuple[int, int], ...] = ()


Arc = tuple[int, int]


@dataclass(frozen=True)
class PlanRequest:
    """A question to the Global Planner (:meth:`~avp_sumo.planning.global_planner.GlobalPlanner.plan`).

    ``start``: a waypoint id (a route from that node), a :class:`Pose` (the rear-axle pose of the
    ego: a connection manoeuvre onto the best route, global-in-the-loop) or None (the drop-off
    node); ``targets``: the bays to choose from, in order of preference on equal cost (None: the
    V2I message's bays; a pick-up point is a pseudo bay whose access node is the pick-up node);
    ``blocked``: arcs (j, k) not to use; ``excluded``: bay ids not to choose; ``avoid``: (x, y) (m)
    that a connection manoeuvre keeps the vehicle's body away from (the jam).

    The planner never keeps anything of a request: the caller owns the blocked arcs and
    excluded bays (:meth:`~avp_sumo.planning.global_planner.GlobalPlanner.jam_blocks` says
    which a jam adds).
    """

    start: int | Pose | None = None
    targets: tuple[Bay, ...] | None = None
    blocked: frozenset[Arc] = frozenset()
    excluded: frozenset[str] = frozenset()
    avoid: tuple[float, float] | None = None
