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
  Heading changes of 180° (U-turns) are never arcs of the criterion (successor
  mode: SUMO's turnaround connections, below). A turn the S-arc-S curve
  below cannot make takes the shortest Dubins curve at r_min only when that is
  no loop and stays inside the message's drivable area (if it has one); else
  there is no arc and the turn is listed in ``infeasible``.

Weights (eq. 1): W = k1·L + k2·S with L the geometric arc length (m) and S = 1
for a left turn (a right turn in a left-hand net: the turn across oncoming
traffic) unless both ends lie on the external perimeter, else 0.

**Successor mode** (any SUMO net; docs/global_planner.md, "Any SUMO lot"). When
the message lists each waypoint's successors (SUMO's lanes, connections and
permitted lane changes), those are the candidate arcs and the criterion decides
only their kind and geometry: a successor with j's orientation on j's lane line
is a straight arc along the lane; one with j's orientation beside it is a lane
change (kept only to the nearest such node whose S-curve curves within 1/r_min);
a chain through ``internal`` nodes is a junction connection, a turn when its
heading changes by ``TURN_MIN_DEG`` or more. A connection follows SUMO's
internal lane (a smooth curve through its samples) where that curves within
1/r_min; a ±90° turn with room for it keeps the S-arc-S curve below; tighter
turns take the shortest Dubins curve at r_min whose footprint stays inside the
message's drivable area (the junction's full area), and otherwise there is no
arc.

**U-turn arcs** (successor mode). A successor the message marks as a turnaround
(``Waypoint.turnarounds``: SUMO's connections of direction ``t``, at a dead end or a
junction of a two-way road) is no turn of the above: its geometry is a U-turn at
r_min made by :func:`avp_sumo.planning.uturn.multi_point_turn` — one forward sweep
where the area allows, else a multi-point turn (forward at full lock towards the far
edge, reverse at the opposite lock, …, a forward Dubins join onto the return lane),
with the whole footprint inside the drivable area shrunk by ``TRACKING_MARGIN``. It
begins on j's straight lane line up to ``UTURN_REACH`` before the lane end and ends on
k's; the arc runs from the node at or before its start to the first node at or after
its end (straight lead and trail). Weight: k1·(L + UTURN_PENALTY + UTURN_CUSP_PENALTY
· cusps) + k2·S (20 m and 10 m per cusp: Dijkstra takes a loop round a block when it
is at most that much longer; S = 1 for a left U-turn in a right-hand net, a right one
in a left-hand net). No fit (a 6.4 m road with this car's r_min of 5.9 m), or no
drivable area: no arc, the turnaround is listed in ``infeasible``. U-turn arcs are no
junction crossings; ``uturns`` maps each to its number of cusps.

Junction crossings (used by the behavioural logic) are the turn arcs and the
straight arcs leaving a node that also has turn arcs; the nodes they join are
clustered into junctions, and each junction's crossing area is the convex hull
of its nodes grown by half a lane width, extended where needed (L corners,
Dubins fallbacks) so that it contains the junction's turn paths.
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Literal

import numpy as np
import shapely
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.infrastructure.v2i import V2IMessage
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.curves import CurvePath, Segment
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.dubins import dubins_all, dubins_shortest
from avp_sumo.planning.path import Path
from avp_sumo.planning.uturn import cusp_count, multi_point_turn

ArcKind = Literal["straight", "left", "right", "change"]
TURN_MIN_DEG = 30.0  # a junction connection turning less than this is "straight" (successor mode)
CURVATURE_TOL = 1.03  # an arc may curve up to this multiple of 1/r_min (sampling of SUMO's shapes)
WIDE_OFFSETS = (0.0, 0.4, 0.8, 1.2, 1.6)  # m: a tight turn may swing this far to its outside (wide turn)
APPROACH_REACH = 12.5  # m: a turn too tight from the lane end may begin this far before it (and end after)
MAX_DETOUR = 2.0  # a fallback turn longer than this multiple of SUMO's internal lane is no turn but a loop
SWEEP_SAGITTA = 0.01  # m: how far a footprint corner may stray between two checked poses of a turn's arc
TRACKING_MARGIN = 0.15  # m: a tight turn's footprint keeps this from the area's edge where it can (MPC tracking)
MARGIN_SEARCH = 10.0  # m: how much longer a lead than the first feasible one's is searched for that margin
UTURN_REACH = 14.0  # m: a U-turn may begin this far before the lane end (along its straight lane line)
UTURN_STARTS = (0.0, 3.0, 8.0)  # m behind the first start inside the area: the U-turn starts tried
UTURN_PENALTY = 20.0  # m-equivalent a U-turn costs (k1 units): a loop round a block up to this much longer wins
UTURN_CUSP_PENALTY = 10.0  # m-equivalent per cusp of a U-turn's multi-point turn (k1 units)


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
    shortest Dubins curve with radius r_min, which may be a loop: the graph uses
    it only when it is not (:meth:`WaypointGraph._criterion_turn`).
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


def hermite_path(poses: list[Pose], spacing: float) -> Path:
    """A smooth forward path through the poses: cubic Hermite pieces, tangents along each pose's heading.

    Each piece's tangent length is its chord, so a piece between two poses on one
    straight line is that segment. Heading and curvature come from the curve's
    derivatives; samples at most ``spacing`` m apart.
    """
    xs, ys, hs, ks = [], [], [], []
    for i, (a, b) in enumerate(zip(poses[:-1], poses[1:], strict=True)):
        d = math.hypot(b.x - a.x, b.y - a.y)
        n = max(2, int(math.ceil(d / spacing)) + 1)
        t = np.linspace(0.0, 1.0, n)[(1 if i else 0):]
        m0 = d * np.array([math.cos(a.theta), math.sin(a.theta)])
        m1 = d * np.array([math.cos(b.theta), math.sin(b.theta)])
        p0, p1 = np.array([a.x, a.y]), np.array([b.x, b.y])
        t2, t3 = t * t, t * t * t
        h00, h10, h01, h11 = 2 * t3 - 3 * t2 + 1, t3 - 2 * t2 + t, -2 * t3 + 3 * t2, t3 - t2
        pos = np.outer(h00, p0) + np.outer(h10, m0) + np.outer(h01, p1) + np.outer(h11, m1)
        d1 = (np.outer(6 * t2 - 6 * t, p0) + np.outer(3 * t2 - 4 * t + 1, m0) + np.outer(-6 * t2 + 6 * t, p1)
              + np.outer(3 * t2 - 2 * t, m1))
        d2 = (np.outer(12 * t - 6, p0) + np.outer(6 * t - 4, m0) + np.outer(-12 * t + 6, p1) + np.outer(6 * t - 2, m1))
        speed = np.maximum(np.hypot(d1[:, 0], d1[:, 1]), 1e-12)
        xs.append(pos[:, 0]); ys.append(pos[:, 1])  # noqa: E702
        hs.append(np.arctan2(d1[:, 1], d1[:, 0]))
        ks.append((d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / speed ** 3)
    x, y = np.concatenate(xs), np.concatenate(ys)
    h = np.unwrap(np.concatenate(hs))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    return Path(x, y, h, np.concatenate(ks), np.ones(len(x)), s)


def hermite_end_curvature(a: Pose, b: Pose) -> float:
    """max |curvature| (1/m) at the two ends of the Hermite piece a → b of :func:`hermite_path` (tangents of the
    chord's length d): 6 (h_a × Δ) / d² − 2 sin Δθ / d at a, −6 (h_b × Δ) / d² − 2 sin Δθ / d at b. Both
    ends are samples of the path, so a piece whose end curvature exceeds a limit has a sample beyond it."""
    dx, dy = b.x - a.x, b.y - a.y
    d2 = dx * dx + dy * dy
    if d2 < 1e-12:
        return math.inf
    d = math.sqrt(d2)
    ca, sa, cb, sb = math.cos(a.theta), math.sin(a.theta), math.cos(b.theta), math.sin(b.theta)
    turn = 2.0 * (ca * sb - sa * cb) / d
    return max(abs(6.0 * (ca * dy - sa * dx) / d2 - turn), abs(-6.0 * (cb * dy - sb * dx) / d2 - turn))


def wide_turn(a: Pose, b: Pose, r: float, delta: float, spacing: float) -> Path | None:
    """A turn from lane pose ``a`` to lane pose ``b`` that swings ``delta`` m to its outside.

    Both lane lines are shifted by ``delta`` away from the turn's centre; the path
    shifts onto the entry line (a Hermite S-curve), follows the circular arc of
    radius ``r`` tangent to both shifted lines, and shifts back onto the exit lane
    line. None when the lines do not meet ahead of a and behind b with room for
    the shifts (each at least sqrt(6·delta·r) long, so that it curves within 1/r).
    """
    phi = (b.theta - a.theta + math.pi) % (2 * math.pi) - math.pi
    if abs(phi) < math.radians(5.0) or abs(phi) > math.radians(175.0):
        return None
    side = 1.0 if phi > 0 else -1.0  # +1: left turn, the outside is to the right
    ua = np.array([math.cos(a.theta), math.sin(a.theta)])
    ub = np.array([math.cos(b.theta), math.sin(b.theta)])
    na = side * np.array([-ua[1], ua[0]])  # towards the turn's centre
    nb = side * np.array([-ub[1], ub[0]])
    pa = np.array([a.x, a.y]) - delta * na
    pb = np.array([b.x, b.y]) - delta * nb
    # intersection X = pa + s·ua = pb + t·ub
    m = np.column_stack([ua, -ub])
    det = float(np.linalg.det(m))
    if abs(det) < 1e-9:
        return None
    sa, tb = np.linalg.solve(m, pb - pa)
    tang = r * math.tan(0.5 * abs(phi))
    d_in, d_out = sa - tang, -tb - tang  # room before the arc on the entry line, after it on the exit line
    need = math.sqrt(6.0 * delta * r) * 1.05 if delta > 0 else 0.0
    if d_in < need - 1e-9 or d_out < need - 1e-9:
        return None
    t1 = pa + (sa - tang) * ua
    t2 = pb + (tb + tang) * ub
    parts = []
    if d_in > 1e-6:
        parts.append(hermite_path([a, Pose(float(t1[0]), float(t1[1]), a.theta)], spacing))
    arc = CurvePath(start=Pose(float(t1[0]), float(t1[1]), a.theta),
                    segments=(Segment("L" if side > 0 else "R", r * abs(phi), 1),), radius=r, word="wide")
    parts.append(arc.sample(spacing))
    if d_out > 1e-6:
        parts.append(hermite_path([Pose(float(t2[0]), float(t2[1]), b.theta), b], spacing))
    path = Path.concatenate(parts)
    if math.hypot(path.x[-1] - b.x, path.y[-1] - b.y) > 1e-3:
        return None
    return path


def _sas_poses(a: np.ndarray, b: np.ndarray, vehicle: VehicleConfig) -> tuple[np.ndarray, np.ndarray]:
    """Poses along the S-arc-S turns from poses ``a`` to ``b`` ((T, 3) arrays of x, y, heading; each turn
    one the S-arc-S curve applies to): per turn its two ends and at least 5 poses on its arc, dense
    enough that the car's outermost corner strays at most ``SWEEP_SAGITTA`` from the chord between two
    of them. Returns the (N, 3) poses and the index of each turn's first pose.

    Why dense: with poses 22.5° apart the outer front corner (11 m from the centre of an 8.5 m arc)
    strays 21 cm between them, and left a T junction's far kerb by 6 cm unseen (a netgenerate grid
    with 3 m lanes). The straights run along the two lane lines: their ends suffice.
    """
    ax, ay, ath = a[:, 0], a[:, 1], a[:, 2]
    ca, sa = np.cos(ath), np.sin(ath)
    dx, dy = b[:, 0] - ax, b[:, 1] - ay
    u, v = ca * dx + sa * dy, -sa * dx + ca * dy
    dth = (b[:, 2] - ath + np.pi) % (2 * np.pi) - np.pi
    r = np.minimum(u, np.abs(v))
    sign = np.where(dth > 0, 1.0, -1.0)
    cx = ax + (u - r) * ca - sign * r * sa  # the arc's centre
    cy = ay + (u - r) * sa + sign * r * ca
    rho = np.hypot(r + 0.5 * vehicle.width, vehicle.rear_to_front_bumper)  # the outer front corner's radius
    step = 2.0 * np.arccos(np.clip(1.0 - SWEEP_SAGITTA / rho, -1.0, 1.0))  # rad: sagitta rho·(1 − cos(step/2))
    n_arc = np.maximum(5, np.ceil(np.abs(dth) / step).astype(np.int64) + 1)
    counts = n_arc + 2
    first = np.r_[0, np.cumsum(counts)[:-1]]
    turn = np.repeat(np.arange(len(a)), counts)
    i = np.arange(int(counts.sum())) - first[turn]
    f = np.clip((i - 1) / (n_arc[turn] - 1), 0.0, 1.0)
    th = ath[turn] + f * dth[turn]
    out = np.column_stack([cx[turn] + sign[turn] * r[turn] * np.sin(th), cy[turn] - sign[turn] * r[turn] * np.cos(th),
                           th])
    ends = np.r_[first, first + counts - 1]
    out[ends] = np.vstack([a, b])
    return out, first


def hermite_len(wps: tuple, j: int, k: int, via: tuple[int, ...]) -> float:
    """Length (m) of the polyline j → via → k (a cheap bound for SUMO's own connection)."""
    pts = [wps[j], *(wps[i] for i in via), wps[k]]
    return float(sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(pts[:-1], pts[1:], strict=True)))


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


class _NetworkKey:
    """A graph-cache key whose hash is computed once (hashing thousands of waypoints is ~1 ms)."""

    __slots__ = ("key", "_hash")

    def __init__(self, key: tuple[object, ...]) -> None:
        self.key = key
        self._hash = hash(key)

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _NetworkKey) and self._hash == other._hash and self.key == other.key


_SHARED: dict[_NetworkKey, WaypointGraph] = {}
_SHARED_MAX = 8


def shared_graph(msg: V2IMessage, vehicle: VehicleConfig, cfg: PlannerConfig) -> WaypointGraph:
    """The waypoint graph of ``msg``'s road network, built once per network in a process.

    Every AVP of a scenario gets the same waypoints (only its bays differ), and the graph depends
    on nothing else (waypoints, 4-way nodes, lane width, r_min, planner configuration): the build
    (≈ 20–80 ms) is done for the first AVP only. Each caller gets its own shallow copy whose
    ``msg`` is its own message; the arcs, arrays and the lazily built arc paths are shared (they
    are pure functions of the network).
    """
    key = _NetworkKey((msg.waypoints, msg.four_way, msg.lane_width, vehicle.r_min, cfg))
    g = _SHARED.get(key)
    if g is None:
        if len(_SHARED) >= _SHARED_MAX:
            _SHARED.clear()
        g = _SHARED[key] = WaypointGraph(msg, vehicle, cfg)
    out = copy.copy(g)
    out.msg = msg
    return out


class WaypointGraph:
    """Adjacency, weights and arc geometry of one V2I waypoint map. Built once per vehicle.

    Long class: building the arcs and querying them share the graph's arrays; :meth:`_build_from_successors` says
    why it is one pass.
    """

    def __init__(self, msg: V2IMessage, vehicle: VehicleConfig, cfg: PlannerConfig) -> None:
        self.msg = msg
        self.cfg = cfg
        self.r_min = vehicle.r_min
        wps = msg.waypoints
        self.n = len(wps)
        # arrays without a list per node (thousands of small lists made the cyclic GC scan the caller's heap)
        self.xy = np.column_stack([np.fromiter((w.x for w in wps), float, self.n),
                                   np.fromiter((w.y for w in wps), float, self.n)]).reshape(-1, 2)
        self.heading = np.fromiter((w.heading for w in wps), float, self.n)
        self.perimeter = np.fromiter((w.perimeter for w in wps), bool, self.n)
        self.arcs: list[Arc] = []
        self.arc_index: dict[tuple[int, int], int] = {}
        self._curves: dict[tuple[int, int], CurvePath | None] = {}
        self._paths: dict[tuple[int, int], Path] = {}
        self._fixed: set[tuple[int, int]] = set()  # arcs whose geometry was built with the graph
        self.infeasible: list[tuple[int, int, str]] = []  # (j, k, kind): turns no curve can drive, no arc
        self.infeasible_uturns: set[tuple[int, int]] = set()  # those of them that are SUMO turnarounds
        self.uturns: dict[tuple[int, int], int] = {}  # U-turn arcs (SUMO turnarounds) and their cusps
        self._drivable: DrivableArea | None | bool = False  # built on first use
        self._eroded: DrivableArea | None | bool = False  # the drivable area shrunk by TRACKING_MARGIN, idem
        self._vehicle = vehicle
        self.penalised: ArcKind = "right" if msg.lefthand else "left"
        if any(w.successors for w in msg.waypoints):
            self._build_from_successors()
        else:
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
        # a turn the S-arc-S curve cannot make (tighter than r_min) takes the shortest Dubins curve only
        # when that is a turn, not a loop off the road: else there is no arc (issue 13)
        kept: list[tuple[int, int, ArcKind, CurvePath | None]] = []
        for j, k, kind in turn_arcs:
            ok, curve = self._criterion_turn(j, k)
            if ok:
                kept.append((j, k, kind, curve))
            else:
                has_turn[j] = False
                self.infeasible.append((j, k, kind))
        for j, _k, _kind, _c in kept:
            has_turn[j] = True  # j may keep its other turn
        for j in np.nonzero(np.isfinite(nearest_u))[0].tolist():
            self._add_arc(j, int(nearest[j]), "straight", float(nearest_u[j]), crossing=bool(has_turn[j]))
        for j, k, kind, curve in kept:
            self._add_arc(j, k, kind, None, crossing=True, curve=curve)

    def _criterion_turn(self, j: int, k: int) -> tuple[bool, CurvePath | None]:
        """Whether the criterion's turn j → k has a curve, and the Dubins fallback's curve (None: S-arc-S).

        Where the S-arc-S turn does not apply, the shortest Dubins curve at r_min is kept only if it
        is no loop (at most MAX_DETOUR times u + |v|, the longest convex turn between the two lane
        lines) and, when the message has a drivable area, keeps the footprint inside it.
        """
        wa, wb = self.msg.waypoints[j], self.msg.waypoints[k]
        if _sas_length(wa.x, wa.y, wa.heading, wb.x, wb.y, wb.heading, self.r_min) is not None:
            return True, None
        curve = dubins_shortest(wa.pose, wb.pose, self.r_min)
        u, v = wa.pose.to_local(wb.x, wb.y)
        if curve.length > MAX_DETOUR * (abs(u) + abs(v)):
            return False, None
        if self.drivable is not None and not self.drivable.contains_path(curve.sample(self.cfg.path_spacing),
                                                                         self._vehicle):
            return False, None
        return True, curve

    @property
    def drivable(self) -> DrivableArea | None:
        """The message's drivable area (None when it has none), built on first use."""
        if self._drivable is False:
            self._drivable = DrivableArea.from_message(self.msg)
        return self._drivable  # type: ignore[return-value]

    def _build_from_successors(self) -> None:
        """Arcs from the message's successor lists (see the module docstring).

        One pass on purpose: it sorts every successor into straight arcs, turns and lane changes, then checks each
        kind in one vectorised call.
        """
        wps = self.msg.waypoints
        cfg = self.cfg
        tol = math.radians(cfg.heading_tol_deg)
        internal = [w.internal for w in wps]
        straight: list[tuple[int, int, float, tuple[int, ...]]] = []
        turns: list[tuple[int, int, ArcKind, tuple[int, ...]]] = []
        changes: dict[tuple[int, int], list[tuple[float, int]]] = {}
        uturns: list[tuple[int, int, tuple[int, ...]]] = []
        for j, wj in enumerate(wps):
            if internal[j]:
                continue
            for first in wj.successors:
                is_uturn = first in wj.turnarounds
                via: list[int] = []
                k = first
                while internal[k] and len(via) < 1000:
                    via.append(k)
                    if not wps[k].successors:
                        break
                    k = wps[k].successors[0]
                if internal[k] or k == j:
                    continue  # a dead internal chain or a loop onto itself
                if is_uturn:  # SUMO's turnaround: a U-turn arc (_add_uturns), never a turn of its own
                    uturns.append((j, k, tuple(via)))
                    continue
                wk = wps[k]
                c, s_ = math.cos(wj.heading), math.sin(wj.heading)
                u = c * (wk.x - wj.x) + s_ * (wk.y - wj.y)
                v = -s_ * (wk.x - wj.x) + c * (wk.y - wj.y)
                dth = (wk.heading - wj.heading + math.pi) % (2 * math.pi) - math.pi
                if not via and abs(dth) < tol and abs(v) <= cfg.lane_tol and u > 1e-6:
                    straight.append((j, k, u, ()))
                elif not via and abs(dth) < tol and u > 1e-6:
                    changes.setdefault((j, 1 if v > 0 else -1), []).append((u, k))
                elif abs(dth) < math.radians(TURN_MIN_DEG):
                    straight.append((j, k, -1.0, tuple(via)))
                else:
                    turns.append((j, k, "left" if dth > 0 else "right", tuple(via)))
        has_turn = np.zeros(self.n, dtype=bool)
        for j, _k, _kind, _via in turns:
            has_turn[j] = True
        # a junction's entry node (one with turns) is usable only with the whole car on the road there:
        # its front reaches into the junction
        entry_ok = np.ones(self.n, dtype=bool)
        if self.drivable is not None and has_turn.any():
            ent = np.nonzero(has_turn)[0]
            entry_ok[ent] = self.drivable.contains_each_fast(self.xy[ent, 0], self.xy[ent, 1], self.heading[ent],
                                                             self._vehicle)
        for j, k, u, via in straight:
            if not entry_ok[j]:
                continue
            dth = (wps[k].heading - wps[j].heading + math.pi) % (2 * math.pi) - math.pi
            if u > 0 and not via and abs(dth) < math.radians(0.5):
                # on one straight lane line: the criterion's straight arc, length along j's heading
                self._add_arc(j, k, "straight", u, crossing=bool(has_turn[j]))
                continue
            path = self._follow(j, k, via)
            if path is not None:
                self._add_fixed(j, k, "straight", path, crossing=bool(has_turn[j]))
        limit = CURVATURE_TOL / self.r_min * (1.0 + 1e-6)
        for (j, _side), cands in changes.items():
            for _u, k in sorted(cands):
                if hermite_end_curvature(wps[j].pose, wps[k].pose) > limit:
                    continue  # too short a change: its curve's ends already curve beyond 1/r_min (no sampling)
                path = hermite_path([wps[j].pose, wps[k].pose], cfg.path_spacing)
                if self._feasible(path):
                    self._add_fixed(j, k, "change", path, crossing=False)
                    break
        pred: dict[int, int] = {}
        nxt: dict[int, int] = {}
        for j, k, u, via in straight:
            if not via and u > 0:
                pred.setdefault(k, j)
                nxt.setdefault(j, k)
        # the S-arc-S turn of the criterion stays in its quarter box of the lanes; what may stick out is the
        # car's body (its front at the lane end, its outer corners on the arc): all such turns in one call
        sas_len = [_sas_length(wps[j].x, wps[j].y, wps[j].heading, wps[k].x, wps[k].y, wps[k].heading, self.r_min)
                   for j, k, _kind, _via in turns]
        sas = [ln is not None for ln in sas_len]
        start_ok = entry_ok[np.array([t[0] for t in turns], dtype=np.int64)] if turns else np.ones(0, dtype=bool)
        sas_ok = np.ones(len(turns), dtype=bool)
        if self.drivable is not None and turns:
            idx = [i for i, ok in enumerate(sas) if ok]
            if idx:
                ends = np.array([(turns[i][0], turns[i][1]) for i in idx], dtype=np.int64)
                pose = np.column_stack([self.xy, self.heading])
                poses, first = _sas_poses(pose[ends[:, 0]], pose[ends[:, 1]], self._vehicle)
                # each turn's first pose is its entry node's, checked as entry_ok (start_ok); its last is its exit
                # node's, shared by the turns into that node: each checked once
                last = np.r_[first[1:], len(poses)] - 1
                inner = np.ones(len(poses), dtype=bool)
                inner[first] = inner[last] = False
                exits, exit_of = np.unique(ends[:, 1], return_inverse=True)
                pi = poses[inner]
                ok = self.drivable.contains_each_fast(pi[:, 0], pi[:, 1], pi[:, 2], self._vehicle)
                ok_exit = self.drivable.contains_each_fast(self.xy[exits, 0], self.xy[exits, 1],
                                                           self.heading[exits], self._vehicle)
                # without the ends, turn t's interior poses start at first[t] - 2 t
                sas_ok[idx] = np.logical_and.reduceat(ok, first - 2 * np.arange(len(first))) & ok_exit[exit_of]
        for t, (j, k, kind, via) in enumerate(turns):
            if sas[t] and start_ok[t] and sas_ok[t]:
                self._add_arc(j, k, kind, sas_len[t], crossing=True)  # the S-arc-S turn of the criterion
                continue
            path = self._follow(j, k, via) if start_ok[t] else None
            if path is not None:
                self._add_fixed(j, k, kind, path, crossing=True)
                continue
            # tighter than r_min: begin the turn earlier / end it later on the straight approach nodes. The first
            # geometry (shortest lead; wide turns, then Dubins) whose footprint keeps TRACKING_MARGIN from the
            # edge of the drivable area; else the first one inside it, as before (a turn at r_min tangent to the
            # lane lines kept 2 cm at a 108° corner and the tracked car left it by 4 cm)
            back, fwd = self._chain(j, pred, APPROACH_REACH), self._chain(k, nxt, APPROACH_REACH)
            found = fallback = None
            fallback_lead = 0.0
            for lead, p, q in sorted((a + b, p, q) for a, p in back for b, q in fwd if (p, q) != (j, k)):
                if fallback is not None and lead > fallback_lead + MARGIN_SEARCH:
                    break
                for path in self._tight_turns(wps[p].pose, wps[q].pose,
                                              MAX_DETOUR * (hermite_len(wps, j, k, via) + lead)):
                    if self._clear(path):
                        found = (p, q, path)
                        break
                    if fallback is None:
                        fallback, fallback_lead = (p, q, path), lead
                if found is not None:
                    break
            found = found or fallback
            if found is not None:
                p, q, path = found
                self._add_fixed(p, q, kind, path, crossing=True)
                has_turn[p] = True
            else:
                self.infeasible.append((j, k, kind))
        if uturns:
            self._add_uturns(uturns, pred, nxt)

    def _add_uturns(self, uturns: list[tuple[int, int, tuple[int, ...]]], pred: dict[int, int],
                    nxt: dict[int, int]) -> None:
        """U-turn arcs for SUMO's turnaround connections j → k (see the module docstring).

        The turn begins ``d`` m before the lane end j, along j's straight lane line: d = d0 + UTURN_STARTS
        (d0 the first 0.5 m step back whose footprint is inside, d ≤ UTURN_REACH = 14 m; the first start whose
        manoeuvre fits) and is :func:`~avp_sumo.planning.uturn.multi_point_turn`
        at r_min with the footprint inside the drivable area shrunk by TRACKING_MARGIN; the arc runs from
        the node p at or before the start (a straight lead) to the first node q on k's straight lane line
        at or beyond the manoeuvre's end (a straight after it). Its weight: k1·(L + UTURN_PENALTY +
        UTURN_CUSP_PENALTY·cusps) + k2·S, with S = 1 for the U-turn across the opposite lane (left in a
        right-hand net, right in a left-hand one) unless both ends lie on the perimeter. No fit, or no
        drivable area to check it against: no arc, (j, k, kind) in ``infeasible``.
        """
        wps = self.msg.waypoints
        for j, k, _via in uturns:
            wj, wk = wps[j], wps[k]
            _u, v = wj.pose.to_local(wk.x, wk.y)
            sense = 1 if v > 0 else -1
            kind: ArcKind = "left" if sense > 0 else "right"
            found = None if self.drivable is None else self._uturn(j, k, sense, pred, nxt)
            if found is None:
                self.infeasible.append((j, k, kind))
                self.infeasible_uturns.add((j, k))
                continue
            p, q, path, cusps = found
            penalty = 1.0 if kind == self.penalised and not (self.perimeter[p] and self.perimeter[q]) else 0.0
            w = self.cfg.k1 * (path.length + UTURN_PENALTY + UTURN_CUSP_PENALTY * cusps) + self.cfg.k2 * penalty
            self.arc_index[(p, q)] = len(self.arcs)
            # no junction crossing: its lead and trail would merge nodes far apart into one junction whose area
            # (and precedence manoeuvre) covers them; the multi-point turn stops at each cusp anyway
            self.arcs.append(Arc(p, q, kind, float(path.length), float(w), False))
            self._curves[(p, q)] = None
            self._paths[(p, q)] = path
            self._fixed.add((p, q))
            self.uturns[(p, q)] = cusps

    def _line_nodes(self, start: int, step: dict[int, int], sign: float, reach: float) -> list[tuple[float, int]]:
        """(signed distance m along ``start``'s heading, node) of the nodes on its straight lane line, walking
        ``step`` (pred: sign −1, behind; nxt: +1, ahead) up to ``reach`` m."""
        out = [(0.0, start)]
        w0 = self.msg.waypoints[start]
        node = start
        while node in step and len(out) < 64:
            node = step[node]
            w = self.msg.waypoints[node]
            u, v = w0.pose.to_local(w.x, w.y)
            dth = abs((w.heading - w0.heading + math.pi) % (2 * math.pi) - math.pi)
            if abs(v) > 0.05 or dth > math.radians(0.5) or sign * u < out[-1][0] * sign - 1e-9 or abs(u) > reach:
                break
            out.append((u, node))
        return out

    def _uturn(self, j: int, k: int, sense: int, pred: dict[int, int], nxt: dict[int, int]
               ) -> tuple[int, int, Path, int] | None:
        """(p, q, path, cusps) of the U-turn arc replacing the turnaround j → k, or None (:meth:`_add_uturns`)."""
        wps = self.msg.waypoints
        # the area near the turn only, shrunk by the margin (eroding a whole lot's area cost 20 ms): the box holds
        # every start and any manoeuvre from it (a cut edge only makes the check stricter)
        reach = UTURN_REACH + 2.0 * self.r_min + self._vehicle.length + 2.0
        x0, y0 = wps[j].x, wps[j].y
        area = DrivableArea(shapely.buffer(shapely.clip_by_rect(self.drivable.geom,  # type: ignore[union-attr]
                                                                x0 - reach, y0 - reach, x0 + reach, y0 + reach),
                                           -TRACKING_MARGIN))

        def ok(x: np.ndarray, y: np.ndarray, h: np.ndarray) -> np.ndarray:
            return area.contains_each_fast(x, y, h, self._vehicle)

        back = self._line_nodes(j, pred, -1.0, 1e9)  # u <= 0: the lead may be longer than UTURN_REACH
        ahead = self._line_nodes(k, nxt, 1.0, 1e9)
        a, line = wps[j].pose, wps[k].pose
        spacing = self.cfg.path_spacing
        # the starts: the first pose back from the lane end whose footprint is inside (one vectorised check), then
        # UTURN_STARTS further back (beyond the end's own shape the road looks the same: more starts found nothing)
        room = -back[-1][0]
        ds = np.arange(0.0, min(UTURN_REACH, room) + 1e-9, 0.5)
        c, s_ = math.cos(a.theta), math.sin(a.theta)
        fits = ok(a.x - ds * c, a.y - ds * s_, np.full(len(ds), a.theta))
        inside = np.nonzero(fits)[0]
        if not len(inside):
            return None
        for i in [inside[0] + int(round(e / 0.5)) for e in UTURN_STARTS]:
            if i >= len(ds) or not fits[i]:
                continue
            d = float(ds[i])
            behind = [(u, n) for u, n in back if u <= -d + 1e-6]
            if not behind:
                break
            u_p, p = behind[0]
            start = Pose(*a.to_world(-d, 0.0), a.theta)
            curve = multi_point_turn(start, line, self.r_min, ok, spacing, sense, start_checked=True)
            if curve is None:
                continue
            end = curve.end()
            u_end, _ = line.to_local(end.x, end.y)
            beyond = [(u, n) for u, n in ahead if u >= u_end - 1e-6]
            if not beyond:
                continue
            u_q, q = beyond[0]
            parts = []
            if -d - u_p > 1e-6:
                parts.append(straight_path(wps[p].pose, start, spacing))
            parts.append(curve.sample(spacing))
            if u_q - u_end > 1e-6:
                parts.append(straight_path(Pose(end.x, end.y, line.theta), wps[q].pose, spacing))
            path = Path.concatenate(parts)
            if p == q or (p, q) in self.arc_index or not self._clear(path):
                continue
            return p, q, path, cusp_count(curve)
        return None

    def _chain(self, start: int, step: dict[int, int], reach: float) -> list[tuple[float, int]]:
        """(distance m, node) along straight lane arcs from ``start`` (``step``: pred or next) up to ``reach``."""
        out = [(0.0, start)]
        node, d = start, 0.0
        while node in step:
            nb = step[node]
            d += float(np.hypot(*(self.xy[nb] - self.xy[node])))
            if d > reach:
                break
            out.append((d, nb))
            node = nb
        return out

    def _tight_turns(self, a: Pose, b: Pose, max_length: float) -> Iterator[Path]:
        """The candidate geometries of a turn from a to b, in order: the wide turns that are feasible
        (:meth:`_feasible`), then the Dubins curves at r_min no longer than max_length with the footprint
        inside the drivable area (shortest first; the first two)."""
        for delta in WIDE_OFFSETS:
            path = wide_turn(a, b, self.r_min, delta, self.cfg.path_spacing)
            if path is not None and self._feasible(path):
                yield path
        yield from itertools.islice(self._dubins_inside_all(a, b, max_length), 2)

    def _clear(self, path: Path) -> bool:
        """Whether the footprint keeps TRACKING_MARGIN from the drivable area's edge along the path (its
        corners and edge midpoints inside the shrunk area: the distance, not a grown rectangle's)."""
        if self.drivable is None:
            return True
        if self._eroded is False:
            self._eroded = self.drivable.eroded(TRACKING_MARGIN)
        return self._eroded.contains_path(path, self._vehicle)  # type: ignore[union-attr]

    def _dubins_inside(self, a: Pose, b: Pose, max_length: float) -> Path | None:
        """The shortest Dubins curve at r_min from a to b no longer than max_length with the footprint inside."""
        return next(self._dubins_inside_all(a, b, max_length), None)

    def _dubins_inside_all(self, a: Pose, b: Pose, max_length: float) -> Iterator[Path]:
        """The Dubins curves at r_min from a to b no longer than max_length with the footprint inside the
        drivable area, shortest first, sampled (none without a drivable area); lazily: each is checked when
        asked for."""
        if self.drivable is None:
            return
        for curve in sorted(dubins_all(a, b, self.r_min), key=lambda c: c.length):
            if curve.length > max_length:
                return
            path = curve.sample(self.cfg.path_spacing)
            if self.drivable.contains_path(path, self._vehicle):
                yield path

    def _feasible(self, path: Path, check_area: bool = True) -> bool:
        """Curvature within 1/r_min and, when the message has a drivable area, the footprint inside it."""
        if float(np.max(np.abs(path.curvature))) > CURVATURE_TOL / self.r_min:
            return False
        return not (check_area and self.drivable is not None) or self.drivable.contains_path(path, self._vehicle)

    def _follow(self, j: int, k: int, via: tuple[int, ...]) -> Path | None:
        """Geometry of a connection j → k through internal nodes ``via``; None if infeasible.

        SUMO's own shape (smoothed) where it curves within 1/r_min; else the shortest
        Dubins curve at r_min that keeps the footprint inside the drivable area and is
        no loop (at most MAX_DETOUR times SUMO's length).
        """
        wps = self.msg.waypoints
        poses = [wps[j].pose, *(wps[i].pose for i in via), wps[k].pose]
        own = hermite_path(poses, self.cfg.path_spacing)
        if self._feasible(own):
            return own
        return self._dubins_inside(poses[0], poses[-1], MAX_DETOUR * own.length)

    def _add_fixed(self, j: int, k: int, kind: ArcKind, path: Path, crossing: bool) -> None:
        """An arc whose geometry is already built (successor mode)."""
        left_penalty = 1.0 if kind == self.penalised and not (self.perimeter[j] and self.perimeter[k]) else 0.0
        w = self.cfg.k1 * path.length + self.cfg.k2 * left_penalty
        self.arc_index[(j, k)] = len(self.arcs)
        self.arcs.append(Arc(j, k, kind, float(path.length), float(w), crossing))
        self._curves[(j, k)] = None
        self._paths[(j, k)] = path
        self._fixed.add((j, k))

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

    def _add_arc(self, j: int, k: int, kind: ArcKind, length: float | None, crossing: bool,
                 curve: CurvePath | None = None) -> None:
        """A criterion arc; a turn is the S-arc-S curve (its length summed unless given, sampled on first use)
        unless ``curve`` (the checked Dubins fallback of :meth:`_criterion_turn`) is given."""
        if kind == "straight":
            assert length is not None
        elif curve is not None:
            length = curve.length
        elif length is None:
            wa, wb = self.msg.waypoints[j], self.msg.waypoints[k]
            length = _sas_length(wa.x, wa.y, wa.heading, wb.x, wb.y, wb.heading, self.r_min)
            assert length is not None, "a turn without a curve must come with one (_criterion_turn)"
        left_penalty = 1.0 if kind == self.penalised and not (self.perimeter[j] and self.perimeter[k]) else 0.0
        w = self.cfg.k1 * length + self.cfg.k2 * left_penalty
        self.arc_index[(j, k)] = len(self.arcs)
        self.arcs.append(Arc(j, k, kind, float(length), float(w), crossing))
        self._curves[(j, k)] = curve

    def _cluster_junctions(self) -> tuple[list[Junction], dict[int, int]]:
        """Junctions: the nodes joined by crossing arcs (connected components), each with its crossing
        area (hull of its nodes, grown by the turns it must contain), and each node's junction.
        One function: the areas are built from its groups, every stage's hulls in one batched call."""
        crossing = [a for a in self.arcs if a.crossing]
        if not crossing:
            return [], {}
        ends = np.array([(a.j, a.k) for a in crossing], dtype=np.int64)
        adj = csr_matrix((np.ones(len(ends)), (ends[:, 0], ends[:, 1])), shape=(self.n, self.n))
        _, label = connected_components(adj, directed=True, connection="weak")
        # junctions in the order their first node appears among the crossing arcs' ends (j, then k)
        end_labels = label[ends.ravel()]
        _, first = np.unique(end_labels, return_index=True)
        order = end_labels[np.sort(first)].tolist()
        by_label = np.argsort(label, kind="stable")  # ascending node ids within each label
        bounds = np.searchsorted(label[by_label], np.arange(label.max() + 2))
        groups = [by_label[bounds[g]:bounds[g + 1]] for g in order]
        four = set(self.msg.four_way)
        half = 0.5 * self.msg.lane_width
        # a junction's crossing area must contain its turns. An S-arc-S turn lies in the triangle
        # (entry, corner of the two lane lines, exit); where that corner lies inside the nodes' hull
        # (4-way and T junctions) the hull already contains the turn. Elsewhere (L corners, where
        # the hull of the two nodes would cut the turn off, and Dubins fallbacks) the turn's
        # samples join the hull: the area covers the turn's lane band, not the whole corner.
        turns: dict[int, list[Arc]] = {}
        for a in self.arcs:
            if a.kind in ("left", "right") or (a.crossing and (a.j, a.k) in self._fixed):
                turns.setdefault(int(label[a.j]), []).append(a)
        big = [i for i, m in enumerate(groups) if len(m) >= 3]
        hulls: list[np.ndarray | None] = [None] * len(groups)
        for i, h in zip(big, _convex_hulls([self.xy[groups[i]] for i in big]), strict=True):
            hulls[i] = h
        wps = self.msg.waypoints
        clouds: list[np.ndarray] = []  # per junction: the points whose hull, grown, is its area
        for g, members in enumerate(groups):
            hull = hulls[g]
            hull_list = hull.tolist() if hull is not None and len(hull) >= 3 else None
            more: list[np.ndarray] = []
            for a in turns.get(order[g], ()):
                if (a.j, a.k) not in self._fixed and self._curves.get((a.j, a.k)) is None and hull_list is not None:
                    # Pose.to_local / to_world inlined
                    wa, wb = wps[a.j], wps[a.k]
                    c, s = math.cos(wa.heading), math.sin(wa.heading)
                    ub = c * (wb.x - wa.x) + s * (wb.y - wa.y)
                    if _in_convex(hull_list, wa.x + c * ub, wa.y + s * ub):
                        continue
                    # not inside: fall through to the samples
                smp = self.arc_path(a.j, a.k)
                more.append(np.column_stack([smp.x, smp.y]))
            # without extra points, the nodes' hull is the grown hull's first stage
            if not more and hull is not None and len(members) > 3:
                clouds.append(hull)
            else:
                clouds.append(np.vstack([self.xy[members], *more]) if more else self.xy[members])
        # only the points' hull vertices can contribute vertices to the grown hull (Minkowski sum)
        again = [g for g, m in enumerate(groups) if clouds[g] is not hulls[g] and len(clouds[g]) > 3]
        for g, h in zip(again, _convex_hulls([clouds[g] for g in again]), strict=True):
            clouds[g] = h
        offs = np.array([[half, half], [-half, half], [-half, -half], [half, -half]])
        areas = _convex_hulls([(c[:, None, :] + offs[None, :, :]).reshape(-1, 2) for c in clouds])
        junctions: list[Junction] = []
        node_junction: dict[int, int] = {}
        for g, members in enumerate(groups):
            ids = members.tolist()
            for i in ids:
                node_junction[i] = g
            junctions.append(Junction(tuple(ids), areas[g], any(i in four for i in ids)))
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
            # cheap reject by the bounding box of the two nodes (criterion turns stay inside it)
            if (a.j, a.k) not in self._fixed and not (min(pa[0], pb[0]) - radius <= x <= max(pa[0], pb[0]) + radius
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


def _in_convex(hull: list[list[float]], x: float, y: float, eps: float = 1e-9) -> bool:
    """Whether (x, y) lies inside or on the counter-clockwise convex polygon ``hull`` (vertex list)."""
    for (x0, y0), (x1, y1) in zip(hull, hull[1:] + hull[:1], strict=True):
        if (x1 - x0) * (y - y0) - (y1 - y0) * (x - x0) < -eps:
            return False
    return True


def _convex_hulls(arrays: list[np.ndarray]) -> list[np.ndarray]:
    """The convex hull of each non-empty (N, 2) point array, counter-clockwise from its lexicographically
    smallest vertex, without collinear vertices; points rounded to 1e-9 m first. A set of one point, or
    of collinear points, gives its distinct extreme points in ascending order.

    All sets in one vectorised GEOS call (one call per junction cost ~70 µs of Python each).
    """
    if not arrays:
        return []
    # a line string through each point set: one coordinate sequence, much cheaper to build than a multipoint
    arrays = [a if len(a) > 1 else np.vstack([a, a]) for a in arrays]
    sizes = np.fromiter((len(a) for a in arrays), np.int64, len(arrays))
    pts = np.round(np.concatenate(arrays), 9)
    hulls = shapely.convex_hull(shapely.linestrings(pts, indices=np.repeat(np.arange(len(arrays)), sizes)))
    coords, idx = shapely.get_coordinates(hulls, return_index=True)
    cuts = np.r_[0, np.searchsorted(idx, np.arange(1, len(arrays))), len(idx)].tolist()
    poly = (shapely.get_type_id(hulls) == shapely.GeometryType.POLYGON).tolist()
    ccw = shapely.is_ccw(shapely.get_exterior_ring(hulls)).tolist()
    flat = coords.tolist()
    out = []
    for i, is_poly in enumerate(poly):
        ring = flat[cuts[i]:cuts[i + 1]]
        if is_poly:
            ring = ring[:-1] if ccw[i] else ring[:0:-1]  # drop the closing vertex; counter-clockwise
            k = ring.index(min(ring))
            ring = ring[k:] + ring[:k]
        else:  # a point or a segment
            ring = sorted(set(map(tuple, ring)))
        out.append(np.array(ring, dtype=float))
    return out
