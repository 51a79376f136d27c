"""The fast sensing / detections / clearance code against straightforward reference implementations.

The references below are the earlier, simpler versions of the same functions
(one numpy pass per sensor group, np.roll, (N, 4, 2) stacks). The fast versions
must give bit-identical results: same visible objects, same sensor masks, same
noise draws for a seed, same Frenet coordinates, same clearances. Worlds are
random (hypothesis), with degenerate cases on purpose: axis-aligned cars in rows
(rays grazing edges), objects exactly at a sensor range, empty and one-object
worlds, objects on top of the ego.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from avp_sumo.behaviour import sensing
from avp_sumo.behaviour.config import SensorConfig
from avp_sumo.behaviour.detections import (
    Detections,
    Detector,
    PathFrame,
    PathObject,
    Polygon,
    _Track,
    points_in_polygon,
)
from avp_sumo.behaviour.sensing import Perception, SensorModel, footprint_samples, points_occluded
from avp_sumo.behaviour.testworld import arc, chain, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import wrap_angles
from avp_sumo.metrics import clearances, footprint
from avp_sumo.planning.path import Path
from avp_sumo.planning.plan import JunctionCrossing
from avp_sumo.world import WorldSnapshot

VEH = VehicleConfig()
SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# ----------------------------------------------------------------------------------------------
# reference implementations (the earlier code, kept verbatim in substance)

_SAMPLE_UNIT = np.array([[0.0, 0.0], [1, 1], [-1, 1], [-1, -1], [1, -1],
                         [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float)
_SHRINK = 0.97
_N_BINS = 720


def ref_footprint_samples(x, y, heading, length, width):
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    u = _SAMPLE_UNIT[None, :, 0] * (0.5 * _SHRINK * length)[:, None]
    v = _SAMPLE_UNIT[None, :, 1] * (0.5 * _SHRINK * width)[:, None]
    return x[:, None] + c * u - s * v, y[:, None] + s * u + c * v


def ref_points_occluded(px, py, owner, cx, cy, ch, hl, hw):
    k = px.size
    rc = np.hypot(cx, cy)
    bc = np.arctan2(cy, cx)
    c, s = np.cos(ch), np.sin(ch)
    ux = np.stack([hl, -hl, -hl, hl])
    uy = np.stack([hw, hw, -hw, -hw])
    qx = cx + c * ux - s * uy
    qy = cy + s * ux + c * uy
    d = wrap_angles(np.arctan2(qy, qx) - bc)
    lo, hi = d.min(axis=0), d.max(axis=0)
    inside = rc <= np.hypot(hl, hw)
    lo = np.where(inside, -np.pi, lo)
    hi = np.where(inside, np.pi, hi)
    r_near = np.maximum(rc - np.hypot(hl, hw), 0.0)
    pr = np.hypot(px, py)
    pb = np.arctan2(py, px)
    nb = _N_BINS
    scale = nb / (2.0 * np.pi)
    pbin = np.minimum(((pb + np.pi) * scale).astype(np.int64), nb - 1)
    b_lo = np.floor((bc + lo + np.pi) * scale).astype(np.int64)
    b_hi = np.floor((bc + hi + np.pi) * scale).astype(np.int64)
    span = np.minimum(b_hi - b_lo + 1, nb)
    total = int(span.sum())
    occ = np.repeat(np.arange(cx.size), span)
    first = np.cumsum(span) - span
    bins = (np.repeat(b_lo, span) + (np.arange(total) - np.repeat(first, span))) % nb
    order = np.argsort(bins, kind="stable")
    occ_sorted = occ[order]
    counts = np.bincount(bins, minlength=nb)
    starts = np.cumsum(counts) - counts
    pc = counts[pbin]
    npairs = int(pc.sum())
    out = np.zeros(k, dtype=bool)
    if npairs == 0:
        return out
    ki = np.repeat(np.arange(k), pc)
    offs = np.arange(npairs) - np.repeat(np.cumsum(pc) - pc, pc)
    mj = occ_sorted[np.repeat(starts[pbin], pc) + offs]
    keep = (mj != owner[ki]) & (pr[ki] > r_near[mj])
    ki, mj = ki[keep], mj[keep]
    if ki.size == 0:
        return out
    cj, sj = c[mj], s[mj]
    ox = -(cj * cx[mj] + sj * cy[mj])
    oy = sj * cx[mj] - cj * cy[mj]
    dx = cj * px[ki] + sj * py[ki]
    dy = -sj * px[ki] + cj * py[ki]
    a, b = hl[mj], hw[mj]
    with np.errstate(divide="ignore", invalid="ignore"):
        ix = 1.0 / dx
        iy = 1.0 / dy
        t1 = (-a - ox) * ix
        t2 = (a - ox) * ix
        t3 = (-b - oy) * iy
        t4 = (b - oy) * iy
        tlo = np.maximum(np.maximum(np.minimum(t1, t2), np.minimum(t3, t4)), 0.0)
        thi = np.minimum(np.minimum(np.maximum(t1, t2), np.maximum(t3, t4)), 1.0)
        hit = tlo < thi
    out[ki[hit]] = True
    return out


def ref_perceive(model: SensorModel, ego: VehicleState, world: WorldSnapshot) -> Perception:
    """The earlier SensorModel.perceive: one pass per sensor group, one polar pass per apex."""
    n = len(world)
    if n == 0:
        return Perception.empty(world.t, ego)
    cth, sth = math.cos(ego.theta), math.sin(ego.theta)
    dxw = world.x - ego.x
    dyw = world.y - ego.y
    u = cth * dxw + sth * dyw
    v = -sth * dxw + cth * dyw
    h = world.heading - ego.theta
    rad = 0.5 * np.hypot(world.length, world.width)
    self_like = np.hypot(u - model.vehicle.rear_to_centre, v) < 0.5 * np.minimum(model.vehicle.width, world.width)
    mask = np.zeros(n, dtype=np.uint8)
    pre = np.nonzero((np.hypot(u - model.vehicle.rear_to_centre, v) - rad < model._reach) & ~self_like)[0]
    if pre.size == 0:
        return Perception.empty(world.t, ego)
    u, v, h, rad = u[pre], v[pre], h[pre], rad[pre]
    length, width = world.length[pre], world.width[pre]
    for origin, sens in model._groups:
        cand = np.zeros(pre.size, dtype=bool)
        polar = {}
        for sen in sens:
            if sen.origin not in polar:
                uo = u - sen.origin
                r = np.hypot(uo, v)
                half_angle = np.arcsin(np.minimum(1.0, rad / np.maximum(r, 1e-9)))
                polar[sen.origin] = (r, np.abs(np.arctan2(v, uo)) - half_angle, r <= rad)
            r, off, inside = polar[sen.origin]
            cand |= (r - rad < sen.range) & ((off <= sen.half_fov) | inside)
        ci = np.nonzero(cand)[0]
        if ci.size == 0:
            continue
        cu, cv, chh = u[ci] - origin, v[ci], h[ci]
        px, py = ref_footprint_samples(cu, cv, chh, length[ci], width[ci])
        cover = []
        ppolar = {}
        for sen in sens:
            if sen.origin not in ppolar:
                qx = px + (origin - sen.origin)
                ppolar[sen.origin] = (np.hypot(qx, py), np.abs(np.arctan2(py, qx)))
            pr, pb = ppolar[sen.origin]
            cov = pr < sen.range
            if sen.half_fov < math.pi:
                cov &= pb <= sen.half_fov
            cover.append((sen, cov))
        need = cover[0][1].copy()
        for _, cov in cover[1:]:
            need |= cov
        los = need
        if model.cfg.occlusion and ci.size > 1:
            kk = np.nonzero(need.ravel())[0]
            if kk.size:
                flat = need.ravel().copy()
                flat[kk] = ~ref_points_occluded(px.ravel()[kk], py.ravel()[kk], kk // 9,
                                                cu, cv, chh, 0.5 * length[ci], 0.5 * width[ci])
                los = flat.reshape(px.shape)
        for sen, cov in cover:
            seen = np.count_nonzero(cov & los, axis=1) >= model.cfg.min_visible_points
            mask[pre[ci[seen]]] |= sen.bit
    idx = np.nonzero(mask)[0]
    cfg, rng = model.cfg, model.rng
    if cfg.dropout > 0.0 and idx.size:
        idx = idx[rng.random(idx.size) >= cfg.dropout]
    if idx.size == 0:
        return Perception.empty(world.t, ego)
    x = world.x[idx].copy()
    y = world.y[idx].copy()
    hd = world.heading[idx].copy()
    sp = world.speed[idx].copy()
    if cfg.noise_std > 0.0:
        x += rng.normal(0.0, cfg.noise_std, idx.size)
        y += rng.normal(0.0, cfg.noise_std, idx.size)
    if cfg.heading_noise_std_deg > 0.0:
        hd = wrap_angles(hd + rng.normal(0.0, math.radians(cfg.heading_noise_std_deg), idx.size))
    if cfg.speed_noise_std > 0.0:
        sp += rng.normal(0.0, cfg.speed_noise_std, idx.size)
    ids = tuple(world.ids[i] for i in idx)
    return Perception(world.t, ego, idx, ids, x, y, hd, world.length[idx].copy(), world.width[idx].copy(),
                      sp, world.parked[idx].copy(), mask[idx])


def ref_points_in_polygon(px, py, poly, margin=0.0):
    px = np.ravel(px)[:, None]
    py = np.ravel(py)[:, None]
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        crosses = ((y0 > py) != (y1 > py)) & (px < (x1 - x0) * (py - y0) / (y1 - y0) + x0)
    inside = (np.count_nonzero(crosses, axis=1) % 2) == 1
    if margin > 0.0:
        ex, ey = x1 - x0, y1 - y0
        l2 = np.maximum(ex * ex + ey * ey, 1e-12)
        t = np.clip(((px - x0) * ex + (py - y0) * ey) / l2, 0.0, 1.0)
        dx, dy = px - (x0 + t * ex), py - (y0 + t * ey)
        inside |= np.min(dx * dx + dy * dy, axis=1) <= margin * margin
    return inside


def ref_frenet(f: PathFrame, px, py, s_lo, s_hi):
    lo = max(int(np.searchsorted(f.s, s_lo, side="right")) - 1, 0)
    hi = min(int(np.searchsorted(f.s, s_hi, side="left")) + 1, len(f.s) - 1)
    if hi <= lo:
        hi = min(lo + 1, len(f.s) - 1)
        lo = hi - 1
    ax, ay = f.x[lo:hi], f.y[lo:hi]
    ux, uy, ln = f.ux[lo:hi], f.uy[lo:hi], f.len[lo:hi]
    shape = np.shape(px)
    qx = np.ravel(px)[:, None] - ax[None, :]
    qy = np.ravel(py)[:, None] - ay[None, :]
    t = np.clip(qx * ux + qy * uy, 0.0, ln)
    ex = qx - t * ux
    ey = qy - t * uy
    j = np.argmin(ex * ex + ey * ey, axis=1)
    r = np.arange(len(j))
    cross = ux[j] * qy[r, j] - uy[j] * qx[r, j]
    dist = np.hypot(ex[r, j], ey[r, j])
    d = np.where(cross >= 0.0, dist, -dist)
    s = f.s[lo:hi][j] + t[r, j]
    return s.reshape(shape), d.reshape(shape), ux[j].reshape(shape), uy[j].reshape(shape)


def ref_clearances(ego, cx, cy, heading, length, width):
    n = len(cx)
    if n == 0:
        return np.zeros(0)
    c, s = np.cos(heading), np.sin(heading)
    hl, hw = 0.5 * length, 0.5 * width
    loc = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float)
    ox = cx[:, None] + c[:, None] * (loc[None, :, 0] * hl[:, None]) - s[:, None] * (loc[None, :, 1] * hw[:, None])
    oy = cy[:, None] + s[:, None] * (loc[None, :, 0] * hl[:, None]) + c[:, None] * (loc[None, :, 1] * hw[:, None])
    others = np.stack([ox, oy], axis=2)
    ego_b = np.broadcast_to(ego, (n, 4, 2))
    dist = np.minimum(_ref_vertex_edge(ego_b, others), _ref_vertex_edge(others, ego_b))
    dist[_ref_sat_overlap(ego_b, others)] = 0.0
    return dist


def _ref_vertex_edge(pts, poly):
    a = poly
    b = np.roll(poly, -1, axis=1)
    ab = b - a
    p = pts[:, :, None, :]
    ap = p - a[:, None, :, :]
    denom = np.maximum((ab ** 2).sum(axis=2), 1e-12)[:, None, :]
    t = np.clip((ap * ab[:, None, :, :]).sum(axis=3) / denom, 0.0, 1.0)
    q = a[:, None, :, :] + t[..., None] * ab[:, None, :, :]
    d = np.sqrt(((p - q) ** 2).sum(axis=3))
    return d.min(axis=(1, 2))


def _ref_sat_overlap(a, b):
    res = np.ones(a.shape[0], dtype=bool)
    for poly in (a, b):
        e = np.roll(poly, -1, axis=1) - poly
        normals = np.stack([-e[:, :, 1], e[:, :, 0]], axis=2)
        pa = np.einsum("nkd,njd->nkj", a, normals)
        pb = np.einsum("nkd,njd->nkj", b, normals)
        sep = (pa.max(axis=1) < pb.min(axis=1)) | (pb.max(axis=1) < pa.min(axis=1))
        res &= ~sep.any(axis=1)
    return res


# the earlier Detector.detect (and the two helpers it changed), as functions of the detector


def ref_update_tracks(self: Detector, t: float, p: Perception) -> dict[str, _Track]:
    cfg = self.cfg
    moving = np.abs(p.speed) >= cfg.v_still
    for k, oid in enumerate(p.ids):
        tr = self._tracks.get(oid)
        if tr is None or t - tr.last_seen > cfg.track_timeout:
            tr = _Track(t, t, t, False)
            self._tracks[oid] = tr
        tr.last_seen = t
        if moving[k]:
            tr.last_moving = t
            tr.was_moving = True
    stale = [oid for oid, tr in self._tracks.items() if t - tr.last_seen > cfg.track_timeout]
    for oid in stale:
        del self._tracks[oid]
    return self._tracks


def ref_detect(self: Detector, t: float, ego: VehicleState, perception: Perception, path: Path, s_ego: float,
           path_index: int, junctions: tuple[JunctionCrossing, ...] = (), junction: int | None = None,
           leader_limit_s: float | None = None, held: np.ndarray | None = None,
           yield_junction: int | None = None) -> Detections:
    """All detections at time ``t`` (s). (The V2I held notice and yields came later: none here.)

    ``s_ego``/``path_index``: the ego's rear-axle arc length on ``path`` and
    nearest sample; ``junction``: index into ``junctions`` to scan (crossing
    area, and the opposite lane when it is a left turn); ``leader_limit_s``: arc
    length beyond which an object no longer counts as the leading vehicle.
    """
    assert held is None or len(held) == 0
    assert yield_junction is None or not junctions[yield_junction].foes
    cfg = self.cfg
    tracks = ref_update_tracks(self, t, perception)
    n = len(perception)
    if n == 0:
        return Detections(t, s_ego, path_index, junction=junction, perception=perception)
    p = perception
    half = 0.5 * self.lane_width + cfg.path_margin
    s_front = s_ego + self.vehicle.rear_to_front_bumper
    frame = self.frame_for(path)
    px, py = ref_footprint_samples(p.x, p.y, p.heading, p.length, p.width)  # (n, 9)
    # pre-select objects near the path window by their centres (cheap), then project all points
    s_c, d_c, tx_c, ty_c = ref_frenet(frame, p.x, p.y, s_ego - self.vehicle.rear_overhang, s_front + cfg.path_horizon)
    rad = 0.5 * np.hypot(p.length, p.width)
    ahead = s_c + rad > s_front
    # footprint points are projected only for objects that can reach the corridor; the
    # opposite lane is decided on the centre alone
    near = ahead & (np.abs(d_c) < half + rad)
    opp_c = ahead & (d_c >= 0.5 * self.lane_width) & (d_c <= 1.5 * self.lane_width)
    in_corr_all = np.zeros(n, dtype=bool)
    smin_all = s_c - rad
    smax_all = s_c + rad
    sel = np.nonzero(near)[0]
    if sel.size:
        sp, dp, _, _ = ref_frenet(frame, px[sel], py[sel], s_ego - self.vehicle.rear_overhang,
                                    s_front + cfg.path_horizon)
        dmin, dmax = dp.min(axis=1), dp.max(axis=1)
        smin, smax = sp.min(axis=1), sp.max(axis=1)
        in_corr_all[sel] = (dmin < half) & (dmax > -half) & (smax > s_front) \
            & (smin < s_front + cfg.path_horizon)
        smin_all[sel], smax_all[sel] = smin, smax
    opp_c &= ~in_corr_all
    on_path: list[PathObject] = []
    opposite: list[PathObject] = []
    keep = np.nonzero(in_corr_all | opp_c)[0]
    if keep.size:
        herr = wrap_angles(p.heading[keep] - np.arctan2(ty_c[keep], tx_c[keep]))
        v_al = p.speed[keep] * np.cos(herr)
        for j, k in enumerate(keep):
            tr = tracks[p.ids[k]]
            po = PathObject(int(k), p.ids[k], max(0.0, float(smin_all[k] - s_front)), float(smin_all[k]),
                            float(smax_all[k]), float(d_c[k]), float(v_al[j]), float(p.speed[k]),
                            float(herr[j]), t - tr.last_moving, tr.was_moving, float(p.x[k]), float(p.y[k]))
            (on_path if in_corr_all[k] else opposite).append(po)
    on_path.sort(key=lambda o: o.gap)
    opposite.sort(key=lambda o: o.gap)

    leader = parking = close = long_obs = None
    if on_path:
        first = on_path[0]
        standing = abs(first.speed) < cfg.v_still
        aligned = abs(first.heading_error) <= math.radians(cfg.leader_heading_tol_deg)
        misaligned = (abs(first.heading_error) > math.radians(cfg.parking_heading_deg)
                      or abs(first.lateral) > cfg.parking_lateral)
        before_limit = leader_limit_s is None or first.s_far <= leader_limit_s
        if (first.was_moving and misaligned and abs(first.speed) < cfg.v_parking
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
    jam = self._jam(on_path, opposite)

    crossing: tuple[str, ...] = ()
    oncoming: tuple[str, ...] = ()
    if junction is not None and 0 <= junction < len(junctions):
        jc = junctions[junction]
        if jc.area is not None and len(jc.area) >= 3:
            area = np.asarray(jc.area, dtype=float)
            inside = ref_points_in_polygon(px, py, area, cfg.crossing_margin)
            inside = inside.reshape(px.shape).any(axis=1)
            inside |= ref_entering(self, ego, p, area)
            inside &= ~p.parked  # cars standing in bays next to the junction never block it
            crossing = tuple(p.ids[k] for k in np.nonzero(inside)[0])
        if jc.turn == "left":
            oncoming = self._oncoming(p, path, jc, set(crossing))
    return Detections(t, s_ego, path_index, tuple(on_path), tuple(opposite), leader, parking, close, long_obs,
                      jam, junction, crossing, oncoming, perception)


def ref_entering(self: Detector, ego: VehicleState, p: Perception, area: np.ndarray) -> np.ndarray:
    """Moving objects whose front enters the (inflated) area within ``crossing_lookahead`` s."""
    cfg = self.cfg
    out = np.zeros(len(p), dtype=bool)
    if cfg.crossing_lookahead <= 0.0:
        return out
    c, s = math.cos(ego.theta), math.sin(ego.theta)
    behind = (c * (p.x - ego.x) + s * (p.y - ego.y) < 0.0) & (np.cos(p.heading - ego.theta) > 0.7)
    cand = np.nonzero((np.abs(p.speed) >= cfg.v_still) & ~behind)[0]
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
    hit = ref_points_in_polygon(qx, qy, area, cfg.crossing_margin).reshape(qx.shape).any(axis=1)
    out[cand[hit]] = True
    return out


# ----------------------------------------------------------------------------------------------
# random worlds

FRONT = VEH.rear_to_front_bumper
_GRID_HEADINGS = (0.0, math.pi / 2, math.pi, -math.pi / 2)


@st.composite
def worlds(draw, max_n: int = 40) -> tuple[VehicleState, WorldSnapshot]:
    """An ego and a world around it: random cars, rows of axis-aligned cars, cars exactly at a range."""
    seed = draw(st.integers(0, 2**31 - 1))
    n = draw(st.integers(0, max_n))
    kind = draw(st.sampled_from(["random", "grid", "rows"]))
    rng = np.random.default_rng(seed)
    ego_theta = draw(st.sampled_from([0.0, math.pi / 2, -math.pi, 0.3]))
    ego = VehicleState(float(draw(st.sampled_from([0.0, 10.0, -3.25]))), 0.0, ego_theta, 1.0)
    if kind == "random":
        x = rng.uniform(-50, 90, n)
        y = rng.uniform(-40, 40, n)
        h = rng.uniform(-math.pi, math.pi, n)
        length, width = rng.uniform(0.5, 6.0, n), rng.uniform(0.5, 2.5, n)
    else:
        # a lot on a 2.5 m / 8 m grid: equal, axis-aligned cars whose edges line up with the rays
        x = np.round(rng.uniform(-40, 80, n) / 2.5) * 2.5
        y = np.round(rng.uniform(-30, 30, n) / 8.0) * 8.0
        if kind == "rows":
            y = np.where(rng.random(n) < 0.5, 5.0, -5.0)
        h = np.array(_GRID_HEADINGS)[rng.integers(0, 4, n)]
        length, width = np.full(n, 4.5), np.full(n, 1.8)
    if n and draw(st.booleans()):
        # one object with its nearest sample point (rear-edge midpoint) exactly at a sensor range
        rng_m = draw(st.sampled_from([80.0, 30.0, 40.0, 15.0]))
        hl = 0.5 * _SHRINK * 4.5
        x[0] = ego.x + (FRONT + rng_m + hl) * math.cos(ego_theta)
        y[0] = ego.y + (FRONT + rng_m + hl) * math.sin(ego_theta)
        h[0], length[0], width[0] = ego_theta, 4.5, 1.8
    if n > 1 and draw(st.booleans()):
        # one object on top of the ego (taken to be the ego itself)
        x[1] = ego.x + VEH.rear_to_centre * math.cos(ego_theta)
        y[1] = ego.y + VEH.rear_to_centre * math.sin(ego_theta)
    speed = np.where(rng.random(n) < 0.3, rng.uniform(-2, 5, n), 0.0)
    parked = rng.random(n) < 0.5
    return ego, WorldSnapshot(1.5, tuple(f"w{i}" for i in range(n)), x, y, h, length, width, speed, parked)


def assert_same_perception(a: Perception, b: Perception) -> None:
    assert a.ids == b.ids
    assert a.t == b.t and a.ego == b.ego
    for name in ("index", "x", "y", "heading", "length", "width", "speed", "parked", "sensors"):
        ga, gb = getattr(a, name), getattr(b, name)
        assert ga.dtype == gb.dtype, name
        assert np.array_equal(ga, gb), name


CONFIGS = (
    SensorConfig(),
    SensorConfig(min_visible_points=3),
    SensorConfig(occlusion=False),
    SensorConfig(noise_std=0.2, heading_noise_std_deg=2.0, speed_noise_std=0.1, dropout=0.2, seed=11),
    SensorConfig(camera_fov_deg=360.0, camera_setback=2.5, short_radar_setback=0.7, min_visible_points=2),
)


@SETTINGS
@given(worlds(), st.integers(0, len(CONFIGS) - 1))
def test_perceive_matches_the_reference(case, ci) -> None:
    ego, world = case
    cfg = CONFIGS[ci]
    fast, ref = SensorModel(cfg, VEH), SensorModel(cfg, VEH)
    for _ in range(2):  # twice: the noise/dropout streams must stay in step
        assert_same_perception(fast.perceive(ego, world), ref_perceive(ref, ego, world))


@pytest.mark.parametrize("dense", [0, 10**9])
def test_perceive_matches_the_reference_in_a_dense_lot(dense: int, monkeypatch: pytest.MonkeyPatch) -> None:
    """A fixed parking lot (many occluders, rays along bay edges), the ego at several poses."""
    monkeypatch.setattr(sensing, "_DENSE_PAIRS", dense)
    xs, ys, hs = [], [], []
    for row in (-5.0, 5.0, 11.0, -11.0, 21.0):
        for i in range(-8, 30):
            xs.append(2.5 * i)
            ys.append(row)
            hs.append(math.pi / 2 if row > 0 else -math.pi / 2)
    n = len(xs)
    world = WorldSnapshot(0.0, tuple(f"p{i}" for i in range(n)), np.array(xs), np.array(ys), np.array(hs),
                          np.full(n, 4.5), np.full(n, 1.8), np.zeros(n), np.ones(n, dtype=bool))
    for cfg in CONFIGS:
        fast, ref = SensorModel(cfg, VEH), SensorModel(cfg, VEH)
        for ex, th in ((0.0, 0.0), (12.5, 0.0), (30.0, math.pi), (7.3, 0.1), (20.0, math.pi / 2)):
            ego = VehicleState(ex, 0.0, th, 2.0)
            p = fast.perceive(ego, world)
            assert_same_perception(p, ref_perceive(ref, ego, world))
        assert 0 < len(p) < n  # some cars seen, many hidden


def test_perceive_edge_cases() -> None:
    m, r = SensorModel(SensorConfig(), VEH), SensorModel(SensorConfig(), VEH)
    ego = VehicleState(0.0, 0.0, 0.0)
    empty = WorldSnapshot.empty(2.0)
    assert_same_perception(m.perceive(ego, empty), ref_perceive(r, ego, empty))
    # only the ego itself, only far away objects, a single object
    for rows in ([(VEH.rear_to_centre, 0.0)], [(500.0, 0.0), (-300.0, 10.0)], [(FRONT + 5.0, 0.0)]):
        a = np.array(rows)
        k = len(a)
        w = WorldSnapshot(0.0, tuple(f"e{i}" for i in range(k)), a[:, 0], a[:, 1], np.zeros(k), np.full(k, 4.5),
                          np.full(k, 1.8), np.zeros(k), np.zeros(k, dtype=bool))
        assert_same_perception(m.perceive(ego, w), ref_perceive(r, ego, w))


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(0, 60), st.booleans())
def test_points_occluded_matches_the_reference(seed, m, grid) -> None:
    rng = np.random.default_rng(seed)
    if grid:
        cx, cy = np.round(rng.uniform(-30, 30, m) / 2.5) * 2.5, np.round(rng.uniform(-30, 30, m) / 4.0) * 4.0
        ch = np.array(_GRID_HEADINGS)[rng.integers(0, 4, m)]
    else:
        cx, cy, ch = rng.uniform(-30, 30, m), rng.uniform(-30, 30, m), rng.uniform(-math.pi, math.pi, m)
    hl, hw = rng.uniform(0.3, 3.0, m), rng.uniform(0.3, 1.2, m)
    px, py = footprint_samples(cx, cy, ch, 2 * hl, 2 * hw)
    assert np.array_equal(px, ref_footprint_samples(cx, cy, ch, 2 * hl, 2 * hw)[0])
    owner = np.repeat(np.arange(m), px.shape[1])
    keep = rng.random(owner.size) < 0.7
    px, py, owner = px.ravel()[keep], py.ravel()[keep], owner[keep]
    want = ref_points_occluded(px, py, owner, cx, cy, ch, hl, hw)
    for dense in (0, 10**9):  # both ways of pairing points with rectangles (sorting / dense table)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(sensing, "_DENSE_PAIRS", dense)
            assert np.array_equal(points_occluded(px, py, owner, cx, cy, ch, hl, hw), want)


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(0, 80), st.sampled_from([0.0, 0.5, 2.0]), st.booleans())
def test_points_in_polygon_matches_the_reference(seed, k, margin, grid) -> None:
    rng = np.random.default_rng(seed)
    nv = int(rng.integers(3, 10))
    ang = np.sort(rng.uniform(0, 2 * math.pi, nv))
    rad = rng.uniform(3.0, 12.0, nv)
    poly = np.column_stack([5.0 + rad * np.cos(ang), -2.0 + rad * np.sin(ang)])
    if grid:  # points on the vertices' coordinates: ties with the edges' y range
        poly = np.round(poly)
        px = rng.choice(poly[:, 0], k) + rng.choice([0.0, margin, -margin], k)
        py = rng.choice(poly[:, 1], k)
    else:
        px, py = rng.uniform(-15, 25, k), rng.uniform(-20, 15, k)
    want = ref_points_in_polygon(px, py, poly, margin)
    assert np.array_equal(points_in_polygon(px, py, poly, margin), want)
    assert np.array_equal(Polygon(poly).contains(px.reshape(-1, 1), py.reshape(-1, 1), margin), want)


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(1, 60), st.floats(-5.0, 60.0), st.floats(0.0, 80.0))
def test_frenet_matches_the_reference(seed, k, s_lo, span) -> None:
    rng = np.random.default_rng(seed)
    path = chain([straight(0.0, 0.0, 0.0, 20.0), arc(20.0, 0.0, 0.0, 8.0, math.pi / 2),
                  straight(28.0, 8.0, math.pi / 2, 30.0)])
    f = PathFrame(path)
    px, py = rng.uniform(-5, 40, (k, 3)), rng.uniform(-10, 45, (k, 3))
    got = f.frenet(px, py, s_lo, s_lo + span)
    want = ref_frenet(f, px, py, s_lo, s_lo + span)
    for g, w in zip(got, want, strict=True):
        assert g.shape == w.shape and np.array_equal(g, w)


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.integers(0, 30), st.booleans())
def test_clearances_match_the_reference(seed, n, grid) -> None:
    rng = np.random.default_rng(seed)
    theta = float(rng.choice([0.0, math.pi / 2, rng.uniform(-math.pi, math.pi)]))
    ego = footprint(1.0, 2.0, theta, VEH)
    if grid:  # touching / overlapping / exactly aligned neighbours
        cx = 1.0 + np.round(rng.uniform(-8, 8, n) / 0.9) * 0.9
        cy = 2.0 + np.round(rng.uniform(-8, 8, n) / 0.9) * 0.9
        h = np.array(_GRID_HEADINGS)[rng.integers(0, 4, n)]
    else:
        cx, cy, h = rng.uniform(-12, 14, n), rng.uniform(-11, 15, n), rng.uniform(-math.pi, math.pi, n)
    length, width = rng.uniform(1.0, 6.0, n), rng.uniform(0.8, 2.5, n)
    got = clearances(ego, cx, cy, h, length, width)
    want = ref_clearances(ego, cx, cy, h, length, width)
    assert got.shape == want.shape and np.array_equal(got, want)
    if n:
        assert np.all(got >= 0.0)


# ----------------------------------------------------------------------------------------------
# closed loop: the whole behavioural logic with the fast code and with the references


def _decision_key(d) -> tuple:
    det = d.detections
    p = det.perception
    seen = () if p is None else (p.ids, p.sensors.tolist(), p.x.tolist(), p.y.tolist())
    return (d.t, d.mode, d.v_des, d.target, d.leader, repr(d.obstacles), d.replan_request is None, seen,
            det.on_path, det.opposite_lane, det.leader, det.parking_leader, det.close_obstacle,
            det.long_range_obstacle, det.jam, det.junction, det.crossing, det.oncoming)


def _junction_run(turn: str) -> list[tuple]:
    from avp_sumo.behaviour.config import BehaviourConfig
    from avp_sumo.behaviour.fsm import BehaviourLogic
    from avp_sumo.behaviour.testworld import LANE, Mover, Parked, TestWorld, junction_scenario, run
    from avp_sumo.control.config import WeightTable

    sc = junction_scenario(turn, stop=True)  # type: ignore[arg-type]
    actors = [Mover("O", np.array([[50.0, 0.5 * LANE], [-80.0, 0.5 * LANE]]), 2.5),  # oncoming
              Mover("C", np.array([[-0.5 * LANE, 45.0], [-0.5 * LANE, -60.0]]), 2.5),  # crossing
              Mover("L", np.array([[-30.0, -0.5 * LANE], [60.0, -0.5 * LANE]]), 1.5)]  # leader
    actors += [Parked(f"P{i}", -35.0 + 2.5 * i, -0.5 * LANE - 4.0, -math.pi / 2) for i in range(12)]
    actors += [Parked(f"Q{i}", -35.0 + 2.5 * i, 0.5 * LANE + 4.0, math.pi / 2) for i in range(0, 12, 2)]
    cfg = SensorConfig(noise_std=0.05, dropout=0.05, seed=3)
    bl = BehaviourLogic(BehaviourConfig(), cfg, VEH, WeightTable())
    tr = run(bl, TestWorld(actors), sc.plan, VehicleState(-40.0, -0.5 * LANE, 0.0, 2.5), 40.0)
    return [_decision_key(d) for d in tr.decisions]


def test_closed_loop_matches_the_reference(monkeypatch) -> None:
    for turn in ("left", "straight"):
        fast = _junction_run(turn)
        with monkeypatch.context() as mp:
            mp.setattr(SensorModel, "perceive", lambda self, ego, world: ref_perceive(self, ego, world))
            mp.setattr(Detector, "detect", ref_detect)
            ref = _junction_run(turn)
        assert len(fast) == len(ref) > 20
        assert any(k[7] for k in fast)  # something was perceived
        for a, b in zip(fast, ref, strict=True):
            assert a == b
