"""Global Planner: Dijkstra to the assigned bays, geometric path, global-in-the-loop.

Paper section III. Input: the V2I message only. The planner is built once per
vehicle (graph, arc geometry) and then queried:

* :meth:`GlobalPlanner.plan` answers a :class:`~avp_sumo.planning.plan.PlanRequest` (start,
  targets, blocked arcs, excluded bays) and is never changed by it; from a node:
  Dijkstra (scipy.sparse.csgraph) from a start
  node to every assigned bay's access node; the chosen bay minimises the
  route cost of eq. (1) (with k2 = 0 this is the route length, the paper's
  choice in section VI). The path joins the arcs' geometry.
* :meth:`GlobalPlanner.replan` — global-in-the-loop (section III-C): given the
  jam position and the ego pose, block the arc closest to the jam, re-run
  Dijkstra to the remaining bays and generate a connection manoeuvre from the
  current pose onto the new route: forward (Dubins) where feasible, else a
  Reeds–Shepp curve that may reverse (the backward-turn connection of
  Fig. 6). Returns :class:`~avp_sumo.planning.plan.Unreachable` when no bay
  can be reached. The request form: :meth:`GlobalPlanner.jam_blocks` (what a jam
  blocks) and ``plan(PlanRequest(pose, blocked=..., excluded=..., avoid=jam))``.

``replan``, ``connect``, ``block_near`` and ``plan(start_node)`` are the older forms that keep
blocked arcs and excluded bays in the planner (``avp-sumo plan --block``, tests).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.errors import UnreachableError
from avp_sumo.geometry import Pose
from avp_sumo.infrastructure.v2i import Bay, V2IMessage
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.curves import CurvePath
from avp_sumo.planning.dubins import dubins_shortest
from avp_sumo.planning.graph import shared_graph
from avp_sumo.planning.path import Path
from avp_sumo.planning.plan import Arc, JunctionCrossing, Plan, PlanRequest, Unreachable
from avp_sumo.planning.reeds_shepp import reeds_shepp_all

REVERSE_FACTOR = 2.0  # a metre driven backwards costs this many forward metres
CUSP_COST = 5.0  # m-equivalent per change of direction
OFF_GRAPH_FACTOR = 1.5  # a manoeuvre off the lane graph costs more than the same length along lanes
CONNECTION_RADIUS_FACTOR = 1.2  # connection manoeuvres turn on this multiple of r_min
MIN_RUN = 2.0  # m; shortest stretch between cusps of a manoeuvre (a 0.8 m nudge was never driven cleanly)
CONNECTION_LEAD = 4.0  # m of straight driving between a connection manoeuvre and a turn of the route
FOLLOW_ARC_TOL = 0.4  # m; the pose must be this close to an arc to keep following it after a re-plan
FOLLOW_ARC_HEADING = math.radians(12.0)  # ... and this well aligned (18° off: the MPC stalled on it)


class GlobalPlanner:
    """Graph search and path generation for one vehicle's V2I message.

    Long class: planning, re-planning and connection manoeuvres read the same graph and search state.
    """

    def __init__(self, msg: V2IMessage, vehicle: VehicleConfig, cfg: PlannerConfig | None = None) -> None:
        self.msg = msg
        self.vehicle = vehicle
        self.cfg = cfg or PlannerConfig()
        self.graph = shared_graph(msg, vehicle, self.cfg)  # built once per road network (issue 17)
        self.blocked: set[tuple[int, int]] = set()
        self.excluded_bays: set[str] = set()
        # the links that give way (V2I yields) by (entry node, exit node), and their foes' lines
        self._foes: dict[tuple[int, int], tuple[int, ...]] = {(y.entry, y.exit): y.foes for y in msg.yields}
        self._lines: dict[int, np.ndarray] = {}  # foe line k as an array, made when a plan first crosses it
        self._road_tree: cKDTree | None = None

    def _line(self, k: int) -> np.ndarray:
        """Foe line ``k`` of the message as an (n, 2) array (m), converted once (a lot has ~1000; a plan
        crosses a few: converting all of them cost the planner's set-up 5-10 ms)."""
        a = self._lines.get(k)
        if a is None:
            a = self._lines[k] = np.array(self.msg.foe_lines[k].points, dtype=float)
        return a

    # -- nominal planning -------------------------------------------------------------
    def plan(self, request: PlanRequest | int | None = None, bays: tuple[Bay, ...] | None = None
             ) -> Plan | Unreachable:
        """Answer ``request``: the best route (from a node) or connection + route (from a pose).

        The older form ``plan(start_node, bays)`` plans from ``start_node`` (default: the drop-off)
        to one of ``bays`` around the planner's own blocked arcs and excluded bays.
        """
        req = request if isinstance(request, PlanRequest) else PlanRequest(
            request, bays, frozenset(self.blocked), frozenset(self.excluded_bays))
        if isinstance(req.start, Pose):
            return self._connect(req)
        start = self.msg.drop_off_node if req.start is None else req.start
        candidates = self._candidates(req)
        if not candidates:
            return Unreachable("no assigned bay is left", tuple(sorted(req.blocked)))
        dist, pred = dijkstra(self.graph.csr(req.blocked), directed=True, indices=start,
                              return_predecessors=True)
        best: tuple[float, int, Bay] | None = None
        for order, b in enumerate(candidates):
            c = float(dist[b.access_node])
            if math.isfinite(c) and (best is None or (c, order) < (best[0], best[1])):
                best = (c, order, b)
        if best is None:
            names = ", ".join(b.id for b in candidates)
            return Unreachable(f"no assigned bay ({names}) is reachable from node {start}",
                               tuple(sorted(req.blocked)))
        cost, _, bay = best
        nodes = _walk(pred, start, bay.access_node)
        return self._assemble(nodes, bay, cost)

    def _candidates(self, req: PlanRequest) -> tuple[Bay, ...]:
        return tuple(b for b in (req.targets if req.targets is not None else self.msg.bays)
                     if b.id not in req.excluded)

    def plan_or_raise(self, start_node: int | None = None) -> Plan:
        """:meth:`plan`, raising :class:`UnreachableError` instead of returning Unreachable."""
        p = self.plan(start_node)
        if isinstance(p, Unreachable):
            raise UnreachableError(f"vehicle {self.msg.vehicle_id!r}: {p.reason}")
        return p

    def _route_path(self, nodes: list[int]) -> tuple[Path, list[float]]:
        g = self.graph
        if len(nodes) == 1:
            w = self.msg.waypoints[nodes[0]]
            ahead = w.pose.to_world(0.01, 0.0)
            p = Path(np.array([w.x, ahead[0]]), np.array([w.y, ahead[1]]), np.full(2, w.heading), np.zeros(2),
                     np.ones(2), np.array([0.0, 0.01]))
            return p, [0.0]
        parts = [g.arc_path(a, b) for a, b in zip(nodes[:-1], nodes[1:], strict=True)]
        node_s = [0.0]
        for p in parts:
            node_s.append(node_s[-1] + p.length)
        return Path.concatenate(parts), node_s

    def _assemble(self, nodes: list[int], bay: Bay, cost: float, connection: Path | None = None) -> Plan:
        path, node_s = self._route_path(nodes)
        conn_s = 0.0
        if connection is not None and connection.length > 1e-6:
            conn_s = connection.length
            path = Path.concatenate([connection, path])
            node_s = [s + conn_s for s in node_s]
        junctions = []
        g = self.graph
        for i, (a, b) in enumerate(zip(nodes[:-1], nodes[1:], strict=True)):
            arc = g.arc(a, b)
            if not arc.crossing:
                continue
            jn = g.junctions[g.node_junction[a]]
            foes = self._foes.get((a, b), ())
            junctions.append(JunctionCrossing(
                s_entry=node_s[i], s_exit=node_s[i + 1], entry_node=a, exit_node=b, turn=arc.kind,
                stop=self.msg.waypoints[a].stop, four_way=jn.four_way, area=jn.area,
                foes=tuple(self._line(k) for k in foes), foe_box=tuple(self.msg.foe_lines[k].box for k in foes)))
        return Plan(bay=bay, route_nodes=tuple(nodes), node_s=tuple(node_s), cost=float(cost),
                    length=path.length, path=path, junctions=tuple(junctions), connection_s=conn_s)

    # -- global-in-the-loop --------------------------------------------------------------
    def _arcs_at(self, x: float, y: float, radius: float = 6.0) -> tuple[Arc | None, frozenset[Arc]]:
        """The arc closest to (x, y) (m) (None if no arc is within ``radius``) and every arc a jam
        there blocks: those as close as the nearest one within half a lane width (a jam reported
        on the road centreline blocks both lanes)."""
        near = self.graph.arcs_near(x, y, radius)
        if not near:
            return None, frozenset()
        d0 = near[0][0]
        first = (near[0][1].j, near[0][1].k)
        return first, frozenset((arc.j, arc.k) for d, arc in near if d <= d0 + 0.5 * self.msg.lane_width)

    def jam_blocks(self, jam_xy: tuple[float, float], targets: tuple[Bay, ...] | None = None
                   ) -> tuple[frozenset[Arc], frozenset[str]]:
        """Global-in-the-loop without side effects: the arcs a jam at ``jam_xy`` (m) blocks, and the
        ids of the ``targets`` (default: the message's bays) it excludes (a bay whose access node
        is the head of the blocked arc, within 8 m of the jam, sits at the jam)."""
        first, arcs = self._arcs_at(*jam_xy)
        if first is None:
            return arcs, frozenset()
        bays = self.msg.bays if targets is None else targets
        return arcs, frozenset(b.id for b in bays if b.access_node == first[1]
                               and _dist(self.msg.waypoints[b.access_node], jam_xy) < 8.0)

    def block_near(self, x: float, y: float, radius: float = 6.0) -> tuple[int, int] | None:
        """Block the arc closest to (x, y) (m) in the planner (older form); returns it, or None."""
        first, arcs = self._arcs_at(x, y, radius)
        self.blocked |= arcs
        return first

    def replan(self, pose: Pose, jam_xy: tuple[float, float]) -> Plan | Unreachable:
        """Global-in-the-loop: block the arc nearest the jam, re-route, connect from ``pose``.

        ``pose`` is the ego's rear-axle pose. The connection may end at any
        node within ``connection_max_length`` from which a remaining bay is
        reachable; the cost is the manoeuvre (reverse metres and cusps
        penalised) plus the eq.-(1) cost to go. A bay whose access node is at
        the jam is no longer a candidate. When nothing is reachable the
        blocks are undone (the vehicle keeps its route and waits) and
        :class:`Unreachable` is returned.
        """
        arcs, bays = self.jam_blocks(jam_xy)
        res = self.plan(PlanRequest(pose, None, frozenset(self.blocked | arcs), frozenset(self.excluded_bays | bays),
                                    jam_xy))
        if not isinstance(res, Unreachable):
            self.blocked |= arcs
            self.excluded_bays |= bays
        return res

    def connect(self, pose: Pose, avoid_xy: tuple[float, float] | None = None) -> Plan | Unreachable:
        """Best (connection manoeuvre + route) from an arbitrary pose to the remaining bays (older form)."""
        return self._connect(PlanRequest(pose, None, frozenset(self.blocked), frozenset(self.excluded_bays), avoid_xy))

    def _connect(self, req: PlanRequest) -> Plan | Unreachable:
        """Best (connection manoeuvre + route) from the pose ``req.start`` to the remaining targets.

        Long: one search with two candidate families (1. stay on the arc the car is on, 2. a Dubins /
        Reeds–Shepp manoeuvre onto a nearby node) that share the cost-to-go table and the best so far.
        """
        pose = req.start
        assert isinstance(pose, Pose)
        avoid_xy = req.avoid
        candidates = self._candidates(req)
        if not candidates:
            return Unreachable("no assigned bay is left", tuple(sorted(req.blocked)))
        csr = self.graph.csr(req.blocked)
        targets = np.array([b.access_node for b in candidates])
        # cost-to-go from every node to each bay: Dijkstra on the reversed graph
        dist_all, pred_all = dijkstra(csr.T.tocsr(), directed=True, indices=targets, return_predecessors=True)
        best_row = np.argmin(dist_all, axis=0)
        to_go = dist_all[best_row, np.arange(self.graph.n)]
        reachable = np.isfinite(to_go)
        if not reachable.any():
            return Unreachable("no assigned bay is reachable after blocking the jam", tuple(sorted(req.blocked)))
        radius = self.cfg.connection_max_length
        best: tuple[float, int, Path] | None = None
        # 1. keep following the arc the vehicle is on, if its head still leads to a bay
        for _, arc in self.graph.arcs_near(pose.x, pose.y, 0.5 * self.msg.lane_width):
            if (arc.j, arc.k) in req.blocked or not reachable[arc.k]:
                continue
            ap = self.graph.arc_path(arc.j, arc.k)
            i = ap.project(pose.x, pose.y)
            if abs(((ap.heading[i] - pose.theta + np.pi) % (2 * np.pi)) - np.pi) > FOLLOW_ARC_HEADING \
                    or i >= len(ap) - 1:
                continue
            # only an arc the car is really on: a turn arc starting beside it (it had gone straight on
            # into the junction) gave a path 1.5 m off that the MPC never started on
            if math.hypot(ap.x[i] - pose.x, ap.y[i] - pose.y) > FOLLOW_ARC_TOL:
                continue
            rest = Path(ap.x[i:], ap.y[i:], ap.heading[i:], ap.curvature[i:], ap.direction[i:], ap.s[i:] - ap.s[i])
            total = rest.length + float(to_go[arc.k])
            if (best is None or total < best[0]) and self._connection_ok(rest, avoid_xy):
                best = (total, arc.k, rest)
        # 2. a Dubins or Reeds–Shepp manoeuvre onto any node nearby (off-graph metres cost more)
        d = np.hypot(self.graph.xy[:, 0] - pose.x, self.graph.xy[:, 1] - pose.y)
        cand_nodes = np.nonzero(reachable & (d <= radius))[0]
        # manoeuvre arcs wider than r_min leave the MPC steering margin to correct the pose error
        # it has after a stop at a cusp (on an r_min arc it can only fall further behind)
        r = CONNECTION_RADIUS_FACTOR * self.vehicle.r_min
        for m in cand_nodes[np.argsort(d[cand_nodes])]:
            goal = self.msg.waypoints[int(m)].pose
            # a manoeuvre never ends right where a turn begins: from a standstill just short of an
            # r_min arc the car cannot take up the arc's curvature in time (it stalled there);
            # it ends CONNECTION_LEAD metres before such a node and drives straight onto it
            nxt = int(pred_all[best_row[m]][m])
            lead = CONNECTION_LEAD if nxt >= 0 and self.graph.arc(int(m), nxt).kind != "straight" else 0.0
            start_goal = Pose(*goal.to_world(-lead, 0.0), goal.theta) if lead > 0.0 else goal
            for curve in self._connection_curves(pose, start_goal, r):
                if curve.length + lead > radius or _shortest_run(curve) < MIN_RUN:
                    continue
                man = OFF_GRAPH_FACTOR * self._manoeuvre_cost(curve) + lead
                total = man + float(to_go[m])
                if best is not None and total >= best[0]:
                    continue
                path = curve.sample(self.cfg.path_spacing)
                if lead > 0.0:
                    path = Path.concatenate([path, _straight(start_goal, lead, self.cfg.path_spacing)])
                if not self._connection_ok(path, avoid_xy):
                    continue
                best = (total, int(m), path)
        if best is None:
            return Unreachable("no feasible connection manoeuvre onto a route to a remaining bay",
                               tuple(sorted(req.blocked)))
        total, m, conn = best
        row = int(best_row[m])
        nodes = [m]
        pr = pred_all[row]
        while pr[nodes[-1]] >= 0:
            nodes.append(int(pr[nodes[-1]]))
        bay = candidates[row]
        return self._assemble(nodes, bay, total, connection=conn)

    def _connection_curves(self, a: Pose, b: Pose, r: float) -> list[CurvePath]:
        out = [dubins_shortest(a, b, r)]
        out.extend(reeds_shepp_all(a, b, r))
        return out

    @staticmethod
    def _manoeuvre_cost(curve: CurvePath) -> float:
        fwd = sum(s.length for s in curve.segments if s.direction > 0)
        rev = sum(s.length for s in curve.segments if s.direction < 0)
        dirs = [s.direction for s in curve.segments if s.length > 1e-9]
        cusps = sum(1 for p, q in zip(dirs[:-1], dirs[1:], strict=True) if p != q)
        return fwd + REVERSE_FACTOR * rev + CUSP_COST * cusps

    def _connection_ok(self, path: Path, avoid_xy: tuple[float, float] | None) -> bool:
        """The manoeuvre stays on the roads and keeps clear of the jam."""
        if self._road_tree is None:
            self._road_tree = cKDTree(self.graph.road_samples())
        # the whole footprint within the lane band of some lane centreline (either direction)
        v = self.vehicle
        step = max(1, int(0.5 / max(self.cfg.path_spacing, 1e-3)))
        x, y, h = path.x[::step], path.y[::step], path.heading[::step]
        c, s = np.cos(h), np.sin(h)
        pts = [np.column_stack([x, y])]
        for du in (-v.rear_overhang, v.rear_to_front_bumper):
            for dv in (-0.5 * v.width, 0.5 * v.width):
                pts.append(np.column_stack([x + du * c - dv * s, y + du * s + dv * c]))
        if avoid_xy is not None:
            # keep the whole body (front bumper reach) away from the jam (the cheaper test first: the
            # answer is the same, both must pass)
            reach = self.vehicle.rear_to_front_bumper + 2.0
            if np.any(np.hypot(path.x - avoid_xy[0], path.y - avoid_xy[1]) < reach):
                return False
        band = 0.5 * self.msg.lane_width + 0.5
        # the nearest road sample is needed only up to the band: beyond the bound the tree answers inf
        # (> band, as the exact distance is), within it the exact distance (the bound is a hair above
        # the band, so a distance equal to it is still measured)
        dist, _ = self._road_tree.query(np.vstack(pts), distance_upper_bound=band * (1.0 + 1e-9) + 1e-9)
        return not bool(np.any(dist > band))


def _shortest_run(curve: CurvePath) -> float:
    """Length (m) of the shortest stretch driven in one direction, when the curve has a cusp; else inf."""
    runs: list[float] = []
    last = 0
    for seg in curve.segments:
        if seg.length <= 1e-9:
            continue
        if seg.direction != last:
            runs.append(0.0)
            last = seg.direction
        runs[-1] += seg.length
    return min(runs) if len(runs) > 1 else math.inf


def _straight(start: Pose, length: float, spacing: float) -> Path:
    """A forward straight of ``length`` m from ``start``, sampled every ``spacing`` m or closer."""
    n = max(2, int(math.ceil(length / spacing)) + 1)
    s = np.linspace(0.0, length, n)
    c, si = math.cos(start.theta), math.sin(start.theta)
    return Path(start.x + c * s, start.y + si * s, np.full(n, start.theta), np.zeros(n), np.ones(n), s)


def _walk(pred: np.ndarray, start: int, goal: int) -> list[int]:
    nodes = [goal]
    while nodes[-1] != start:
        p = int(pred[nodes[-1]])
        if p < 0:
            raise RuntimeError("broken predecessor chain")
        nodes.append(p)
    return nodes[::-1]


def _dist(w: object, xy: tuple[float, float]) -> float:
    return math.hypot(w.x - xy[0], w.y - xy[1])  # type: ignore[attr-defined]
