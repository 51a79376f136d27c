"""The sensor-health expectations of all AVPs in one vectorised pass (issue 17).

Every step, each AVP's :class:`~avp_sumo.behaviour.tracking.PerceptionPipeline` predicts its tracks
to the step's time and asks which of them each sensor should see
(:meth:`~avp_sumo.behaviour.tracking.SensorHealth.expected`: sample points in the shrunk sectors,
lines of sight clear of the other tracks). That is the largest part of the tracking (about 40 numpy
calls per AVP on arrays of 5–40 tracks). :func:`expected_batch` does it for all AVPs at once:

* the tracks of all AVPs stacked (one row each, with its AVP's pose and ranges as columns);
* the sector tests on all rows at once;
* the occlusion of all AVPs in a few calls of the multi-scene routine
  (:func:`avp_sumo.behaviour.sensing._occluded`, one scene per AVP and line-of-sight origin; at most
  45 scenes a call because of its int16 bearing bins).

Every quantity is computed element-wise with the same operations as the per-AVP method (the AVP's
cos and sin with :mod:`math`, as there), so the results are bit-identical
(``tests/unit/test_batch_tracking.py``). :func:`prepare_tracking` hands each pipeline its
prediction and expectations (:meth:`~avp_sumo.behaviour.tracking.PerceptionPipeline.prepare`); the
pipeline's next step uses them when it is for that time, pose and ranges, else it computes them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from avp_sumo.behaviour.sensing import N_SAMPLES, _occluded, _samples
from avp_sumo.behaviour.tracking import PerceptionPipeline, Prediction, SensorHealth, sigma_pos
from avp_sumo.control.interface import VehicleState

_ONES9 = np.ones(N_SAMPLES, dtype=np.uint8)
_MAX_SCENES = 45  # the multi-scene occlusion routine's limit (int16 bearing bins)


def prepare_tracking(t: float, pipelines: Sequence[PerceptionPipeline], egos: Sequence[VehicleState],
                     ranges: Sequence[np.ndarray]) -> None:
    """Predict every pipeline's tracks to ``t`` (s) and compute what its sensors should see of them
    from ``egos[k]`` with ``ranges[k]`` (m per sensor), all AVPs in one pass; handed to each pipeline
    for its next step (nothing of the pipelines changes here)."""
    preds = [pl.tracker.predicted(t) for pl in pipelines]
    exps = expected_batch([pl.health for pl in pipelines], egos, preds,
                          [pl.tracker.h for pl in pipelines], [pl.tracker.length for pl in pipelines],
                          [pl.tracker.width for pl in pipelines], ranges)
    for pl, ego, rng, pred, exp in zip(pipelines, egos, ranges, preds, exps, strict=True):
        pl.prepare(ego, rng, pred, exp)


def expected_batch(healths: Sequence[SensorHealth], egos: Sequence[VehicleState], preds: Sequence[Prediction],
                   hs: Sequence[np.ndarray], lengths: Sequence[np.ndarray], widths: Sequence[np.ndarray],
                   ranges: Sequence[np.ndarray]) -> list[np.ndarray]:
    """For every k, ``healths[k].visible(egos[k], X[:, 0], X[:, 1], h, length, width, ranges[k],
    (X[:, 0], X[:, 1], h, length, width, sigma_pos(P)), owned=True)`` with ``X``, ``P`` = ``preds[k].X``,
    ``.P`` and ``h``, ``length``, ``width`` = ``hs[k]``, ``lengths[k]``, ``widths[k]``: (S, N_k) booleans.

    Monitors with different sensor geometry (:attr:`SensorHealth.geometry_key`) go in separate passes."""
    n = len(healths)
    if not (len(egos) == len(preds) == len(hs) == len(lengths) == len(widths) == len(ranges) == n):
        raise ValueError("expected_batch: all arguments must have the same length")
    out: list[np.ndarray | None] = [None] * n
    groups: dict[tuple[object, ...], list[int]] = {}
    for k, h in enumerate(healths):
        if len(hs[k]) == 0:
            out[k] = np.zeros((len(h.sensors), 0), dtype=bool)
        else:
            groups.setdefault(h.geometry_key, []).append(k)
    for members in groups.values():
        res = _visible_group(healths[members[0]], [egos[k] for k in members], [preds[k] for k in members],
                             [hs[k] for k in members], [lengths[k] for k in members],
                             [widths[k] for k in members], [ranges[k] for k in members])
        for k, e in zip(members, res, strict=True):
            out[k] = e
    return out  # type: ignore[return-value]


def _visible_group(hm: SensorHealth, egos: list[VehicleState], preds: list[Prediction], hs: list[np.ndarray],
                   lengths: list[np.ndarray], widths: list[np.ndarray], ranges: list[np.ndarray]) -> list[np.ndarray]:
    """:func:`expected_batch` for AVPs of one sensor geometry (``hm``'s), none without tracks.

    One pass on purpose: it repeats :meth:`SensorHealth.visible` (owned occluders) stage by stage on
    the stacked rows, so that the results stay bit-identical to it."""
    if len(egos) == 1:  # one AVP: the per-AVP method itself (the stacking would only add calls)
        X, h = preds[0].X, hs[0]
        return [hm.visible(egos[0], X[:, 0], X[:, 1], h, lengths[0], widths[0], ranges[0],
                           (X[:, 0], X[:, 1], h, lengths[0], widths[0], sigma_pos(preds[0].P)), owned=True)]
    g = hm._geom
    counts = np.array([len(h) for h in hs], dtype=np.intp)
    bounds = np.concatenate([[0], np.cumsum(counts)])
    # the AVPs' own values with math.cos / math.sin (as the per-AVP method), one row per track
    ex = np.repeat(np.array([e.x for e in egos]), counts)
    ey = np.repeat(np.array([e.y for e in egos]), counts)
    th = np.repeat(np.array([e.theta for e in egos]), counts)
    c = np.repeat(np.array([math.cos(e.theta) for e in egos]), counts)
    s = np.repeat(np.array([math.sin(e.theta) for e in egos]), counts)
    X = np.concatenate([p.X for p in preds])
    x, y = X[:, 0], X[:, 1]
    h = np.concatenate(hs)
    length, width = np.concatenate(lengths), np.concatenate(widths)
    dx, dy = x - ex, y - ey
    u, v = c * dx + s * dy, -s * dx + c * dy
    hr = h - th
    ch, sh = np.cos(hr), np.sin(hr)
    px, py = _samples(u, v, ch, sh, length, width)  # (N, 9) ego frame, rear axle origin
    qx = px - g.apex  # (S, N, 9) relative to each sensor's apex
    lim = np.repeat(np.stack([hm.cfg.coverage_shrink * r for r in ranges], axis=1), counts, axis=1)  # (S, N)
    inside = np.hypot(qx, py) < lim[:, :, None]
    if g.front.size:
        inside[g.front] &= np.abs(np.arctan2(py, qx[g.front])) <= g.fov_lim
    if hm.occlusion:
        sig = sigma_pos(np.concatenate([p.P for p in preds]))
        hidden = _hidden_group(hm, counts, bounds, u, v, hr, ch, sh, px, py, inside, length, width, sig)
        inside &= ~hidden[g.los]
    seen = (inside.view(np.uint8).reshape(-1, N_SAMPLES) @ _ONES9).reshape(len(hm.sensors), -1) >= hm.min_points
    return [seen[:, a:b] for a, b in zip(bounds[:-1].tolist(), bounds[1:].tolist(), strict=True)]


def _hidden_group(hm: SensorHealth, counts: np.ndarray, bounds: np.ndarray, u: np.ndarray, v: np.ndarray,
                  hr: np.ndarray, ch: np.ndarray, sh: np.ndarray, px: np.ndarray, py: np.ndarray,
                  inside: np.ndarray, length: np.ndarray, width: np.ndarray, sig: np.ndarray) -> np.ndarray:
    """(origins, N, 9): :meth:`SensorHealth._hidden` (owned) of every AVP; one scene per (AVP, origin),
    the AVPs in chunks the multi-scene routine can take at once."""
    g = hm._geom
    n_o = len(g.origins)
    grow = hm.cfg.occlusion_margin + sig
    hl, hw = 0.5 * length + grow, 0.5 * width + grow
    need = np.logical_or.reduceat(inside, g.los_starts, axis=0) if g.los_sorted \
        else np.stack([inside[g.los == k].any(axis=0) for k in range(n_o)])
    hidden = np.zeros((n_o,) + px.shape, dtype=bool)
    per_call = max(1, _MAX_SCENES // n_o)
    n_avp = counts.size
    for a0 in range(0, n_avp, per_call):
        a1 = min(n_avp, a0 + per_call)
        r0, r1 = int(bounds[a0]), int(bounds[a1])
        kk = need[:, r0:r1].reshape(n_o, -1).nonzero()  # (origin, flat point within the chunk)
        if kk[0].size == 0:
            continue
        m = r1 - r0
        org, flat = kk
        rank = np.repeat(np.arange(a1 - a0), counts[a0:a1])  # AVP of each row of the chunk
        row = flat // N_SAMPLES
        ppx = px[r0:r1].ravel()[flat] - g.origin_arr[org]
        ppy = py[r0:r1].ravel()[flat]
        owner = row + org * m  # rectangles: origin-major, the chunk's rows in each
        sl = slice(r0, r1)
        if n_o == 1:
            hid = _occluded(ppx, ppy, owner, rank[row], u[sl] - g.origins[0], v[sl], hr[sl], hl[sl], hw[sl], rank,
                            a1 - a0, ch[sl], sh[sl])
        else:
            rgrp = (rank[None, :] * n_o + np.arange(n_o)[:, None]).ravel()
            hid = _occluded(ppx, ppy, owner, rank[row] * n_o + org, np.concatenate([u[sl] - o for o in g.origins]),
                            np.tile(v[sl], n_o), np.tile(hr[sl], n_o), np.tile(hl[sl], n_o), np.tile(hw[sl], n_o),
                            rgrp, (a1 - a0) * n_o, np.tile(ch[sl], n_o), np.tile(sh[sl], n_o))
        part = np.zeros((n_o, m * N_SAMPLES), dtype=bool)
        part[org[hid], flat[hid]] = True
        hidden[:, r0:r1] = part.reshape(n_o, m, N_SAMPLES)
    return hidden
