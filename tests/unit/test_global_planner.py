"""Dijkstra bay choice, route geometry and global-in-the-loop on hand-built maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.plan import Plan, Unreachable

from .synthetic import grid_message

VEH = VehicleConfig()

# 3 x 3 junctions, 40 m x 30 m blocks; drop-off on the south perimeter heading east
BAYS = [((1, 0), (1, 1), 0.5, "A:0"),  # nearest: middle row, first block (left turn needed)
        ((2, 1), (2, 0), 0.5, "B:0"),  # top row, westbound
        ((1, 2), (1, 1), 0.3, "C:0")]  # middle row, westbound in the east block


def planner(cfg: PlannerConfig | None = None, **kw: object) -> tuple[GlobalPlanner, dict]:
    msg, names = grid_message(3, 3, bays=BAYS, drop=((0, 0), (0, 1), 0.1), **kw)  # type: ignore[arg-type]
    return GlobalPlanner(msg, VEH, cfg or PlannerConfig(k2=0.0)), names


def test_bay_choice_minimises_route_cost_and_path_is_continuous() -> None:
    gp, names = planner()
    plan = gp.plan()
    assert isinstance(plan, Plan)
    costs = {}
    from scipy.sparse.csgraph import dijkstra

    d = dijkstra(gp.graph.csr(), indices=gp.msg.drop_off_node)
    for b in gp.msg.bays:
        costs[b.id] = d[b.access_node]
    assert plan.bay.id == min(costs, key=costs.get)
    assert plan.cost == pytest.approx(min(costs.values()))
    p = plan.path
    steps = np.hypot(np.diff(p.x), np.diff(p.y))
    assert steps.max() <= gp.cfg.path_spacing + 1e-9
    assert np.max(np.abs(p.curvature)) <= 1 / VEH.r_min + 1e-9
    assert plan.length == pytest.approx(plan.cost, rel=1e-9)  # k2 = 0: cost is the route length
    end = gp.msg.waypoints[plan.bay.access_node]
    assert math.hypot(p.x[-1] - end.x, p.y[-1] - end.y) < 1e-6
    assert plan.route_nodes[0] == gp.msg.drop_off_node and plan.route_nodes[-1] == plan.bay.access_node
    assert len(plan.node_s) == len(plan.route_nodes)
    assert all(b >= a for a, b in zip(plan.node_s[:-1], plan.node_s[1:], strict=True))


def test_left_turn_penalty_changes_the_route() -> None:
    gp0, _ = planner(PlannerConfig(k2=0.0))
    gp1, _ = planner(PlannerConfig(k2=500.0))
    p0, p1 = gp0.plan(), gp1.plan()
    assert isinstance(p0, Plan) and isinstance(p1, Plan)
    lefts = lambda p: sum(1 for j in p.junctions if j.turn == "left"  # noqa: E731
                          and not (gp0.msg.waypoints[j.entry_node].perimeter
                                   and gp0.msg.waypoints[j.exit_node].perimeter))
    assert lefts(p1) < lefts(p0) or p1.bay.id != p0.bay.id


def test_junction_crossings_are_recorded_with_stop_flags() -> None:
    gp, names = planner(stop_junctions={(0, 1)})
    plan = gp.plan()
    assert isinstance(plan, Plan)
    assert plan.junctions, "the route crosses junctions"
    first = plan.junctions[0]
    assert first.entry_node == names[("end", (0, 0), (0, 1))] and first.stop
    for jc in plan.junctions:
        assert jc.s_exit > jc.s_entry
        assert jc.area.shape[1] == 2 and len(jc.area) >= 4


def test_blocking_routes_moves_to_second_then_third_bay() -> None:
    gp, names = planner()
    first = gp.plan()
    assert isinstance(first, Plan)
    order = [first.bay.id]
    for _ in range(2):
        acc = gp.msg.waypoints[gp.msg.bay(order[-1]).access_node]
        gp.block_near(acc.x, acc.y, radius=1.0)
        gp.excluded_bays.add(order[-1])
        nxt = gp.plan()
        assert isinstance(nxt, Plan)
        assert nxt.bay.id not in order
        order.append(nxt.bay.id)
    assert sorted(order) == sorted(b.id for b in gp.msg.bays)
    acc = gp.msg.waypoints[gp.msg.bay(order[-1]).access_node]
    gp.block_near(acc.x, acc.y, radius=1.0)
    gp.excluded_bays.add(order[-1])
    assert isinstance(gp.plan(), Unreachable)


def test_replan_after_jam_generates_a_reverse_connection() -> None:
    gp, names = planner()
    plan = gp.plan()
    assert isinstance(plan, Plan)
    # the ego has just entered the aisle of the chosen bay; a jam stands between it and the bay
    target = plan.bay.access_node
    i_acc = plan.route_nodes.index(target)
    s_acc = plan.node_s[i_acc]
    s_ego = s_acc - 10.0
    k = int(np.searchsorted(plan.path.s, s_ego))
    ego = Pose(float(plan.path.x[k]), float(plan.path.y[k]), float(plan.path.heading[k]))
    jx, jy = ego.to_world(6.5, 0.0)
    new = gp.replan(ego, (jx, jy))
    assert isinstance(new, Plan)
    assert new.bay.id != plan.bay.id
    assert new.connection_s > 0
    conn = new.path.s <= new.connection_s
    # the connection starts at the ego pose and reverses (the jam blocks the lane ahead)
    assert math.hypot(new.path.x[0] - ego.x, new.path.y[0] - ego.y) < 1e-6
    assert np.any(new.path.direction[conn] < 0)
    # it never gets closer to the jam than the ego already was
    d_jam = np.hypot(new.path.x - jx, new.path.y - jy)
    assert d_jam.min() >= min(6.5, VEH.rear_to_front_bumper + 2.0) - 1e-6
    assert np.max(np.abs(new.path.curvature)) <= 1 / VEH.r_min + 1e-9


def test_unreachable_is_a_typed_result() -> None:
    # drop-off on an isolated lane: nothing is reachable
    gp, names = planner()
    for a in gp.graph.arcs:
        gp.blocked.add((a.j, a.k))
    res = gp.plan()
    assert isinstance(res, Unreachable) and "reachable" in res.reason


def test_connect_starts_at_the_pose_not_on_an_arc_beside_it() -> None:
    """A pose 1.5 m beside a route (on the same heading) gets a manoeuvre from where it is: a plan
    that keeps "following" an arc starting 1.5 m away was never started on by the MPC."""
    gp, _ = planner()
    plan = gp.plan()
    assert isinstance(plan, Plan)
    p = plan.path
    k = int(np.searchsorted(p.s, 0.5 * plan.length))
    while abs(p.curvature[k]) > 1e-9:  # a straight stretch
        k += 10
    side = Pose(*Pose(float(p.x[k]), float(p.y[k]), float(p.heading[k])).to_world(0.0, 1.5), float(p.heading[k]))
    on = Pose(*Pose(float(p.x[k]), float(p.y[k]), float(p.heading[k])).to_world(0.0, 0.2), float(p.heading[k]))
    for pose, tol in ((side, 1e-6), (on, 0.2 + 1e-6)):
        new = gp.connect(pose)
        assert isinstance(new, Plan)
        assert math.hypot(new.path.x[0] - pose.x, new.path.y[0] - pose.y) <= tol


def test_graph_is_shared_per_network_and_plans_do_not_change() -> None:
    """Two AVPs of one lot with different bays: one graph build, each planner with its own message."""
    from dataclasses import replace

    from avp_sumo.planning import graph as graph_mod

    graph_mod._SHARED.clear()
    msg, _ = grid_message(3, 3, bays=BAYS, drop=((0, 0), (0, 1), 0.1))
    other = replace(msg, vehicle_id="other", bays=msg.bays[1:])
    a, b = GlobalPlanner(msg, VEH, PlannerConfig(k2=0.0)), GlobalPlanner(other, VEH, PlannerConfig(k2=0.0))
    assert len(graph_mod._SHARED) == 1
    assert a.graph.arcs is b.graph.arcs and a.graph.msg is msg and b.graph.msg is other
    fresh = graph_mod.WaypointGraph(other, VEH, PlannerConfig(k2=0.0))
    pb = b.plan()
    graph_mod._SHARED.clear()
    pf = GlobalPlanner(other, VEH, PlannerConfig(k2=0.0)).plan()
    assert isinstance(pb, Plan) and isinstance(pf, Plan)
    assert pb.bay.id == pf.bay.id and np.array_equal(pb.path.x, pf.path.x) and np.array_equal(pb.path.y, pf.path.y)
    assert [(x.j, x.k, x.weight) for x in fresh.arcs] == [(x.j, x.k, x.weight) for x in a.graph.arcs]
    # a different planner configuration is another graph
    GlobalPlanner(msg, VEH, PlannerConfig(k2=1.0))
    assert len(graph_mod._SHARED) == 2
