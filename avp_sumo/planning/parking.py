"""Parking Planner: the manoeuvre from the parking proximity pose into a perpendicular bay (and out).

The paper (section II) leaves the final manoeuvre to a Parking Planner; this is ours.

Scene, in the internal frame (m, rad). The bay (:class:`~avp_sumo.infrastructure.v2i.Bay`) is a
rectangle whose ``heading`` points from the aisle into the bay. The *bay line* is the bay's
entrance edge; the aisle is the strip of free width ``aisle_width`` in front of the bay row, its
far side a wall parallel to the bay line; the back line of the bay row (``bay.length`` behind the
bay line) is a wall too. Neighbouring parked cars are :class:`~avp_sumo.control.interface.Obstacle`
rectangles (footprint centre, heading, size). The ego footprint, inflated by ``margin`` (cars) or
``wall_margin`` (the two walls), must be free at every sample (``spacing`` apart) of the manoeuvre.

Goal. Forward-in: the car faces ``bay.heading``; reverse-in: it faces the opposite way; in both the
footprint centre is the bay centre. Poses are rear-axle poses (:class:`VehicleConfig`).

Method. (1) Reeds–Shepp candidates at the planning radius ``radius_factor · r_min`` from the start
to a *pre-goal* ``d`` m in front of the goal on the bay's centre line (``d`` from
``final_straight``), followed by the straight ``d`` into the bay; every candidate with at most
``max_cusps`` direction changes is ranked by cost (length, reverse factor, ``cusp_cost`` per cusp,
a penalty for a final straight shorter than ``preferred_straight``) and collision-checked in that
order; the first free one wins. (2) Only when none is free: hybrid A* over Reeds–Shepp primitives
(L, S, R forward and reverse, ``search_step`` long) with analytic Reeds–Shepp shots to the
pre-goals, bounded by ``search_max_expansions``. In ``"auto"`` mode forward-in and reverse-in are
both tried and the cheaper one is taken.

Summon uses :func:`plan_unpark`: the reverse of a parking manoeuvre (the car leaves its bay and
ends on the aisle at a pose of the caller's choice, e.g. the bay's proximity pose).

:func:`bay_pose_error` measures the final pose against the bay's centre line. This module is
pure geometry (it returns manoeuvres); tracking one with the MPC is
:class:`avp_sumo.behaviour.parking.ManoeuvreTracker`.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Literal

import numpy as np

from avp_sumo.basetypes import Obstacle, VehicleConfig
from avp_sumo.geometry import Pose, wrap_angle
from avp_sumo.infrastructure.v2i import Bay
from avp_sumo.planning.curves import CurvePath, Segment, advance
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.planning.path import Path
from avp_sumo.planning.reeds_shepp import reeds_shepp_all

if TYPE_CHECKING:
    from avp_sumo.planning.drivable import DrivableArea

__all__ = ["ParkingFailure", "ParkingManoeuvre", "ParkingScene", "bay_goal", "bay_pose_error",
           "entrance_bay", "footprints_hit", "plan_parking", "plan_unpark", "proximity_pose"]

Direction = Literal["forward", "reverse"]


@dataclass(frozen=True, eq=False)
class ParkingScene:
    """The static surroundings of one bay.

    ``bay``: the target bay; ``aisle_width``: free width (m) from the bay line to the aisle's far
    side; ``obstacles``: parked cars around (footprint rectangles); ``back_clearance``: extra room
    (m) behind the bay row's back line (0: the back line is a wall); ``area``: the drivable area
    (the message's, with this bay and its access strip) that every footprint must stay inside,
    grown by nothing (None: only the two walls bound the manoeuvre); ``aisle``: a pose on the
    aisle at the bay (world frame: the access node, its heading the aisle's direction), which
    decides whether the bay is across the aisle or parallel to it and on which side
    (:func:`entrance_bay`). None: the start pose decides, which is right only for a start on the
    aisle (the proximity pose): a re-plan from half inside a perpendicular bay would see a
    parallel one, its walls turned by 90°.
    """

    bay: Bay
    aisle_width: float
    obstacles: tuple[Obstacle, ...] = ()
    back_clearance: float = 0.0
    area: DrivableArea | None = None
    aisle: Pose | None = None


@dataclass(frozen=True, eq=False)
class ParkingManoeuvre:
    """A collision-free manoeuvre.

    ``curve``: the Reeds–Shepp-primitive curve (rear axle, planning radius); ``path``: it sampled
    at ``ParkingConfig.spacing``; ``goal``: the end pose; ``direction``: forward-in or reverse-in
    (for an unpark: the direction of the last segment); ``cusps``: direction changes; ``method``:
    ``"reeds_shepp"`` (a direct curve) or ``"search"`` (hybrid A*); ``cost``: the ranking cost (m);
    ``clearance``: the smallest distance (m) of the inflated footprint's samples to a car or wall
    is at least 0 (the margins are extra); ``plan_time_s``: wall time of the planning call;
    ``expansions``: nodes expanded by the search (0 for a direct curve).
    """

    bay_id: str
    direction: Direction
    curve: CurvePath
    path: Path
    goal: Pose
    cusps: int
    method: str
    cost: float
    plan_time_s: float
    expansions: int = 0

    def segments(self) -> list[Path]:
        """The path split at its cusps: one :class:`Path` per driving direction, in order."""
        return split_at_cusps(self.path)


@dataclass(frozen=True)
class ParkingFailure:
    """No manoeuvre into (or out of) ``bay_id``; ``reason`` says why, in one line."""

    bay_id: str
    reason: str
    plan_time_s: float = 0.0


# ------------------------------------------------------------------------------------------ geometry
def bay_goal(bay: Bay, direction: Direction, vehicle: VehicleConfig) -> Pose:
    """The rear-axle pose with the footprint centred in ``bay``, facing in (forward) or out (reverse)."""
    rc = vehicle.rear_to_centre
    h = bay.heading if direction == "forward" else wrap_angle(bay.heading + math.pi)
    return Pose(bay.x - rc * math.cos(h), bay.y - rc * math.sin(h), h)


def proximity_pose(bay: Bay, lane_offset: float, aisle_heading: float) -> Pose:
    """A rear-axle pose on the aisle opposite the bay centre: ``lane_offset`` m in front of the bay
    line, facing ``aisle_heading`` (the shape of the V2I access node)."""
    ex, ey = _entrance(bay)
    c, s = math.cos(bay.heading), math.sin(bay.heading)
    return Pose(ex - lane_offset * c, ey - lane_offset * s, aisle_heading)


def entrance_bay(bay: Bay, x: float, y: float, heading: float) -> Bay:
    """The bay as seen from the aisle pose (x, y, heading): its ``heading`` from the aisle into it.

    A perpendicular (or angled) bay, whose car axis is within 45° of across the aisle, is
    returned as it is. A parallel bay (a roadside parkingArea with angle 0: the car parks along
    the lane) is the same rectangle turned by 90°: heading across the aisle towards the bay
    centre, ``width`` its length along the aisle, ``length`` its depth. The walls of the
    planner (the aisle's far side, the kerb behind the bay) and the bay line are then those of
    either kind; the goal keeps the real bay's car axis.
    """
    if abs(math.cos(bay.heading - heading)) < math.cos(math.radians(45.0)):
        return bay
    nx, ny = -math.sin(heading), math.cos(heading)  # left of the aisle direction
    side = 1.0 if (bay.x - x) * nx + (bay.y - y) * ny > 0.0 else -1.0
    return Bay(bay.id, bay.x, bay.y, wrap_angle(heading + side * 0.5 * math.pi), bay.length, bay.width,
               bay.access_node, bay.parking)


def _entrance(bay: Bay) -> tuple[float, float]:
    """Centre of the bay line (m)."""
    return (bay.x - 0.5 * bay.length * math.cos(bay.heading), bay.y - 0.5 * bay.length * math.sin(bay.heading))


def bay_pose_error(x: float, y: float, theta: float, bay: Bay, vehicle: VehicleConfig) -> tuple[float, float, float]:
    """(lateral m, longitudinal m, heading rad) of the footprint against the bay's centre line.

    Lateral/longitudinal: the footprint centre relative to the bay centre, across / along the bay
    axis (signed); heading: the vehicle axis against the bay axis, modulo π (forward or reverse
    in), in [−π/2, π/2). (x, y) is the rear-axle centre.
    """
    rc = vehicle.rear_to_centre
    cx, cy = x + rc * math.cos(theta), y + rc * math.sin(theta)
    c, s = math.cos(bay.heading), math.sin(bay.heading)
    dx, dy = cx - bay.x, cy - bay.y
    lon = c * dx + s * dy
    lat = -s * dx + c * dy
    dh = (theta - bay.heading + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    return lat, lon, dh


class _Checker:
    """Vectorised collision test of inflated rear-axle-pose footprints against cars and the two walls."""

    def __init__(self, scene: ParkingScene, vehicle: VehicleConfig, margin: float, wall_margin: float,
                 frame: _Frame | None = None) -> None:
        self.rc = vehicle.rear_to_centre
        self.vehicle = vehicle
        # the drivable area is in the world frame; the checker's poses are canonical (``frame``)
        self.area = scene.area if frame is not None else None
        self.frame = frame
        self.hl = 0.5 * vehicle.length + margin
        self.hw = 0.5 * vehicle.width + margin
        self.whl = 0.5 * vehicle.length + wall_margin
        self.whw = 0.5 * vehicle.width + wall_margin
        b = scene.bay
        self.ex, self.ey = _entrance(b)
        self.bc, self.bs = math.cos(b.heading), math.sin(b.heading)
        self.bh = b.heading
        self.u_lo = -scene.aisle_width
        self.u_hi = b.length + scene.back_clearance
        ob = scene.obstacles
        self.n_obs = len(ob)
        self.ox = np.array([o.x for o in ob], dtype=float)
        self.oy = np.array([o.y for o in ob], dtype=float)
        oh = np.array([o.heading for o in ob], dtype=float)
        self.oc, self.os = np.cos(oh), np.sin(oh)
        self.ohl = np.array([0.5 * o.length for o in ob], dtype=float)
        self.ohw = np.array([0.5 * o.width for o in ob], dtype=float)

    def hits(self, x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        """Bool per pose: the inflated footprint touches a car or crosses a wall, or the footprint
        leaves the drivable area."""
        hit = self.hits_walls_cars(x, y, th)
        if self.area is not None and not hit.all():
            free = ~hit
            wx, wy, wt = self.frame.world(x[free], y[free], th[free])  # type: ignore[union-attr]
            hit[free] = ~self.area.contains_each_fast(wx, wy, wt, self.vehicle)
        return hit

    def hits_walls_cars(self, x: np.ndarray, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        """Bool per pose: the inflated footprint touches a car or crosses a wall."""
        c, s = np.cos(th), np.sin(th)
        cx = x + self.rc * c
        cy = y + self.rc * s
        # walls: extent of the rectangle along the bay axis
        u = (cx - self.ex) * self.bc + (cy - self.ey) * self.bs
        ca = np.abs(c * self.bc + s * self.bs)  # |cos(θ − bay heading)|
        sa = np.abs(s * self.bc - c * self.bs)
        ext = self.whl * ca + self.whw * sa
        hit = (u - ext < self.u_lo) | (u + ext > self.u_hi)
        if self.n_obs:
            # separating-axis test of oriented boxes, all poses x all cars
            dx = cx[:, None] - self.ox[None, :]
            dy = cy[:, None] - self.oy[None, :]
            ec, es = c[:, None], s[:, None]
            oc, os_ = self.oc[None, :], self.os[None, :]
            cross_c = ec * oc + es * os_  # cos(θe − θo)
            cross_s = es * oc - ec * os_  # sin(θe − θo)
            acc, ass = np.abs(cross_c), np.abs(cross_s)
            ohl, ohw = self.ohl[None, :], self.ohw[None, :]
            sep = np.abs(dx * ec + dy * es) > self.hl + ohl * acc + ohw * ass  # ego long axis
            sep |= np.abs(-dx * es + dy * ec) > self.hw + ohl * ass + ohw * acc  # ego lateral axis
            sep |= np.abs(dx * oc + dy * os_) > ohl + self.hl * acc + self.hw * ass  # car long axis
            sep |= np.abs(-dx * os_ + dy * oc) > ohw + self.hl * ass + self.hw * acc  # car lateral axis
            hit |= ~np.all(sep, axis=1)
        return hit

    def why(self, x: float, y: float, th: float) -> str:
        """What the inflated footprint at one pose touches (for failure reasons)."""
        xa, ya, ta = np.array([x]), np.array([y]), np.array([th])
        cx, cy = x + self.rc * math.cos(th), y + self.rc * math.sin(th)
        u = (cx - self.ex) * self.bc + (cy - self.ey) * self.bs
        ext = (self.whl * abs(math.cos(th - self.bh)) + self.whw * abs(math.sin(th - self.bh)))
        if u - ext < self.u_lo:
            return "the aisle's far side"
        if u + ext > self.u_hi:
            return "the bay row's back line"
        if self.n_obs and self.hits_walls_cars(xa, ya, ta)[0]:
            d = np.hypot(self.ox - cx, self.oy - cy)
            return f"a parked car at ({self.ox[int(np.argmin(d))]:.1f}, {self.oy[int(np.argmin(d))]:.1f})"
        if self.hits(xa, ya, ta)[0]:
            return "the edge of the drivable area"
        return "nothing"


def footprints_hit(x: np.ndarray, y: np.ndarray, th: np.ndarray, obstacles: tuple[Obstacle, ...],
                   vehicle: VehicleConfig, margin: float) -> np.ndarray:
    """Bool per rear-axle pose: the footprint inflated by ``margin`` (m) touches one of ``obstacles``
    (no walls). For checks at run time, e.g. the rest of a manoeuvre against cars that arrived."""
    if not obstacles:
        return np.zeros(len(x), dtype=bool)
    b = Bay("", 0.0, 0.0, 0.0, 1.0, 1e6, 0)
    chk = _Checker(ParkingScene(b, 1e6, obstacles), vehicle, margin, 0.0)
    chk.u_lo, chk.u_hi = -math.inf, math.inf
    return chk.hits(np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(th, dtype=float))


# ------------------------------------------------------------------------------------------ curves
def _merge(segs: list[Segment]) -> tuple[Segment, ...]:
    out: list[Segment] = []
    for sg in segs:
        if sg.length <= 1e-9:
            continue
        if out and out[-1].kind == sg.kind and out[-1].direction == sg.direction:
            out[-1] = Segment(sg.kind, out[-1].length + sg.length, sg.direction)
        else:
            out.append(sg)
    return tuple(out)


def _curve(start: Pose, segs: list[Segment], radius: float) -> CurvePath:
    m = _merge(segs)
    if not m:
        m = (Segment("S", 0.0, 1),)
    return CurvePath(start, m, radius, "".join(s.symbol for s in m))


def _cusps(segs: tuple[Segment, ...] | list[Segment]) -> int:
    n, prev = 0, 0
    for sg in segs:
        if sg.length > 1e-9:
            if prev and sg.direction != prev:
                n += 1
            prev = sg.direction
    return n


def _cost(segs: tuple[Segment, ...] | list[Segment], cfg: ParkingConfig) -> float:
    c = 0.0
    for sg in segs:
        c += sg.length * (cfg.reverse_cost if sg.direction < 0 else 1.0)
    return c + cfg.cusp_cost * _cusps(segs)


def split_at_cusps(path: Path) -> list[Path]:
    """One :class:`Path` per constant-direction stretch (arc length restarts at 0 in each)."""
    cut = [int(i) for i in path.cusps()]
    bounds = [0, *[i + 0 for i in cut], len(path) - 1]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        if b <= a:
            continue
        sl = slice(a, b + 1)
        d = np.full(b + 1 - a, path.direction[b])  # sample a carries the previous segment's values
        k = path.curvature[sl].copy()
        k[0] = k[1] if len(k) > 1 else k[0]
        out.append(Path(path.x[sl], path.y[sl], path.heading[sl], k, d, path.s[sl] - path.s[a]))
    return out


# ------------------------------------------------------------------------------------------ planner
@dataclass(frozen=True)
class _Goal:
    direction: Direction
    goal: Pose
    pre: tuple[tuple[float, Pose], ...]  # (final straight d, pre-goal pose)
    final_dir: int  # driving direction of the final straight


def _goals(bay: Bay, direction: Direction, vehicle: VehicleConfig, cfg: ParkingConfig, fr: _Frame) -> _Goal:
    """The goal and pre-goals of the world ``bay`` in the canonical frame ``fr``."""
    g = bay_goal(bay, direction, vehicle)
    fd = 1 if direction == "forward" else -1
    c, s = math.cos(g.theta), math.sin(g.theta)
    pre = tuple((d, fr.pose(Pose(g.x - fd * d * c, g.y - fd * d * s, g.theta))) for d in cfg.final_straight)
    return _Goal(direction, fr.pose(g), pre, fd)


def _sample_segments(start: Pose, segs: tuple[Segment, ...], radius: float, spacing: float
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p = CurvePath(start, segs, radius, "").sample(spacing)
    return p.x, p.y, p.heading


def _direct(start: Pose, tg: _Goal, chk: _Checker, radius: float, cfg: ParkingConfig,
            max_cusps: int, prefix: tuple[Segment, ...] = (), max_checks: int | None = None,
            n_pre: int | None = None) -> tuple[float, tuple[Segment, ...]] | None:
    """The cheapest free Reeds–Shepp (+ final straight) curve from ``start``, or None.

    ``prefix``: segments already driven (they count for the cusp limit); ``max_checks``: collision
    check at most this many of the cheapest candidates; ``n_pre``: use only the first pre-goals.
    """
    cands: list[tuple[float, int, tuple[Segment, ...]]] = []
    k = 0
    for d, pg in tg.pre[:n_pre]:
        tail = [Segment("S", d, tg.final_dir)] if d > 0 else []
        for rs in reeds_shepp_all(start, pg, radius):
            segs = _merge([*rs.segments, *tail])
            if not segs or abs(wrap_angle(rs.end().theta - pg.theta)) > 1e-6:
                continue
            if _cusps([*prefix, *segs]) > max_cusps:
                continue
            c = _cost([*prefix[-1:], *segs], cfg) + max(0.0, cfg.preferred_straight - d)
            cands.append((c, k, segs))
            k += 1
    cands.sort(key=lambda t: (t[0], t[1]))
    if max_checks is not None:
        cands = cands[:max_checks]
    coarse = max(3.0 * cfg.spacing, 0.3)
    for c, _k, segs in cands:
        # a coarse pass rejects most colliding candidates at a third of the cost
        x, y, th = _sample_segments(start, segs, radius, coarse)
        if chk.hits(x, y, th).any():
            continue
        x, y, th = _sample_segments(start, segs, radius, cfg.spacing)
        if not chk.hits(x, y, th).any():
            return c, segs
    return None


_PRIMS: tuple[tuple[str, int], ...] = (("S", 1), ("L", 1), ("R", 1), ("S", -1), ("L", -1), ("R", -1))


def _search(start: Pose, tg: _Goal, chk: _Checker, radius: float, cfg: ParkingConfig
            ) -> tuple[float, tuple[Segment, ...], int] | None:
    """Hybrid A* over L/S/R primitives (forward and reverse) with analytic Reeds–Shepp shots.

    Weighted A* (``search_heuristic_weight``) with h = max(distance to the pre-goal, R·|Δθ|); a
    state is (x, y, θ) on the ``search_xy_res`` / ``search_heading_res_deg`` grid and the
    last driving direction. Shots are tried every ``search_shot_every`` expansions near the goal.
    One function: the open list, the visited grid and the expansion loop share their state.
    """
    res, hres = cfg.search_xy_res, math.radians(cfg.search_heading_res_deg)
    nh = round(2 * math.pi / hres)
    step = cfg.search_step
    n_sub = max(2, int(math.ceil(step / cfg.spacing)))
    cx0 = 0.5 * (start.x + tg.goal.x)
    cy0 = 0.5 * (start.y + tg.goal.y)
    ext = cfg.search_extent + 0.5 * start.distance(tg.goal)
    pg = tg.pre[0][1]
    gx, gy, gt = pg.x, pg.y, pg.theta
    wh = cfg.search_heuristic_weight

    def h(x: float, y: float, th: float) -> float:
        return wh * max(math.hypot(x - gx, y - gy), radius * abs(wrap_angle(th - gt)))

    # nodes: x, y, th, g, cusps, last_dir, parent, segment
    nodes: list[tuple[float, float, float, float, int, int, int, Segment | None]] = [
        (start.x, start.y, start.theta, 0.0, 0, 0, -1, None)]
    heap: list[tuple[float, int]] = [(h(start.x, start.y, start.theta), 0)]
    closed: set[tuple[int, int, int, int]] = set()
    best_g: dict[tuple[int, int, int, int], float] = {}
    expansions = 0
    # primitives' sub-sample offsets in the node's frame, stacked: (n_prim * n_sub, 3)
    # full and half steps: tight aisles need the finer moves, open ones the long ones
    segs_p = [Segment(kind, ln, d) for ln in (step, 0.5 * step) for kind, d in _PRIMS]  # type: ignore[arg-type]
    sub = np.array([advance(0.0, 0.0, 0.0, Segment(sg.kind, sg.length * (j + 1) / n_sub, sg.direction), radius)
                    for sg in segs_p for j in range(n_sub)])
    n_p = len(segs_p)
    dirs_p = [sg.direction for sg in segs_p]
    while heap and expansions < cfg.search_max_expansions:
        _f, ni = heapq.heappop(heap)
        x, y, th, g, cu, ld, _par, _sg = nodes[ni]
        key = (round(x / res), round(y / res), round(th / hres) % nh, ld)
        if key in closed:
            continue
        closed.add(key)
        expansions += 1
        near = abs(wrap_angle(th - gt)) < 0.5 * math.pi and math.hypot(x - gx, y - gy) < 2.0 * radius
        if near and expansions % cfg.search_shot_every == 1 % cfg.search_shot_every:
            prefix = _trace(nodes, ni)
            shot = _direct(Pose(x, y, th), tg, chk, radius, cfg, cfg.max_cusps, prefix, max_checks=4, n_pre=2)
            if shot is not None:
                segs = _merge([*prefix, *shot[1]])
                return _cost(segs, cfg), segs, expansions
        c, s = math.cos(th), math.sin(th)
        px = x + c * sub[:, 0] - s * sub[:, 1]
        py = y + s * sub[:, 0] + c * sub[:, 1]
        pt = th + sub[:, 2]
        hit = chk.hits(px, py, pt).reshape(n_p, n_sub).any(axis=1)
        for j in range(n_p):
            if hit[j]:
                continue
            dj = dirs_p[j]
            ncu = cu + (1 if ld and dj != ld else 0)
            if ncu > cfg.max_cusps:
                continue
            e = (j + 1) * n_sub - 1
            nx_, ny_, nt = float(px[e]), float(py[e]), float(pt[e])
            if abs(nx_ - cx0) > ext or abs(ny_ - cy0) > ext:
                continue
            nkey = (round(nx_ / res), round(ny_ / res), round(nt / hres) % nh, dj)
            if nkey in closed:
                continue
            ng = g + segs_p[j].length * (cfg.reverse_cost if dj < 0 else 1.0) + (cfg.cusp_cost if ncu > cu else 0.0)
            if best_g.get(nkey, math.inf) <= ng:
                continue
            best_g[nkey] = ng
            nodes.append((nx_, ny_, nt, ng, ncu, dj, ni, segs_p[j]))
            heapq.heappush(heap, (ng + h(nx_, ny_, nt), len(nodes) - 1))
    return None


def _flip(segs: tuple[Segment, ...]) -> tuple[Segment, ...]:
    """The same curve driven from its end to its start."""
    return tuple(Segment(sg.kind, sg.length, -sg.direction) for sg in reversed(segs))  # type: ignore[arg-type]


def _search_from_bay(start: Pose, tg: _Goal, chk: _Checker, radius: float, cfg: ParkingConfig
                     ) -> tuple[float, tuple[Segment, ...], int] | None:
    """The search run backwards: from the goal in the bay out to ``start``, then flipped.

    The bay entrance is the bottleneck; grown from the bay, the tree explores the few poses that
    leave it instead of the open aisle, and the analytic shots end at the (free) start pose.
    """
    back = _Goal(tg.direction, start, ((0.0, start),), 1)
    r = _search(tg.goal, back, chk, radius, cfg)
    if r is None:
        return None
    segs = _flip(r[1])
    return _cost(segs, cfg), segs, r[2]


def _trace(nodes: list[tuple[float, float, float, float, int, int, int, Segment | None]], i: int
           ) -> tuple[Segment, ...]:
    segs: list[Segment] = []
    while i >= 0:
        sg = nodes[i][7]
        if sg is not None:
            segs.append(sg)
        i = nodes[i][6]
    return tuple(segs[::-1])


def _narrow_reason(scene: ParkingScene, vehicle: VehicleConfig, cfg: ParkingConfig) -> str | None:
    b = scene.bay
    need_w = vehicle.width + 2.0 * cfg.margin
    if b.width < need_w:
        return (f"bay {b.id} is too narrow: {b.width:.2f} m wide, the vehicle needs "
                f"{vehicle.width:.2f} + 2 x {cfg.margin:.2f} m margin = {need_w:.2f} m")
    need_l = vehicle.length + 2.0 * cfg.wall_margin
    if b.length + scene.back_clearance < need_l:
        return (f"bay {b.id} is too short: {b.length:.2f} m long, the vehicle needs "
                f"{vehicle.length:.2f} + 2 x {cfg.wall_margin:.2f} m margin = {need_l:.2f} m")
    return None


class _Frame:
    """The canonical planning frame of a bay: origin at the bay line's centre, the bay along −y,
    mirrored so that the start faces +x (the grid of the search is then aligned with the aisle
    and the result does not depend on the lot's orientation or side)."""

    def __init__(self, bay: Bay, start: Pose) -> None:
        self.ox, self.oy = _entrance(bay)
        self.rot = bay.heading + 0.5 * math.pi  # world angle of the canonical x axis
        c, s = math.cos(self.rot), math.sin(self.rot)
        self.c, self.s = c, s
        self.mirror = False
        self.mirror = math.cos(self.theta(start.theta)) < 0.0

    def theta(self, th: float) -> float:
        t = th - self.rot
        return wrap_angle(math.pi - t if self.mirror else t)

    def pose(self, p: Pose) -> Pose:
        dx, dy = p.x - self.ox, p.y - self.oy
        u, v = self.c * dx + self.s * dy, -self.s * dx + self.c * dy
        return Pose(-u if self.mirror else u, v, self.theta(p.theta))

    def world(self, u: np.ndarray, v: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Canonical poses back in the world frame (the inverse of :meth:`pose`)."""
        if self.mirror:
            u, t = -u, math.pi - t
        return self.ox + self.c * u - self.s * v, self.oy + self.s * u + self.c * v, t + self.rot

    def scene(self, sc: ParkingScene) -> ParkingScene:
        b = sc.bay
        bc = self.pose(Pose(b.x, b.y, b.heading))
        bay = Bay(b.id, bc.x, bc.y, -0.5 * math.pi, b.width, b.length, b.access_node)
        obs = []
        for o in sc.obstacles:
            q = self.pose(Pose(o.x, o.y, o.heading))
            obs.append(Obstacle(q.x, q.y, q.theta, o.length, o.width, o.speed))
        return ParkingScene(bay, sc.aisle_width, tuple(obs), sc.back_clearance, sc.area)

    def segments(self, segs: tuple[Segment, ...]) -> tuple[Segment, ...]:
        """Canonical segments as driven in the world (a mirror swaps left and right)."""
        if not self.mirror:
            return segs
        sw = {"L": "R", "R": "L", "S": "S"}
        return tuple(Segment(sw[sg.kind], sg.length, sg.direction) for sg in segs)  # type: ignore[arg-type]


def plan_parking(start: Pose, scene: ParkingScene, vehicle: VehicleConfig, cfg: ParkingConfig | None = None,
                 direction: str | None = None) -> ParkingManoeuvre | ParkingFailure:
    """Plan the manoeuvre from ``start`` (rear-axle pose, normally the proximity pose) into ``scene.bay``.

    ``direction``: ``"forward"``, ``"reverse"`` or ``"auto"``; ``None`` uses ``cfg.mode``. Returns a
    :class:`ParkingFailure` with a one-line reason when the bay is too narrow / short, the goal pose
    is blocked, the start pose itself collides, or no manoeuvre with at most ``cfg.max_cusps``
    direction changes was found. Planning happens in the bay's canonical frame (:class:`_Frame`);
    the returned curve and path are in the world frame. Long because each failure reason is
    checked and worded where it arises.
    """
    t0 = time.perf_counter()
    cfg = cfg or ParkingConfig()
    mode = direction or cfg.mode
    bid = scene.bay.id
    if mode not in ("auto", "forward", "reverse"):
        raise ValueError(f"parking direction must be 'auto', 'forward' or 'reverse', got {mode!r}")
    narrow = _narrow_reason(scene, vehicle, cfg)
    if narrow is not None:
        return ParkingFailure(bid, narrow, time.perf_counter() - t0)
    real_bay = scene.bay
    # parallel bays: the walls turn by 90°; which kind the bay is follows the aisle, not the start
    # (a car reversing into a perpendicular bay stands almost along the bay's axis)
    ap = start if scene.aisle is None else scene.aisle
    wall = entrance_bay(real_bay, ap.x, ap.y, ap.theta)
    fr = _Frame(wall, start)
    wstart = start
    start = fr.pose(start)
    scene = fr.scene(replace(scene, bay=wall))
    chk = _Checker(scene, vehicle, cfg.margin, cfg.wall_margin, fr)
    if chk.hits(np.array([start.x]), np.array([start.y]), np.array([start.theta]))[0]:
        return ParkingFailure(bid, f"bay {bid}: the start pose already touches "
                                   f"{chk.why(start.x, start.y, start.theta)} (margin {cfg.margin:.2f} m)",
                              time.perf_counter() - t0)
    radius = cfg.radius_factor * vehicle.r_min
    dirs: list[Direction] = ["forward", "reverse"] if mode == "auto" else [mode]  # type: ignore[list-item]
    reasons = []
    goals = []
    for dn in dirs:
        tg = _goals(real_bay, dn, vehicle, cfg, fr)
        g = tg.goal
        if chk.hits(np.array([g.x]), np.array([g.y]), np.array([g.theta]))[0]:
            reasons.append(f"{dn}-in goal pose touches {chk.why(g.x, g.y, g.theta)}")
            continue
        goals.append(tg)
    # direct curves first, for every allowed direction; search only if none is free
    # in "auto" mode forward-in is preferred by cfg.forward_bonus m of cost: it is searched even
    # when a direct reverse-in curve exists, and it wins unless it is that much dearer
    found: list[tuple[float, _Goal, tuple[Segment, ...], str, int]] = []
    for tg in goals:
        r = _direct(start, tg, chk, radius, cfg, cfg.max_cusps)
        if r is not None:
            found.append((r[0], tg, r[1], "reeds_shepp", 0))
    have = {f[1].direction for f in found}
    for tg in goals:
        if tg.direction in have:
            continue
        if found and not (mode == "auto" and tg.direction == "forward" and cfg.forward_bonus > 0.0):
            continue
        r2 = _search_from_bay(start, tg, chk, radius, cfg)
        if r2 is None:
            r2 = _search(start, tg, chk, radius, cfg)
        if r2 is not None:
            found.append((r2[0], tg, r2[1], "search", r2[2]))
        else:
            reasons.append(f"no {tg.direction}-in manoeuvre with <= {cfg.max_cusps} direction changes "
                           f"(Reeds-Shepp and {cfg.search_max_expansions}-node search)")
    if not found:
        return ParkingFailure(bid, f"bay {bid}: " + "; ".join(reasons), time.perf_counter() - t0)
    bonus = cfg.forward_bonus if mode == "auto" else 0.0
    found.sort(key=lambda t: t[0] - (bonus if t[1].direction == "forward" else 0.0))
    cost, tg, segs, method, nexp = found[0]
    curve = _curve(wstart, list(fr.segments(tuple(segs))), radius)
    path = curve.sample(cfg.spacing)
    return ParkingManoeuvre(bid, tg.direction, curve, path, curve.end(), curve.cusps, method, cost,
                            time.perf_counter() - t0, nexp)


def plan_unpark(parked: Pose, exit_pose: Pose, scene: ParkingScene, vehicle: VehicleConfig,
                cfg: ParkingConfig | None = None) -> ParkingManoeuvre | ParkingFailure:
    """The manoeuvre out of ``scene.bay`` from the parked rear-axle pose to ``exit_pose`` on the aisle.

    Planned as a parking manoeuvre from ``exit_pose`` into the bay in the parked car's
    orientation, then driven backwards (every segment's direction flipped, order reversed):
    a Reeds–Shepp curve read backwards is a curve of the same family.
    """
    t0 = time.perf_counter()
    cfg = cfg or ParkingConfig()
    bay = scene.bay
    fwd = abs(wrap_angle(parked.theta - bay.heading)) < 0.5 * math.pi
    m = plan_parking(exit_pose, scene, vehicle, cfg, "forward" if fwd else "reverse")
    if isinstance(m, ParkingFailure):
        return ParkingFailure(bay.id, m.reason.replace("-in ", "-out ") + " (leaving the bay)",
                              time.perf_counter() - t0)
    rev = [Segment(sg.kind, sg.length, -sg.direction) for sg in reversed(m.curve.segments)]  # type: ignore[arg-type]
    start = m.goal
    curve = _curve(start, rev, m.curve.radius)
    path = curve.sample(cfg.spacing)
    dn: Direction = "forward" if curve.segments[-1].direction > 0 else "reverse"
    return ParkingManoeuvre(bay.id, dn, curve, path, curve.end(), curve.cusps, m.method, m.cost,
                            time.perf_counter() - t0, m.expansions)


def __getattr__(name: str) -> object:
    # the manoeuvre tracker moved to the behaviour layer (it builds MPC references); old import path
    if name == "ParkingTracker":
        from avp_sumo.behaviour.parking import ManoeuvreTracker

        return ManoeuvreTracker
    raise AttributeError(name)
