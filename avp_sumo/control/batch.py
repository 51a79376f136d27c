"""The MPC of many vehicles in one batched pass (issue 17).

:class:`BatchMpc` steps any number of :class:`~avp_sumo.control.mpc.OsqpController` objects at
once and returns exactly what each one's own :meth:`~avp_sumo.control.mpc.Controller.step` would:

* the reference data p of all vehicles is built in one vectorised pass
  (:mod:`avp_sumo.control.batch_params`: projection, progress and path samples for all at once;
  target, leader and obstacle slots in a scalar loop);
* the constraint bounds of all vehicles are computed in one vectorised pass (:func:`bounds_batch`,
  the same arithmetic as :meth:`~avp_sumo.control.mpc._Problem.bounds`);
* the Gauss–Newton QP data (P, q) of every vehicle comes from **one call** of the problem's
  QP-data Function mapped over the vehicles (``Function.map``, zero-copy buffers), once per SQP
  iteration; so do the predicted trajectories;
* the QPs are solved either (``solver="loop"``) per vehicle on the controller's own OSQP
  workspace (its warm start, duals and adaptive ρ stay per vehicle) in one tight loop through
  OSQP's extension object, or (``solver="block"``) as one block-diagonal OSQP problem: one
  values-only update, one warm start (assembled from every vehicle's own shifted primal and
  duals) and one solve per SQP iteration for all vehicles.

With ``"loop"`` every vehicle's numbers go through the same compiled code in the same order, so
the moves are bit-identical to the per-vehicle controller (``tests/unit/test_batch_mpc.py``).
With ``"block"`` OSQP's termination test and adaptive ρ are global, so the moves agree within
OSQP's tolerance (the test states the bound); it removes the per-vehicle Python around OSQP
(docs/performance.md has the figures). Either way the warm starts live in the controllers, which
stay usable on their own between batched steps.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from avp_sumo.control.batch_params import PathBank, build_params_batch
from avp_sumo.control.interface import ControlResult, MpcReference, VehicleState
from avp_sumo.control.model import NU, NX
from avp_sumo.control.mpc import OsqpController, _Problem, reverse_floor

log = logging.getLogger(__name__)


def bounds_batch(prob: _Problem, z0: np.ndarray, a_prev: np.ndarray, direction: np.ndarray,
                 l: np.ndarray, u: np.ndarray, v_floor: np.ndarray | None = None) -> None:
    """:meth:`_Problem.bounds` for K vehicles at once, written into ``l``, ``u`` (K, n_con).

    ``z0`` (K, NX) states, ``a_prev`` (K,) applied accelerations (m/s²), ``direction`` (K,) path
    directions (+1, −1, 0 unknown), ``v_floor`` (K,) reverse-speed floors (m/s, NaN: none).
    Same operations element by element as the scalar version.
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
    v_lo = np.where(direction <= 0, veh.v_min, 0.0)
    if v_floor is not None:
        use = (direction < 0) & ~np.isnan(v_floor)
        v_lo = np.where(use, np.maximum(v_lo, np.minimum(np.nan_to_num(v_floor), 0.0)), v_lo)
    v_lo = v_lo[:, None]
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


class _Block:
    """One block-diagonal OSQP problem holding the QPs of ``n`` vehicles (one block each).

    P and A are block-diagonal with the per-vehicle sparsity, so one values-only update per SQP
    iteration, one warm start and one ``solve`` serve every vehicle. OSQP's termination test and
    adaptive ρ are global: the solution agrees with the per-vehicle solves within OSQP's
    tolerance, not bit for bit. Rows of a vehicle that is not solved this step get a trivial
    block (P = I, q = 0, free bounds).

    Just over the limit: building, updating and solving one block-diagonal problem share its index maps.
    """

    def __init__(self, c0: OsqpController, n: int) -> None:
        import osqp
        import scipy.sparse as sp

        prob, cfg = c0.prob, c0.cfg
        self.n, self.nu, self.m = n, prob.nu, prob.n_con
        row, colind = c0._P_ind
        nnz = prob.P_sparsity.nnz()
        self.diag = np.array([i for j in range(prob.nu) for i in range(colind[j], colind[j + 1]) if row[i] == j])
        pd = np.zeros(nnz)
        pd[self.diag] = 1.0
        blk = sp.csc_matrix((pd + 0.1, row, colind), shape=(prob.nu, prob.nu))
        P = sp.block_diag([blk] * n, format="csc")
        P.sort_indices()
        A = sp.block_diag([c0._A] * n, format="csc")
        self.l = np.tile(prob.l0.clip(-1e30, 1e30), n)
        self.u = np.tile(prob.u0.clip(-1e30, 1e30), n)
        self.solver = osqp.OSQP()
        self.solver.setup(P, np.zeros(n * prob.nu), A, self.l, self.u, verbose=False, eps_abs=cfg.osqp_eps,
                          eps_rel=cfg.osqp_eps, max_iter=cfg.osqp_max_iter, polishing=False, warm_starting=True,
                          adaptive_rho=True, check_termination=5)
        self.raw = self.solver._solver
        self.solved = c0._solved
        self.inacc = c0._inacc
        self.Px = np.zeros((n, nnz))
        self.q = np.zeros((n, prob.nu))
        self.x0 = np.zeros((n, prob.nu))
        self.y0 = np.zeros((n, prob.n_con))
        self.free_l = np.full(prob.n_con, -1e30)
        self.free_u = np.full(prob.n_con, 1e30)
        self.unit = pd

    def set_bounds(self, m: _Mapped, ok: list[bool]) -> None:
        L = self.l.reshape(self.n, self.m)
        U = self.u.reshape(self.n, self.m)
        np.clip(m.L, -1e30, 1e30, out=L)
        np.clip(m.Ub, -1e30, 1e30, out=U)
        for k, good in enumerate(ok):
            if not good:
                L[k], U[k] = self.free_l, self.free_u
        self.raw.update_data_vec(q=None, l=self.l, u=self.u)

    def solve(self, m: _Mapped, ctrls: list[OsqpController], ok: list[bool], status: list[str], ys: list[Any],
              it: int, owner: BatchMpc) -> bool:
        """One SQP iteration's QPs of all vehicles in one OSQP solve; False when it did not solve."""
        Px, q = self.Px, self.q
        Px[:] = m.Px
        q[:] = m.q
        finite = np.isfinite(Px).all(axis=1) & np.isfinite(q).all(axis=1)
        for k in (~finite | ~np.array(ok)).nonzero()[0].tolist():
            if ok[k]:  # non-finite QP data: that vehicle falls back, the others are solved
                ok[k] = False
                status[k] = "fallback: non-finite QP data"
                self.l.reshape(self.n, self.m)[k] = self.free_l
                self.u.reshape(self.n, self.m)[k] = self.free_u
                self.raw.update_data_vec(q=None, l=self.l, u=self.u)
            Px[k] = self.unit
            q[k] = 0.0
        raw = self.raw
        raw.update_data_mat(P_x=Px.ravel(), P_i=None, A_x=None, A_i=None)
        raw.update_data_vec(q=q.ravel(), l=None, u=None)
        if it == 0:
            for k, c in enumerate(ctrls):
                if ok[k]:
                    self.x0[k] = c._guess
                    self.y0[k] = c._y_last[c._y_perm]
                else:
                    self.x0[k] = 0.0
                    self.y0[k] = 0.0
            raw.warm_start(self.x0.ravel(), self.y0.ravel())
        raw.solve()
        info = raw.info
        owner.osqp_own += info.solve_time + info.update_time
        if info.status_val != self.solved and info.status_val != self.inacc:
            return False
        owner.block_solves += 1
        sol = raw.solution
        x = sol.x.reshape(self.n, self.nu)
        y = sol.y.reshape(self.n, self.m)
        for k, c in enumerate(ctrls):
            if ok[k]:
                c.qp_iterations += info.iter
                m.U[k] = x[k]
                ys[k] = y[k]
        return True


class BatchMpc:
    """Steps many OSQP controllers in one batched pass; see the module docstring.

    ``solver``: ``"loop"`` (default): each vehicle's QP on its own OSQP workspace, moves
    bit-identical to ``Controller.step``; ``"block"``: all vehicles' QPs as one block-diagonal
    OSQP problem (one solve per SQP iteration; moves within OSQP's tolerance of the per-vehicle
    ones; if the block problem does not solve, that step falls back to the loop).
    ``times``: cumulative wall time (s) of the parts of the batched steps so far
    (``params``, ``bounds``, ``qp_data``, ``osqp``, ``finish``); ``osqp_own``: OSQP's own
    ``solve_time + update_time`` summed over the same solves (its internal timers: the floor).

    Long class because :meth:`_step_group` mirrors :meth:`Controller.step` (see there); the rest groups the
    controllers and caches the blocks.
    """

    def __init__(self, solver: str = "loop") -> None:
        if solver not in ("loop", "block"):
            raise ValueError(f"unknown batched QP solver {solver!r} (known: loop, block)")
        self.solver = solver
        self._mapped: dict[tuple[int, int], _Mapped] = {}
        self._blocks: dict[tuple[int, int], _Block] = {}
        self._bank = PathBank()
        self.times: dict[str, float] = {"params": 0.0, "bounds": 0.0, "qp_data": 0.0, "osqp": 0.0,
                                        "finish": 0.0}
        self.osqp_own = 0.0
        self.solves = 0
        self.vehicle_steps = 0
        self.block_failures = 0
        self.block_solves = 0
        self.params_fallbacks = 0  # batched reference passes that raised (then done per vehicle)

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

    def _params(self, prob: _Problem, m: _Mapped, good: list[int], ctrls: list[OsqpController],
                refs: list[MpcReference], ok: list[bool], status: list[str]) -> None:
        """The reference data of the vehicles ``good`` into ``m.P`` (one vectorised pass; per vehicle
        as ``_build_params`` if that pass raises, so a bad reference costs only its own vehicle)."""
        allk = len(good) == m.n
        try:
            if allk:
                m.direction[:] = build_params_batch(ctrls, m.z0, m.a_prev, refs, m.P, self._bank)
            else:
                sub = np.zeros((len(good), m.P.shape[1]))
                d = build_params_batch(ctrls, m.z0[good], m.a_prev[good], refs, sub, self._bank)
                m.P[good] = sub
                m.direction[good] = d
            return
        except Exception as exc:  # noqa: BLE001 - redo per vehicle: exactly the per-vehicle behaviour
            log.debug("batched QP data failed (%s); built per vehicle", exc)
            self.params_fallbacks += 1
        for k, c, ref in zip(good, ctrls, refs, strict=True):
            try:
                c._build_params(c._z0, float(m.a_prev[k]), ref)
                m.P[k] = c.p
                m.direction[k] = c._direction
            except Exception as exc:  # noqa: BLE001 - as Controller.step: never raise
                ok[k] = False
                status[k] = f"fallback: {exc}"[:200]

    def _solve_loop(self, m: _Mapped, ctrls: list[OsqpController], ok: list[bool], status: list[str],
                    ys: list[Any], it: int) -> None:
        """One SQP iteration's QPs, one per vehicle on its own OSQP workspace (as ``OsqpController._solve``)."""
        nu = m.U.shape[1]
        solved, inacc = ctrls[0]._solved, ctrls[0]._inacc
        own = 0.0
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
            own += info.solve_time + info.update_time
            if st_val != solved and st_val != inacc:
                ok[k] = False
                status[k] = f"fallback: osqp status {info.status}"[:200]
                continue
            sol = raw.solution
            m.U[k] = sol.x[:nu]
            ys[k] = sol.y
        self.osqp_own += own

    def _block_for(self, prob: _Problem, m: _Mapped, c0: OsqpController) -> _Block | None:
        key = (id(prob), m.n)
        blk = self._blocks.get(key)
        if blk is None:
            if len(self._blocks) > 16:
                self._blocks.clear()
            try:
                blk = self._blocks[key] = _Block(c0, m.n)
            except Exception as exc:  # noqa: BLE001 - no block problem: the per-vehicle loop is always there
                log.debug("block-diagonal OSQP problem not built (%s); solving per vehicle", exc)
                return None
        return blk

    def _step_group(self, ctrls: list[OsqpController], states: list[VehicleState],
                    refs: list[MpcReference]) -> list[ControlResult]:
        """One :meth:`OsqpController.step` for each of ``ctrls`` (one shared problem), batched: validation and
        reference data, SQP iterations, clipping, warm-start shift, prediction.

        One pass on purpose: it mirrors :meth:`Controller.step` stage by stage (the comments mark the stages), so
        that the two can be read side by side (their results agree within OSQP's tolerance, see :class:`_Block`).
        """
        tm = self.times
        t_start = time.perf_counter()
        prob = ctrls[0].prob
        n = len(ctrls)
        self.vehicle_steps += n
        m = self._get(prob, n)
        ok = [True] * n
        status = ["ok"] * n
        # ---- validation (what Controller.step does first), then the reference data of all ----
        for k, (c, st) in enumerate(zip(ctrls, states, strict=True)):
            c.steps += 1
            vals = (st.x, st.y, st.theta, st.v, st.delta)
            if not all(map(math.isfinite, vals)) or not math.isfinite(st.a):
                ok[k] = False
                status[k] = "fallback: non-finite state"
                continue
            c._z0[:] = vals
            m.z0[k] = c._z0
            m.a_prev[k] = st.a
            if not c._warm:
                c._guess[:] = 0.0
                c._guess[0::NU] = min(max(st.a, c.vehicle.a_min), c.vehicle.a_max)
            m.U[k] = c._guess
        good = [k for k in range(n) if ok[k]]
        if good:
            self._params(prob, m, good, [ctrls[k] for k in good], [refs[k] for k in good], ok, status)
        t1 = time.perf_counter()
        tm["params"] += t1 - t_start
        # the reverse-speed floor of each vehicle, as Controller.step (reverse_floor)
        floors = [reverse_floor(c.cfg.reverse_speed_margin, r.v_des, float(d))
                  for c, r, d in zip(ctrls, refs, m.direction, strict=True)]
        v_floor = np.array([np.nan if f is None else f for f in floors])
        bounds_batch(prob, m.z0, m.a_prev, m.direction, m.L, m.Ub, v_floor)
        t2 = time.perf_counter()
        tm["bounds"] += t2 - t1
        # ---- SQP iterations: QP data of all vehicles in one mapped call, then the solves ----
        t_qp = 0.0
        t_os = 0.0
        ys: list[Any] = [None] * n
        block = self._block_for(prob, m, ctrls[0]) if self.solver == "block" else None
        if block is None:
            for k, c in enumerate(ctrls):
                if ok[k]:
                    c._raw.update_data_vec(q=None, l=m.L[k], u=m.Ub[k])
        else:
            block.set_bounds(m, ok)
        loop_bounds_set = block is None
        for it in range(ctrls[0].cfg.sqp_iterations):
            ta = time.perf_counter()
            m.qp_eval()
            tb = time.perf_counter()
            t_qp += tb - ta
            if block is not None and block.solve(m, ctrls, ok, status, ys, it, self):
                t_os += time.perf_counter() - tb
                continue
            if not loop_bounds_set:  # the block problem failed: this and the next iterations per vehicle
                for k, c in enumerate(ctrls):
                    if ok[k]:
                        c._raw.update_data_vec(q=None, l=m.L[k], u=m.Ub[k])
                loop_bounds_set = True
                block = None
                self.block_failures += 1
            self._solve_loop(m, ctrls, ok, status, ys, it)
            t_os += time.perf_counter() - tb
        tm["qp_data"] += t_qp
        tm["osqp"] += t_os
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
                    a, w = c._clip_first(U[0], U[1], st, floors[k])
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
