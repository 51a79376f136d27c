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

Junctions tighter than r_min (issue 13): two plain ``netgenerate`` grids (netconvert's
default junction radius 4 m; 3.2 m and 3.0 m lanes). Right turns leave 5.6 m and the
corners 1.6 m between lane end and corner, less than r_min = 5.92 m, so a turn there
begins on an approach node before the lane end and ends after the target lane's start
(a wide turn or a Dubins curve at r_min, each with the whole footprint inside the
drivable area), or has no arc (``WaypointGraph.infeasible``). It is compared with SUMO
over the same stretch (the rest of the entry lane, the internal lanes, the start of the
exit lane): measured right turns −0.37 … +0.94 m, left turns −1.48 … −0.36 m (a turn
that swings wide is longer, one that starts earlier cuts the corner), asserted within
1.6 m; the footprint stays inside the message's drivable area and inside SUMO's own
pavement (lanes and junction shapes, not their hulls). Before, such a turn was a 40–46 m
Dubins loop off the lanes. On the 3.2 m grid every SUMO connection has an arc; on the 3.0 m
grid the four left turns from the centre into the T junctions have none (the car's outer
front corner crosses the far kerb from every start), SUMO's router takes them, and the
planner's routes detour. netgenerate slows its turns (internal lanes at 3.9–8 m/s, 13.9 m/s
on the lanes), so SUMO's fastest route may have fewer turns than our shortest one: then
ours is shorter in SUMO's lengths too and SUMO's is faster in its own travel times.
"""

from __future__ import annotations

import math
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import sumolib

from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot, sumo_binary
from avp_sumo.infrastructure.netreader import build_message, load_scenario
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.graph import CURVATURE_TOL, WaypointGraph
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
# the same grid with 3.0 m lanes: the left turns from the centre into the T junctions put the car's outer
# front corner past the far kerb from every start (no arc; SUMO's router still turns there). pa3 lies on
# a lane SUMO's router reaches through such a turn
NARROW = "netgenerate_grid_3m_lanes"
NARROW_ADD = """<additional>
    <parkingArea id="pa1" lane="A1B1_0" startPos="5" endPos="30" roadsideCapacity="5"/>
    <parkingArea id="pa3" lane="A1A0_0" startPos="5" endPos="30" roadsideCapacity="4"/>
</additional>
"""
NARROW_ROU = NETGEN_ROU.replace("pa1:2 pa2:1 pa2:3", "pa3:1 pa1:2")
TIGHT = (NETGEN, NARROW)  # junctions tighter than r_min: turns begin before the lane end / end after the start
ROUTE_TOL_ROUNDING = 0.011  # m per lane / internal lane: net.xml writes lengths and shapes to 0.01 m
PER_TURN_TOL = 0.5  # m: |our turn − SUMO's internal lane| (measured 0.26 right, 0.40 left)
# m: |our turn − SUMO over the same stretch| where the junction is tighter than r_min (measured on the two
# grids: right turns -0.37 .. +0.94, left turns -1.48 .. -0.36; module docstring)
TIGHT_PER_TURN_TOL = 1.6


@pytest.fixture(scope="module")
def scenarios(tmp_path_factory) -> dict[str, tuple[Path, str]]:
    """name -> (sumocfg, AVP vehicle id): every committed network plus generated lots."""
    out: dict[str, tuple[Path, str]] = {}
    for cfg in NETWORK_CFGS:
        out[cfg.parent.name] = (cfg, load_scenario(cfg).avp_ids[0])
    for name, params in GENERATED.items():
        files = make_lot(params, tmp_path_factory.mktemp(name), name, avp=[AvpSpec("ego1", 1.0)])
        out[name] = (files.sumocfg, "ego1")
    for name, extra, add, rou in ((NETGEN, (), NETGEN_ADD, NETGEN_ROU),
                                  (NARROW, ("--default.lanewidth", "3.0"), NARROW_ADD, NARROW_ROU)):
        d = tmp_path_factory.mktemp(name)
        subprocess.run([sumo_binary("netgenerate"), "--grid", "--grid.number", "3", "--grid.length", "50",
                        "--default.lanenumber", "1", "--default.junctions.radius", "4", *extra,
                        "--no-turnarounds.except-deadend", "true", "-o", str(d / "ng.net.xml")],
                       check=True, capture_output=True, timeout=60)
        (d / "ng.add.xml").write_text(add)
        (d / "ng.rou.xml").write_text(rou)
        (d / "ng.sumocfg").write_text(NETGEN_CFG)
        out[name] = (d / "ng.sumocfg", "ego1")
    return out


ALL = [c.parent.name for c in NETWORK_CFGS] + list(GENERATED)
WITH_NETGEN = [*ALL, NETGEN, NARROW]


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
        if w.internal:  # samples of a junction's internal lane: shape only, never a route node
            continue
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


def connection(nc: NetCheck, la: str, lb: str):
    conn = [c for c in nc.net.getLane(la).getOutgoing() if c.getToLane().getID() == lb]
    assert len(conn) == 1, (la, lb)
    return conn[0]


def turn_span(nc: NetCheck, j: int, k: int) -> tuple[float, float, float]:
    """(m) SUMO's lengths over the stretch of a junction arc j -> k: the rest of j's lane after j (0 from
    the lane end), the connection's internal lanes, and k's lane up to k (0 onto the lane start)."""
    la, lb = nc.lane_of[j].lane, nc.lane_of[k].lane
    pre = 0.0 if nc.lane_nodes[la][-1] == j else \
        sumolib.geomhelper.polyLength(nc.net.getLane(la).getShape()) - nc.lane_of[j].s
    post = 0.0 if nc.lane_nodes[lb][0] == k else nc.lane_of[k].s
    return pre, internal_length(nc.net, connection(nc, la, lb)), post


def junction_arc(nc: NetCheck, la: str, lb: str):
    """The graph's one arc from lane ``la`` onto lane ``lb`` (from its end, or from an approach node)."""
    hits = [a for a in nc.graph.arcs if nc.lane_of[a.j].lane == la and nc.lane_of[a.k].lane == lb]
    assert len(hits) == 1, (la, lb, hits)
    return hits[0]


def strict_area(net: sumolib.net.Net):
    """SUMO's own pavement for passenger cars: lanes and internal lanes at their width, junction shapes as
    they are (not their convex hulls, which the message uses)."""
    import shapely

    geoms = [shapely.buffer(shapely.linestrings(ln.getShape()), 0.5 * ln.getWidth(), cap_style="flat",
                            join_style="round", quad_segs=4)
             for e in net.getEdges(withInternal=True) for ln in e.getLanes() if ln.allows("passenger")]
    geoms += [shapely.make_valid(shapely.Polygon([q[:2] for q in nd.getShape()])) for nd in net.getNodes()
              if len(nd.getShape()) >= 3]
    return DrivableArea(shapely.union_all(geoms))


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
    # along lanes: consecutive nodes; across junctions: one arc per SUMO connection, from the lane's end
    # (or, where the junction is tighter than r_min, from an approach node before it) onto the target lane
    expected: dict[tuple[str, str], str] = {}
    for lid, nodes in nc.lane_nodes.items():
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            expected[(f"{lid}#{a}", f"{lid}#{b}")] = "straight"
    n_conn = 0
    turnarounds: set[tuple[str, str]] = set()
    for ln in lanes:
        for c in ln.getOutgoing():
            to = c.getToLane()
            if to.getEdge().getFunction() != "" or not to.allows("passenger"):
                continue
            if c.getDirection() in ("t", "T"):  # a turnaround: a U-turn arc (a left one in these right-hand nets)
                turnarounds.add((ln.getID(), to.getID()))
                expected[(ln.getID(), to.getID())] = "left"
                continue
            n_conn += 1
            expected[(ln.getID(), to.getID())] = SUMO_KIND[c.getDirection()]
    actual: dict[tuple[str, str], str] = {}
    for a in g.arcs:
        la, lb = nc.lane_of[a.j].lane, nc.lane_of[a.k].lane
        key = (f"{la}#{a.j}", f"{lb}#{a.k}") if la == lb else (la, lb)
        assert key not in actual, f"{name}: two arcs for {key}"
        actual[key] = a.kind
    missing = {jk: kind for jk, kind in expected.items() if jk not in actual}
    extra = {jk: kind for jk, kind in actual.items() if jk not in expected}
    # a SUMO connection without an arc is exactly a turn the graph reports infeasible (no curve at r_min
    # keeps the footprint inside the drivable area from any start): none is lost silently
    infeasible = {(nc.lane_of[j].lane, nc.lane_of[k].lane): kind for j, k, kind in g.infeasible}
    assert len(infeasible) == len(g.infeasible)
    assert missing == infeasible, f"{name}: SUMO connections / lane steps without an arc: {missing}"
    # the dead-end entry's U-turn: infeasible on a 6.4 m road (no multi-point turn fits this car), a U-turn arc
    # on the 4 m lanes of wide_lanes_4x2 (the netgenerate grids have no turnarounds)
    assert all((jk in infeasible) == (name != "wide_lanes_4x2") for jk in turnarounds), name
    assert len(g.uturns) == (len(turnarounds) if name == "wide_lanes_4x2" else 0)
    turns_infeasible = {jk: kind for jk, kind in infeasible.items() if jk not in turnarounds}
    assert bool(turns_infeasible) == (name == NARROW), (name, turns_infeasible)
    assert not extra, f"{name}: arcs SUMO does not connect: {extra}"
    wrong = {jk: (actual[jk], kind) for jk, kind in expected.items() if jk in actual and actual[jk] != kind}
    assert not wrong, f"{name}: arc kind differs from SUMO's direction: {wrong}"
    assert n_conn > 0 and sum(1 for k in actual.values() if k != "straight") > 0


@pytest.mark.parametrize("name", WITH_NETGEN)
def test_turn_lengths_against_sumo_internal_lanes(scenarios, name: str) -> None:
    """Each junction turn: our curve vs SUMO's internal lane, within the convex-curve bound.

    Where the junction is tighter than r_min (the netgenerate grids) a turn may begin on an approach
    node before the lane end and end after the target lane's start: it is compared with SUMO over the
    same stretch, and it must keep the footprint inside the message's drivable area and inside SUMO's
    own pavement (lanes and junction shapes, not their hulls) with curvature within 1/r_min.
    """
    cfg, vid = scenarios[name]
    nc = net_check(cfg, vid)
    g = nc.graph
    tight = name in TIGHT
    pavement = strict_area(nc.net) if tight else None
    diffs: dict[str, list[float]] = {"left": [], "right": [], "straight": []}
    for a in g.arcs:
        la, lb = nc.lane_of[a.j].lane, nc.lane_of[a.k].lane
        if la == lb:
            continue
        if (a.j, a.k) in g.uturns:  # a multi-point turn (test_uturns.py): on the road at r_min, not SUMO's shape
            p = g.arc_path(a.j, a.k)
            assert float(np.max(np.abs(p.curvature))) <= 1.0 / VEH.r_min + 1e-9, (name, a)
            assert g.drivable.contains_each(p.x, p.y, p.heading, VEH).all(), (name, a)
            continue
        pre, internal, post = turn_span(nc, a.j, a.k)
        sumo_len = pre + internal + post
        wa, wb = g.msg.waypoints[a.j], g.msg.waypoints[a.k]
        u, v = wa.pose.to_local(wb.x, wb.y)
        chord = math.hypot(u, v)
        if not tight or a.kind == "straight":
            assert pre == 0.0 and post == 0.0, (name, a)  # from the lane end onto the lane start
        if a.kind == "straight":
            assert a.length == pytest.approx(sumo_len, abs=ROUTE_TOL_ROUNDING)
        elif not tight:
            assert chord - 1e-6 <= a.length <= u + abs(v) + 1e-6  # our curve: convex, in the triangle
            assert abs(a.length - sumo_len) <= u + abs(v) - chord + ROUTE_TOL_ROUNDING
        else:
            p = g.arc_path(a.j, a.k)
            assert float(np.max(np.abs(p.curvature))) <= CURVATURE_TOL / VEH.r_min, (name, a)
            assert g.drivable.contains_each(p.x, p.y, p.heading, VEH).all(), (name, a)  # exact polygon test
            assert pavement.contains_each(p.x, p.y, p.heading, VEH).all(), (name, a)
            assert chord - 1e-6 <= a.length <= sumo_len + TIGHT_PER_TURN_TOL, (name, a)  # a turn, no loop
        diffs[a.kind].append(a.length - sumo_len)
    assert diffs["right"], f"{name}: no right turn"
    if tight:  # measured (module docstring): within 1.5 m of SUMO over the same stretch, either way
        assert all(abs(d) < TIGHT_PER_TURN_TOL for d in diffs["right"] + diffs["left"]), diffs
        assert diffs["left"]
    else:  # measured on these lots (documented in the module docstring): ours is slightly shorter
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
    """(our path length, Σ our turn − SUMO over its stretch) driving SUMO's edge sequence from start to goal."""
    lanes = [nc.net.getEdge(e).getLanes()[0].getID() for e in edges]  # one lane per direction
    turns = [junction_arc(nc, la, lb) for la, lb in zip(lanes[:-1], lanes[1:], strict=True)]
    nodes: list[int] = []
    for i, lid in enumerate(lanes):
        on = nc.lane_nodes[lid]
        lo = on.index(start) if i == 0 else on.index(turns[i - 1].k)
        hi = on.index(goal) + 1 if i == len(lanes) - 1 else on.index(turns[i].j) + 1
        assert lo < hi, (lid, lo, hi)
        nodes.extend(on[lo:hi])
    length = sum(nc.graph.arc(a, b).length for a, b in zip(nodes[:-1], nodes[1:], strict=True))
    diff = sum(t.length - sum(turn_span(nc, t.j, t.k)) for t in turns)
    return length, diff


@pytest.mark.parametrize("name", [*ALL, NETGEN])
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
        ours = route_lanes(nc, p.route_nodes)
        theirs = [nc.net.getEdge(e).getLanes()[0].getID() for e in edges]
        if ours == theirs:
            # SUMO's route: within the per-turn geometric differences of SUMO's own figure
            turns = sum(1 for a, c in zip(p.route_nodes[:-1], p.route_nodes[1:], strict=True)
                        if nc.graph.arc(a, c).kind != "straight")
            tol = TIGHT_PER_TURN_TOL if name in TIGHT else PER_TURN_TOL
            assert abs(p.length - sumo_adj) <= tol * turns + rounding, (name, b.id, p.length, sumo_adj)
            if math.isclose(p.length, ours_on_sumo, abs_tol=1e-6):
                assert p.length - sumo_adj == pytest.approx(diff, abs=rounding)
        else:
            # only where netconvert slows the turns (internal lanes at 3.9-8 m/s, 13.9 m/s on the lanes):
            # SUMO's router takes the fastest route, fewer turns; ours is shorter in SUMO's lengths too
            assert name in TIGHT, (name, b.id, ours, theirs)
            (l_ours, t_ours), (l_theirs, t_theirs) = sumo_measure(nc, ours), sumo_measure(nc, theirs)
            assert l_theirs == pytest.approx(length, abs=rounding)  # the measure is SUMO's findRoute length
            assert l_ours < l_theirs and t_theirs < t_ours, (name, b.id, l_ours, l_theirs, t_ours, t_theirs)


def route_lanes(nc: NetCheck, nodes: tuple[int, ...] | list[int]) -> list[str]:
    """The lanes a route of waypoints drives, in order."""
    out: list[str] = []
    for n in nodes:
        lid = nc.lane_of[n].lane
        if not out or out[-1] != lid:
            out.append(lid)
    return out


def sumo_measure(nc: NetCheck, lanes: list[str]) -> tuple[float, float]:
    """SUMO's length (m) and free-flow travel time (s) of a lane sequence: its lanes and the internal lanes
    of the connections between them, each at its own speed limit."""
    length = time = 0.0
    for i, lid in enumerate(lanes):
        ln = nc.net.getLane(lid)
        length += ln.getLength()
        time += ln.getLength() / ln.getSpeed()
        if i + 1 < len(lanes):
            via = connection(nc, lid, lanes[i + 1]).getViaLaneID()
            while via:
                vl = nc.net.getLane(via)
                length += vl.getLength()
                time += vl.getLength() / vl.getSpeed()
                outs = vl.getOutgoing()
                via = outs[0].getViaLaneID() if outs else ""
    return length, time


# ----------------------------------------------------------------------------- 3. turns no curve can drive
def test_infeasible_turns_are_avoided_and_reported(scenarios) -> None:
    """3.0 m lanes, junction radius 4 m: the four left turns from the centre into the T junctions have no
    curve at r_min that keeps the footprint inside the drivable area from any start (the criterion's own
    turn puts the outer front corner past the far kerb). They have no arc; SUMO's router takes them to
    both bays, the planner's routes detour (and stay inside the area), and ``avp-sumo plan`` says so."""
    import json
    import sys

    from avp_sumo.planning.graph import turn_curve

    cfg, vid = scenarios[NARROW]
    pcfg = PlannerConfig(k2=0.0)
    nc = net_check(cfg, vid, pcfg)
    g, msg = nc.graph, nc.graph.msg
    bad = {(nc.lane_of[j].lane, nc.lane_of[k].lane) for j, k, _ in g.infeasible}
    assert bad == {("B1A1_0", "A1A0_0"), ("B1B0_0", "B0C0_0"), ("B1B2_0", "B2A2_0"), ("B1C1_0", "C1C2_0")}
    for j, k, kind in g.infeasible:
        la, lb = nc.lane_of[j].lane, nc.lane_of[k].lane
        assert SUMO_KIND[connection(nc, la, lb).getDirection()] == kind == "left"
        assert nc.lane_nodes[la][-1] == j and nc.lane_nodes[lb][0] == k  # listed from lane end to lane start
        p = turn_curve(msg.waypoints[j].pose, msg.waypoints[k].pose, VEH.r_min).sample(0.25)
        assert float(np.max(g.drivable.off_road(p.x, p.y, p.heading, VEH))) > 0.0
    gp = GlobalPlanner(msg, VEH, pcfg)
    start = nc.lane_of[msg.drop_off_node]
    start_edge = nc.net.getLane(start.lane).getEdge().getID()
    plans = [gp.plan(bays=(b,)) for b in msg.bays]
    queries = [(start_edge, nc.net.getLane(nc.lane_of[b.access_node].lane).getEdge().getID()) for b in msg.bays]
    for b, p, (edges, length) in zip(msg.bays, plans, sumo_routes(load_scenario(cfg).net_file, queries),
                                     strict=True):
        assert isinstance(p, Plan), (b.id, p)
        ours = route_lanes(nc, p.route_nodes)
        theirs = [nc.net.getEdge(e).getLanes()[0].getID() for e in edges]
        assert any(t in bad for t in zip(theirs[:-1], theirs[1:], strict=True)), (b.id, theirs)  # SUMO turns there
        assert not any(t in bad for t in zip(ours[:-1], ours[1:], strict=True)), (b.id, ours)
        assert ours[0] == theirs[0] and ours[-1] == theirs[-1] and ours != theirs
        (l_ours, _), (l_theirs, _) = sumo_measure(nc, ours), sumo_measure(nc, theirs)
        assert l_theirs == pytest.approx(length, abs=ROUTE_TOL_ROUNDING * (2 * len(edges) + 1))
        assert l_ours > l_theirs + 50.0, (b.id, l_ours, l_theirs)  # a detour (measured: +205 m, +77 m)
        assert float(np.max(g.drivable.off_road(p.path.x, p.path.y, p.path.heading, VEH))) == 0.0, b.id
    res = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "plan", str(cfg), "--vehicle", vid],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    listed = json.loads(res.stdout)["infeasible_turns"]
    assert sorted((t["from"], t["to"], t["kind"]) for t in listed) == sorted(g.infeasible)
    assert res.stderr.count("tighter than r_min") == len(g.infeasible) == 4, res.stderr


def _park(cfg: Path, out: Path, in_bay: bool) -> dict:
    from dataclasses import replace

    from avp_sumo.config import AvpConfig, SimConfig
    from avp_sumo.planning.parking_config import ParkingConfig
    from avp_sumo.sumo.runner import run_isolated

    c = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=200.0), parking=ParkingConfig(enabled=in_bay))
    (a,) = run_isolated(cfg, out, c, plots=False)["avp"]
    return a


@pytest.mark.parametrize("in_bay", [False, True], ids=["proximity", "in_bay"])
def test_avp_parks_on_the_netgenerate_grid(scenarios, in_bay: bool, tmp_path: Path) -> None:
    """The grid whose junctions are tighter than r_min: the AVP's route turns from an approach node
    before the lane end, and it parks with 0 collisions, 0 violations and the footprint on the road."""
    cfg, vid = scenarios[NETGEN]
    nc = net_check(cfg, vid)
    plan = GlobalPlanner(nc.graph.msg, VEH).plan()
    assert isinstance(plan, Plan)
    early = [(a, c) for a, c in zip(plan.route_nodes[:-1], plan.route_nodes[1:], strict=True)
             if nc.lane_of[a].lane != nc.lane_of[c].lane and sum(turn_span(nc, a, c)[::2]) > 0.0]
    assert early, "the route takes no turn that begins before the lane end"
    a = _park(cfg, tmp_path, in_bay)
    assert a["parked"] and a["bay"] == plan.bay.id, (a.get("status"), a.get("bay"))
    assert a["parked_in"] == ("bay" if in_bay else "proximity")
    assert a["collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0
