"""The waypoint graph: adjacency from the paper's criterion, arc weights of eq. (1).

Paper section III-A: nodes j and k are joined by an arc j → k iff

1. x_k > 0 in the frame with origin at j and x axis along j's heading, and
2. no other node with j's orientation lies between j and k.

Read literally, every node ahead would be joined to j. We interpret the
criterion so that arcs follow lanes and the junction turns a car can drive:

* **Straight arcs.** k has j's orientation (within ``heading_tol_deg``) and lies
  on j's lane line (|y_k| ≤ ``lane_tol``): j → k iff k is the *nearest* such node
  ahead (condition 2 along the lane line). This joins consecutive nodes of a
  lane and, across a junction, a lane end to the straight continuation.
* **Turn arcs.** k's heading differs from j's by ±90° (within tolerance), k lies
  on the matching side (left turn: y_k > 0, right turn: y_k < 0), x_k > 0, the
  distance |jk| ≤ ``max_turn_span``, and no node with j's orientation lies on
  j's lane line between j and k (condition 2: only the last node before a
  junction, its stop line, can turn). Among the candidates of one turn sense,
  the nearest one is the junction exit (the first node after the turn).
  Heading changes of 180° (U-turns) are never arcs.

Weights (eq. 1): W = k1·L + k2·S with L the geometric arc length (m) and S = 1
for a left turn unless both ends lie on the external perimeter, else 0.

Junction crossings (used by the behavioural logic) are the turn arcs and the
straight arcs leaving a node that also has turn arcs; the nodes they join are
clustered into junctions, and each junction's crossing area is the convex hull
of its nodes grown by half a lane width, extended where needed (L corners,
Dubins fallbacks) so that it contains the junction's turn paths.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.infrastructure.v2i import V2IMessage
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.curves import CurvePath, Segment
from avp_sumo.planning.dubins import dubins_shortest
from avp_sumo.planning.path import Path

ArcKind = Literal["straight", "left", "right"]


@dataclass(frozen=True, slots=True)
class Arc:
    """A directed arc j → k with its geometric length (m), kind, and eq.-(1) weight."""

    j: int
    k: int
    kind: ArcKind
    length: float
    weight: float
    crossing: bool  # traverses a junction


@dataclass(frozen=True, eq=False)
class Junction:
    """A junction of the waypoint map: member node ids and crossing-area polygon (m)."""

    nodes: tuple[int, ...]
    area: np.ndarray  # (k, 2), counter-clockwise
    four_way: bool


def turn_curve(a: Pose, b: Pose, r_min: float) -> CurvePath:
    """The junction-turn curve from entry pose ``a`` to exit pose ``b``.

    For a ±90° turn: a straight, a circular arc tangent to both lane lines of
    the largest radius that fits (≥ r_min), and a straight — the path keeps to
    the lane lines and stays inside the quarter box spanned by the two lanes,
    so it never invades the opposite lane. Other geometries fall back to the
    shortest Dubins curve with radius r_min.
    """
    sas = _straight_arc_straight(a, b, r_min)
    if sas is None:
        return dubins_shortest(a, b, r_min)
    segs, r = sas
    return CurvePath(start=a, segments=segs, radius=r, word=f"S{segs[1].kind}S")


def _straight_arc_straight(a: Pose, b: Pose, r_min: float) -> tuple[tuple[Segment, Segment, Segment], float] | None:
    """Segments and radius of the S-arc-S turn from ``a`` to ``b``, or None when it does not apply."""
    u, v = a.to_local(b.x, b.y)
    dth = (b.theta - a.theta + math.pi) % (2 * math.pi) - math.pi
    if abs(abs(dth) - math.pi / 2) < math.radians(3.0) and u > 0 and v * dth > 0:
        r = min(u, abs(v))
        if r >= r_min - 1e-9:
            kind = "L" if dth > 0 else "R"
            return (Segment("S", u - r, 1), Segment(kind, r * abs(dth), 1), Segment("S", abs(v) - r, 1)), r
    return None


def straight_path(a: Pose, b: Pose, spacing: float, direction: int = 1) -> Path:
    """Straight path from a to b, heading fixed at a's heading, samples ≤ spacing apart."""
    d = math.hypot(b.x - a.x, b.y - a.y)
    n = max(2, int(math.ceil(d / spacing)) + 1)
    t = np.linspace(0.0, 1.0, n)
    return Path(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), np.full(n, a.theta), np.zeros(n),
                np.full(n, float(direction)), t * d)


def _sas_length(ax: float, ay: float, ath: float, bx: float, by: float, bth: float, r_min: float) -> float | None:
    """Length (m) of :func:`_straight_arc_straight` from pose a to pose b without building it (same floats)."""
    dx, dy = bx - ax, by - ay
    c, s = math.cos(ath), math.sin(ath)
    u, v = c * dx + s * dy, -s * dx + c * dy
    dth = (bth - ath + math.pi) % (2 * math.pi) - math.pi
    if abs(abs(dth) - math.pi / 2) < math.radians(3.0) and u > 0 and v * dth > 0:
        r = min(u, abs(v))
        if r >= r_min - 1e-9:
            return math.fsum((u - r, r * abs(dth), abs(v) - r))
    return None


_SHARED: dict[tuple[object, ...], WaypointGraph] = {}
_SHARED_MAX = 8


def shared_graph(msg: V2IMessage, vehicle: VehicleConfig, cfg: PlannerConfig) -> WaypointGraph:
    """The waypoint graph of ``msg``'s road network, built once per network in a process.

    Every AVP of a scenario gets the same waypoints (only its bays differ), and the graph depends
    on nothing else (waypoints, 4-way nodes, lane width, r_min, planner configuration): the build
    (≈ 20–80 ms) is done for the first AVP only. Each caller gets its own shallow copy whose
    ``msg`` is its own message; the arcs, arrays and the lazily built arc paths are shared (they
    are pure functions of the network).
    """
    key = (msg.waypoints, msg.four_way, msg.lane_width, vehicle.r_min, cfg)
    g = _SHARED.get(key)
    if g is None:
        if len(_SHARED) >= _SHARED_MAX:
            _SHARED.clear()
        g = _SHARED[key] = WaypointGraph(msg, vehicle, cfg)
    out = copy.copy(g)
    out.msg = msg
    return out


class WaypointGraph:
    """Adjacency, weights and arc geometry of one V2I waypoint map. Built once per vehicle."""

    def __init__(self, msg: V2IMessage, vehicle: VehicleConfig, cfg: PlannerConfig) -> None:
        self.msg = msg
        self.cfg = cfg
        self.r_min = vehicle.r_min
        wps = msg.waypoints
        self.n = len(wps)
        self.xy = np.array([[w.x, w.y] for w in wps], dtype=float).reshape(-1, 2)
        self.heading = np.array([w.heading for w in wps], dtype=float)
        self.perimeter = np.array([w.perimeter for w in wps], dtype=bool)
        self.arcs: list[Arc] = []
        self.arc_index: dict[tuple[int, int], int] = {}
        self._curves: dict[tuple[int, int], CurvePath | None] = {}
        self._paths: dict[tuple[int, int], Path] = {}
        self._build()
        self._weights = np.array([a.weight for a in self.arcs])
        self._rows = np.array([a.j for a in self.arcs], dtype=np.int64)
        self._cols = np.array([a.k for a in self.arcs], dtype=np.int64)
        self.junctions, self.node_junction = self._cluster_junctions()

    # -- construction ------------------------------------------------------------------
    def _build(self) -> None:
        """Arcs from candidate pairs, not one dense n × n matrix (same criterion, same floats).

        Same-orientation pairs come in dense blocks of heading bins at least
        ``heading_tol`` wide (a pair within the tolerance lies in the same or an
        adjacent bin); turn pairs from a k-d tree query within ``max_turn_span``.
        Each pair's u, v, heading difference and distance use the criterion's
        formulas, and ties break towards the lower node id.
        """
        cfg = self.cfg
        n = self.n
        if n == 0:
            return
        tol = math.radians(cfg.heading_tol_deg)
        c, s = np.cos(self.heading), np.sin(self.heading)
        # -- straight arcs: nearest same-orientation node ahead on j's lane line ---------------
        nearest = np.zeros(n, dtype=np.int64)
        nearest_u = np.full(n, np.inf)
        x, y, h = self.xy[:, 0], self.xy[:, 1], self.heading
        for m, nbr in self._heading_blocks(tol):
            # dense block rows m x columns nbr (ascending ids: argmin breaks ties to the lower id)
            dx = x[None, nbr] - x[m, None]
            dy = y[None, nbr] - y[m, None]
            cm, sm = c[m, None], s[m, None]
            u = cm * dx + sm * dy
            v = -sm * dx + cm * dy
            dth = (h[None, nbr] - h[m, None] + np.pi) % (2 * np.pi) - np.pi
            big = np.where((np.abs(dth) < tol) & (np.abs(v) <= cfg.lane_tol) & (u > 1e-6), u, np.inf)
            col = np.argmin(big, axis=1)
            nearest[m] = nbr[col]
            nearest_u[m] = big[np.arange(len(m)), col]
        # -- turn arcs: the nearest junction exit of each sense, before j's next line node ---------
        has_turn = np.zeros(n, dtype=bool)
        turn_arcs: list[tuple[int, int, ArcKind]] = []
        J, K = self._pairs_within(cfg.max_turn_span)
        if len(J):
            u, v, dth = self._local(J, K, c, s)
            dist = np.hypot(self.xy[K, 0] - self.xy[J, 0], self.xy[K, 1] - self.xy[J, 1])
            base = (u > 1e-6) & (dist <= cfg.max_turn_span) & (u < nearest_u[J] - 1e-6)
            for sense, kind in ((1.0, "left"), (-1.0, "right")):
                cand = base & (np.abs(dth - sense * np.pi / 2) < tol) & (sense * v > cfg.lane_tol)
                Jc, Kc, dc = J[cand], K[cand], dist[cand]
                if not len(Jc):
                    continue
                order = np.lexsort((Kc, dc, Jc))
                Js = Jc[order]
                first = order[np.r_[True, Js[1:] != Js[:-1]]]
                for j, k in zip(Jc[first].tolist(), Kc[first].tolist(), strict=True):
                    turn_arcs.append((j, k, kind))  # type: ignore[arg-type]
                    has_turn[j] = True
        for j in np.nonzero(np.isfinite(nearest_u))[0].tolist():
            self._add_arc(j, int(nearest[j]), "straight", float(nearest_u[j]), crossing=bool(has_turn[j]))
        for j, k, kind in turn_arcs:
            self._add_arc(j, k, kind, None, crossing=True)

    def _local(self, J: np.ndarray, K: np.ndarray, c: np.ndarray, s: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_k, y_k) in j's frame (m) and heading of k minus heading of j wrapped to [-pi, pi) per pair."""
        dx = self.xy[K, 0] - self.xy[J, 0]
        dy = self.xy[K, 1] - self.xy[J, 1]
        cj, sj = c[J], s[J]
        u = cj * dx + sj * dy
        v = -sj * dx + cj * dy
        dth = (self.heading[K] - self.heading[J] + np.pi) % (2 * np.pi) - np.pi
        return u, v, dth

    def _heading_blocks(self, tol: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """(rows, columns) id blocks covering every pair (j, k) whose headings may differ by < ``tol``.

        Headings fall into bins at least ``tol`` wide, so such a pair lies in the same
        or an adjacent bin (circularly). Ids ascend in both arrays.
        """
        n = self.n
        nb = int(2 * np.pi / (tol * (1.0 + 1e-6)))
        everyone = np.arange(n)
        if nb < 3:
            return [(everyone, everyone)]
        width = 2 * np.pi / nb  # > tol
        b = np.minimum((np.mod(self.heading, 2 * np.pi) / width).astype(np.int64), nb - 1)
        members = [np.nonzero(b == i)[0] for i in range(nb)]
        out = []
        for i in range(nb):
            if len(members[i]):
                nbr = np.sort(np.concatenate([members[(i - 1) % nb], members[i], members[(i + 1) % nb]]))
                out.append((members[i], nbr))
        return out

    def _pairs_within(self, r: float) -> tuple[np.ndarray, np.ndarray]:
        """All ordered pairs (j, k), j != k, at most r apart (a slight superset; callers filter exactly)."""
        pairs = cKDTree(self.xy).query_pairs(r * (1.0 + 1e-9) + 1e-9, output_type="ndarray")
        if not len(pairs):
            e = np.zeros(0, dtype=np.int64)
            return e, e
        J = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int64)
        K = np.concatenate([pairs[:, 1], pairs[:, 0]]).astype(np.int64)
        return J, K

    def _add_arc(self, j: int, k: int, kind: ArcKind, length: float | None, crossing: bool) -> None:
        curve: CurvePath | None = None
        if kind == "straight":
            assert length is not None
        else:
            # the S-arc-S turn's length is the sum of its segments; the curve is built when first sampled
            wa, wb = self.msg.waypoints[j], self.msg.waypoints[k]
            length = _sas_length(wa.x, wa.y, wa.heading, wb.x, wb.y, wb.heading, self.r_min)
            if length is None:
                curve = dubins_shortest(wa.pose, wb.pose, self.r_min)
                length = curve.length
        left_penalty = 1.0 if kind == "left" and not (self.perimeter[j] and self.perimeter[k]) else 0.0
        w = self.cfg.k1 * length + self.cfg.k2 * left_penalty
        self.arc_index[(j, k)] = len(self.arcs)
        self.arcs.append(Arc(j, k, kind, float(length), float(w), crossing))
        self._curves[(j, k)] = curve

    def _cluster_junctions(self) -> tuple[list[Junction], dict[int, int]]:
        parent = list(range(self.n))

        def find(i: int) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for a in self.arcs:
            if a.crossing:
                parent[find(a.j)] = find(a.k)
        groups: dict[int, list[int]] = {}
        for a in self.arcs:
            if a.crossing:
                for i in (a.j, a.k):
                    groups.setdefault(find(i), [])
        for i in range(self.n):
            r = find(i)
            if r in groups:
                groups[r].append(i)
        four = set(self.msg.four_way)
        junctions: list[Junction] = []
        node_junction: dict[int, int] = {}
        half = 0.5 * self.msg.lane_width
        # a junction's crossing area must contain its turns. An S-arc-S turn lies in the triangle
        # (entry, corner of the two lane lines, exit); where that corner lies inside the nodes' hull
        # (4-way and T junctions) the hull already contains the turn. Elsewhere (L corners, where
        # the hull of the two nodes would cut the turn off, and Dubins fallbacks) the turn's
        # samples join the hull: the area covers the turn's lane band, not the whole corner.
        turns: dict[int, list[Arc]] = {}
        for a in self.arcs:
            if a.kind != "straight":
                turns.setdefault(find(a.j), []).append(a)
        wps = self.msg.waypoints
        for root, members in groups.items():
            members = sorted(set(members))
            pts = self.xy[members]
            hull = _convex_hull(pts) if len(members) >= 3 else None
            more: list[np.ndarray] = []
            for a in turns.get(root, ()):
                wa, wb = wps[a.j], wps[a.k]
                if self._curves.get((a.j, a.k)) is None and hull is not None and len(hull) >= 3:
                    # Pose.to_local / to_world inlined
                    c, s = math.cos(wa.heading), math.sin(wa.heading)
                    ub = c * (wb.x - wa.x) + s * (wb.y - wa.y)
                    if _in_convex(hull, wa.x + c * ub, wa.y + s * ub):
                        continue
                    # not inside: fall through to the samples
                smp = self.arc_path(a.j, a.k)
                more.append(np.column_stack([smp.x, smp.y]))
            if more:
                pts = np.vstack([pts, *more])
            # without extra points, reuse the nodes' hull (what _grown_hull computes first anyway)
            area = _grown_hull(hull, half, hulled=True) if not more and hull is not None and len(members) > 3 \
                else _grown_hull(pts, half)
            for i in members:
                node_junction[i] = len(junctions)
            junctions.append(Junction(tuple(members), area, any(i in four for i in members)))
        return junctions, node_junction

    # -- queries ---------------------------------------------------------------------------
    def csr(self, blocked: frozenset[tuple[int, int]] | set[tuple[int, int]] = frozenset()) -> csr_matrix:
        """Sparse adjacency with eq.-(1) weights; blocked arcs removed."""
        w = self._weights
        keep = np.ones(len(self.arcs), dtype=bool)
        for jk in blocked:
            i = self.arc_index.get(jk)
            if i is not None:
                keep[i] = False
        return csr_matrix((w[keep], (self._rows[keep], self._cols[keep])), shape=(self.n, self.n))

    def arc(self, j: int, k: int) -> Arc:
        return self.arcs[self.arc_index[(j, k)]]

    def arc_path(self, j: int, k: int) -> Path:
        """The sampled geometric path of arc j → k (cached)."""
        key = (j, k)
        p = self._paths.get(key)
        if p is None:
            a, b = self.msg.waypoints[j].pose, self.msg.waypoints[k].pose
            if self.arcs[self.arc_index[key]].kind == "straight":
                p = straight_path(a, b, self.cfg.path_spacing)
            else:
                curve = self._curves[key]
                if curve is None:
                    curve = self._curves[key] = turn_curve(a, b, self.r_min)
                p = curve.sample(self.cfg.path_spacing)
            self._paths[key] = p
        return p

    def arcs_near(self, x: float, y: float, radius: float) -> list[tuple[float, Arc]]:
        """Arcs whose geometry passes within ``radius`` m of (x, y), nearest first."""
        out = []
        for a in self.arcs:
            pa, pb = self.xy[a.j], self.xy[a.k]
            # cheap reject by the bounding box of the two nodes (turns stay inside it)
            if not (min(pa[0], pb[0]) - radius <= x <= max(pa[0], pb[0]) + radius
                    and min(pa[1], pb[1]) - radius <= y <= max(pa[1], pb[1]) + radius):
                continue
            p = self.arc_path(a.j, a.k)
            d = float(np.min(np.hypot(p.x - x, p.y - y)))
            if d <= radius:
                out.append((d, a))
        out.sort(key=lambda t: (t[0], t[1].j, t[1].k))
        return out

    def road_samples(self) -> np.ndarray:
        """(M, 2) points sampled along every arc: the drivable lane centrelines."""
        pts = [np.column_stack([self.arc_path(a.j, a.k).x, self.arc_path(a.j, a.k).y]) for a in self.arcs]
        return np.vstack(pts) if pts else np.zeros((0, 2))


def _in_convex(hull: np.ndarray, x: float, y: float, eps: float = 1e-9) -> bool:
    """Whether (x, y) lies inside or on the counter-clockwise convex polygon ``hull``."""
    h = hull.tolist()
    for (x0, y0), (x1, y1) in zip(h, h[1:] + h[:1], strict=True):
        if (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0) < -eps:
            return False
    return True


def _grown_hull(pts: np.ndarray, grow: float, hulled: bool = False) -> np.ndarray:
    """Convex hull of points, each grown into a square of half-side ``grow`` (CCW polygon).

    ``hulled``: ``pts`` is already ``_convex_hull`` of the points.
    """
    offs = np.array([[grow, grow], [-grow, grow], [-grow, -grow], [grow, -grow]])
    # only the points' hull vertices can contribute vertices to the grown hull (Minkowski sum)
    if len(pts) > 3 and not hulled:
        pts = _convex_hull(pts)
    cloud = (pts[:, None, :] + offs[None, :, :]).reshape(-1, 2)
    return _convex_hull(cloud)


def _convex_hull(p: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain; returns the hull counter-clockwise."""
    pts = sorted(set(map(tuple, np.round(p, 9).tolist())))  # python floats: fast, same arithmetic
    if len(pts) <= 2:
        return np.array(pts, dtype=float)

    # monotone chain with the cross product (a - o) x (b - o) inlined (hot loop)
    lower: list[tuple[float, float]] = []
    for q in pts:
        while len(lower) >= 2 and ((lower[-1][0] - lower[-2][0]) * (q[1] - lower[-2][1])
                                   - (lower[-1][1] - lower[-2][1]) * (q[0] - lower[-2][0])) <= 0:
            lower.pop()
        lower.append(q)
    upper: list[tuple[float, float]] = []
    for q in reversed(pts):
        while len(upper) >= 2 and ((upper[-1][0] - upper[-2][0]) * (q[1] - upper[-2][1])
                                   - (upper[-1][1] - upper[-2][1]) * (q[0] - upper[-2][0])) <= 0:
            upper.pop()
        upper.append(q)
    return np.array(lower[:-1] + upper[:-1], dtype=float)
