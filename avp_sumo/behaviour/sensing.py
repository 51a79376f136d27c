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
no SUMO import. The arrays are small (tens to hundreds of entries), so the cost
is mostly per numpy call: all sensors and both line-of-sight groups are done in
one pass (one row per sensor; the groups' occlusion scenes share one call in
disjoint bearing-bin ranges). Typical cost: about 0.2–0.3 ms per step with 200
vehicles in the snapshot (see ``benchmarks/sensing_bench.py``). The results are
bit-identical to the straightforward per-group version kept as the reference in
``tests/unit/test_sensing_reference.py``.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.behaviour.config import SensorConfig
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
_HALF_SHRINK = 0.5 * _SHRINK
_SAMPLE_U = _SAMPLE_UNIT[None, :, 0]
_SAMPLE_V = _SAMPLE_UNIT[None, :, 1]
# corners (hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw) as sign columns (multiplying by ±1 is exact)
_CORNER_U = np.array([1.0, -1.0, -1.0, 1.0])[:, None]
_CORNER_V = np.array([1.0, 1.0, -1.0, -1.0])[:, None]
_MIN_MAX = np.array([0, 3])
_FULL_SPAN = np.array([-np.pi, np.pi])[:, None]
_TWO_PI = 2.0 * np.pi
_ONES = np.ones(N_SAMPLES, dtype=np.uint8)
# occlusion pairs: a dense (intervals × points) membership table up to this many cells, else sorting
_DENSE_PAIRS = 12000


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
    ``ego``: the ego state the perception was computed for. ``person``: the
    object is a pedestrian (from :attr:`WorldSnapshot.person`; None = none is).
    ``coverage``: the free-space range each sensor reports (m, in :data:`SENSOR_BITS`
    order: its configured range, 0 for a blind one), or None when unknown.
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
    person: np.ndarray | None = None
    coverage: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.person is None:
            object.__setattr__(self, "person", np.zeros(len(self.ids), dtype=bool))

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
    def empty(t: float, ego: VehicleState, coverage: np.ndarray | None = None) -> Perception:
        z = np.zeros(0)
        return Perception(t, ego, np.zeros(0, dtype=int), (), z, z, z, z, z, z,
                          np.zeros(0, dtype=bool), np.zeros(0, dtype=np.uint8), coverage=coverage)


def footprint_samples(x: np.ndarray, y: np.ndarray, heading: np.ndarray, length: np.ndarray,
                      width: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The nine sample points (N, 9) x and y of N footprints (centre, corners, edge midpoints)."""
    return _samples(x, y, np.cos(heading), np.sin(heading), length, width)


def _samples(x: np.ndarray, y: np.ndarray, c: np.ndarray, s: np.ndarray, length: np.ndarray,
             width: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`footprint_samples` given ``c``, ``s`` = cos, sin of the headings."""
    c, s = c[:, None], s[:, None]
    u = _SAMPLE_U * (_HALF_SHRINK * length)[:, None]
    v = _SAMPLE_V * (_HALF_SHRINK * width)[:, None]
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
    return _occluded(px, py, owner, None, cx, cy, ch, hl, hw, None, 1)


def _occluded(px: np.ndarray, py: np.ndarray, owner: np.ndarray, pgrp: np.ndarray | None, cx: np.ndarray,
              cy: np.ndarray, ch: np.ndarray, hl: np.ndarray, hw: np.ndarray, rgrp: np.ndarray | None,
              ngroups: int, c: np.ndarray | None = None, s: np.ndarray | None = None) -> np.ndarray:
    """:func:`points_occluded` for several independent scenes at once.

    Point k only meets the rectangles with ``rgrp == pgrp[k]`` (both None: one
    scene). Every point/rectangle quantity is computed element-wise exactly as
    in the one-scene case, so the result equals one call per scene; the scenes
    share the numpy call overhead. ``c``, ``s``: cos and sin of ``ch`` when the
    caller has them already. At most 45 scenes (bins are int16).

    One function on purpose: the bearing-bin tables are built and consumed in the same pass; split, the intermediate
    (intervals, points) arrays would be handed from call to call.
    """
    k = px.size
    out = np.zeros(k, dtype=bool)
    m = cx.size
    if k == 0 or m == 0:
        return out
    rc = np.hypot(cx, cy)
    bc = np.arctan2(cy, cx)
    if c is None or s is None:
        c, s = np.cos(ch), np.sin(ch)
    # angular half-spans of the rectangles around their centre bearings (corner bearings)
    ux = _CORNER_U * hl
    uy = _CORNER_V * hw
    qx = cx + c * ux - s * uy
    qy = cy + s * ux + c * uy
    d = (np.arctan2(qy, qx) - bc + np.pi) % _TWO_PI - np.pi  # wrap_angles, (4, M)
    d.sort(axis=0)
    lohi = d[_MIN_MAX]  # rows: min, max over the corners
    circ = np.hypot(hl, hw)
    inside = rc <= circ  # origin (nearly) inside: test everything exactly
    lohi = np.where(inside, _FULL_SPAN, lohi)
    r_near = np.maximum(rc - circ, 0.0)
    pr = np.hypot(px, py)
    pb = np.arctan2(py, px)
    # bearing buckets (0.5°): a rectangle covers the bins b_lo .. b_lo + span - 1 (mod nb) that its
    # angular span touches; a point meets only the rectangles covering its own bin (pairs ~ K·few
    # instead of K·M), then only those that start nearer than it and are not its owner
    nb = _N_BINS
    scale = nb / (2.0 * np.pi)
    # bin numbers are small: int16 holds them (and the scene offsets) exactly
    pbin = np.minimum(((pb + np.pi) * scale).astype(np.int16), nb - 1)
    b = np.floor((bc + lohi + np.pi) * scale).astype(np.int16)
    span = np.minimum(b[1] - b[0] + 1, nb)
    lo = b[0] % nb
    end = lo + span
    rect = None
    wrap = (end > nb).nonzero()[0]
    if wrap.size:  # an interval across ±π: split it in two, [lo, nb) and [0, end - nb)
        lo = np.concatenate([lo, np.zeros(wrap.size, dtype=np.int16)])
        span = np.concatenate([np.minimum(end, nb) - lo[:m], end[wrap] - nb])
        rect = np.concatenate([np.arange(m), wrap])
    # scene g owns the bins [g·nb, (g+1)·nb); intervals no longer wrap, so membership is one
    # unsigned comparison in a dense (intervals, points) table of small integers
    if pgrp is not None and rgrp is not None and ngroups > 1:
        pbin = pbin + (pgrp * nb).astype(np.int16)
        lo = lo + (rgrp * nb if rect is None else (rgrp * nb)[rect]).astype(np.int16)
    if k * lo.size <= _DENSE_PAIRS:
        member = (pbin - lo[:, None]).view(np.uint16) < span.view(np.uint16)[:, None]
        f = member.ravel().nonzero()[0]
        mj = f // k
        ki = f - mj * k
    else:  # many points and rectangles: sort the points by bin, look the intervals up
        order = pbin.argsort(kind="stable")
        sb = pbin[order]
        first = sb.searchsorted(lo, side="left")
        cnt = sb.searchsorted(lo + span, side="left") - first
        cs = cnt.cumsum()
        mj = np.arange(lo.size).repeat(cnt)
        ki = order[np.arange(int(cs[-1])) + (first - (cs - cnt)).repeat(cnt)]
    if rect is not None:
        mj = rect[mj]
    keep = (mj != owner[ki]) & (pr[ki] > r_near[mj])
    ki, mj = ki[keep], mj[keep]
    if ki.size == 0:
        return out
    # exact Liang–Barsky test per pair (see segments_blocked); per-rectangle terms first
    ox = -(c * cx + s * cy)
    oy = s * cx - c * cy
    cj, sj = c[mj], s[mj]
    pxk, pyk = px[ki], py[ki]
    with np.errstate(divide="ignore", invalid="ignore"):
        ix = 1.0 / (cj * pxk + sj * pyk)
        iy = 1.0 / ((-s)[mj] * pxk + cj * pyk)
        t1 = (-hl - ox)[mj] * ix
        t2 = (hl - ox)[mj] * ix
        t3 = (-hw - oy)[mj] * iy
        t4 = (hw - oy)[mj] * iy
        tlo = np.maximum(np.maximum(np.minimum(t1, t2), np.minimum(t3, t4)), 0.0)
        thi = np.minimum(np.minimum(np.maximum(t1, t2), np.maximum(t3, t4)), 1.0)
        hit = tlo < thi
    out[ki[hit]] = True
    return out


def noise_stream(seed: int, vehicle_id: str) -> np.random.Generator:
    """The sensor-noise Generator of one vehicle: seeded with ``seed`` (``sensors.seed`` after
    :func:`~avp_sumo.sumo.runner.resolve_seeds`, i.e. derived from ``--seed``), a CRC-32 of the
    word ``sensors`` (so it is not the localisation stream of the same vehicle) and a CRC-32 of
    ``vehicle_id`` (a stable hash, unlike Python's salted ``hash()``): the same inputs give the same
    draws in every process; another seed or another vehicle, other draws."""
    return np.random.default_rng([int(seed), zlib.crc32(b"sensors"), zlib.crc32(vehicle_id.encode("utf-8"))])


class SensorModel:
    """The ego's sensor set, built once per vehicle; :meth:`perceive` every step.

    ``cfg``: ranges, fields of view, mountings, noise; ``vehicle``: the ego's
    geometry (the front sensors are mounted relative to its front bumper, the
    surround view at its footprint centre).

    Long class because :meth:`perceive` is one pass (see there); the rest is the per-vehicle set-up it reuses.
    """

    def __init__(self, cfg: SensorConfig, vehicle: VehicleConfig, stream: str = "") -> None:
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
        self.rng = noise_stream(cfg.seed, stream)
        # Everything below is the per-step work of all sensors and groups at once, laid out as
        # rows (one per sensor, in group order) so that each numpy call serves every sensor.
        order = [(gi, origin, sen) for gi, (origin, g) in enumerate(self._groups) for sen in g]
        offsets = sorted({origin - sen.origin for _, origin, sen in order})
        self._apex_col = np.array([sen.origin for _, _, sen in order])[:, None]  # (S, 1) sensor apexes
        self._range_col = np.array([sen.range for _, _, sen in order])[:, None]
        self._fov_col = np.array([sen.half_fov for _, _, sen in order])[:, None]
        self._group_starts = np.array([i for i, (gi, _, _) in enumerate(order) if i == 0 or order[i - 1][0] != gi])
        self._group_origin = np.array([origin for origin, _ in self._groups])
        # apex offsets of the points (traced from the group origin), per sensor; an all-round
        # sensor has no field-of-view test (|bearing| <= inf always holds, like no test)
        self._off_col = np.array(offsets)[:, None, None]
        self._s_off = np.array([offsets.index(origin - sen.origin) for _, origin, sen in order])
        self._s_group = np.array([gi for gi, _, _ in order])[:, None, None]
        self._s_range = np.array([sen.range for _, _, sen in order])[:, None, None]
        self._s_fov = np.array([sen.half_fov if sen.half_fov < math.pi else math.inf
                                for _, _, sen in order])[:, None, None]
        # a blind sensor (fault injection) contributes no bit: it sees nothing
        blind = {SENSOR_BITS[name] for name in cfg.blind}
        self._s_bits = np.array([0 if sen.bit in blind else sen.bit for _, _, sen in order], dtype=np.uint8)
        by_name = {sen.name: sen for sen in self.sensors}
        self.coverage = np.array([0.0 if SENSOR_BITS[name] in blind else by_name[name].range
                                  for name in SENSOR_BITS])
        self.coverage.setflags(write=False)
        self._prepared: tuple[VehicleState, WorldSnapshot, Perception] | None = None
        self._prepared_reach: tuple[VehicleState, WorldSnapshot, bool] | None = None

    def prepare(self, ego: VehicleState, world: WorldSnapshot, perception: Perception) -> None:
        """Hand in the result of the next :meth:`perceive` call, computed elsewhere (the batched
        tick's one pass for all AVPs, :mod:`avp_sumo.behaviour.batch_sensing`). It is used only if
        that call is for these very ``ego`` and ``world`` objects, and only once."""
        self._prepared = (ego, world, perception)

    def prepare_reach(self, ego: VehicleState, world: WorldSnapshot, within: bool) -> None:
        """Hand in the result of the next :meth:`anything_within_reach` call, computed elsewhere (the
        batched tick, :func:`avp_sumo.behaviour.batch_sensing.within_reach_batch`); used only if that
        call is for these very ``ego`` and ``world`` objects, and only once."""
        self._prepared_reach = (ego, world, within)

    @property
    def reach(self) -> float:
        """The farthest sensor's reach (m) from the footprint centre (:meth:`anything_within_reach`)."""
        return self._reach

    @property
    def max_range(self) -> float:
        """Largest distance (m) from the rear axle at which anything can be seen."""
        return max(s.origin + s.range for s in self.sensors)

    def anything_within_reach(self, ego: VehicleState, world: WorldSnapshot) -> bool:
        """Whether any object of ``world`` (without the ego) comes within the farthest sensor's reach
        of ``ego``'s footprint centre, whatever the fields of view, occlusion or faults: ground truth,
        as the lot's infrastructure knows it (the start-up check's "nothing there to confirm")."""
        pre = self._prepared_reach
        if pre is not None:
            self._prepared_reach = None
            if pre[0] is ego and pre[1] is world:
                return pre[2]
        if len(world) == 0:
            return False
        cth, sth = math.cos(ego.theta), math.sin(ego.theta)
        cx = ego.x + self.vehicle.rear_to_centre * cth
        cy = ego.y + self.vehicle.rear_to_centre * sth
        dist_c = np.hypot(world.x - cx, world.y - cy)
        self_like = dist_c < 0.5 * np.minimum(self.vehicle.width, world.width)
        rad = 0.5 * np.hypot(world.length, world.width)
        return bool(np.any((dist_c - rad < self._reach) & ~self_like))

    def perceive(self, ego: VehicleState, world: WorldSnapshot) -> Perception:
        """The objects of ``world`` the ego sees from state ``ego`` (rear-axle reference).

        ``world`` must not contain the ego itself (use ``WorldSnapshot.without``);
        as a safeguard, an object whose centre lies within half a car width of the
        ego's footprint centre is taken to be the ego and ignored.

        One pass on purpose: the ego-frame coordinates, candidate rows and sample-point coverage are computed once
        for all sensors, and :func:`avp_sumo.behaviour.batch_sensing.perceive_batch` mirrors it stage by stage.
        """
        pre = self._prepared
        if pre is not None:
            self._prepared = None
            if pre[0] is ego and pre[1] is world:
                return pre[2]
        n = len(world)
        if n == 0:
            return Perception.empty(world.t, ego, self.coverage)
        cth, sth = math.cos(ego.theta), math.sin(ego.theta)
        # object centres and headings in the ego frame (rear axle origin, x forward)
        dxw = world.x - ego.x
        dyw = world.y - ego.y
        u = cth * dxw + sth * dyw
        v = -sth * dxw + cth * dyw
        h = world.heading - ego.theta
        length, width = world.length, world.width
        rad = 0.5 * np.hypot(length, width)
        dist_c = np.hypot(u - self.vehicle.rear_to_centre, v)
        self_like = dist_c < 0.5 * np.minimum(self.vehicle.width, width)
        pre = ((dist_c - rad < self._reach) & ~self_like).nonzero()[0]
        if pre.size == 0:
            return Perception.empty(world.t, ego, self.coverage)
        if pre.size < n:
            u, v, h, rad = u[pre], v[pre], h[pre], rad[pre]
            length, width = length[pre], width[pre]
        # candidates per sensor (one row each): the circumscribed circle meets the sector (conservative)
        uo = u - self._apex_col
        r = np.hypot(uo, v)
        half_angle = np.arcsin(np.minimum(1.0, rad / np.maximum(r, 1e-9)))
        off = np.abs(np.arctan2(v, uo)) - half_angle
        cand = (r - rad < self._range_col) & ((off <= self._fov_col) | (r <= rad))
        cand = np.logical_or.reduceat(cand, self._group_starts, axis=0)  # (groups, n)
        gi, oi = cand.nonzero()  # candidate rows, grouped, each group in snapshot order
        if oi.size == 0:
            return Perception.empty(world.t, ego, self.coverage)
        cu, cv, chh = u[oi] - self._group_origin[gi], v[oi], h[oi]
        cl, cw = length[oi], width[oi]
        cc, sc = np.cos(chh), np.sin(chh)
        px, py = _samples(cu, cv, cc, sc, cl, cw)  # (C, 9), relative to the group origin
        # coverage (S, C, 9) of the sample points by each sensor (only its own group's rows)
        qx = px + self._off_col
        pr = np.hypot(qx, py)[self._s_off]
        pb = np.abs(np.arctan2(py, qx))[self._s_off]
        cover = (pr < self._s_range) & (pb <= self._s_fov) & (gi[:, None] == self._s_group)
        need = np.logical_or.reduce(cover, axis=0)
        if self.cfg.occlusion:
            kk = need.ravel().nonzero()[0]
            if kk.size:
                own = kk // N_SAMPLES
                hidden = _occluded(px.ravel()[kk], py.ravel()[kk], own, gi[own], cu, cv, chh, 0.5 * cl, 0.5 * cw,
                                   gi, len(self._groups), cc, sc)
                if np.logical_or.reduce(hidden):
                    vis = need.ravel().copy()
                    vis[kk[hidden]] = False
                    cover &= vis.reshape(need.shape)
        seen = (cover.view(np.uint8) @ _ONES) >= self.cfg.min_visible_points  # (S, C) visible points
        bits = self._s_bits @ seen.view(np.uint8)  # distinct bits: sum == or
        mask = np.zeros(pre.size, dtype=np.uint8)
        np.bitwise_or.at(mask, oi, bits)
        nz = mask.nonzero()[0]
        idx = pre[nz]
        mask = mask[nz]
        if self.cfg.dropout > 0.0 and idx.size:
            keep = self.rng.random(idx.size) >= self.cfg.dropout
            idx, mask = idx[keep], mask[keep]
        if idx.size == 0:
            return Perception.empty(world.t, ego, self.coverage)
        x = world.x[idx]  # fancy indexing copies
        y = world.y[idx]
        hd = world.heading[idx]
        sp = world.speed[idx]
        if self.cfg.noise_std > 0.0:
            x += self.rng.normal(0.0, self.cfg.noise_std, idx.size)
            y += self.rng.normal(0.0, self.cfg.noise_std, idx.size)
        if self.cfg.heading_noise_std_deg > 0.0:
            hd = wrap_angles(hd + self.rng.normal(0.0, math.radians(self.cfg.heading_noise_std_deg), idx.size))
        if self.cfg.speed_noise_std > 0.0:
            sp += self.rng.normal(0.0, self.cfg.speed_noise_std, idx.size)
        ids = world.ids
        return Perception(world.t, ego, idx, tuple([ids[i] for i in idx.tolist()]), x, y, hd, world.length[idx],
                          world.width[idx], sp, world.parked[idx], mask, world.person[idx], self.coverage)


def _half_fov(fov_deg: float) -> float:
    return min(math.pi, 0.5 * math.radians(fov_deg))
