"""The Global Planner against SUMO itself: lane connectivity (sumolib) and route lengths (libsumo router).

The only planner tests that read the SUMO net. Waypoints are mapped to lanes by
geometry (``net.getNeighboringLanes`` and the lane shapes), never by the
message's internal ordering, so the check is independent of how netreader
numbers the nodes.

Route lengths. ``libsumo.simulation.findRoute(a, b).length`` is the sum of the
normal lanes of the route *and* the internal (junction) lanes between them.
Along lanes and straight through junctions our path is the same polyline as
SUMO's (a lane end and the straight continuation's start are joined by a
segment, which is exactly SUMO's straight internal lane). Turns differ: ours
is straight + circular arc of the largest radius that fits + straight
(:func:`avp_sumo.planning.graph.turn_curve`); SUMO's internal lane is its own
smoothed curve between the same two lane ends. Both are convex curves with
the same end points and end tangents that stay in the triangle (lane end,
corner of the two lane lines, lane start), so each turn's length difference
is bounded by ``u + |v| − chord`` (u, v: the lane start in the lane end's
frame; 3.6 m for a right turn, 5.5 m for a left turn with 3.2 m lanes). Measured
on the lots here: ours is 0.26 m shorter per right turn (9.74 m vs SUMO's
10.00 m) and 0.40 m shorter per left turn (14.77 m vs 15.16 m); straight
crossings agree to 0.01 m. The tests assert the bound, |difference| < 0.5 m
per turn, and the exact decomposition
``planner − SUMO = Σ over turns (our turn − SUMO's internal lane)`` (to the
0.01 m rounding of net.xml per lane) along SUMO's own route.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest
import sumolib

from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot, sumo_binary
from avp_sumo.infrastructure.netreader import build_message, load_scenario
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.graph import WaypointGraph
from avp_sumo.planning.plan import Plan
from tests.sumohelp import headless, in_fresh_process

ROOT = Path(__file__).resolve().parents[2]
NETWORK_CFGS = sorted((ROOT / "networks").glob("*/*.sumocfg"))
VEH = VehicleConfig()
GENERATED = {
    "small_3x3": LotParams(aisles=3, cross_aisles=3, aisle_length=36.0, bays_per_side=6, occupancy=0.5, seed=3,
                           stop_junctions=("n1_1",)),
    "lot_5x5": LotParams(aisles=5, cross_aisles=5, aisle_length=36.0, bays_per_side=6, occupancy=0.6, seed=4),
    "wide_lanes_4x2": LotParams(aisles=4, cross_aisles=2, aisle_length=45.0, bays_per_side=8, lane_width=3.5,
                                occupancy=0.3, seed=5, entry_row=2),
}
# a plain netgenerate grid (netconvert's default junction geometry, radius 4 m): lanes end 7.2 m from
# interior junction centres and 3.2 m from corners, so right turns leave 5.6 m (corners 1.6 m) < r_min
NETGEN = "netgenerate_grid"
NETGEN_ADD = """<additional>
    <parkingArea id="pa1" lane="A1B1_0" startPos="5" endPos="30" roadsideCapacity="5"/>
    <parkingArea id="pa2" lane="C1C2_0" startPos="5" endPos="30" roadsideCapacity="4"/>
</additional>
"""
NETGEN_ROU = """<routes>
    <vType id="avp" length="4.5" width="1.8"><param key="avp" value="true"/></vType>
    <vehicle id="ego1" type="avp" depart="1" departSpeed="0"><route edges="A0B0"/>
        <param key="avp.bays" value="pa1:2 pa2:1 pa2:3"/></vehicle>
</routes>
"""
NETGEN_CFG = """<configuration><input><net-file value="ng.net.xml"/><route-files value="ng.rou.xml"/>
    <additional-files value="ng.add.xml"/></input></configuration>
"""
TIGHT = pytest.mark.xfail(strict=True, reason="known limitation: where SUMO's junction leaves less than r_min "
                          "for a turn, turn_curve falls back to a Dubins loop (40-46 m instead of ~9 m, off the lanes)")
ROUTE_TOL_ROUNDING = 0.011  # m per lane / internal lane: net.xml writes lengths and shapes to 0.01 m
PER_TURN_TOL = 0.5  # m: |our turn − SUMO's internal lane| (measured 0.26 right, 0.40 left)


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory) -> dict[str, tuple[Path, str]]:
    """name -> (sumocfg, AVP vehicle id): every committed network plus generated lots."""
    out: dict[str, tuple[Path, str]] = {}
    for cfg in NETWORK_CFGS:
        out[cfg.parent.name] = (cfg, load_scenario(cfg).avp_ids[0])
    for name, params in GENERATED.items():
        files = make_lot(params, tmp_path_factory.mktemp(name), name, avp=[AvpSpec("ego1", 1.0)])
        out[name] = (files.sumocfg, "ego1")
    d = tmp_path_factory.mktemp(NETGEN)
    subprocess.run([sumo_binary("netgenerate"), "--grid", "--grid.number", "3", "--grid.length", "50",
                    "--default.lanenumber", "1", "--default.junctions.radius", "4",
                    "--no-turnarounds.except-deadend", "true", "-o", str(d / "ng.net.xml")],
                   check=True, capture_output=True, timeout=60)
    (d / "ng.add.xml").write_text(NETGEN_ADD)
    (d / "ng.rou.xml").write_text(NETGEN_ROU)
    (d / "ng.sumocfg").write_text(NETGEN_CFG)
    out[NETGEN] = (d / "ng.sumocfg", "ego1")
    return out


ALL = [c.parent.name for c in NETWORK_CFGS] + list(GENERATED)
WITH_NETGEN = [*ALL, NETGEN]
ALL_TIGHT_XFAIL = [*ALL, pytest.param(NETGEN, marks=TIGHT)]


# ----------------------------------------------------------------------------- mapping by geometry
@dataclass(frozen=True)
class OnLane:
    lane: str
    s: float  # arc length along the lane (m)
    d: float  # lateral distance to the centreline (m)


def _lane_heading_at(shape: list[tuple[float, float]], s: float) -> float:
    acc = 0.0
    for (x0, y0), (x1, y1) in zip(shape[:-1], shape[1:], strict=True):
        seg = math.hypot(x1 - x0, y1 - y0)
        if s <= acc + seg + 1e-9:
            return math.atan2(y1 - y0, x1 - x0)
        acc += seg
    (x0, y0), (x1, y1) = shape[-2], shape[-1]
    return math.atan2(y1 - y0, x1 - x0)


def map_to_lane(net: sumolib.net.Net, x: float, y: float, heading: float, r: float = 0.3) -> list[OnLane]:
    """Normal passenger lanes whose centreline passes within r of (x, y) with the same heading."""
    out = []
    for lane, _ in net.getNeighboringLanes(x, y, r, includeJunctions=False):
        if lane.getEdge().getFunction() != "" or not lane.allows("passenger"):
            continue
        shape = lane.getShape()
        s, d = sumolib.geomhelper.polygonOffsetAndDistanceToPoint((x, y), shape, perpendicular=False)
        h = _lane_heading_at(shape, s)
        if d <= r and abs((h - heading + math.pi) % (2 * math.pi) - math.pi) < math.radians(5):
            out.append(OnLane(lane.getID(), s, d))
    return out


@dataclass
class NetCheck:
    net: sumolib.net.Net
    graph: WaypointGraph
    lane_of: dict[int, OnLane]  # waypoint id -> its lane
    lane_nodes: dict[str, list[int]]  # lane id -> waypoint ids in driving order


def net_check(cfg: Path, vid: str, planner_cfg: PlannerConfig | None = None) -> NetCheck:
    sc = load_scenario(cfg)
    msg = build_message(sc, vid, rear_to_front=VEH.rear_to_front_bumper)
    graph = WaypointGraph(msg, VEH, planner_cfg or PlannerConfig())
    net = sumolib.net.readNet(str(sc.net_file), withInternal=True)
    lane_of: dict[int, OnLane] = {}
    for w in msg.waypoints:
        hits = map_to_lane(net, w.x, w.y, w.heading)
        assert len(hits) == 1, f"waypoint {w.id} at ({w.x:.2f}, {w.y:.2f}) maps to lanes {hits}"
        assert hits[0].d < 0.02, f"waypoint {w.id} is {hits[0].d:.3f} m off lane {hits[0].lane}"
        lane_of[w.id] = hits[0]
    lane_nodes: dict[str, list[int]] = {}
    for i, on in lane_of.items():
        lane_nodes.setdefault(on.lane, []).append(i)
    for lid in lane_nodes:
        lane_nodes[lid].sort(key=lambda i: lane_of[i].s)
    return NetCheck(net, graph, lane_of, lane_nodes)


def normal_lanes(net: sumolib.net.Net) -> list:
    return [ln for e in net.getEdges(withInternal=False) if e.getFunction() == ""
            for ln in e.getLanes() if ln.allows("passenger")]


def internal_length(net: sumolib.net.Net, conn) -> float:
    """Length (m) of the internal lane chain of a connection (SUMO's junction geometry)."""
    total, via = 0.0, conn.getViaLaneID()
    while via:
        vl = net.getLane(via)
        total += vl.getLength()
        outs = vl.getOutgoing()
        # a split internal lane (left turn waiting inside the junction) continues via the next one
        via = outs[0].getViaLaneID() if outs else ""
    return total


SUMO_KIND = {"s": "straight", "r": "right", "R": "right", "l": "left", "L": "left"}


# ----------------------------------------------------------------------------- 1. connectivity
@pytest.mark.parametrize("name", WITH_NETGEN)
def test_graph_arcs_equal_sumo_lane_connectivity(scenarios, name: str) -> None:
    cfg, vid = scenarios[name]
    nc = net_check(cfg, vid)
    net, g = nc.net, nc.graph
    lanes = normal_lanes(net)
    # every passenger lane carries a node at its start and at its end
    for ln in lanes:
        nodes = nc.lane_nodes.get(ln.getID())
        assert nodes, f"{name}: lane {ln.getID()} has no waypoint"
        assert nc.lane_of[nodes[0]].s < 0.02, f"{name}: lane {ln.getID()} has no start node"
        shape_len = sumolib.geomhelper.polyLength(ln.getShape())
        assert abs(nc.lane_of[nodes[-1]].s - shape_len) < 0.02, f"{name}: lane {ln.getID()} has no end node"
    expected: dict[tuple[int, int], str] = {}
    for nodes in nc.lane_nodes.values():
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            expected[(a, b)] = "straight"
    n_conn = 0
    for ln in lanes:
        for c in ln.getOutgoing():
            to = c.getToLane()
            if c.getDirection() in ("t", "T") or to.getEdge().getFunction() != "" or not to.allows("passenger"):
                continue
            n_conn += 1
            j, k = nc.lane_nodes[ln.getID()][-1], nc.lane_nodes[to.getID()][0]
            expected[(j, k)] = SUMO_KIND[c.getDirection()]
    actual = {(a.j, a.k): a.kind for a in g.arcs}
    missing = {jk: (nc.lane_of[jk[0]].lane, nc.lane_of[jk[1]].lane, kind)
               for jk, kind in expected.items() if jk not in actual}
    extra = {jk: (nc.lane_of[jk[0]].lane, nc.lane_of[jk[1]].lane, kind)
             for jk, kind in actual.items() if jk not in expected}
    assert not missing, f"{name}: SUMO connections / lane steps without an arc: {missing}"
    assert not extra, f"{name}: arcs SUMO does not connect: {extra}"
    wrong = {jk: (actual[jk], kind) for jk, kind in expected.items() if actual[jk] != kind}
    assert not wrong, f"{name}: arc kind differs from SUMO's direction: {wrong}"
    assert n_conn > 0 and sum(1 for k in actual.values() if k != "straight") > 0


@pytest.mark.parametrize("name", ALL_TIGHT_XFAIL)
def test_turn_lengths_against_sumo_internal_lanes(scenarios, name: str) -> None:
    """Each junction turn: our curve vs SUMO's internal lane, within the convex-curve bound."""
    cfg, vid = scenarios[name]
    nc = net_check(cfg, vid)
    g = nc.graph
    diffs: dict[str, list[float]] = {"left": [], "right": [], "straight": []}
    for a in g.arcs:
        la, lb = nc.lane_of[a.j].lane, nc.lane_of[a.k].lane
        if la == lb:
            continue
        conn = [c for c in nc.net.getLane(la).getOutgoing() if c.getToLane().getID() == lb]
        assert len(conn) == 1
        sumo_len = internal_length(nc.net, conn[0])
        wa, wb = g.msg.waypoints[a.j], g.msg.waypoints[a.k]
        u, v = wa.pose.to_local(wb.x, wb.y)
        chord = math.hypot(u, v)
        if a.kind == "straight":
            assert a.length == pytest.approx(sumo_len, abs=ROUTE_TOL_ROUNDING)
        else:
            assert chord - 1e-6 <= a.length <= u + abs(v) + 1e-6  # our curve: convex, in the triangle
            assert abs(a.length - sumo_len) <= u + abs(v) - chord + ROUTE_TOL_ROUNDING
        diffs[a.kind].append(a.length - sumo_len)
    assert diffs["right"], f"{name}: no right turn"
    # measured on these lots (documented in the module docstring): ours is slightly shorter
    assert all(-PER_TURN_TOL < d < 0.0 for d in diffs["right"] + diffs["left"]), diffs


# ----------------------------------------------------------------------------- 2. route lengths
def _sumo_routes(net_file: str, queries: list[tuple[str, str]]) -> list[tuple[tuple[str, ...], float]]:
    """Run in a fresh spawned process: SUMO's router for each (from edge, to edge)."""
    with headless("-n", net_file, "--weights.minor-penalty", "0") as sim:
        out = []
        for a, b in queries:
            r = sim.simulation.findRoute(a, b)
            out.append((tuple(r.edges), float(r.length)))
        return out


def sumo_routes(net_file: Path, queries: list[tuple[str, str]]) -> list[tuple[tuple[str, ...], float]]:
    return in_fresh_process(_sumo_routes, str(net_file), queries, timeout=120)


def our_length_along(nc: NetCheck, edges: tuple[str, ...], start: int, goal: int) -> tuple[float, float]:
    """(our path length, Σ our turn − SUMO internal) driving SUMO's edge sequence from node start to goal."""
    lanes = [nc.net.getEdge(e).getLanes()[0].getID() for e in edges]  # one lane per direction
    nodes: list[int] = []
    for i, lid in enumerate(lanes):
        on = nc.lane_nodes[lid]
        lo = on.index(start) if i == 0 else 0
        hi = on.index(goal) + 1 if i == len(lanes) - 1 else len(on)
        nodes.extend(on[lo:hi])
    length = sum(nc.graph.arc(a, b).length for a, b in zip(nodes[:-1], nodes[1:], strict=True))
    diff = 0.0
    for la, lb in zip(lanes[:-1], lanes[1:], strict=True):
        conn = [c for c in nc.net.getLane(la).getOutgoing() if c.getToLane().getID() == lb]
        assert len(conn) == 1, (la, lb)
        diff += nc.graph.arc(nc.lane_nodes[la][-1], nc.lane_nodes[lb][0]).length - internal_length(nc.net, conn[0])
    return length, diff


@pytest.mark.parametrize("name", ALL_TIGHT_XFAIL)
def test_route_lengths_match_sumo_router(scenarios, name: str) -> None:
    """Drop-off -> each assigned bay: our route length vs SUMO's router, start/end positions adjusted.

    SUMO runs with ``--weights.minor-penalty 0`` (1.28 adds 1.5 s per minor link by default, which
    makes its router prefer fewer turns); all lanes have the same speed, so its fastest route is
    its shortest. The planner runs with k2 = 0 (cost = length).
    """
    cfg, vid = scenarios[name]
    pcfg = PlannerConfig(k2=0.0)
    nc = net_check(cfg, vid, pcfg)
    msg = nc.graph.msg
    gp = GlobalPlanner(msg, VEH, pcfg)
    start = nc.lane_of[msg.drop_off_node]
    start_edge = nc.net.getLane(start.lane).getEdge().getID()
    plans: list[Plan] = []
    queries = []
    for b in msg.bays:
        p = gp.plan(bays=(b,))
        assert isinstance(p, Plan), (name, b.id, p)
        plans.append(p)
        queries.append((start_edge, nc.net.getLane(nc.lane_of[b.access_node].lane).getEdge().getID()))
    routes = sumo_routes(load_scenario(cfg).net_file, queries)
    for b, p, (edges, length) in zip(msg.bays, plans, routes, strict=True):
        end = nc.lane_of[b.access_node]
        sumo_adj = length - start.s - (nc.net.getLane(end.lane).getLength() - end.s)
        ours_on_sumo, diff = our_length_along(nc, edges, msg.drop_off_node, b.access_node)
        n_lanes = len(edges)
        rounding = ROUTE_TOL_ROUNDING * (2 * n_lanes + 1)
        # SUMO's route, measured in our geometry: differs from SUMO's length by exactly the turn differences
        assert ours_on_sumo - sumo_adj == pytest.approx(diff, abs=rounding), (name, b.id)
        # Dijkstra is optimal: never longer than SUMO's route in our geometry
        assert p.length <= ours_on_sumo + 1e-6, (name, b.id)
        assert p.cost == pytest.approx(p.length, rel=1e-9)
        # and within the per-turn geometric differences of SUMO's own figure
        turns = sum(1 for a, c in zip(p.route_nodes[:-1], p.route_nodes[1:], strict=True)
                    if nc.graph.arc(a, c).kind != "straight")
        assert abs(p.length - sumo_adj) <= PER_TURN_TOL * turns + rounding, (name, b.id, p.length, sumo_adj)
        if math.isclose(p.length, ours_on_sumo, abs_tol=1e-6):
            assert p.length - sumo_adj == pytest.approx(diff, abs=rounding)
