"""Detections: what the behavioural logic extracts from a Perception and the route (section V).

Definitions (all distances in m, along the current :class:`~avp_sumo.planning.path.Path`):

* *gap*: arc length from the ego's front bumper to the nearest sample point of
  the other footprint (clamped at 0);
* *on the path*: the footprint's lateral interval w.r.t. the path (left +)
  intersects ±(lane_width/2 + path_margin) and some of it is ahead of the
  front bumper, within ``path_horizon``;
* *opposite lane*: the lane to the left of the path, lane_width wide
  (footprint centre at lateral offset in [lane_width/2, 3·lane_width/2]); in a
  left-hand net (``lefthand``) the lane to its right;
* *standing*: |speed| < ``v_still``; a track's *standing time* is the time since
  it was last seen moving (or since it was first seen);
* *leading vehicle*: the nearest on-path object, if it faces along the path
  (within ``leader_heading_tol_deg``), has been seen moving, is within
  ``acc_range`` and its front has not passed the entry of the next pending
  precedence junction (a leader entering such a junction no longer counts: the
  ego must stop / give way on its own);
* *parking leading vehicle*: the nearest on-path object, seen moving before,
  now slower than ``v_parking`` and misaligned with the path (heading off by more
  than ``parking_heading_deg`` or centre more than ``parking_lateral`` off the
  path) but not facing the ego (heading off by at most ``parking_heading_max_deg``):
  it is turning into a bay; within ``parking_range``;
* *close-range obstacle*: the nearest on-path object within ``close_range`` when it
  is not the leading vehicle and not driving away along the path, or a standing
  leader closer than ``leader_min_gap``;
* *long-range standing obstacle*: the nearest standing on-path object that was
  never seen moving, within ``long_range`` (lowers v_des in Nominal);
* *jam*: standing on-path objects that have stood for ``jam_time``
  (``jam_time_leader`` for one seen moving before, e.g. a former or parking
  leader) within ``jam_range``,
  clustered within ``jam_cluster`` along the path, together with standing
  objects in the opposite lane beside them; with ``jam_both_lanes`` the opposite
  lane must be blocked too. Its position (x_jam, y_jam) is the mean centre of the
  cluster. Cars the infrastructure holds before a manoeuvring AVP (``held``, a V2I
  notice) and the standing queue behind them are no jam: they wait only until the
  manoeuvre has passed (the ego stops behind them, Stop or ACC);
* *pedestrians* (``Perception.person``): a person counts as on the path when its
  footprint, or its centre extrapolated at constant velocity up to
  ``pedestrian_lookahead``, comes within ``pedestrian_margin`` of the corridor
  (someone stepping into the aisle is on the path before they are in it); the
  nearest such person within ``pedestrian_stop_range`` that is not walking away
  along the path is a close-range obstacle (the ego stops and waits); a person
  walking ahead along the path can be the leading vehicle (the ego follows at
  walking pace); persons never make a jam or a parking leader (they move on, and a
  re-plan around a person would be wrong);
* *crossing area*: objects with a sample point inside the junction polygon
  inflated by ``crossing_margin``, or moving objects whose front, extrapolated
  at constant velocity, enters it within ``crossing_lookahead`` (a vehicle about
  to enter; followers behind the ego and cars classified as parked in a bay are
  ignored); *oncoming*: objects in the opposite lane
  beyond a left-turn junction's entry (a right turn's in a left-hand net: the turn that
  crosses the oncoming traffic; entry-pose frame, up to
  ``opposite_range``), moving towards it and arriving within ``oncoming_time_gap``;
* *foes* (a crossing whose link gives way, V2I ``yields``): vehicles on one of the foe
  lines (centre within half a lane + 0.5 m, heading within ``yield_heading_deg``) that are
  inside the junction on it, or whose front reaches the junction within ``yield_time_gap``
  or stands within ``yield_standing_m`` of it;
  persons, parked cars and the ego's own leaders along its path are left out. While there
  are any, no leader counts beyond that crossing's entry (the ego gives way first).

Track association across steps uses the perception's ids (the stand-in for a
tracker); tracks unseen for ``track_timeout`` are dropped.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.behaviour.config import BehaviourConfig
from avp_sumo.behaviour.sensing import Perception, footprint_samples
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import wrap_angle, wrap_angles
from avp_sumo.planning.path import Path
from avp_sumo.planning.plan import JunctionCrossing

# m along the path; an object whose centre is this close to a held car's centre of the V2I notice
# is that car (cars queued in one lane stand >= 5 m apart; only centres in the corridor count)
HELD_MATCH_M = 2.0
HELD_HALF_LENGTH_M = 2.5  # m; half the length assumed for a held car the ego does not see


@dataclass(frozen=True, slots=True)
class PathObject:
    """A perceived object related to the path.

    ``k``: row in the Perception; ``id``; ``gap`` (m, ≥ 0); ``s_near``/``s_far``:
    arc length of its nearest/farthest sample point; ``lateral``: signed offset of
    its centre (m, left +); ``v_along``: its velocity component along the path
    (m/s); ``speed`` (m/s); ``heading_error``: its heading minus the path tangent
    (rad); ``standing_time`` (s); ``was_moving``: seen moving since tracked;
    ``person``: a pedestrian.
    """

    k: int
    id: str
    gap: float
    s_near: float
    s_far: float
    lateral: float
    v_along: float
    speed: float
    heading_error: float
    standing_time: float
    was_moving: bool
    x: float
    y: float
    person: bool = False


@dataclass(frozen=True, slots=True)
class JamDetection:
    """A jam: position (m) of the blocking cluster, its gap (m), object ids, both lanes blocked."""

    x: float
    y: float
    gap: float
    ids: tuple[str, ...]
    both_lanes: bool


@dataclass(frozen=True, eq=False)
class Detections:
    """Everything the FSM needs from one perception step (see the module doc for definitions).

    ``s_ego``: arc length (m) of the ego's rear axle on the path; ``path_index``:
    the nearest path sample; ``junction``: index in ``plan.junctions`` of the
    junction scanned (None when none); ``crossing``/``oncoming``: ids detected
    in its crossing area / oncoming in its opposite lane; ``foes``: ids on the foe links that the
    link of the junction passed as ``yield_junction`` gives way to (approaching within
    ``yield_time_gap`` or inside the junction on them).
    """

    t: float
    s_ego: float
    path_index: int
    on_path: tuple[PathObject, ...] = ()
    opposite_lane: tuple[PathObject, ...] = ()
    leader: PathObject | None = None
    parking_leader: PathObject | None = None
    close_obstacle: PathObject | None = None
    long_range_obstacle: PathObject | None = None
    jam: JamDetection | None = None
    junction: int | None = None
    crossing: tuple[str, ...] = ()
    oncoming: tuple[str, ...] = ()
    perception: Perception | None = field(default=None, repr=False)
    foes: tuple[str, ...] = ()

    @property
    def stop_cause(self) -> str | None:
        """The transition-5 condition that holds, or None (jam > parking leader > close range)."""
        if self.jam is not None:
            return "jam detection"
        if self.parking_leader is not None:
            return "parking leading vehicle"
        if self.close_obstacle is not None:
            return "close-range obstacle on the path"
        return None

    @property
    def stop_by(self) -> tuple[str, ...]:
        """The ids of what makes :attr:`stop_cause` hold (the jam's vehicles, or the one object); () if none."""
        if self.jam is not None:
            return tuple(self.jam.ids)
        obj = self.parking_leader or self.close_obstacle
        return () if obj is None else (obj.id,)

    @property
    def crossing_clear(self) -> bool:
        """Nothing in the scanned crossing area and nothing oncoming."""
        return not self.crossing and not self.oncoming


# ----------------------------------------------------------------------------------------------
# path helpers


def path_pose_at(path: Path, s: float) -> tuple[float, float, float]:
    """Pose (x, y, heading) of the path at arc length ``s`` (m), linearly interpolated, clamped."""
    s = min(max(s, float(path.s[0])), float(path.s[-1]))
    i = int(np.searchsorted(path.s, s, side="right")) - 1
    i = min(max(i, 0), len(path) - 2)
    ds = path.s[i + 1] - path.s[i]
    f = 0.0 if ds <= 0 else (s - path.s[i]) / ds
    x = path.x[i] + f * (path.x[i + 1] - path.x[i])
    y = path.y[i] + f * (path.y[i + 1] - path.y[i])
    h = path.heading[i] + f * wrap_angle(float(path.heading[i + 1] - path.heading[i]))
    return float(x), float(y), wrap_angle(float(h))


def path_index_at(path: Path, s: float) -> int:
    """Index of the last path sample at or before arc length ``s``."""
    return int(min(max(np.searchsorted(path.s, s, side="right") - 1, 0), len(path) - 1))


class PathFrame:
    """A ≈1 m polyline of a Path for fast vectorised Frenet projection of many points."""

    def __init__(self, path: Path, spacing: float = 1.0) -> None:
        self.path = path
        step = max(1, int(round(spacing / max(path.length / max(len(path) - 1, 1), 1e-6))))
        idx = np.arange(0, len(path), step)
        if idx[-1] != len(path) - 1:
            idx = np.append(idx, len(path) - 1)
        self.x = path.x[idx]
        self.y = path.y[idx]
        self.s = path.s[idx]
        self._s_list: list[float] = self.s.tolist()  # for bisect: cheaper than np.searchsorted on a scalar
        dx, dy = np.diff(self.x), np.diff(self.y)
        ln = np.hypot(dx, dy)
        ok = ln > 1e-9
        self.ux = np.where(ok, dx / np.where(ok, ln, 1.0), 1.0)
        self.uy = np.where(ok, dy / np.where(ok, ln, 1.0), 0.0)
        self.len = ln

    def frenet(self, px: np.ndarray, py: np.ndarray, s_lo: float, s_hi: float
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Project points (any shape) onto the path between s_lo and s_hi.

        Returns arc length s, signed lateral offset d (left of the travel
        direction +), and the unit travel direction (tx, ty) at the projection.
        """
        if s_lo == s_lo and s_hi == s_hi:  # not NaN: bisect == np.searchsorted, and cheaper on a scalar
            lo = max(bisect.bisect_right(self._s_list, s_lo) - 1, 0)
            hi = min(bisect.bisect_left(self._s_list, s_hi) + 1, len(self.s) - 1)
        else:
            lo = max(int(np.searchsorted(self.s, s_lo, side="right")) - 1, 0)
            hi = min(int(np.searchsorted(self.s, s_hi, side="left")) + 1, len(self.s) - 1)
        if hi <= lo:
            hi = min(lo + 1, len(self.s) - 1)
            lo = hi - 1
        ax, ay = self.x[lo:hi], self.y[lo:hi]
        ux, uy, ln = self.ux[lo:hi], self.uy[lo:hi], self.len[lo:hi]
        shape = np.shape(px)
        qx = np.ravel(px)[:, None] - ax
        qy = np.ravel(py)[:, None] - ay
        t = np.minimum(np.maximum(qx * ux + qy * uy, 0.0), ln)  # == np.clip(·, 0, ln), a cheaper call
        ex = qx - t * ux
        ey = qy - t * uy
        j = (ex * ex + ey * ey).argmin(axis=1)
        f = j + np.arange(0, j.size * ux.size, ux.size)  # flat index of (row, j[row])
        uxj, uyj = ux[j], uy[j]
        cross = uxj * qy.ravel()[f] - uyj * qx.ravel()[f]
        dist = np.hypot(ex.ravel()[f], ey.ravel()[f])
        d = np.where(cross >= 0.0, dist, -dist)
        s = self.s[lo:hi][j] + t.ravel()[f]
        return s.reshape(shape), d.reshape(shape), uxj.reshape(shape), uyj.reshape(shape)


def points_in_polygon(px: np.ndarray, py: np.ndarray, poly: np.ndarray, margin: float = 0.0) -> np.ndarray:
    """Which points lie inside polygon ``poly`` (k, 2) or within ``margin`` (m) of its edges.

    Returns a flat boolean array (one entry per point of ``px``, ``py``, any shape).
    """
    return Polygon(poly).contains(px, py, margin)


class Polygon:
    """A polygon (k, 2) (m) prepared for :meth:`contains`: edge arrays and bounding box built once."""

    def __init__(self, poly: np.ndarray) -> None:
        poly = np.asarray(poly, dtype=float).reshape(-1, 2)
        self.poly = poly
        x0, y0 = poly[:, 0], poly[:, 1]
        nxt = np.arange(1, len(poly) + 1) % max(len(poly), 1)  # next vertex (closing edge included)
        x1, y1 = x0[nxt], y0[nxt]
        self.x0, self.y0 = x0[None, :], y0[None, :]
        self.y1 = y1[None, :]
        self.ex, self.ey = (x1 - x0)[None, :], (y1 - y0)[None, :]
        self.l2 = np.maximum(self.ex * self.ex + self.ey * self.ey, 1e-12)
        # no vertices: an empty box, nothing is inside
        self.box = (float(x0.min()), float(x0.max()), float(y0.min()), float(y0.max())) if len(poly) else \
            (math.inf, -math.inf, math.inf, -math.inf)

    def contains(self, px: np.ndarray, py: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Which points lie inside the polygon or within ``margin`` (m) of its edges (flat boolean array).

        Points outside the bounding box grown by ``margin`` (plus 1 mm, far above round-off)
        are neither inside (no edge straddles them on the correct side, an even count) nor
        within the margin; only the others get the even–odd and the edge-distance tests.
        """
        px = np.ravel(px)
        py = np.ravel(py)
        out = np.zeros(px.size, dtype=bool)
        if px.size == 0:
            return out
        g = max(margin, 0.0) + 1e-3
        xmin, xmax, ymin, ymax = self.box
        cand = ((px >= xmin - g) & (px <= xmax + g) & (py >= ymin - g) & (py <= ymax + g)).nonzero()[0]
        if cand.size == 0:
            return out
        qx = px[cand][:, None]
        qy = py[cand][:, None]
        x0, y0, ex, ey = self.x0, self.y0, self.ex, self.ey
        dy0 = qy - y0
        with np.errstate(divide="ignore", invalid="ignore"):
            crosses = ((y0 > qy) != (self.y1 > qy)) & (qx < ex * dy0 / ey + x0)
        inside = (crosses.view(np.uint8).sum(axis=1, dtype=np.int64) % 2) == 1
        if margin > 0.0:
            t = np.minimum(np.maximum(((qx - x0) * ex + dy0 * ey) / self.l2, 0.0), 1.0)  # == np.clip
            dx, dy = qx - (x0 + t * ex), qy - (y0 + t * ey)
            inside |= np.minimum.reduce(dx * dx + dy * dy, axis=1) <= margin * margin
        out[cand] = inside
        return out


# ----------------------------------------------------------------------------------------------
# the detector


@dataclass
class _Track:
    first_seen: float
    last_seen: float
    last_moving: float
    was_moving: bool


class Detector:
    """Turns perceptions into :class:`Detections`; keeps the per-object tracks (standing times).

    ``lane_width`` (m) overrides ``cfg.lane_width`` (the V2I message gives it); ``lefthand``: the
    net drives on the left (the message says so): the opposite lane lies right of the path and the
    turn that crosses it is the right turn.

    Long class: every detection kind reads the per-object tracks it keeps; :meth:`detect` says why it is one pass.
    """

    def __init__(self, cfg: BehaviourConfig, vehicle: VehicleConfig, lane_width: float | None = None,
                 lefthand: bool = False) -> None:
        self.cfg = cfg
        self.vehicle = vehicle
        self.lane_width = cfg.lane_width if lane_width is None else lane_width
        self.side = -1.0 if lefthand else 1.0  # +1: the opposite lane is left of the path
        self.across_turn = "right" if lefthand else "left"  # the turn that crosses the oncoming lane
        self._tracks: dict[str, _Track] = {}
        self._frame: PathFrame | None = None
        self._polygons: dict[int, tuple[np.ndarray, Polygon]] = {}
        self._foe_cache: tuple[JunctionCrossing, tuple | None] | None = None  # (crossing, its foe segments)

    def reset(self) -> None:
        """Forget all tracks."""
        self._tracks.clear()

    def frame_for(self, path: Path) -> PathFrame:
        if self._frame is None or self._frame.path is not path:
            self._frame = PathFrame(path)
        return self._frame

    def _update_tracks(self, t: float, p: Perception) -> dict[str, _Track]:
        cfg = self.cfg
        moving = (np.abs(p.speed) >= cfg.v_still).tolist()
        tracks = self._tracks
        timeout = cfg.track_timeout
        for oid, mv in zip(p.ids, moving, strict=True):
            tr = tracks.get(oid)
            if tr is None or t - tr.last_seen > timeout:
                tr = _Track(t, t, t, False)
                tracks[oid] = tr
            tr.last_seen = t
            if mv:
                tr.last_moving = t
                tr.was_moving = True
        stale = [oid for oid, tr in tracks.items() if t - tr.last_seen > timeout]
        for oid in stale:
            del tracks[oid]
        return tracks

    def detect(self, t: float, ego: VehicleState, perception: Perception, path: Path, s_ego: float,
               path_index: int, junctions: tuple[JunctionCrossing, ...] = (), junction: int | None = None,
               leader_limit_s: float | None = None, held: np.ndarray | None = None,
               yield_junction: int | None = None) -> Detections:
        """All detections at time ``t`` (s).

        ``s_ego``/``path_index``: the ego's rear-axle arc length on ``path`` and
        nearest sample; ``junction``: index into ``junctions`` to scan (crossing
        area, and the opposite lane when it is a left turn); ``leader_limit_s``: arc
        length beyond which an object no longer counts as the leading vehicle; ``held``: centres
        (k, 2) (m) of the cars the infrastructure holds before a manoeuvring AVP (no jam, with the
        queue behind them); ``yield_junction``: index into ``junctions`` of a crossing whose link
        gives way (its ``foes``): the vehicles on those foe links are ``Detections.foes`` and, when
        there are any, no leader counts beyond that crossing's entry (the ego yields first).

        One pass on purpose: the sample points and path projections computed once for the objects near the path
        serve every detection kind (leader, obstacles, jam, crossing area, opposite lane, persons).
        """
        cfg = self.cfg
        tracks = self._update_tracks(t, perception)
        n = len(perception)
        if n == 0:
            return Detections(t, s_ego, path_index, junction=junction, perception=perception)
        p = perception
        half = 0.5 * self.lane_width + cfg.path_margin
        s_front = s_ego + self.vehicle.rear_to_front_bumper
        frame = self.frame_for(path)
        jc = junctions[junction] if junction is not None and 0 <= junction < len(junctions) else None
        scan_area = jc is not None and jc.area is not None and len(jc.area) >= 3
        # sample points (n, 9) of every object only when the crossing area is scanned; else only
        # those of the objects near the corridor are needed (row by row the same numbers)
        px = py = None
        if scan_area:
            px, py = footprint_samples(p.x, p.y, p.heading, p.length, p.width)
        # pre-select objects near the path window by their centres (cheap), then project all points
        s_c, d_c, tx_c, ty_c = frame.frenet(p.x, p.y, s_ego - self.vehicle.rear_overhang, s_front + cfg.path_horizon)
        rad = 0.5 * np.hypot(p.length, p.width)
        ahead = s_c + rad > s_front
        # footprint points are projected only for objects that can reach the corridor; the
        # opposite lane is decided on the centre alone
        near = ahead & (np.abs(d_c) < half + rad)
        d_opp = self.side * d_c
        opp_c = ahead & (d_opp >= 0.5 * self.lane_width) & (d_opp <= 1.5 * self.lane_width)
        in_corr_all = np.zeros(n, dtype=bool)
        smin_all = s_c - rad
        smax_all = s_c + rad
        foes: tuple[str, ...] = ()
        yj = junctions[yield_junction] if yield_junction is not None and 0 <= yield_junction < len(junctions) \
            else None
        sel = near.nonzero()[0]
        if sel.size:
            if px is None or py is None:
                qx, qy = footprint_samples(p.x[sel], p.y[sel], p.heading[sel], p.length[sel], p.width[sel])
            else:
                qx, qy = px[sel], py[sel]
            sp, dp, _, _ = frame.frenet(qx, qy, s_ego - self.vehicle.rear_overhang, s_front + cfg.path_horizon)
            lo_r, hi_r = np.minimum.reduce, np.maximum.reduce  # no Python wrapper per call
            smin, smax = lo_r(sp, axis=1), hi_r(sp, axis=1)
            # the lateral extent over the points projected onto the path ahead only: on a path that comes
            # back beside itself (a U-turn) a car behind the ego has points nearest the start of the window
            # (d ~ 0) and others nearest the return run (d ~ one lane), and the two would make a straddle
            ahead_p = (sp > s_front) & (sp < s_front + cfg.path_horizon)
            dmin = lo_r(np.where(ahead_p, dp, np.inf), axis=1)
            dmax = hi_r(np.where(ahead_p, dp, -np.inf), axis=1)
            in_corr_all[sel] = (dmin < half) & (dmax > -half)
            smin_all[sel], smax_all[sel] = smin, smax
        is_person = p.person
        if np.logical_or.reduce(is_person):
            in_corr_all |= self._persons_on_path(p, frame, s_ego, s_front, half, s_c, rad, smin_all, smax_all)
        opp_c &= ~in_corr_all
        if yj is not None and yj.foes:
            # a car driving along the ego's path ahead (its leader) is no foe, also where a foe link merges
            along = in_corr_all & (np.abs(wrap_angles(p.heading - np.arctan2(ty_c, tx_c)))
                                   <= math.radians(cfg.leader_heading_tol_deg))
            foes = self._foes(p, yj, along)
            if foes:
                leader_limit_s = yj.s_entry if leader_limit_s is None else min(leader_limit_s, yj.s_entry)
        on_path: list[PathObject] = []
        opposite: list[PathObject] = []
        keep = (in_corr_all | opp_c).nonzero()[0]
        if keep.size:
            herr = wrap_angles(p.heading[keep] - np.arctan2(ty_c[keep], tx_c[keep]))
            v_al = p.speed[keep] * np.cos(herr)
            for j, k in enumerate(keep):
                tr = tracks[p.ids[k]]
                po = PathObject(int(k), p.ids[k], max(0.0, float(smin_all[k] - s_front)), float(smin_all[k]),
                                float(smax_all[k]), float(d_c[k]), float(v_al[j]), float(p.speed[k]),
                                float(herr[j]), t - tr.last_moving, tr.was_moving, float(p.x[k]), float(p.y[k]),
                                bool(is_person[k]))
                (on_path if in_corr_all[k] else opposite).append(po)
        on_path.sort(key=lambda o: o.gap)
        opposite.sort(key=lambda o: o.gap)

        leader = parking = close = long_obs = None
        if on_path:
            first = on_path[0]
            standing = abs(first.speed) < cfg.v_still
            aligned = abs(first.heading_error) <= math.radians(cfg.leader_heading_tol_deg)
            misaligned = (abs(first.heading_error) > math.radians(cfg.parking_heading_deg)
                          or abs(first.lateral) > cfg.parking_lateral) \
                and abs(first.heading_error) <= math.radians(cfg.parking_heading_max_deg)
            before_limit = leader_limit_s is None or first.s_far <= leader_limit_s
            if (not first.person and first.was_moving and misaligned and abs(first.speed) < cfg.v_parking
                    and first.gap <= cfg.parking_range):
                parking = first
            elif first.was_moving and aligned and first.gap <= cfg.acc_range and before_limit:
                leader = first
            moving_away = aligned and first.v_along > cfg.v_still
            if leader is None and parking is None and first.gap < cfg.close_range and not moving_away:
                close = first
            elif leader is not None and standing and first.gap < cfg.leader_min_gap:
                close = first
            for o in on_path:
                if not o.was_moving and abs(o.speed) < cfg.v_still and o.gap <= cfg.long_range:
                    long_obs = o
                    break
            if close is None or not close.person:
                # the nearest person in (or stepping into) the corridor stops the ego unless it walks
                # ahead along the path (then it is the leader, or nothing when it walks away faster)
                for o in on_path:
                    if not o.person or o.gap > cfg.pedestrian_stop_range or (close is not None and o.gap > close.gap):
                        continue
                    along = abs(o.heading_error) <= math.radians(cfg.leader_heading_tol_deg) \
                        and o.v_along > cfg.v_still
                    if not along:
                        close = o
                    break
        held_s = None
        if held is not None and len(held):
            # where the held cars of the V2I notice stand along the path (only those in the corridor)
            hs, hd, _, _ = frame.frenet(held[:, 0], held[:, 1], s_ego - self.vehicle.rear_overhang,
                                        s_front + cfg.path_horizon)
            held_s = hs[(np.abs(hd) < half) & (hs > s_front) & (hs < s_front + cfg.path_horizon)]
        jam = self._jam([o for o in on_path if not o.person], [o for o in opposite if not o.person], held_s)

        crossing: tuple[str, ...] = ()
        oncoming: tuple[str, ...] = ()
        if jc is not None:
            if scan_area and px is not None and py is not None:
                area = self._polygon(jc.area)
                inside = area.contains(px, py, cfg.crossing_margin)
                inside = np.logical_or.reduce(inside.reshape(px.shape), axis=1)
                inside |= self._entering(ego, p, area)
                inside &= ~p.parked  # cars standing in bays next to the junction never block it
                crossing = tuple(p.ids[k] for k in np.nonzero(inside)[0])
            if jc.turn == self.across_turn:
                oncoming = self._oncoming(p, path, jc, set(crossing))
        return Detections(t, s_ego, path_index, tuple(on_path), tuple(opposite), leader, parking, close, long_obs,
                          jam, junction, crossing, oncoming, perception, foes)

    def _foes(self, p: Perception, jc: JunctionCrossing, exclude: np.ndarray) -> tuple[str, ...]:
        """Ids of the vehicles on the foe links of ``jc`` (see :class:`Detections`): centre within half
        a lane width + 0.5 m of a foe line, heading within ``yield_heading_deg`` of it there (its
        nearest segment), and either inside the junction on it (front past the line's ``box``, rear
        not past its end) or moving towards it with the front reaching ``box`` within
        ``yield_time_gap`` s, or standing (at any speed) with the front within ``yield_standing_m`` of
        ``box``. Persons, parked cars and the rows in ``exclude`` (the ego's leaders)
        are left out. All lines in one pass (segments padded to a (line, segment) grid)."""
        cfg = self.cfg
        segs = self._foe_segments(jc)
        if segs is None:
            return ()
        ax, ay, sx, sy, ln, s0, box, end, grid, pad, (x0, y0, x1, y1) = segs
        reach = 0.5 * self.lane_width + 0.5
        cand = (~p.person & ~p.parked & ~exclude & (p.x >= x0 - reach) & (p.x <= x1 + reach)
                & (p.y >= y0 - reach) & (p.y <= y1 + reach)).nonzero()[0]
        if cand.size == 0:
            return ()
        # projection of every candidate (rows) on every segment of every line (columns)
        rx, ry = p.x[cand][:, None] - ax[None, :], p.y[cand][:, None] - ay[None, :]
        f = np.clip((rx * sx[None, :] + ry * sy[None, :]) / (ln**2)[None, :], 0.0, 1.0)
        dist = np.hypot(rx - f * sx[None, :], ry - f * sy[None, :])
        # per line its nearest segment (the first of equals)
        dg = dist[:, grid]
        dg[:, pad] = np.inf
        k = grid[np.arange(grid.shape[0])[None, :], np.argmin(dg, axis=2)]  # (candidates, lines) segment index
        rows = np.arange(cand.size)[:, None]
        d = dist[rows, k]
        s_on = s0[k] + f[rows, k] * ln[k]
        ux, uy = sx[k] / ln[k], sy[k] / ln[k]
        h = p.heading[cand][:, None]
        aligned = np.cos(h) * ux + np.sin(h) * uy >= math.cos(math.radians(cfg.yield_heading_deg))
        half_len = 0.5 * p.length[cand][:, None]
        front = s_on + half_len
        inside = (front >= box[k]) & (s_on - half_len <= end[k])
        v = p.speed[cand][:, None]
        coming = (front < box[k]) & (v > cfg.v_still) & ((box[k] - front) <= cfg.yield_time_gap * np.maximum(v, 0.0))
        waiting = (front < box[k]) & (box[k] - front <= cfg.yield_standing_m)  # at the head of the foe link
        hit = np.logical_or.reduce((d <= reach) & aligned & (inside | coming | waiting), axis=1)
        return tuple(p.ids[int(cand[i])] for i in np.nonzero(hit)[0])

    def _foe_segments(self, jc: JunctionCrossing) -> tuple | None:
        """The segments of ``jc``'s foe lines as flat arrays (start, vector, length, arc length at the
        start along its line, the line's ``box`` and end arc length), the (line, segment) index grid
        with its padding mask, and their bounding box; cached while the same crossing comes back."""
        hit = self._foe_cache
        if hit is not None and hit[0] is jc:
            return hit[1]
        parts = []
        for line, box in zip(jc.foes, jc.foe_box, strict=True):
            a, d = line[:-1], np.diff(line, axis=0)
            ln = np.hypot(d[:, 0], d[:, 1])
            ok = ln > 1e-9
            a, d, ln = a[ok], d[ok], ln[ok]
            if len(ln) == 0:
                continue
            s0 = np.concatenate([[0.0], np.cumsum(ln)[:-1]])
            parts.append((a, d, ln, s0, np.full(len(ln), box), np.full(len(ln), s0[-1] + ln[-1])))
        out = None
        if parts:
            a, d, ln, s0, box, end = (np.concatenate([pt[k] for pt in parts]) for k in range(6))
            width = max(len(pt[2]) for pt in parts)
            starts = np.cumsum([0] + [len(pt[2]) for pt in parts[:-1]])
            grid = np.zeros((len(parts), width), dtype=np.int64)
            pad = np.ones((len(parts), width), dtype=bool)
            for g, (st, pt) in enumerate(zip(starts, parts, strict=True)):
                grid[g, :len(pt[2])] = np.arange(st, st + len(pt[2]))
                pad[g, :len(pt[2])] = False
            pts = np.concatenate([np.asarray(x, dtype=float) for x in jc.foes])
            bb = (float(pts[:, 0].min()), float(pts[:, 1].min()), float(pts[:, 0].max()), float(pts[:, 1].max()))
            out = (a[:, 0], a[:, 1], d[:, 0], d[:, 1], ln, s0, box, end, grid, pad, bb)
        self._foe_cache = (jc, out)
        return out

    def _persons_on_path(self, p: Perception, frame: PathFrame, s_ego: float, s_front: float, half: float,
                         s_c: np.ndarray, rad: np.ndarray, smin_all: np.ndarray, smax_all: np.ndarray) -> np.ndarray:
        """Which rows are persons in or stepping into the corridor (see the module doc); fills their
        arc-length span in ``smin_all``/``smax_all`` from the centre (a person is ~0.5 m across)."""
        cfg = self.cfg
        out = np.zeros(len(p), dtype=bool)
        k = p.person.nonzero()[0]
        steps = np.linspace(0.0, cfg.pedestrian_lookahead, 5)
        vx = (p.speed[k] * np.cos(p.heading[k]))[:, None]
        vy = (p.speed[k] * np.sin(p.heading[k]))[:, None]
        fx = p.x[k][:, None] + vx * steps[None, :]
        fy = p.y[k][:, None] + vy * steps[None, :]
        s_hi = s_front + cfg.path_horizon
        fs, fd, _, _ = frame.frenet(fx, fy, s_ego - self.vehicle.rear_overhang, s_hi)
        reach = half + cfg.pedestrian_margin + rad[k][:, None]
        hit = np.logical_or.reduce((np.abs(fd) < reach) & (fs + rad[k][:, None] > s_front) & (fs < s_hi), axis=1)
        out[k[hit]] = True
        # the gap is to where the person is now (not where it may be)
        smin_all[k] = s_c[k] - rad[k]
        smax_all[k] = s_c[k] + rad[k]
        return out

    def _jam(self, on_path: list[PathObject], opposite: list[PathObject],
             held_s: np.ndarray | None = None) -> JamDetection | None:
        cfg = self.cfg

        def stood(o: PathObject) -> bool:
            need = cfg.jam_time_leader if o.was_moving else cfg.jam_time
            return abs(o.speed) < cfg.v_still and o.standing_time >= need

        # a parking leader that stays put becomes a jam too, after jam_time_leader (it was moving)
        cands = [o for o in on_path if o.gap <= cfg.jam_range and stood(o)]
        if held_s is not None and len(held_s) and cands:
            cands = self._not_queued(on_path, cands, held_s)
        if not cands:
            return None
        first = cands[0]
        cluster = [o for o in cands if o.s_near <= first.s_far + cfg.jam_cluster]
        s_lo, s_hi = first.s_near - cfg.jam_cluster, max(o.s_far for o in cluster) + cfg.jam_cluster
        beside = [o for o in opposite if s_lo <= o.s_near <= s_hi and stood(o)]
        both = bool(beside)
        if cfg.jam_both_lanes and not both:
            return None
        objs = cluster + beside
        return JamDetection(float(np.mean([o.x for o in objs])), float(np.mean([o.y for o in objs])),
                            first.gap, tuple(o.id for o in objs), both)

    def _not_queued(self, on_path: list[PathObject], cands: list[PathObject], held_s: np.ndarray) -> list[PathObject]:
        """``cands`` without the objects of a queue waiting for a manoeuvre: the held cars (``held_s``:
        the arc lengths (m) of their centres on the path, from the V2I notice; an object whose centre
        is within ``HELD_MATCH_M`` of one is that car, since a track's id is only a label) and the
        standing objects behind them, each within ``jam_cluster`` of the next one ahead (a held car
        the ego does not see, hidden by the queue, counts too): the infrastructure holds the queue
        only until the manoeuvre has passed."""
        queued: set[int] = set()
        # walk from the far end back towards the ego; ``ahead``: s_near of the nearest queued thing so far
        items = sorted([(float(h) - HELD_HALF_LENGTH_M, None) for h in held_s]
                       + [(o.s_near, o) for o in on_path], key=lambda it: it[0], reverse=True)
        ahead: float | None = None
        for s_near, o in items:
            if o is None:
                ahead = s_near if ahead is None else min(ahead, s_near)
                continue
            centre = 0.5 * (o.s_near + o.s_far)
            is_held = bool(np.min(np.abs(held_s - centre)) <= HELD_MATCH_M)
            standing = abs(o.speed) < self.cfg.v_still
            if is_held or (standing and ahead is not None and ahead - o.s_far <= self.cfg.jam_cluster):
                queued.add(o.k)
                ahead = o.s_near if ahead is None else min(ahead, o.s_near)
        return [o for o in cands if o.k not in queued]

    def _polygon(self, area: np.ndarray) -> Polygon:
        """The prepared :class:`Polygon` of a junction area, cached while the same unchanged array comes back."""
        hit = self._polygons.get(id(area))
        if hit is not None and hit[0] is area and np.array_equal(hit[1].poly, area):
            return hit[1]
        poly = Polygon(np.array(area, dtype=float))  # own copy: the check above sees in-place edits
        if len(self._polygons) > 64:
            self._polygons.clear()
        self._polygons[id(area)] = (area, poly)
        return poly

    def _entering(self, ego: VehicleState, p: Perception, area: Polygon) -> np.ndarray:
        """Moving objects whose front enters the (inflated) area within ``crossing_lookahead`` s."""
        cfg = self.cfg
        out = np.zeros(len(p), dtype=bool)
        if cfg.crossing_lookahead <= 0.0:
            return out
        c, s = math.cos(ego.theta), math.sin(ego.theta)
        behind = (c * (p.x - ego.x) + s * (p.y - ego.y) < 0.0) & (np.cos(p.heading - ego.theta) > 0.7)
        cand = ((np.abs(p.speed) >= cfg.v_still) & ~behind).nonzero()[0]
        if cand.size == 0:
            return out
        taus = np.arange(0.5, cfg.crossing_lookahead + 1e-9, 0.5)
        hc, hs = np.cos(p.heading[cand]), np.sin(p.heading[cand])
        sgn = np.sign(p.speed[cand])
        fx = p.x[cand] + sgn * hc * 0.5 * p.length[cand]
        fy = p.y[cand] + sgn * hs * 0.5 * p.length[cand]
        vx, vy = p.speed[cand] * hc, p.speed[cand] * hs
        qx = fx[:, None] + vx[:, None] * taus[None, :]
        qy = fy[:, None] + vy[:, None] * taus[None, :]
        hit = np.logical_or.reduce(area.contains(qx, qy, cfg.crossing_margin).reshape(qx.shape), axis=1)
        out[cand[hit]] = True
        return out

    def _oncoming(self, p: Perception, path: Path, jc: JunctionCrossing, exclude: set[str]) -> tuple[str, ...]:
        cfg = self.cfg
        ex, ey, eh = path_pose_at(path, jc.s_entry)
        c, s = math.cos(eh), math.sin(eh)
        u = c * (p.x - ex) + s * (p.y - ey)
        v = self.side * (-s * (p.x - ex) + c * (p.y - ey))
        v_toward = -p.speed * np.cos(p.heading - eh)  # speed towards the entry, along −u
        band = (v >= 0.5 * self.lane_width - 0.5) & (v <= 1.5 * self.lane_width + 0.5)
        ahead = (u >= 0.0) & (u <= cfg.opposite_range)
        coming = v_toward > cfg.v_still
        eta = u / np.maximum(v_toward, 1e-6)
        hit = band & ahead & coming & (eta <= cfg.oncoming_time_gap) & ~p.parked
        return tuple(p.ids[k] for k in np.nonzero(hit)[0] if p.ids[k] not in exclude)
