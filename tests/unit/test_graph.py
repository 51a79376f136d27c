"""Adjacency criterion, eq.-(1) weights, junction clustering on hand-built maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.infrastructure.v2i import Bay, V2IMessage, Waypoint
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.graph import WaypointGraph, turn_curve

from .synthetic import grid_message

VEH = VehicleConfig()


def arcs_of(g: WaypointGraph) -> dict[tuple[int, int], str]:
    return {(a.j, a.k): a.kind for a in g.arcs}


def test_straight_chain_joins_consecutive_nodes_only() -> None:
    wps = tuple(Waypoint(i, 10.0 * i, 0.0, 0.0) for i in range(5))
    msg = V2IMessage("e", 3.2, 2.5, 5.0, wps, (), (Bay("b:0", 0, -5, -math.pi / 2, 2.5, 5, 4),), 0)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    assert arcs_of(g) == {(0, 1): "straight", (1, 2): "straight", (2, 3): "straight", (3, 4): "straight"}
    assert g.arc(0, 1).length == pytest.approx(10.0)


def test_opposite_lane_and_parallel_lanes_are_not_joined() -> None:
    # eastbound at y=0, westbound at y=3.2, and a parallel eastbound lane 20 m north
    wps = (Waypoint(0, 0, 0, 0), Waypoint(1, 20, 0, 0), Waypoint(2, 20, 3.2, math.pi), Waypoint(3, 0, 3.2, math.pi),
           Waypoint(4, 10, 20, 0), Waypoint(5, 30, 20, 0))
    msg = V2IMessage("e", 3.2, 2.5, 5.0, wps, (), (Bay("b:0", 0, -5, 0, 2.5, 5, 1),), 0)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    assert arcs_of(g) == {(0, 1): "straight", (2, 3): "straight", (4, 5): "straight"}


def test_four_way_junction_has_left_straight_right_and_no_u_turn() -> None:
    msg, names = grid_message(3, 3)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    arcs = arcs_of(g)
    c = (1, 1)
    entry = names[("end", (1, 0), c)]  # eastbound, arriving at the centre junction
    out = {k: kind for (j, k), kind in arcs.items() if j == entry}
    assert out == {names[("start", c, (1, 2))]: "straight", names[("start", c, (2, 1))]: "left",
                   names[("start", c, (0, 1))]: "right"}
    # the centre junction's 8 lane ends/starts are its 4-way waypoints
    members = {names[(kind, a, b)] for kind, a, b in [k for k in names if k[0] in ("start", "end")]
               if (kind == "end" and b == c) or (kind == "start" and a == c)}
    assert members <= set(msg.four_way)
    jn = g.junctions[g.node_junction[entry]]
    assert set(jn.nodes) == members and jn.four_way


def test_t_junction_stem_turns_only() -> None:
    msg, names = grid_message(2, 3, missing={frozenset({(0, 1), (1, 1)})})
    # junction (1,1) is a T: west, east and (missing south) -> no; use (0,1): west, east, and north removed
    g = WaypointGraph(msg, VEH, PlannerConfig())
    arcs = arcs_of(g)
    entry = names[("end", (0, 0), (0, 1))]  # eastbound arriving at the T (0,1) whose north leg is missing
    out = {k: kind for (j, k), kind in arcs.items() if j == entry}
    assert out == {names[("start", (0, 1), (0, 2))]: "straight"}
    # a mid-lane node cannot turn: the lane end (same orientation) lies between it and any junction exit
    mid = names[("start", (0, 0), (0, 1))]
    assert {kind for (j, _), kind in arcs.items() if j == mid} == {"straight"}


def test_left_turn_penalty_except_on_perimeter() -> None:
    cfg = PlannerConfig(k1=1.0, k2=25.0)
    msg, names = grid_message(3, 3)
    g = WaypointGraph(msg, VEH, cfg)
    # interior left: eastbound into the centre, turning north
    a = g.arc(names[("end", (1, 0), (1, 1))], names[("start", (1, 1), (2, 1))])
    assert a.kind == "left" and a.weight == pytest.approx(cfg.k1 * a.length + cfg.k2)
    # perimeter left at the south-east corner: eastbound along the south edge, turning north along the east edge
    p = g.arc(names[("end", (0, 1), (0, 2))], names[("start", (0, 2), (1, 2))])
    assert p.kind == "left" and p.weight == pytest.approx(cfg.k1 * p.length)
    # right turns are never penalised
    r = g.arc(names[("end", (1, 0), (1, 1))], names[("start", (1, 1), (0, 1))])
    assert r.kind == "right" and r.weight == pytest.approx(cfg.k1 * r.length)


def test_turn_curve_stays_in_its_quarter_box_with_bounded_curvature() -> None:
    msg, names = grid_message(3, 3)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    for arc in g.arcs:
        if arc.kind == "straight":
            continue
        p = g.arc_path(arc.j, arc.k)
        a, b = msg.waypoints[arc.j], msg.waypoints[arc.k]
        assert np.max(np.abs(p.curvature)) <= 1.0 / VEH.r_min + 1e-9
        assert math.hypot(p.x[-1] - b.x, p.y[-1] - b.y) < 1e-6
        u, v = zip(*(a.pose.to_local(x, y) for x, y in zip(p.x, p.y, strict=True)), strict=True)
        ub, vb = a.pose.to_local(b.x, b.y)
        # inside the box spanned by entry and exit: never crosses into the opposite lanes
        assert min(u) >= -1e-9 and max(u) <= ub + 1e-9
        assert min(np.sign(vb) * np.array(v)) >= -1e-9 and max(np.sign(vb) * np.array(v)) <= abs(vb) + 1e-9


def test_turn_curve_falls_back_to_dubins_when_too_tight() -> None:
    c = turn_curve(Pose(0, 0, 0), Pose(3.0, -3.0, -math.pi / 2), VEH.r_min)
    assert c.word in ("LSL", "LSR", "RSL", "RSR", "LRL", "RLR")
    assert c.end_error(Pose(3.0, -3.0, -math.pi / 2)) < 1e-6


def _corner_message(u: float, v: float, turn_deg: float = 90.0,
                    drivable: tuple = ()) -> V2IMessage:
    """Eastbound lane 0 -> 1 ending at (0, 0), a right turn onto a lane starting at (u, -v)."""
    h = -math.radians(turn_deg)
    wps = (Waypoint(0, -20.0, 0.0, 0.0), Waypoint(1, 0.0, 0.0, 0.0), Waypoint(2, u, -v, h),
           Waypoint(3, u + 20.0 * math.cos(h), -v + 20.0 * math.sin(h), h))
    return V2IMessage("e", 3.2, 2.5, 5.0, wps, (), (Bay("b:0", 0, -5, -math.pi / 2, 2.5, 5, 3),), 0,
                      drivable=drivable)


def test_a_turn_tighter_than_r_min_is_no_arc_not_a_loop() -> None:
    """Issue 13: where the S-arc-S curve does not fit (3 m ahead, 3 m aside < r_min), the shortest Dubins
    curve is a loop of about 40 m: the graph has no arc there and lists the turn as infeasible."""
    g = WaypointGraph(_corner_message(3.0, 3.0), VEH, PlannerConfig())
    assert turn_curve(Pose(0, 0, 0), Pose(3.0, -3.0, -math.pi / 2), VEH.r_min).length > 30.0
    assert (1, 2) not in g.arc_index and g.infeasible == [(1, 2, "right")]
    assert 1 not in g.node_junction  # no crossing left there, so no junction either
    # with room (8 m ahead and aside) the same turn is the criterion's S-arc-S curve
    roomy = WaypointGraph(_corner_message(8.0, 8.0), VEH, PlannerConfig())
    assert roomy.arc(1, 2).kind == "right" and roomy.infeasible == []
    assert roomy.arc(1, 2).length == pytest.approx(8.0 * math.pi / 2)


def test_an_off_square_turn_keeps_a_short_dubins_curve_inside_the_drivable_area() -> None:
    """An 85° turn with room (no S-arc-S: that needs 90° ± 3°) keeps the Dubins curve, no loop; the same
    turn is refused when the message's drivable area does not hold the footprint along it."""
    g = WaypointGraph(_corner_message(9.0, 9.0, 85.0), VEH, PlannerConfig())
    a = g.arc(1, 2)
    assert a.kind == "right" and a.length < 9.0 + 9.0 and g.infeasible == []
    p = g.arc_path(1, 2)
    assert np.max(np.abs(p.curvature)) <= 1.0 / VEH.r_min + 1e-9
    # a drivable area of the two lanes only (no junction): the turn's footprint leaves it
    lanes = (((-25.0, -1.6), (1.0, -1.6), (1.0, 1.6), (-25.0, 1.6)),), \
        (((7.4, -7.0), (10.6, -7.0), (10.6, -40.0), (7.4, -40.0)),)
    tight = WaypointGraph(_corner_message(9.0, 9.0, 85.0, drivable=lanes), VEH, PlannerConfig())
    assert (1, 2) not in tight.arc_index and tight.infeasible == [(1, 2, "right")]
