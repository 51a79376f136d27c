"""The MPC of many vehicles in one batched pass (issue 17).

:class:`BatchMpc` steps any number of :class:`~avp_sumo.control.mpc.OsqpController` objects at
once and returns exactly what each one's own :meth:`~avp_sumo.control.mpc.Controller.step` would:

* the reference data p of each vehicle is still built by the controller itself
  (``_build_params``: path projection, obstacles, weights: per-vehicle data of different sizes);
* the constraint bounds of all vehicles are computed in one vectorised pass (:func:`bounds_batch`,
  the same arithmetic as :meth:`~avp_sumo.control.mpc._Problem.bounds`);
* the Gauss–Newton QP data (P, q) of every vehicle comes from **one call** of the problem's
  QP-data Function mapped over the vehicles (``Function.map``, zero-copy buffers), once per SQP
  iteration; so do the predicted trajectories;
* the QPs are solved per vehicle on the controller's own OSQP workspace (its warm start, duals and
  adaptive ρ stay per vehicle), through OSQP's extension object, in one tight loop.

Because every vehicle's numbers go through the same compiled code in the same order, the moves
are bit-identical to the per-vehicle controller (``tests/unit/test_batch_mpc.py``); the
controllers stay usable on their own between batched steps (the state lives in them).
A block-diagonal OSQP problem was considered and not used: OSQP's termination test and ρ
adaptation are global, so one stiff vehicle makes every block iterate (docs/performance.md).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from avp_sumo.control.interface import ControlResult, MpcReference, VehicleState
from avp_sumo.control.model import NU, NX
from avp_sumo.control.mpc import OsqpController, _Problem


def bounds_batch(prob: _Problem, z0: np.ndarray, a_prev: np.ndarray, direction: np.ndarray,
                 l: np.ndarray, u: np.ndarray) -> None:
    """:meth:`_Problem.bounds` for K vehicles at once, written into ``l``, ``u`` (K, n_con).

    ``z0`` (K, NX) states, ``a_prev`` (K,) applied accelerations (m/s²), ``direction`` (K,) path
    directions (+1, −1, 0 unknown). Same operations element by element as the scalar version.
    """
    veh, hp, hc, ts = prob.vehicle, prob.hp, prob.hc, prob.ts
    k = z0.shape[0]
    l[:] = prob.l0
    u[:] = prob.u0
    a_p = np.minimum(np.maximum(a_prev, veh.a_min), veh.a_max)
    l[:, 2 * hc] = prob.l0[2 * hc] + a_p
    u[:, 2 * hc] = prob.u0[2 * hc] + a_p
    v0, d0 = z0[:, 3], z0[:, 4]
    a_lo = np.empty((k, hc))
    a_hi = np.empty((k, hc))
    lo = hi = a_p
    for j in range(hc):
        lo = np.maximum(veh.a_min, lo + veh.jerk_min * ts)
        hi = np.minimum(veh.a_max, hi + veh.jerk_max * ts)
        a_lo[:, j], a_hi[:, j] = lo, hi
    # M @ a per vehicle, as the scalar version's matrix-vector product (one row at a time: the same
    # summation as numpy's gemv for these tiny sizes is not guaranteed by a batched matmul)
    dv_lo = np.empty((k, hp))
    dv_hi = np.empty((k, hp))
    M = prob.M
    for i in range(k):
        np.matmul(M, a_lo[i], out=dv_lo[i])
        np.matmul(M, a_hi[i], out=dv_hi[i])
    rv = slice(prob.row_v, prob.row_v + hp)
    v_hi = np.where(direction >= 0, veh.v_max, 0.0)[:, None]
    v_lo = np.where(direction <= 0, veh.v_min, 0.0)[:, None]
    np.maximum(v_hi - v0[:, None], dv_lo, out=u[:, rv])
    np.minimum(v_lo - v0[:, None], dv_hi, out=l[:, rv])
    dd = prob._dd
    rd = slice(prob.row_d, prob.row_d + hp)
    np.maximum(veh.max_steer - d0[:, None], -dd, out=u[:, rd])
    np.minimum(-veh.max_steer - d0[:, None], dd, out=l[:, rd])


class _Mapped:
    """The QP-data and prediction Functions of one problem mapped over ``n`` vehicles, with buffers."""

    def __init__(self, prob: _Problem, n: int) -> None:
        nu, npar, nnz = prob.nu, prob.lay.n, prob.P_sparsity.nnz()
        self.n = n
        # row k of each array is vehicle k: a C-ordered (n, m) array is CasADi's column-major (m, n)
        self.P = np.zeros((n, npar))
        self.U = np.zeros((n, nu))
        self.Px = np.zeros((n, nnz))
        self.q = np.zeros((n, nu))
        self.pred = np.zeros((n, (prob.hp + 1) * NX))
        self.L = np.zeros((n, prob.n_con))
        self.Ub = np.zeros((n, prob.n_con))
        self.z0 = np.zeros((n, NX))
        self.a_prev = np.zeros(n)
        self.direction = np.zeros(n)
        fq = prob.f_qp.map(n, "serial") if n > 1 else prob.f_qp
        fp = prob.f_pred.map(n, "serial") if n > 1 else prob.f_pred
        self._fq, self._fp = fq, fp  # keep the Functions alive with their buffers
        self.qp_buf, self.qp_eval = fq.buffer()
        self.qp_buf.set_arg(0, memoryview(self.U))
        self.qp_buf.set_arg(1, memoryview(self.P))
        self.qp_buf.set_res(0, memoryview(self.Px))
        self.qp_buf.set_res(1, memoryview(self.q))
        self.pred_buf, self.pred_eval = fp.buffer()
        self.pred_buf.set_arg(0, memoryview(self.P))
        self.pred_buf.set_arg(1, memoryview(self.U))
        self.pred_buf.set_res(0, memoryview(self.pred))


class BatchMpc:
    """Steps many OSQP controllers in one batched pass; see the module docstring.

    ``times``: cumulative wall time (s) of the parts of the batched steps so far
    (``params``, ``bounds``, ``qp_data``, ``osqp``, ``finish``); ``osqp_own``: OSQP's own
    ``solve_time`` summed over the same solves (its internal timer: the floor).
    """

    def __init__(self) -> None:
        self._mapped: dict[tuple[int, int], _Mapped] = {}
        self.times: dict[str, float] = {"params": 0.0, "bounds": 0.0, "qp_data": 0.0, "osqp": 0.0,
                                        "finish": 0.0}
        self.osqp_own = 0.0
        self.solves = 0
        self.vehicle_steps = 0

    def _get(self, prob: _Problem, n: int) -> _Mapped:
        key = (id(prob), n)
        m = self._mapped.get(key)
        if m is None:
            if len(self._mapped) > 64:  # N changes with membership: keep the recent sizes only
                self._mapped.clear()
            m = self._mapped[key] = _Mapped(prob, n)
        return m

    def step(self, ctrls: Sequence[OsqpController], states: Sequence[VehicleState],
             refs: Sequence[MpcReference]) -> list[ControlResult]:
        """One MPC step of every vehicle: ``ctrls[k].step(states[k], refs[k])`` for all k, batched.

        Controllers of different problems (vehicle or MPC configurations) are grouped. Never raises
        for a vehicle's bad input: that vehicle gets the controller's fallback, as in ``step``.
        """
        n = len(ctrls)
        if not (len(states) == len(refs) == n):
            raise ValueError("ctrls, states and refs must have the same length")
        out: list[ControlResult | None] = [None] * n
        groups: dict[int, list[int]] = {}
        for k, c in enumerate(ctrls):
            if not isinstance(c, OsqpController) or c._raw is None:
                out[k] = c.step(states[k], refs[k])  # no batched path for it: its own step
                continue
            groups.setdefault(id(c.prob), []).append(k)
        for idx in groups.values():
            res = self._step_group([ctrls[k] for k in idx], [states[k] for k in idx], [refs[k] for k in idx])
            for k, r in zip(idx, res, strict=True):
                out[k] = r
        return out  # type: ignore[return-value]

    def _step_group(self, ctrls: list[OsqpController], states: list[VehicleState],
                    refs: list[MpcReference]) -> list[ControlResult]:
        tm = self.times
        t_start = time.perf_counter()
        prob = ctrls[0].prob
        n = len(ctrls)
        self.vehicle_steps += n
        m = self._get(prob, n)
        nu = prob.nu
        ok = [True] * n
        status = ["ok"] * n
        # ---- per vehicle: validation and reference data (what Controller.step does first) ----
        for k, (c, st, ref) in enumerate(zip(ctrls, states, refs, strict=True)):
            c.steps += 1
            try:
                vals = (st.x, st.y, st.theta, st.v, st.delta)
                if not all(map(math.isfinite, vals)) or not math.isfinite(st.a):
                    raise ValueError("non-finite state")
                z0 = c._z0
                z0[:] = vals
                if not c._warm:
                    c._guess[:] = 0.0
                    c._guess[0::NU] = min(max(st.a, c.vehicle.a_min), c.vehicle.a_max)
                c._build_params(z0, st.a, ref)
                m.P[k] = c.p
                m.z0[k] = z0
                m.a_prev[k] = st.a
                m.direction[k] = c._direction
                m.U[k] = c._guess
            except Exception as exc:  # noqa: BLE001 - as Controller.step: never raise
                ok[k] = False
                status[k] = f"fallback: {exc}"[:200]
        t1 = time.perf_counter()
        tm["params"] += t1 - t_start
        bounds_batch(prob, m.z0, m.a_prev, m.direction, m.L, m.Ub)
        t2 = time.perf_counter()
        tm["bounds"] += t2 - t1
        # ---- SQP iterations: QP data of all vehicles in one mapped call, then the solves ----
        solved, inacc = ctrls[0]._solved, ctrls[0]._inacc
        t_qp = 0.0
        t_os = 0.0
        own = 0.0
        ys: list[Any] = [None] * n
        for k, c in enumerate(ctrls):
            if ok[k]:
                c._raw.update_data_vec(q=None, l=m.L[k], u=m.Ub[k])
        for it in range(ctrls[0].cfg.sqp_iterations):
            ta = time.perf_counter()
            m.qp_eval()
            tb = time.perf_counter()
            t_qp += tb - ta
            for k, c in enumerate(ctrls):
                if not ok[k]:
                    continue
                raw = c._raw
                raw.update_data_mat(P_x=m.Px[k], P_i=None, A_x=None, A_i=None)
                raw.update_data_vec(q=m.q[k], l=None, u=None)
                if it == 0:
                    x_ws = c._x_last
                    x_ws[:] = c._guess
                    raw.warm_start(x_ws, c._y_last[c._y_perm])
                raw.solve()
                info = raw.info
                st_val = info.status_val
                c.qp_iterations += info.iter
                own += info.solve_time
                if st_val != solved and st_val != inacc:
                    ok[k] = False
                    status[k] = f"fallback: osqp status {info.status}"[:200]
                    continue
                sol = raw.solution
                m.U[k] = sol.x[:nu]
                ys[k] = sol.y
            t_os += time.perf_counter() - tb
        tm["qp_data"] += t_qp
        tm["osqp"] += t_os
        self.osqp_own += own
        self.solves += n * ctrls[0].cfg.sqp_iterations
        t3 = time.perf_counter()
        # ---- per vehicle: clip, shift the warm start, prediction (one mapped call) ----
        for k, c in enumerate(ctrls):
            if ok[k]:
                c._U[:] = m.U[k]
                c._y_last[:] = ys[k]
                if not np.all(np.isfinite(c._U)):
                    ok[k] = False
                    status[k] = "fallback: non-finite solution"
        m.pred_eval()
        dt_each = (time.perf_counter() - t_start) / n
        out: list[ControlResult] = []
        hp = prob.hp
        for k, (c, st) in enumerate(zip(ctrls, states, strict=True)):
            if ok[k]:
                try:
                    U = c._U
                    a, w = c._clip_first(U[0], U[1], st)
                    c._guess[:-NU] = U[NU:]
                    c._guess[-NU:] = U[-NU:]
                    c._warm = True
                    pred = m.pred[k].reshape(hp + 1, NX).copy()
                    fb = False
                except Exception as exc:  # noqa: BLE001
                    ok[k] = False
                    status[k] = f"fallback: {exc}"[:200]
            if not ok[k]:
                a, w, pred = c._fallback(st)
                fb = True
            c.solve_times.append(dt_each)
            out.append(ControlResult(a=float(a), w_delta=float(w), predicted=pred, solve_time_s=dt_each,
                                     fallback=fb, status=status[k]))
        tm["finish"] += time.perf_counter() - t3
        return out
