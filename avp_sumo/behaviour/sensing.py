"""On-board sensor model (paper section II): radars, cameras, occlusion, noise.

The ego carries a front long-range radar, a front short-range radar, a front
camera and surround-view cameras. Each sensor is a circular sector (range, field
of view) whose apex sits on the vehicle's longitudinal axis. Other vehicles
hide what is behind them: an object is seen by a sensor when at least
``SensorConfig.min_visible_points`` of its nine sample points (centre, corners,
edge midpoints) lie inside the sector with an unobstructed line of sight, i.e.
the segment from the sensor to the point crosses no *other* footprint
(Fig. 5: a parked car hides a jam behind it). Lines of sight are traced from
the front-most front sensor for the three front sensors and from the footprint
centre for the surround view; a bearing-bucket pre-filter keeps the exact
segment/rectangle tests to the few pairs that can intersect.

Everything is vectorised with numpy and works on a
:class:`~avp_sumo.world.WorldSnapshot` (ground truth, without the ego itself);
no SUMO import. Typical cost: about 0.5 ms per step with 200 vehicles in
the snapshot (see ``benchmarks/sensing_bench.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from avp_sumo.behaviour.config import SensorConfig
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import wrap_angles
from avp_sumo.world import WorldSnapshot

#: Bit of each sensor in :attr:`Perception.sensors`.
LONG_RADAR = 1
SHORT_RADAR = 2
CAMERA = 4
SURROUND = 8
SENSOR_BITS: dict[str, int] = {"long_radar": LONG_RADAR, "short_radar": SHORT_RADAR,
                               "camera": CAMERA, "surround": SURROUND}

# Sample points of a footprint in units of (half length, half width); slightly
# shrunk so that a ray grazing a neighbour's edge is not blocked by round-off.
_SAMPLE_UNIT = np.array([[0.0, 0.0], [1, 1], [-1, 1], [-1, -1], [1, -1],
                         [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=float)
_SHRINK = 0.97
_N_BINS = 720  # bearing buckets of the occlusion pre-filter (0.5°)
N_SAMPLES = len(_SAMPLE_UNIT)


@dataclass(frozen=True, slots=True)
class Sensor:
    """One sensor: ``origin`` metres ahead of the rear axle on the vehicle axis, facing forward.

    ``range`` in m, ``half_fov`` in rad (π for an all-round sensor), ``bit`` its
    flag in :attr:`Perception.sensors`.
    """

    name: str
    bit: int
    origin: float
    range: float
    half_fov: float


@dataclass(frozen=True, eq=False)
class Perception:
    """What the ego perceives at one instant: the visible objects, as parallel arrays of length K.

    ``index``: row of each object in the :class:`WorldSnapshot` it came from
    (bookkeeping only); ``ids``: its id (used by the detections as the stand-in
    for a tracker's data association). ``x``, ``y``: measured footprint centre
    (m, internal frame); ``heading`` (rad); ``length``, ``width`` (m);
    ``speed`` (m/s, signed along heading); ``parked``: classified as parked in a
    bay; ``sensors``: bit mask of the sensors that saw it (:data:`SENSOR_BITS`).
    ``ego``: the ego state the perception was computed for.
    """

    t: float
    ego: VehicleState
    index: np.ndarray
    ids: tuple[str, ...]
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    length: np.ndarray
    width: np.ndarray
    speed: np.ndarray
    parked: np.ndarray
    sensors: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)

    def seen_by(self, name: str) -> np.ndarray:
        """Boolean mask of the objects seen by sensor ``name`` (a key of :data:`SENSOR_BITS`)."""
        return (self.sensors & SENSOR_BITS[name]) != 0

    def sensor_names(self, k: int) -> tuple[str, ...]:
        """Names of the sensors that saw object ``k``."""
        return tuple(n for n, b in SENSOR_BITS.items() if int(self.sensors[k]) & b)

    def find(self, obj_id: str) -> int | None:
        """Row of the object with id ``obj_id``, or None when it is not perceived."""
        try:
            return self.ids.index(obj_id)
        except ValueError:
            return None

    @staticmethod
    def empty(t: float, ego: VehicleState) -> Perception:
        z = np.zeros(0)
        return Perception(t, ego, np.zeros(0, dtype=int), (), z, z, z, z, z, z,
                          np.zeros(0, dtype=bool), np.zeros(0, dtype=np.uint8))


def footprint_samples(x: np.ndarray, y: np.ndarray, heading: np.ndarray, length: np.ndarray,
                      width: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nine sample points (N, 9) x and y of N footprints (centre, corners, edge midpoints)."""
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    u = _SAMPLE_UNIT[None, :, 0] * (0.5 * _SHRINK * length)[:, None]
    v = _SAMPLE_UNIT[None, :, 1] * (0.5 * _SHRINK * width)[:, None]
    return x[:, None] + c * u - s * v, y[:, None] + s * u + c * v


def segments_blocked(px: np.ndarray, py: np.ndarray, cx: np.ndarray, cy: np.ndarray, ch: np.ndarray,
                     hl: np.ndarray, hw: np.ndarray) -> np.ndarray:
    """Which segments origin→(px, py) cross which rectangles: (K, M) boolean.

    Frame: the origin is (0, 0). Rectangles: centres (cx, cy) (M,), headings ch,
    half length hl and half width hw (m). Liang–Barsky clipping of each segment
    against each rectangle in the rectangle's own frame.
    """
    c, s = np.cos(ch), np.sin(ch)
    # origin in each rectangle frame (M,)
    ox = -(c * cx + s * cy)
    oy = s * cx - c * cy
    # segment direction in each rectangle frame (K, M)
    dx = c[None, :] * px[:, None] + s[None, :] * py[:, None]
    dy = -s[None, :] * px[:, None] + c[None, :] * py[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        ix = 1.0 / dx
        iy = 1.0 / dy
        t1 = (-hl - ox) * ix
        t2 = (hl - ox) * ix
        t3 = (-hw - oy) * iy
        t4 = (hw - oy) * iy
        tlo = np.maximum(np.maximum(np.minimum(t1, t2), np.minimum(t3, t4)), 0.0)
        thi = np.minimum(np.minimum(np.maximum(t1, t2), np.maximum(t3, t4)), 1.0)
        return tlo < thi


def points_occluded(px: np.ndarray, py: np.ndarray, owner: np.ndarray, cx: np.ndarray, cy: np.ndarray,
                    ch: np.ndarray, hl: np.ndarray, hw: np.ndarray) -> np.ndarray:
    """Which points (K,) are hidden from the origin by a rectangle (M,) other than their ``owner``.

    A cheap angular/range pre-filter selects the (point, rectangle) pairs where
    the rectangle's angular span (seen from the origin) contains the point's
    bearing and the rectangle starts nearer than the point; only those pairs
    get the exact Liang–Barsky test of :func:`segments_blocked`.
    """
    k = px.size
    rc = np.hypot(cx, cy)
    bc = np.arctan2(cy, cx)
    c, s = np.cos(ch), np.sin(ch)
    # angular half-spans of the rectangles around their centre bearings (corner bearings)
    ux = np.stack([hl, -hl, -hl, hl])
    uy = np.stack([hw, hw, -hw, -hw])
    qx = cx + c * ux - s * uy
    qy = cy + s * ux + c * uy
    d = wrap_angles(np.arctan2(qy, qx) - bc)  # (4, M)
    lo, hi = d.min(axis=0), d.max(axis=0)
    inside = rc <= np.hypot(hl, hw)  # origin (nearly) inside: test everything exactly
    lo = np.where(inside, -np.pi, lo)
    hi = np.where(inside, np.pi, hi)
    r_near = np.maximum(rc - np.hypot(hl, hw), 0.0)
    pr = np.hypot(px, py)
    pb = np.arctan2(py, px)
    # bucket the bearings: each rectangle is listed in every bin its span touches, so a
    # point meets only the rectangles of its own bin (pairs ~ K·few instead of K·M)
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


class SensorModel:
    """The ego's sensor set, built once per vehicle; :meth:`perceive` every step.

    ``cfg``: ranges, fields of view, mountings, noise; ``vehicle``: the ego's
    geometry (the front sensors are mounted relative to its front bumper, the
    surround view at its footprint centre).
    """

    def __init__(self, cfg: SensorConfig, vehicle: VehicleConfig) -> None:
        self.cfg = cfg
        self.vehicle = vehicle
        front = vehicle.rear_to_front_bumper
        self.sensors: tuple[Sensor, ...] = (
            Sensor("long_radar", LONG_RADAR, front - cfg.long_radar_setback, cfg.long_radar_range,
                   _half_fov(cfg.long_radar_fov_deg)),
            Sensor("short_radar", SHORT_RADAR, front - cfg.short_radar_setback, cfg.short_radar_range,
                   _half_fov(cfg.short_radar_fov_deg)),
            Sensor("camera", CAMERA, front - cfg.camera_setback, cfg.camera_range,
                   _half_fov(cfg.camera_fov_deg)),
            Sensor("surround", SURROUND, vehicle.rear_to_centre, cfg.surround_range, math.pi),
        )
        # Lines of sight are traced once per group: the front sensors from the front-most of
        # them (their apexes differ by ~1 m, which changes what is hidden very little), the
        # surround view from the footprint centre. Ranges and fields of view use each apex.
        front_s = tuple(sen for sen in self.sensors if sen.half_fov < math.pi)
        round_s = tuple(sen for sen in self.sensors if sen.half_fov >= math.pi)
        self._groups = [(max(sen.origin for sen in g), g) for g in (front_s, round_s) if g]
        self._reach = max(abs(sen.origin - vehicle.rear_to_centre) + sen.range for sen in self.sensors)
        self.rng = np.random.default_rng(cfg.seed)

    @property
    def max_range(self) -> float:
        """Largest distance (m) from the rear axle at which anything can be seen."""
        return max(s.origin + s.range for s in self.sensors)

    def perceive(self, ego: VehicleState, world: WorldSnapshot) -> Perception:
        """The objects of ``world`` the ego sees from state ``ego`` (rear-axle reference).

        ``world`` must not contain the ego itself (use ``WorldSnapshot.without``);
        as a safeguard, an object whose centre lies within half a car width of the
        ego's footprint centre is taken to be the ego and ignored.
        """
        n = len(world)
        if n == 0:
            return Perception.empty(world.t, ego)
        cth, sth = math.cos(ego.theta), math.sin(ego.theta)
        # object centres and headings in the ego frame (rear axle origin, x forward)
        dxw = world.x - ego.x
        dyw = world.y - ego.y
        u = cth * dxw + sth * dyw
        v = -sth * dxw + cth * dyw
        h = world.heading - ego.theta
        rad = 0.5 * np.hypot(world.length, world.width)
        self_like = np.hypot(u - self.vehicle.rear_to_centre, v) < 0.5 * np.minimum(self.vehicle.width, world.width)

        mask = np.zeros(n, dtype=np.uint8)
        pre = np.nonzero((np.hypot(u - self.vehicle.rear_to_centre, v) - rad < self._reach) & ~self_like)[0]
        if pre.size == 0:
            return Perception.empty(world.t, ego)
        u, v, h, rad = u[pre], v[pre], h[pre], rad[pre]
        length, width = world.length[pre], world.width[pre]
        for origin, sens in self._groups:
            cand = np.zeros(pre.size, dtype=bool)
            polar: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
            for sen in sens:
                if sen.origin not in polar:
                    uo = u - sen.origin
                    r = np.hypot(uo, v)
                    # conservative: the circumscribed circle meets the sector
                    half_angle = np.arcsin(np.minimum(1.0, rad / np.maximum(r, 1e-9)))
                    polar[sen.origin] = (r, np.abs(np.arctan2(v, uo)) - half_angle, r <= rad)
                r, off, inside = polar[sen.origin]
                cand |= (r - rad < sen.range) & ((off <= sen.half_fov) | inside)
            ci = np.nonzero(cand)[0]
            if ci.size == 0:
                continue
            cu, cv, chh = u[ci] - origin, v[ci], h[ci]
            px, py = footprint_samples(cu, cv, chh, length[ci], width[ci])  # (C, 9), origin-relative
            cover = []
            ppolar: dict[float, tuple[np.ndarray, np.ndarray]] = {}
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
            if self.cfg.occlusion and ci.size > 1:
                kk = np.nonzero(need.ravel())[0]
                if kk.size:
                    flat = need.ravel().copy()
                    flat[kk] = ~points_occluded(px.ravel()[kk], py.ravel()[kk], kk // N_SAMPLES,
                                                cu, cv, chh, 0.5 * length[ci], 0.5 * width[ci])
                    los = flat.reshape(px.shape)
            for sen, cov in cover:
                seen = np.count_nonzero(cov & los, axis=1) >= self.cfg.min_visible_points
                mask[pre[ci[seen]]] |= sen.bit

        idx = np.nonzero(mask)[0]
        if self.cfg.dropout > 0.0 and idx.size:
            idx = idx[self.rng.random(idx.size) >= self.cfg.dropout]
        if idx.size == 0:
            return Perception.empty(world.t, ego)
        x = world.x[idx].copy()
        y = world.y[idx].copy()
        hd = world.heading[idx].copy()
        sp = world.speed[idx].copy()
        if self.cfg.noise_std > 0.0:
            x += self.rng.normal(0.0, self.cfg.noise_std, idx.size)
            y += self.rng.normal(0.0, self.cfg.noise_std, idx.size)
        if self.cfg.heading_noise_std_deg > 0.0:
            hd = wrap_angles(hd + self.rng.normal(0.0, math.radians(self.cfg.heading_noise_std_deg), idx.size))
        if self.cfg.speed_noise_std > 0.0:
            sp += self.rng.normal(0.0, self.cfg.speed_noise_std, idx.size)
        ids = tuple(world.ids[i] for i in idx)
        return Perception(world.t, ego, idx, ids, x, y, hd, world.length[idx].copy(), world.width[idx].copy(),
                          sp, world.parked[idx].copy(), mask[idx])


def _half_fov(fov_deg: float) -> float:
    return min(math.pi, 0.5 * math.radians(fov_deg))
