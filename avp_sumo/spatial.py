"""A uniform-grid spatial index over a world snapshot, for the batched tick (issue 17).

Pure numpy. :class:`SnapshotGrid` is built once per snapshot (one sort) and answers "which objects
may be within r of these query points" for many queries at once, as (query, object) pairs. The
batched perception and the batched collision check (:func:`near_pairs`) both use it, so their
work grows with the pairs that are actually near, not with AVPs × vehicles.
"""

from __future__ import annotations

import numpy as np

from avp_sumo.world import WorldSnapshot


class SnapshotGrid:
    """A uniform grid over the footprint centres of a snapshot (cell size ``cell`` m).

    :meth:`pairs` returns, for query points and a radius, every object whose centre lies in a cell
    that meets the query square (a superset of the objects within the radius; callers apply
    their exact test). Built once per snapshot: one sort.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, cell: float = 20.0) -> None:
        self.cell = float(cell)
        self.n = int(x.size)
        if self.n == 0:
            self.order = np.zeros(0, dtype=np.int64)
            return
        self.x0 = float(x.min())
        self.y0 = float(y.min())
        cx = np.floor((x - self.x0) / self.cell).astype(np.int64)
        cy = np.floor((y - self.y0) / self.cell).astype(np.int64)
        self.nx = int(cx.max()) + 1
        self.ny = int(cy.max()) + 1
        key = cy * self.nx + cx
        self.order = np.argsort(key, kind="stable")
        self.keys = key[self.order]

    def pairs(self, xq: np.ndarray, yq: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """(query index, object index) of the candidate pairs, sorted by query then object."""
        nq = int(xq.size)
        if self.n == 0 or nq == 0:
            z = np.zeros(0, dtype=np.int64)
            return z, z
        c = self.cell
        ix0 = np.clip(np.floor((xq - radius - self.x0) / c).astype(np.int64), 0, self.nx - 1)
        ix1 = np.clip(np.floor((xq + radius - self.x0) / c).astype(np.int64), 0, self.nx - 1)
        iy0 = np.floor((yq - radius - self.y0) / c).astype(np.int64)
        iy1 = np.floor((yq + radius - self.y0) / c).astype(np.int64)
        # a query square entirely outside the grid gets nothing
        outside = (xq + radius < self.x0) | (xq - radius > self.x0 + c * self.nx) \
            | (iy1 < 0) | (iy0 > self.ny - 1)
        iy0 = np.clip(iy0, 0, self.ny - 1)
        iy1 = np.clip(iy1, 0, self.ny - 1)
        nrow = np.where(outside, 0, iy1 - iy0 + 1)
        q = np.repeat(np.arange(nq), nrow)
        if q.size == 0:
            z = np.zeros(0, dtype=np.int64)
            return z, z
        first_row = np.cumsum(nrow) - nrow
        row = iy0[q] + (np.arange(q.size) - first_row[q])
        # one contiguous run of the sorted keys per (query, grid row)
        lo = np.searchsorted(self.keys, row * self.nx + ix0[q], side="left")
        hi = np.searchsorted(self.keys, row * self.nx + ix1[q], side="right")
        cnt = hi - lo
        tot = int(cnt.sum())
        if tot == 0:
            z = np.zeros(0, dtype=np.int64)
            return z, z
        qq = np.repeat(q, cnt)
        start = np.cumsum(cnt) - cnt
        pos = np.arange(tot) - np.repeat(start, cnt) + np.repeat(lo, cnt)
        obj = self.order[pos]
        key = qq * self.n + obj
        key.sort()
        return key // self.n, key % self.n


def near_pairs(grid: SnapshotGrid, x: np.ndarray, y: np.ndarray, xq: np.ndarray, yq: np.ndarray,
               half: float, own: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (query k, object j) with |x_j − xq_k| < half and |y_j − yq_k| < half, j ≠ own[k].

    ``x``, ``y``: the object centres the grid was built on (m); ``own[k]``: the row of query k's
    own vehicle (−1: none). Sorted by query, then object: the same pairs in the same order as the
    dense (K, N) box test followed by ``nonzero()``.
    """
    qa, oi = grid.pairs(xq, yq, half)
    keep = (np.abs(x[oi] - xq[qa]) < half) & (np.abs(y[oi] - yq[qa]) < half) & (oi != own[qa])
    return qa[keep], oi[keep]


def clearance_pairs_near(grid: SnapshotGrid, world: WorldSnapshot, xs: np.ndarray, ys: np.ndarray,
                         corners: np.ndarray, own: np.ndarray,
                         half: float = 15.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The orchestrator's collision check of K AVPs, on the grid: pairs and their clearances.

    AVP k (rear axle at ``xs[k]``, ``ys[k]``, footprint ``corners[k]`` (4, 2) from
    :func:`avp_sumo.metrics.footprint`, snapshot row ``own[k]`` or −1) is checked against every
    snapshot vehicle whose centre lies in the ``half`` box around its rear axle. Returns the
    pairs (AVP k, row j) sorted by AVP then row, and the clearance of each (m, 0 = overlap):
    the same pairs and the same arithmetic as the dense (K, N) version.
    """
    from avp_sumo.metrics import clearances_pairs

    ii, jj = near_pairs(grid, world.x, world.y, xs, ys, half, own)
    d = clearances_pairs(corners[ii, :, 0].T, corners[ii, :, 1].T, world.x[jj], world.y[jj], world.heading[jj],
                         world.length[jj], world.width[jj])
    return ii, jj, d
