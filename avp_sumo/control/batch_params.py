"""The MPC reference data p of many vehicles in one vectorised pass (issue 17).

:func:`build_params_batch` writes, for every vehicle k, the same parameter vector that
``ctrls[k]._build_params(z0[k], a_prev[k], refs[k])`` would write (and updates the controllers'
projection hint, direction and target cache the same way), bit for bit
(``tests/unit/test_batch_mpc.py``). The array work of the per-vehicle version — projection on
the path around the hint, the arc length, the predicted progress along the horizon, the path
samples there — runs once for all vehicles on a :class:`PathBank` (every vehicle's path
concatenated, rebuilt when a path changes); the small per-vehicle parts (target, leader,
obstacle slots, weights) stay a Python loop of scalar work.

Every array quantity is computed element-wise with the operations of the per-vehicle code
(``np.searchsorted`` is replaced by a vectorised binary search with the same "left" result;
``math.cos``/``math.sin`` stay scalar), which is what keeps the result identical.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from avp_sumo.control.interface import MpcReference
from avp_sumo.control.model import NX
from avp_sumo.control.mpc import _N_OBS, _N_REF, _N_WEIGHTS, OsqpController, _PathCache
from avp_sumo.planning.path import Path

_WINDOW_BACK = 4  # Path.project: the window around a hint is [hint − 4, hint + window)


class PathBank:
    """All paths in use, concatenated: x, y, s, heading, curvature·direction… and segment bounds."""

    def __init__(self) -> None:
        self._paths: dict[int, tuple[Path, int]] = {}  # id → (path, base offset)
        self._dirty = True
        self.x = self.y = self.s = self.h = self.k = self.d = np.zeros(0)
        self.seg_lo = self.seg_hi = np.zeros(0, dtype=np.int64)

    def bases(self, paths: Sequence[Path], caches: Sequence[_PathCache]) -> np.ndarray:
        """Offset of each path in the bank (rebuilt from exactly these paths when one is new)."""
        ids = [id(p) for p in paths]
        if any(i not in self._paths or self._paths[i][0] is not p for i, p in zip(ids, paths, strict=True)):
            self._rebuild(paths, caches)
        return np.array([self._paths[i][1] for i in ids], dtype=np.int64)

    def _rebuild(self, paths: Sequence[Path], caches: Sequence[_PathCache]) -> None:
        uniq: dict[int, tuple[Path, _PathCache]] = {}
        for p, pc in zip(paths, caches, strict=True):
            uniq.setdefault(id(p), (p, pc))
        self._paths = {}
        xs, ys, ss, hs, ks, ds, los, his = [], [], [], [], [], [], [], []
        base = 0
        for i, (p, pc) in uniq.items():
            n = len(p)
            self._paths[i] = (p, base)
            xs.append(p.x)
            ys.append(p.y)
            ss.append(p.s)
            hs.append(p.heading)
            ks.append(p.curvature)
            ds.append(p.direction)
            # segment bounds of every sample (the constant-direction piece it belongs to)
            seg = np.searchsorted(pc.ends, np.arange(n))
            los.append(pc.starts[seg] + base)
            his.append(pc.ends[seg] + base)
            base += n
        self.x, self.y, self.s = np.concatenate(xs), np.concatenate(ys), np.concatenate(ss)
        self.h, self.k, self.d = np.concatenate(hs), np.concatenate(ks), np.concatenate(ds)
        self.seg_lo = np.concatenate(los).astype(np.int64)
        self.seg_hi = np.concatenate(his).astype(np.int64)


def _searchsorted_left(a: np.ndarray, lo: np.ndarray, hi: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per row, ``lo + np.searchsorted(a[lo:hi], v, 'left')``: (K, M) values, (K, 1) bounds."""
    lo = np.broadcast_to(lo, v.shape).copy()
    hi = np.broadcast_to(hi, v.shape).copy()
    while True:
        act = lo < hi
        if not act.any():
            return lo
        mid = (lo + hi) >> 1
        go_right = act & (a[np.minimum(mid, a.size - 1)] < v)
        go_left = act & ~go_right
        lo = np.where(go_right, mid + 1, lo)
        hi = np.where(go_left, mid, hi)


def build_params_batch(ctrls: Sequence[OsqpController], z0: np.ndarray, a_prev: np.ndarray,
                       refs: Sequence[MpcReference], P: np.ndarray, bank: PathBank) -> np.ndarray:
    """Fill the rows of ``P`` (K, n_par) as each controller's ``_build_params``; returns dir0 (K,).

    ``z0`` (K, NX) states, ``a_prev`` (K,) applied accelerations; the controllers' guesses are
    their current ``_guess``. All controllers share one problem.

    Long on purpose: it follows :meth:`Controller._build_params` stage by stage, vectorised over the vehicles, so
    that the two can be compared and stay bit for bit the same.
    """
    c0 = ctrls[0]
    lay, cfg, veh = c0.lay, c0.cfg, c0.vehicle
    hp, ts = cfg.hp, cfg.ts
    nk = len(ctrls)
    paths = [r.path for r in refs]
    caches = []
    hints = np.zeros(nk, dtype=np.int64)
    full = []  # vehicles without a hint: the full search of Path.project
    for k, (c, ref) in enumerate(zip(ctrls, refs, strict=True)):
        pc = c._path_cache
        if pc is None or pc.path is not ref.path:
            pc = c._path_cache = _PathCache(ref.path)
            c._hint = None
        caches.append(pc)
        hint = ref.path_index if ref.path_index is not None else c._hint
        if hint is None:
            full.append(k)
        else:
            hints[k] = hint
    base = bank.bases(paths, caches)
    lens = np.array([len(p) for p in paths], dtype=np.int64)
    # ---- projection around the hint (Path.project), all vehicles at once ----
    window = 80
    lo = np.maximum(0, hints - _WINDOW_BACK)
    hi = np.minimum(lens, hints + window)
    span = np.arange(window + _WINDOW_BACK)
    # samples past hi repeat the last one: argmin returns the first minimum, so they never win
    cols = np.minimum(lo[:, None] + span[None, :], (hi - 1)[:, None]) + base[:, None]
    d2 = (bank.x[cols] - z0[:, 0:1]) ** 2 + (bank.y[cols] - z0[:, 1:2]) ** 2
    idx = lo + d2.argmin(axis=1)
    for k in full:
        idx[k] = paths[k].project(float(z0[k, 0]), float(z0[k, 1]), None)
    g = idx + base
    lo_g, hi_g = bank.seg_lo[g], bank.seg_hi[g]
    dir0 = bank.d[g].copy()
    dir0[dir0 == 0.0] = 1.0  # float(direction) or 1.0
    hd = bank.h[g]
    ch = np.array([math.cos(v) for v in hd.tolist()])
    sh = np.array([math.sin(v) for v in hd.tolist()])
    s0 = bank.s[g] + dir0 * (ch * (z0[:, 0] - bank.x[g]) + sh * (z0[:, 1] - bank.y[g]))
    # predicted progress from each shifted previous solution (trapezoid: exact, v linear in time)
    a_seq = np.stack([c._guess[c._a_seq_idx] for c in ctrls])
    v = z0[:, 3:4] + ts * np.cumsum(a_seq, axis=1)
    v_all = np.concatenate((z0[:, 3:4], v), axis=1)
    dist = np.cumsum(0.5 * ts * (v_all[:, :-1] + v_all[:, 1:]), axis=1)
    s_i = np.clip(s0[:, None] + dir0[:, None] * dist, bank.s[lo_g][:, None], bank.s[hi_g][:, None])
    ii = _searchsorted_left(bank.s, base[:, None], (base + lens)[:, None], s_i)
    ii = np.clip(ii, lo_g[:, None], hi_g[:, None])
    refs_v = P[:, lay.refs:lay.refs + _N_REF * hp].reshape(nk, hp, _N_REF)
    refs_v[:, :, 0] = bank.x[ii]
    refs_v[:, :, 1] = bank.y[ii]
    refs_v[:, :, 2] = bank.h[ii]
    rk = bank.d[ii] * bank.k[ii]
    refs_v[:, :, 3] = rk
    refs_v[:, :, 4] = np.arctan(veh.wheelbase * rk) if cfg.steer_feedforward else 0.0
    P[:, lay.z0:lay.z0 + NX] = z0
    P[:, lay.a_prev] = a_prev
    P[:, lay.dir0] = dir0
    # ---- the small per-vehicle parts: weights, speed, lane, target, leader, obstacles ----
    wcols = P[:, lay.w:lay.w + _N_WEIGHTS]
    infl = 0.5 * veh.width + cfg.obs_margin
    n_obs = lay.n_obs
    idx_l = idx.tolist()
    s0_l = s0.tolist()
    for k, (c, ref) in enumerate(zip(ctrls, refs, strict=True)):
        c._hint = idx_l[k]
        c._direction = float(dir0[k])
        p = P[k]
        wts = ref.weights
        acc_on = 1.0 if (ref.leader is not None and wts.W_ACC > 0.0) else 0.0
        q4 = max(wts.Q4, cfg.q4_floor)
        q4_over = cfg.acc_overspeed_weight if acc_on else 0.0
        wcols[k] = (wts.W_L, cfg.W_o, wts.W_ACC, wts.Q1, wts.Q2, wts.Q3, q4, wts.Q5, wts.R1, wts.R2, q4_over)
        x0, y0, th0 = float(z0[k, 0]), float(z0[k, 1]), float(z0[k, 2])
        c._set_goal_params(p, ref, x0, y0, th0, s0_l[k])
        if acc_on:
            gap, vl = ref.leader  # type: ignore[misc]
            p[lay.leader:lay.leader + 3] = (gap, vl, 1.0)
        else:
            p[lay.leader:lay.leader + 3] = (1e3, 0.0, 0.0)
        if n_obs:
            obs = p[lay.obs:lay.obs + _N_OBS * n_obs].reshape(n_obs, _N_OBS)
            obs[:] = c._obs_far
            ob = ref.obstacles
            if ob:
                if len(ob) > n_obs:
                    d2o = [(o.x - z0[k, 0]) ** 2 + (o.y - z0[k, 1]) ** 2 for o in ob]
                    ob = [ob[j] for j in np.argsort(d2o)[:n_obs]]
                for j, o in enumerate(ob):
                    obs[j] = (o.x, o.y, o.heading, o.speed, 0.5 * o.length + infl, 0.5 * o.width + infl, 1.0)
    np.sqrt(wcols, out=wcols)
    return dir0
