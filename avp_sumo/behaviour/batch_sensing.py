"""Perception of all AVPs in one vectorised pass over (AVP, object) pairs (issue 17).

:func:`perceive_batch` gives, for every ego k, exactly what
``models[k].perceive(egos[k], world.without(ids[k]))`` gives (same visible objects, sensor masks,
indices, noise draws: ``tests/unit/test_batch_sensing.py``), but instead of one pass per ego it

* finds the candidate pairs with a uniform grid over the snapshot
  (:class:`avp_sumo.spatial.SnapshotGrid`, also used by the batched collision check), so the
  work grows with the pairs in sensor reach, not with AVPs × vehicles;
* runs the range / field-of-view / coverage tests on all pairs at once (one row per sensor);
* does the occlusion of all egos in a few calls of the per-ego code's own multi-scene routine
  (:func:`avp_sumo.behaviour.sensing._occluded`: one scene per ego and sensor group; at most 45
  scenes a call because of its int16 bearing bins, hence chunks of 22 egos).

Every quantity is computed element-wise with the same operations as the per-ego version, so the
results are bit-identical. Only the final assembly of each ego's :class:`Perception` (and its
optional noise draws) is a loop over the egos.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from avp_sumo.behaviour.sensing import N_SAMPLES, Perception, SensorModel, _occluded, _samples
from avp_sumo.control.interface import VehicleState
from avp_sumo.geometry import wrap_angles
from avp_sumo.spatial import SnapshotGrid
from avp_sumo.world import WorldSnapshot

_ONES = np.ones(N_SAMPLES, dtype=np.uint8)
_EGOS_PER_OCCLUSION_CALL = 22  # 22 egos × 2 sensor groups = 44 scenes (the routine's limit is 45)


def perceive_batch(models: Sequence[SensorModel], egos: Sequence[VehicleState], world: WorldSnapshot,
                   own: Sequence[int | None], grid: SnapshotGrid | None = None) -> list[Perception]:
    """What each ego perceives; ``own[k]``: the row of ego k in ``world`` (None: not in it).

    Equal to ``models[k].perceive(egos[k], world.without(world.ids[own[k]]))`` for every k.
    Models with different sensor or vehicle configurations are handled in separate passes.
    ``grid``: a :class:`SnapshotGrid` of ``world`` to reuse (built here when None).
    """
    n_ego = len(models)
    if not (len(egos) == len(own) == n_ego):
        raise ValueError("models, egos and own must have the same length")
    out: list[Perception | None] = [None] * n_ego
    if len(world) and grid is None:
        grid = SnapshotGrid(world.x, world.y)
    groups: dict[tuple[object, object], list[int]] = {}
    for k, m in enumerate(models):
        groups.setdefault((m.cfg, m.vehicle), []).append(k)
    for members in groups.values():
        res = _perceive_group([models[k] for k in members], [egos[k] for k in members], world,
                              [own[k] for k in members], grid)
        for k, p in zip(members, res, strict=True):
            out[k] = p
    return out  # type: ignore[return-value]


def within_reach_batch(models: Sequence[SensorModel], egos: Sequence[VehicleState], world: WorldSnapshot,
                       own: Sequence[int | None]) -> list[bool]:
    """For every k, ``models[k].anything_within_reach(egos[k], world.without(world.ids[own[k]]))``
    (``own[k]``: the row of ego k in ``world``, None: not in it), all egos in one (egos × objects)
    pass: the same element-wise arithmetic (the egos' cos and sin with :mod:`math`), so the same answers."""
    n_ego = len(models)
    if not (len(egos) == len(own) == n_ego):
        raise ValueError("models, egos and own must have the same length")
    if n_ego == 0:
        return []
    n = len(world)
    rows = np.array([-1 if i is None else i for i in own], dtype=np.int64)
    if n == 0:
        return [False] * n_ego
    rc = np.array([m.vehicle.rear_to_centre for m in models])
    cth = np.array([math.cos(e.theta) for e in egos])
    sth = np.array([math.sin(e.theta) for e in egos])
    cx = np.array([e.x for e in egos]) + rc * cth
    cy = np.array([e.y for e in egos]) + rc * sth
    dist_c = np.hypot(world.x[None, :] - cx[:, None], world.y[None, :] - cy[:, None])
    self_like = dist_c < 0.5 * np.minimum(np.array([m.vehicle.width for m in models])[:, None], world.width[None, :])
    rad = 0.5 * np.hypot(world.length, world.width)
    near = (dist_c - rad < np.array([m.reach for m in models])[:, None]) & ~self_like
    ego_rows = (rows >= 0).nonzero()[0]
    near[ego_rows, rows[ego_rows]] = False  # each ego's own row is not in its world
    # an ego whose world has no rows left (it was the only object) gets False, as len(world) == 0 does
    return near.any(axis=1).tolist()


def _perceive_group(models: list[SensorModel], egos: list[VehicleState], world: WorldSnapshot,
                    own: list[int | None], grid: SnapshotGrid | None) -> list[Perception]:
    """Perceive for a group of egos with the same sensor set: the pre-filter of all (ego, object) pairs, then each
    ego's visible objects in snapshot order.

    One pass on purpose: it repeats :meth:`SensorModel.perceive` stage by stage on the pairs' arrays, built once, so
    that the results stay bit-identical to it (see the module docstring).
    """
    m0 = models[0]
    veh = m0.vehicle
    na = len(models)
    n = len(world)
    if n == 0 or grid is None:
        return [Perception.empty(world.t, e) for e in egos]
    ex = np.array([e.x for e in egos])
    ey = np.array([e.y for e in egos])
    eth = np.array([e.theta for e in egos])
    cth = np.array([math.cos(t) for t in eth])  # math.cos: as the per-ego code (scalar)
    sth = np.array([math.sin(t) for t in eth])
    rad_all = 0.5 * np.hypot(world.length, world.width)
    # the query: every object whose centre may be within reach of the ego footprint centre
    r2c = veh.rear_to_centre
    R = m0._reach + float(rad_all.max()) + 1.0
    qa, oi = grid.pairs(ex + r2c * cth, ey + r2c * sth, R)
    own_arr = np.array([-1 if o is None else o for o in own], dtype=np.int64)
    keep = oi != own_arr[qa]
    qa, oi = qa[keep], oi[keep]
    # --- the per-ego pre-filter, element-wise on the pairs ---
    c_p, s_p = cth[qa], sth[qa]
    dxw = world.x[oi] - ex[qa]
    dyw = world.y[oi] - ey[qa]
    u = c_p * dxw + s_p * dyw
    v = -s_p * dxw + c_p * dyw
    h = world.heading[oi] - eth[qa]
    length, width = world.length[oi], world.width[oi]
    rad = rad_all[oi]
    dist_c = np.hypot(u - r2c, v)
    self_like = dist_c < 0.5 * np.minimum(veh.width, width)
    pre = ((dist_c - rad < m0._reach) & ~self_like).nonzero()[0]
    qa, oi = qa[pre], oi[pre]
    u, v, h, rad, length, width = u[pre], v[pre], h[pre], rad[pre], length[pre], width[pre]
    mask = np.zeros(pre.size, dtype=np.uint8)
    if pre.size:
        uo = u - m0._apex_col
        r = np.hypot(uo, v)
        # the per-ego test is (r − rad < range) & ((off ≤ fov) | (r ≤ rad)) with off = |bearing| −
        # half angle; off ≤ π always holds (|atan2| ≤ π), so all-round sensors need r only, and
        # the bearing is computed only where it decides: the same booleans, far fewer atan2/asin
        inr = r - rad < m0._range_col
        close = r <= rad
        cand = inr & (close | (m0._fov_col >= math.pi))
        si, pj = (inr & ~cand).nonzero()
        if si.size:
            rr = r[si, pj]
            half_angle = np.arcsin(np.minimum(1.0, rad[pj] / np.maximum(rr, 1e-9)))
            off = np.abs(np.arctan2(v[pj], uo[si, pj])) - half_angle
            cand[si, pj] = off <= m0._fov_col[si, 0]
        cand = np.logical_or.reduceat(cand, m0._group_starts, axis=0)  # (groups, pairs)
        pi, gi = cand.T.nonzero()  # candidates ordered by ego, object, group
        if pi.size:
            cu, cv, chh = u[pi] - m0._group_origin[gi], v[pi], h[pi]
            cl, cw = length[pi], width[pi]
            cc, sc = np.cos(chh), np.sin(chh)
            px, py = _samples(cu, cv, cc, sc, cl, cw)
            qx = px + m0._off_col
            pr = np.hypot(qx, py)[m0._s_off]
            pb = np.abs(np.arctan2(py, qx))[m0._s_off]
            cover = (pr < m0._s_range) & (pb <= m0._s_fov) & (gi[:, None] == m0._s_group)
            if m0.cfg.occlusion:
                _occlude(cover, qa[pi], gi, cu, cv, chh, cl, cw, cc, sc, px, py, len(m0._groups))
            seen = (cover.view(np.uint8) @ _ONES) >= m0.cfg.min_visible_points
            bits = m0._s_bits @ seen.view(np.uint8)
            np.bitwise_or.at(mask, pi, bits)
    # --- per ego: its visible objects, in snapshot order ---
    bounds = np.searchsorted(qa, np.arange(na + 1))
    out: list[Perception] = []
    ids = world.ids
    for k, (m, ego) in enumerate(zip(models, egos, strict=True)):
        lo, hi = bounds[k], bounds[k + 1]
        mk = mask[lo:hi]
        nz = mk.nonzero()[0]
        idx_w = oi[lo:hi][nz]  # rows in the full snapshot
        mk = mk[nz]
        ok = own_arr[k]
        idx = idx_w - (idx_w > ok) if ok >= 0 else idx_w  # rows in world.without(ego)
        cfg = m.cfg
        if cfg.dropout > 0.0 and idx.size:
            keep_d = m.rng.random(idx.size) >= cfg.dropout
            idx, idx_w, mk = idx[keep_d], idx_w[keep_d], mk[keep_d]
        if idx.size == 0:
            out.append(Perception.empty(world.t, ego))
            continue
        x = world.x[idx_w]
        y = world.y[idx_w]
        hd = world.heading[idx_w]
        sp = world.speed[idx_w]
        if cfg.noise_std > 0.0:
            x += m.rng.normal(0.0, cfg.noise_std, idx.size)
            y += m.rng.normal(0.0, cfg.noise_std, idx.size)
        if cfg.heading_noise_std_deg > 0.0:
            hd = wrap_angles(hd + m.rng.normal(0.0, math.radians(cfg.heading_noise_std_deg), idx.size))
        if cfg.speed_noise_std > 0.0:
            sp += m.rng.normal(0.0, cfg.speed_noise_std, idx.size)
        out.append(Perception(world.t, ego, idx, tuple([ids[i] for i in idx_w.tolist()]), x, y, hd,
                              world.length[idx_w], world.width[idx_w], sp, world.parked[idx_w], mk,
                              world.person[idx_w], m.coverage))
    return out


def _occlude(cover: np.ndarray, ego: np.ndarray, gi: np.ndarray, cu: np.ndarray, cv: np.ndarray,
             chh: np.ndarray, cl: np.ndarray, cw: np.ndarray, cc: np.ndarray, sc: np.ndarray, px: np.ndarray,
             py: np.ndarray, n_groups: int) -> None:
    """Clear the covered sample points hidden by another candidate of the same ego and group (in place).

    ``cover`` (S, C, 9); candidates are ordered by ego. One scene per (ego, group), in chunks of
    egos that the multi-scene routine can take at once.
    """
    need = np.logical_or.reduce(cover, axis=0)  # (C, 9)
    nc = gi.size
    if nc == 0:
        return
    # chunk boundaries: candidates of egos [e0, e0 + chunk)
    uniq = np.unique(ego)
    starts = np.searchsorted(ego, uniq[::_EGOS_PER_OCCLUSION_CALL])
    ends = np.append(starts[1:], nc)
    hidden = np.zeros(need.size, dtype=bool)  # flat (C · 9)
    hl, hw = 0.5 * cl, 0.5 * cw
    for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
        sub = need[a:b]
        kk = sub.ravel().nonzero()[0]
        if kk.size == 0:
            continue
        e = ego[a:b]
        # scene = (ego rank within the chunk) · groups + group
        rank = np.searchsorted(np.unique(e), e)
        scene = rank * n_groups + gi[a:b]
        own = kk // N_SAMPLES
        hid = _occluded(px[a:b].ravel()[kk], py[a:b].ravel()[kk], own, scene[own], cu[a:b], cv[a:b], chh[a:b],
                        hl[a:b], hw[a:b], scene, int(scene.max()) + 1, cc[a:b], sc[a:b])
        if hid.any():
            hidden[a * N_SAMPLES + kk[hid]] = True
    if hidden.any():
        cover &= ~hidden.reshape(need.shape)
