"""The Local Planner: MPC with artificial potential fields (paper section IV, cost (2), constraints (3)).

Formulation (docs/mpc.md has the details and the decisions):

* Decision variables U = [a_0, w_0, …, a_{Hc−1}, w_{Hc−1}]: the Hc control moves (held constant
  after Hc). The states are a function of the inputs (single shooting over the RK4 twin of
  :mod:`avp_sumo.control.model`).
* Because v̇ = a and δ̇ = w_δ, the predicted v and δ are *linear* in U: every constraint of (3)
  is linear and exact (hard); only the cost is non-linear. Bounds that a disturbed initial state
  makes impossible are relaxed to the closest reachable trajectory (:meth:`_Problem.bounds`).
* Cost (2) is a sum of squared residuals r(U; p) over the predicted steps i = 1..Hp (APFs,
  target pose, speed, steering, Δv = a·Ts, Δδ = w_δ·Ts).
* ``"ipopt"``: the reference NLP (nlpsol/IPOPT, exact Hessian, warm-started primal and dual).
  ``"osqp"``: production Gauss–Newton SQP on OSQP: one CasADi Function of (Z_guess, p) returns
  the QP's P (upper triangle, fixed sparsity) and q; A is constant; l, u are updated from the
  state; OSQP only updates values (no re-setup) and is warm-started.

The reference data p (path reference points along the horizon, obstacles, leader, target,
weights) is built with a little vectorised numpy work per step from the shifted previous solution.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import pathlib
import platform
import shutil
import subprocess
import tempfile
import time
from collections import deque
from typing import Any

import casadi as ca
import numpy as np
import scipy.sparse as sp

from avp_sumo.basetypes import VehicleConfig
from avp_sumo.control import potentials as apf
from avp_sumo.control.config import ModeWeights, MpcConfig, check_jit_flags
from avp_sumo.control.interface import ControlResult, MpcReference, VehicleState
from avp_sumo.control.model import CA, NU, NX, rk4
from avp_sumo.planning.path import Path

log = logging.getLogger(__name__)

_INF = 1e30
_N_WEIGHTS = 11  # W_L, W_o, W_ACC, Q1..Q5, R1, R2, Q4over
_N_REF = 5  # rx, ry, rθ, rκ (travel-direction signed), δ_ff
_N_OBS = 7  # ox, oy, heading, speed, semi_u, semi_w, active


class _Layout:
    """Offsets of the blocks of the parameter vector p."""

    def __init__(self, hp: int, n_obs: int) -> None:
        self.hp = hp
        self.n_obs = n_obs
        o = 0
        self.z0 = o; o += NX  # noqa: E702
        self.a_prev = o; o += 1  # noqa: E702
        self.w = o; o += _N_WEIGHTS  # noqa: E702
        self.v_des = o; o += 2  # v_des, sign(v_des)  # noqa: E702
        self.half_free = o; o += 1  # noqa: E702
        self.target = o; o += 3  # noqa: E702
        self.dir0 = o; o += 1  # noqa: E702
        self.sink = o; o += 2  # s_remaining at the start, active  # noqa: E702
        self.leader = o; o += 3  # gap, speed, active  # noqa: E702
        self.refs = o; o += _N_REF * hp  # noqa: E702
        self.obs = o; o += _N_OBS * n_obs  # noqa: E702
        self.n = o


class _Problem:
    """The symbolic MPC problem for one vehicle and configuration (built once).

    Long class: the symbolic problem (costs, constraints, bounds) is built once, in one place; each method builds
    one part of it.
    """

    def __init__(self, vehicle: VehicleConfig, cfg: MpcConfig, cached: dict[str, Any] | None = None) -> None:
        """Build the problem, or restore its functions from ``cached`` (see :func:`get_problem`)."""
        self.vehicle = vehicle
        self.cfg = cfg
        hp, hc, ts = cfg.hp, cfg.hc, cfg.ts
        self.hp, self.hc, self.ts = hp, hc, ts
        self.nu = NU * hc
        self.lay = _Layout(hp, cfg.max_obstacles)
        self._linear_constraints()
        self._nlp: dict[str, Any] | None = None
        self.from_cache = cached is not None
        if cached is not None:
            self.n_res = int(cached["n_res"])
            self.f_pred = ca.Function.deserialize(cached["f_pred"])
            self.cost_fn = ca.Function.deserialize(cached["cost"])
            self.res_fn = ca.Function.deserialize(cached["res"])
            self.P_sparsity = ca.Sparsity.deserialize(cached["P"])
            self.jit = bool(cached["jit"])
            self.qp_lib = cached["qp_lib"]
            self.f_qp = (ca.external(*cached["qp_lib"]) if cached["qp_lib"] is not None
                         else ca.Function.deserialize(cached["f_qp"]))
            return
        U = ca.SX.sym("U", self.nu)
        p = ca.SX.sym("p", self.lay.n)
        r, traj = self._residuals(U, p)
        self.n_res = r.shape[0]
        self.f_pred = ca.Function("mpc_pred", [p, U], [traj])  # (NX, hp+1)

        # ---- Gauss–Newton QP data in one Function: (U_guess, p) -> (P upper triangle, q) ----
        nu = self.nu
        J = ca.jacobian(r, U)
        reg = cfg.gn_regularisation
        # P = 2 JᵀJ + reg·I, q = 2 Jᵀ(r − J U) − reg·U: the linearised residuals around U, plus a
        # small proximal term (keeps P positive definite when a direction has no cost)
        H = ca.triu(ca.densify(2.0 * ca.mtimes(J.T, J)) + reg * ca.SX.eye(nu))
        g = 2.0 * ca.mtimes(J.T, r - ca.mtimes(J, U)) - reg * U
        fopts = {"cse": True}
        self.f_qp = ca.Function("mpc_qp", [U, p], [H, g], fopts)
        self.jit = False
        self.qp_lib: tuple[str, str] | None = None
        if cfg.jit:
            self.f_qp, self.jit, self.qp_lib = _jit(self.f_qp, cfg.jit_flags)
        self.P_sparsity = H.sparsity()
        self.cost_fn = ca.Function("mpc_cost", [U, p], [ca.sumsqr(r)], fopts)
        self.res_fn = ca.Function("mpc_res", [U, p], [r], fopts)
        # ---- exact NLP for IPOPT (same residuals, same linear constraints) ----
        self._nlp = {"x": U, "p": p, "f": ca.sumsqr(r), "g": ca.mtimes(ca.DM(self.A), U)}

    @property
    def nlp(self) -> dict[str, Any]:
        """The exact NLP for IPOPT (symbolic; rebuilt on first use when the problem came from the cache)."""
        if self._nlp is None:
            U = ca.SX.sym("U", self.nu)
            p = ca.SX.sym("p", self.lay.n)
            r, _ = self._residuals(U, p)
            self._nlp = {"x": U, "p": p, "f": ca.sumsqr(r), "g": ca.mtimes(ca.DM(self.A), U)}
        return self._nlp

    def _linear_constraints(self) -> None:
        """The constant constraint matrix A (rows a_k, w_k, jerk_k, v_i − v_0, δ_i − δ_0) and its bounds."""
        hp, hc, ts, nu = self.hp, self.hc, self.ts, self.nu
        rows = []
        for k in range(hc):
            rows.append(_unit(nu, {NU * k: 1.0}))  # a_k
        for k in range(hc):
            rows.append(_unit(nu, {NU * k + 1: 1.0}))  # w_k
        for k in range(hc):  # jerk: a_k − a_{k−1} (a_{−1} = the applied a, moved into the bounds)
            rows.append(_unit(nu, {NU * k: 1.0, NU * (k - 1): -1.0} if k > 0 else {0: 1.0}))
        # v_i − v_0 = Ts Σ_{j<i} a_j and δ_i − δ_0 = Ts Σ_{j<i} w_j (inputs held after Hc)
        self.M = np.zeros((hp, hc))  # M[i−1, k] = Ts · (number of steps j < i using input k)
        for i in range(1, hp + 1):
            for j in range(i):
                self.M[i - 1, min(j, hc - 1)] += ts
        for comp in (0, 1):
            for i in range(hp):
                rows.append(_unit(nu, {NU * k + comp: self.M[i, k] for k in range(hc)}))
        self.A = np.array(rows)
        self.n_con = self.A.shape[0]
        self.row_v = 3 * hc
        self.row_d = self.row_v + hp
        self._base_bounds()

    def to_cache(self) -> dict[str, Any]:
        """What :func:`get_problem` stores on disk to skip the symbolic build in the next process."""
        return {"n_res": self.n_res, "f_pred": self.f_pred.serialize(), "cost": self.cost_fn.serialize(),
                "res": self.res_fn.serialize(), "P": self.P_sparsity.serialize(), "jit": self.jit,
                "qp_lib": self.qp_lib, "f_qp": None if self.qp_lib is not None else self.f_qp.serialize()}

    # ------------------------------------------------------------------
    def _residuals(self, U: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        """The residuals of cost (2) over the horizon (symbolic, built once) and the predicted trajectory.

        Long on purpose: one loop over the prediction steps writes every term of (2) in the paper's
        order (lane, obstacles, ACC, sink, target, speed, steering, input rates), so that the cost
        can be read against the equation in one place.
        """
        cfg, veh, lay = self.cfg, self.vehicle, self.lay
        hp, hc, ts = self.hp, self.hc, self.ts
        z = tuple(p[lay.z0 + k] for k in range(NX))
        # the square roots of the weights are parameters (sqrt(0) has no derivative w.r.t. p)
        sw = [p[lay.w + k] for k in range(_N_WEIGHTS)]
        sWL, sWo, sWacc, sQ1, sQ2, sQ3, sQ4, sQ5, sR1, sR2, sQ4o = sw
        v_des, sgn_v = p[lay.v_des], p[lay.v_des + 1]
        half_free = p[lay.half_free]
        xt, yt, tht = p[lay.target], p[lay.target + 1], p[lay.target + 2]
        dir0 = p[lay.dir0]
        s_rem0, sink_on = p[lay.sink], p[lay.sink + 1]
        gap0, v_lead, acc_on = p[lay.leader], p[lay.leader + 1], p[lay.leader + 2]
        ego_pts = _ego_points(veh, cfg.obs_ego_points)
        res = []
        traj = [ca.vertcat(*z)]
        dist = 0.0  # signed distance travelled along the car's facing (m)
        for i in range(1, hp + 1):
            k = min(i - 1, hc - 1)
            a, wd = U[NU * k], U[NU * k + 1]
            v_prev = z[3]
            z = rk4(z, a, wd, ts, cfg.rk4_substeps, veh.wheelbase, CA)
            traj.append(ca.vertcat(*z))
            x, y, th, v, d = z
            dist = dist + 0.5 * ts * (v_prev + v)  # exact: v is linear in time
            t_i = i * ts
            ro = lay.refs + _N_REF * (i - 1)
            rx, ry, rth, rk, dff = (p[ro + j] for j in range(_N_REF))
            # lane keeping
            e = apf.lane_offset(x, y, rx, ry, rth, rk, CA)
            res.append(sWL * apf.p_lane(e, half_free, cfg.lane_k_border, CA))
            # obstacles (each one moves at constant speed along its heading)
            c, s = ca.cos(th), ca.sin(th)
            for j in range(lay.n_obs):
                oo = lay.obs + _N_OBS * j
                ox, oy, oh, osp, su, sv, on = (p[oo + m] for m in range(_N_OBS))
                oxi = ox + osp * t_i * ca.cos(oh)
                oyi = oy + osp * t_i * ca.sin(oh)
                for off in ego_pts:
                    rho = apf.obstacle_rho(x + off * c, y + off * s, oxi, oyi, oh, su, sv, cfg.obs_power, CA)
                    res.append(sWo * on * apf.p_obstacle(rho, cfg.obs_decay, CA))
            # ACC and sink (W_ACC); progress along the path = dir0 · distance travelled
            prog = dir0 * dist
            gap = gap0 + v_lead * t_i - prog
            v_path = dir0 * v
            res.append(sWacc * acc_on * apf.p_acc(gap, v_path, cfg.acc_d0, cfg.acc_time_headway,
                                                  cfg.acc_sigma, cfg.acc_sat, CA))
            res.append(sWacc * acc_on * apf.p_acc_close(gap, v_path, cfg.acc_d0, cfg.acc_time_headway,
                                                        cfg.acc_sigma, cfg.acc_k_close, CA))
            res.append(sWacc * sink_on * apf.p_sink(s_rem0 - prog, cfg.sink_sigma))
            # target pose, speed, steering effort (relative to the path's feedforward steering)
            # saturated: a distant target must not pull the car above v_des (it accelerated to
            # 15 km/h towards a stop line 20 m away); within target_sat the term is quadratic
            E = cfg.target_sat
            res.append(sQ1 * E * ca.tanh((x - xt) / E))
            res.append(sQ2 * E * ca.tanh((y - yt) / E))
            res.append(sQ3 * (th - tht))
            # with an ACC leader the speed term fades out near the safe gap (ACC sets the speed)
            fade = 1.0 - acc_on * (1.0 - apf.acc_fade(gap, v_path, cfg.acc_d0, cfg.acc_time_headway,
                                                       cfg.acc_fade_gap, cfg.acc_fade_width, CA))
            res.append(sQ4 * fade * (v - v_des))
            res.append(sQ4o * ca.fmax(sgn_v * (v - v_des), 0.0))
            res.append(sQ5 * (d - dff))
            res.append(sR1 * ts * a)  # Δv(i) = a·Ts
            res.append(sR2 * ts * wd)  # Δδ(i) = w_δ·Ts
        return ca.vertcat(*res), ca.horzcat(*traj)

    # ------------------------------------------------------------------
    def _base_bounds(self) -> None:
        veh, hc, ts = self.vehicle, self.hc, self.ts
        m = self.n_con
        l = np.full(m, -_INF)
        u = np.full(m, _INF)
        l[0:hc], u[0:hc] = veh.a_min, veh.a_max
        l[hc:2 * hc], u[hc:2 * hc] = -veh.steer_rate_max, veh.steer_rate_max
        l[2 * hc:3 * hc], u[2 * hc:3 * hc] = veh.jerk_min * ts, veh.jerk_max * ts
        self.l0, self.u0 = l, u
        self.l = l.copy()
        self.u = u.copy()
        self._dd = self.M.sum(axis=1) * veh.steer_rate_max  # largest |δ_i − δ_0| the rate bound allows

    def bounds(self, z0: np.ndarray, a_prev: float, direction: float = 0.0,
               v_floor: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """l, u of the constraints for the current state (arrays are reused, do not keep them).

        ``v_floor`` (m/s, < 0): the lowest speed allowed on a reverse segment instead of the
        vehicle's v_min (a reverse run at the paper's −1 m/s stays there, whatever pushes it).

        The v and δ bounds are relaxed only where they cannot be met: when even the hardest
        braking (steering back) that the jerk/acceleration (rate) bounds allow stays outside,
        the bound becomes that extreme trajectory, so the QP stays feasible after a disturbance.
        """
        veh, hp, hc, ts = self.vehicle, self.hp, self.hc, self.ts
        l, u = self.l, self.u
        a_p = min(max(a_prev, veh.a_min), veh.a_max)
        l[2 * hc] = self.l0[2 * hc] + a_p
        u[2 * hc] = self.u0[2 * hc] + a_p
        v0, d0 = z0[3], z0[4]
        # extreme input sequences within the a / jerk bounds (v_i is monotone in every a_k)
        a_lo = np.empty(hc)
        a_hi = np.empty(hc)
        lo = hi = a_p
        for k in range(hc):
            lo = max(veh.a_min, lo + veh.jerk_min * ts)
            hi = min(veh.a_max, hi + veh.jerk_max * ts)
            a_lo[k], a_hi[k] = lo, hi
        dv_lo = self.M @ a_lo
        dv_hi = self.M @ a_hi
        rv = slice(self.row_v, self.row_v + hp)
        # the path's direction decides the sign of v: never back up on a forward segment (a car
        # stopping at a target would otherwise reverse after an overshoot), never creep forward on
        # a reverse one; 0 (unknown) keeps the full ODD range
        v_hi = veh.v_max if direction >= 0 else 0.0
        v_lo = veh.v_min if direction <= 0 else 0.0
        if v_floor is not None and direction < 0:
            v_lo = max(v_lo, min(v_floor, 0.0))
        np.maximum(v_hi - v0, dv_lo, out=u[rv])
        np.minimum(v_lo - v0, dv_hi, out=l[rv])
        dd = self._dd
        rd = slice(self.row_d, self.row_d + hp)
        np.maximum(veh.max_steer - d0, -dd, out=u[rd])
        np.minimum(-veh.max_steer - d0, dd, out=l[rd])
        return l, u


def reverse_floor(margin: float, v_des: float, direction: float) -> float | None:
    """The reverse-speed floor (m/s): ``v_des − margin`` on a reverse run (``v_des`` < 0 m/s, path
    ``direction`` < 0), None otherwise or when ``margin`` (m/s) is negative (off). One rule for the
    per-vehicle and the batched step."""
    if margin < 0.0 or v_des >= 0.0 or direction >= 0:
        return None
    return v_des - margin


def _jit(f: ca.Function, flags: str) -> tuple[ca.Function, bool, tuple[str, str] | None]:
    """JIT-compile ``f`` with the system C compiler (≈4x faster); the VM version if that fails.

    The compiled library is cached on disk (see :func:`_jit_cache_dir`), keyed by a hash of
    the generated C code, the flags and the CasADi version, so a fresh process loads it in
    milliseconds instead of compiling for seconds. Without a usable cache directory it is
    compiled into a private temporary directory for this process; without a compiler the
    interpreted function is used. Returns the function, whether it is compiled, and (name,
    library path) when it came from the disk cache.

    The compiler always runs as an argument list without a shell (never CasADi's ``"shell"``
    compiler plugin, which hands one command string to ``system()``), and ``flags`` must pass
    :func:`~avp_sumo.control.config.check_jit_flags`: they come from a configuration file.
    """
    argv_flags = check_jit_flags(flags)
    cache = _jit_cache_dir()
    if cache is not None:
        try:
            fn, lib = _jit_cached(f, argv_flags, cache)
            return fn, True, lib
        except Exception as exc:  # noqa: BLE001 - any cache problem: compile privately instead
            log.warning("MPC: the shared JIT cache failed (%s); compiling privately", exc)
    try:
        tmp = tempfile.TemporaryDirectory(prefix="avp_sumo_jit_")
        fn, _ = _jit_cached(f, argv_flags, pathlib.Path(tmp.name))
        _PRIVATE_JIT_DIRS.append(tmp)  # the library stays loadable until the process ends
        return fn, True, None
    except Exception as exc:  # noqa: BLE001 - no compiler: the interpreted function is still correct
        log.warning("MPC: JIT compilation failed (%s); using the interpreted function (slower)", exc)
        return f, False, None


#: temporary directories of libraries compiled without a cache (removed when the process ends)
_PRIVATE_JIT_DIRS: list[tempfile.TemporaryDirectory[str]] = []


def _jit_cache_dir() -> pathlib.Path | None:
    """Directory of the compiled-function cache: ``$AVP_SUMO_JIT_CACHE``, else
    ``$XDG_CACHE_HOME/avp_sumo/jit`` (``~/.cache/avp_sumo/jit``); None if the variable is
    set to ``off`` / empty or the directory cannot be created."""
    env = os.environ.get("AVP_SUMO_JIT_CACHE")
    if env is not None and env.strip().lower() in ("", "0", "off", "none"):
        return None
    if env:
        d = pathlib.Path(env)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        d = pathlib.Path(base) / "avp_sumo" / "jit"
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    return d


def _c_compiler() -> str | None:
    """Absolute path of the C compiler: ``$CC`` if it names one executable, else ``cc``, else ``gcc``."""
    for name in (os.environ.get("CC", ""), "cc", "gcc"):
        path = shutil.which(name) if name and not name.startswith("-") else None
        if path is not None:
            return path
    return None


def _jit_cached(f: ca.Function, flags: tuple[str, ...], cache: pathlib.Path) -> tuple[ca.Function, tuple[str, str]]:
    """``f`` as an external function compiled from generated C, through the on-disk cache.

    The key hashes exactly what determines the binary (C source, flags, compiler, CasADi
    version), so a changed problem never loads a stale library. The library is compiled in a
    private temporary directory and moved into place with ``os.replace``: concurrent
    processes at worst compile the same file twice, never load a half-written one.
    """
    name = f.name() + "_jit"
    fx = ca.Function(name, f.sx_in(), f.call(f.sx_in()), {"cse": True})
    cg = ca.CodeGenerator(name + ".c", {"with_header": False})
    cg.add(fx)
    code = cg.dump()
    cc = _c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler")
    key = hashlib.sha256("\0".join((code, " ".join(flags), cc, ca.__version__, platform.machine())).encode()
                         ).hexdigest()
    lib = cache / f"{name}_{key[:24]}.so"
    if not lib.is_file():
        with tempfile.TemporaryDirectory(dir=cache) as tmp:
            src = pathlib.Path(tmp) / (name + ".c")
            src.write_text(code, encoding="utf-8")
            out = pathlib.Path(tmp) / "lib.so"
            # an argument list, no shell: nothing in flags or paths is ever interpreted
            subprocess.run([cc, *flags, "-fPIC", "-shared", str(src), "-o", str(out), "-lm"],
                           check=True, capture_output=True, timeout=600, shell=False)
            os.replace(out, lib)
    return ca.external(name, str(lib)), (name, str(lib))


_PROBLEMS: dict[tuple[VehicleConfig, MpcConfig], _Problem] = {}


def get_problem(vehicle: VehicleConfig, cfg: MpcConfig) -> _Problem:
    """The (cached) problem for a vehicle and configuration: built once per process.

    Across processes (every simulation of a sweep runs in its own) the built functions are
    kept in the compiled-function cache directory too, keyed by the vehicle, the
    configuration, CasADi's version and the source of the modules that define the problem:
    a fresh process then skips the ~0.35 s symbolic build. Any problem with that file: built.
    """
    key = (vehicle, cfg)
    prob = _PROBLEMS.get(key)
    if prob is None:
        prob = _PROBLEMS[key] = _load_or_build(vehicle, cfg)
    return prob


def _problem_file(vehicle: VehicleConfig, cfg: MpcConfig) -> pathlib.Path | None:
    cache = _jit_cache_dir() if cfg.jit else None
    if cache is None:
        return None
    import avp_sumo.control.model as model_mod

    src = "".join(pathlib.Path(m.__file__).read_text(encoding="utf-8") for m in (apf, model_mod)
                  if m.__file__) + pathlib.Path(__file__).read_text(encoding="utf-8")
    key = hashlib.sha256("\0".join((repr(vehicle), repr(cfg), ca.__version__, src)).encode()).hexdigest()
    return cache / f"mpc_problem_{key[:24]}.pkl"


def _load_or_build(vehicle: VehicleConfig, cfg: MpcConfig) -> _Problem:
    import pickle

    f = _problem_file(vehicle, cfg)
    if f is not None and f.is_file():
        try:
            blob = pickle.loads(f.read_bytes())
            if blob["qp_lib"] is None or pathlib.Path(blob["qp_lib"][1]).is_file():
                return _Problem(vehicle, cfg, cached=blob)
        except Exception as exc:  # noqa: BLE001 - a stale or broken file: build instead
            log.info("MPC: problem cache %s unusable (%s); building", f, exc)
    prob = _Problem(vehicle, cfg)
    if f is not None and prob.qp_lib is not None:
        try:
            tmp = f.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_bytes(pickle.dumps(prob.to_cache()))
            os.replace(tmp, f)
        except Exception as exc:  # noqa: BLE001 - not cached: the next process builds again
            log.info("MPC: could not write the problem cache %s (%s)", f, exc)
    return prob


def _unit(n: int, entries: dict[int, float]) -> np.ndarray:
    v = np.zeros(n)
    for k, val in entries.items():
        v[k] += val
    return v


def _ego_points(veh: VehicleConfig, n: int) -> list[float]:
    """Offsets (m, from the rear axle along the heading) of the ego's obstacle evaluation points."""
    c = veh.rear_to_centre
    if n == 1:
        return [c]
    span = max(0.5 * veh.length - 0.5 * veh.width, 0.0)
    return [c - span + 2.0 * span * k / (n - 1) for k in range(n)]


class _PathCache:
    """Per-path data computed once: cusp segment bounds."""

    def __init__(self, path: Path) -> None:
        self.path = path
        cusps = path.cusps()
        # segment k spans samples [starts[k], ends[k]] with a constant direction
        self.starts = np.concatenate([[0], cusps + 1])
        self.ends = np.concatenate([cusps, [len(path) - 1]])
        self.n = len(path)


class Controller:
    """Common part of both controllers: reference building, fallback, bookkeeping.

    ``step`` never raises: any failure (exception, non-finite or infeasible solve) applies the
    comfortable-braking fallback, increments ``fallbacks`` and continues. ``solve_times`` holds
    the wall time (s) of the last steps (parameter work + QP build + solve).

    Long class: reference building, fallback and bookkeeping are what both controllers share.
    """

    name = "base"

    def __init__(self, vehicle: VehicleConfig, cfg: MpcConfig) -> None:
        self.vehicle = vehicle
        self.cfg = cfg
        self.prob = get_problem(vehicle, cfg)
        self.lay = self.prob.lay
        self.p = np.zeros(self.lay.n)
        self._z0 = np.zeros(NX)
        self._direction = 0.0  # travel direction of the path at the projection (+1, -1; 0 unknown)
        self.fallbacks = 0
        self.steps = 0
        self.solve_times: deque[float] = deque(maxlen=100_000)
        self._pred_buf, self._pred_eval = _buffer(self.prob.f_pred)
        self._pred_out = np.zeros((self.prob.hp + 1) * NX)
        self._pred_buf.set_arg(0, memoryview(self.p))
        self._U = np.zeros(self.prob.nu)
        self._pred_buf.set_arg(1, memoryview(self._U))
        self._pred_buf.set_res(0, memoryview(self._pred_out))
        self._a_seq_idx = np.array([NU * min(j, cfg.hc - 1) for j in range(cfg.hp)])
        self._obs_far = np.array([1e4, 1e4, 0.0, 0.0, 1.0, 1.0, 0.0])
        self._ego_pts = _ego_points(vehicle, cfg.obs_ego_points)
        self.reset()

    # ---------------- public API ----------------
    def reset(self) -> None:
        """Forget the warm start and the path hint (counters are kept)."""
        self._guess = np.zeros(self.prob.nu)
        self._warm = False
        self._path_cache: _PathCache | None = None
        self._hint: int | None = None
        self._tar_key: tuple[int, tuple[float, float, float]] | None = None
        self._tar_s = 0.0
        self._reset_solver()

    def step(self, state: VehicleState, ref: MpcReference) -> ControlResult:
        """One MPC step: the control (a, w_δ) to apply over the next Ts. Never raises."""
        t0 = time.perf_counter()
        self.steps += 1
        status = "ok"
        try:
            vals = (state.x, state.y, state.theta, state.v, state.delta)
            if not all(map(math.isfinite, vals)) or not math.isfinite(state.a):
                raise ValueError("non-finite state")
            z0 = self._z0
            z0[:] = vals
            if not self._warm:
                self._guess[:] = 0.0
                self._guess[0::NU] = min(max(state.a, self.vehicle.a_min), self.vehicle.a_max)
            self._build_params(z0, state.a, ref)
            v_floor = self._v_floor(ref)
            l, u = self.prob.bounds(z0, state.a, self._direction, v_floor)
            ok, status = self._solve(l, u)
            U = self._U
            if not ok or not np.all(np.isfinite(U)):
                raise RuntimeError(status if status != "ok" else "non-finite solution")
            a, w = self._clip_first(U[0], U[1], state, v_floor)
            self._guess[:-NU] = U[NU:]
            self._guess[-NU:] = U[-NU:]
            self._warm = True
            self._pred_eval()
            pred = self._pred_out.reshape(self.prob.hp + 1, NX).copy()
            fb = False
        except Exception as exc:  # noqa: BLE001 - the controller must never raise
            a, w, pred = self._fallback(state)
            status = f"fallback: {exc}"[:200]
            fb = True
        dt = time.perf_counter() - t0
        self.solve_times.append(dt)
        return ControlResult(a=float(a), w_delta=float(w), predicted=pred, solve_time_s=dt, fallback=fb,
                             status=status)

    # ---------------- solver hooks ----------------
    def _reset_solver(self) -> None:
        pass

    def _solve(self, l: np.ndarray, u: np.ndarray) -> tuple[bool, str]:
        """Solve with the current self.p / self._guess; write the inputs into self._U."""
        raise NotImplementedError

    # ---------------- helpers ----------------
    def _v_floor(self, ref: MpcReference) -> float | None:
        """The reverse-speed floor (m/s) of this step: v_des − ``reverse_speed_margin`` on a reverse
        run (v_des < 0 on a reverse segment), None otherwise or when the margin is negative (off)."""
        return reverse_floor(self.cfg.reverse_speed_margin, ref.v_des, self._direction)

    def _clip_first(self, a: float, w: float, state: VehicleState,
                    v_floor: float | None = None) -> tuple[float, float]:
        """Clip the first move onto the hard bounds of (3) (removes solver tolerance slips)."""
        veh, ts = self.vehicle, self.cfg.ts
        a_p = min(max(state.a, veh.a_min), veh.a_max)
        lo = max(veh.a_min, a_p + veh.jerk_min * ts)
        hi = min(veh.a_max, a_p + veh.jerk_max * ts)
        # v bound on the next state, where reachable within the jerk/acceleration bounds
        lo_v = ((veh.v_min if v_floor is None else max(veh.v_min, v_floor)) - state.v) / ts
        hi_v = (veh.v_max - state.v) / ts
        lo2, hi2 = max(lo, lo_v), min(hi, hi_v)
        if lo2 <= hi2:
            lo, hi = lo2, hi2
        a = min(max(a, lo), hi)
        wl = max(-veh.steer_rate_max, (-veh.max_steer - state.delta) / ts)
        wh = min(veh.steer_rate_max, (veh.max_steer - state.delta) / ts)
        if wl > wh:
            wl = wh = 0.0
        w = min(max(w, wl), wh)
        return a, w

    def _fallback(self, state: VehicleState) -> tuple[float, float, np.ndarray]:
        """Comfortable braking towards standstill within the jerk, a and steering-rate bounds."""
        self.fallbacks += 1
        self._warm = False
        self._reset_solver()
        veh, ts = self.vehicle, self.cfg.ts
        try:
            v = float(state.v) if math.isfinite(state.v) else 0.0
            a_prev = float(state.a) if math.isfinite(state.a) else 0.0
            a_p = min(max(a_prev, veh.a_min), veh.a_max)
            want = min(max(-v / ts, -self.cfg.fallback_decel), self.cfg.fallback_decel)
            lo = max(veh.a_min, a_p + veh.jerk_min * ts)
            hi = min(veh.a_max, a_p + veh.jerk_max * ts)
            a = min(max(want, lo), hi)
            w = 0.0  # hold the steering angle
            z = np.array([state.x, state.y, state.theta, v, state.delta], dtype=float)
            pred = np.zeros((self.cfg.hp + 1, NX))
            pred[0] = z
            for i in range(1, self.cfg.hp + 1):
                x, y, th, vv, d = pred[i - 1]
                pred[i] = (x + vv * ts * math.cos(th), y + vv * ts * math.sin(th),
                           th + vv * ts * math.tan(d) / veh.wheelbase, vv + a * ts, d)
            if not np.all(np.isfinite(pred)):
                pred = np.full((self.cfg.hp + 1, NX), np.nan)
            return a, w, pred
        except Exception as exc:  # noqa: BLE001 - the fallback solve must never raise either
            log.debug("MPC: fallback solve failed (%s)", exc)
            return 0.0, 0.0, np.full((self.cfg.hp + 1, NX), np.nan)

    def _set_goal_params(self, p: np.ndarray, ref: MpcReference, x0: float, y0: float, th0: float,
                         s0: float) -> None:
        """Write the speed, lane and target parts of the parameter vector ``p`` for ``ref``.

        ``x0, y0, th0`` is the initial state's pose (m, rad, internal frame), ``s0`` its arc
        length on ``ref.path`` (m). Shared by :meth:`_build_params` and the batched tick
        (:mod:`avp_sumo.control.batch_params`); the target's arc length is cached per path and target.
        """
        lay, cfg, veh, path = self.lay, self.cfg, self.vehicle, ref.path
        p[lay.v_des] = ref.v_des
        p[lay.v_des + 1] = 1.0 if ref.v_des >= 0.0 else -1.0
        p[lay.half_free] = max(0.5 * ref.lane_width - 0.5 * veh.width, cfg.lane_min_half_free)
        if ref.target is not None:
            xt, yt, tht = ref.target
            p[lay.target] = xt
            p[lay.target + 1] = yt
            p[lay.target + 2] = th0 + math.remainder(tht - th0, 2.0 * math.pi)
            key = (id(path), (float(xt), float(yt), float(tht)))
            if key != self._tar_key:
                j = path.project(xt, yt)
                hj = path.heading[j]
                dj = float(path.direction[j]) or 1.0
                self._tar_s = path.s[j] + dj * (math.cos(hj) * (xt - path.x[j]) + math.sin(hj) * (yt - path.y[j]))
                self._tar_key = key
            p[lay.sink] = self._tar_s - s0
            p[lay.sink + 1] = 1.0
        else:
            p[lay.target:lay.target + 3] = (x0, y0, th0)
            p[lay.sink] = 0.0
            p[lay.sink + 1] = 0.0

    def _build_params(self, z0: np.ndarray, a_prev: float, ref: MpcReference) -> None:
        """Fill the parameter vector ``self.p`` for this solve: state, weights, path samples over
        the horizon, obstacles, leader, target and sink (layout :class:`_Layout`).

        Long on purpose: it writes the parameter vector in the layout's order, block by block, and
        the blocks share the path projection of this step.
        """
        lay, cfg, veh, p = self.lay, self.cfg, self.vehicle, self.p
        hp, ts = cfg.hp, cfg.ts
        path = ref.path
        pc = self._path_cache
        if pc is None or pc.path is not path:
            pc = self._path_cache = _PathCache(path)
            self._hint = None
        hint = ref.path_index if ref.path_index is not None else self._hint
        idx = path.project(z0[0], z0[1], hint)
        self._hint = idx
        seg = int(np.searchsorted(pc.ends, idx))
        lo_i, hi_i = pc.starts[seg], pc.ends[seg]
        dir0 = float(path.direction[idx]) or 1.0
        self._direction = dir0
        hd = path.heading[idx]
        s0 = path.s[idx] + dir0 * (math.cos(hd) * (z0[0] - path.x[idx]) + math.sin(hd) * (z0[1] - path.y[idx]))
        # predicted progress from the shifted previous solution (v linear in time: trapezoid is exact)
        a_seq = self._guess[self._a_seq_idx]
        v = z0[3] + ts * np.cumsum(a_seq)
        v_all = np.concatenate(([z0[3]], v))
        dist = np.cumsum(0.5 * ts * (v_all[:-1] + v_all[1:]))
        s_i = np.clip(s0 + dir0 * dist, path.s[lo_i], path.s[hi_i])
        ii = np.clip(np.searchsorted(path.s, s_i), lo_i, hi_i)
        refs = p[lay.refs:lay.refs + _N_REF * hp].reshape(hp, _N_REF)
        refs[:, 0] = path.x[ii]
        refs[:, 1] = path.y[ii]
        refs[:, 2] = path.heading[ii]
        rk = path.direction[ii] * path.curvature[ii]
        refs[:, 3] = rk
        refs[:, 4] = np.arctan(veh.wheelbase * rk) if cfg.steer_feedforward else 0.0
        # the reference headings continuous with the car's heading (for the frame only, harmless)
        p[lay.z0:lay.z0 + NX] = z0
        p[lay.a_prev] = a_prev
        # weights
        wts: ModeWeights = ref.weights
        acc_on = 1.0 if (ref.leader is not None and wts.W_ACC > 0.0) else 0.0
        # Nominal drive: Table II's Q4 = 0 would leave nothing that drives the car (docs/mpc.md)
        q4 = max(wts.Q4, cfg.q4_floor)
        q4_over = cfg.acc_overspeed_weight if acc_on else 0.0  # one-sided: not faster than v_des
        p[lay.w:lay.w + _N_WEIGHTS] = (wts.W_L, cfg.W_o, wts.W_ACC, wts.Q1, wts.Q2, wts.Q3, q4, wts.Q5,
                                      wts.R1, wts.R2, q4_over)
        np.sqrt(p[lay.w:lay.w + _N_WEIGHTS], out=p[lay.w:lay.w + _N_WEIGHTS])
        p[lay.dir0] = dir0
        self._set_goal_params(p, ref, z0[0], z0[1], z0[2], s0)
        if acc_on:
            gap, vl = ref.leader  # type: ignore[misc]
            p[lay.leader:lay.leader + 3] = (gap, vl, 1.0)
        else:
            p[lay.leader:lay.leader + 3] = (1e3, 0.0, 0.0)
        # obstacles: the nearest ones in the slots, the others parked far away and inactive
        n_obs = lay.n_obs
        obs = p[lay.obs:lay.obs + _N_OBS * n_obs].reshape(n_obs, _N_OBS) if n_obs else None
        if obs is not None:
            obs[:] = self._obs_far
            ob = ref.obstacles
            if ob:
                if len(ob) > n_obs:
                    d2 = [(o.x - z0[0]) ** 2 + (o.y - z0[1]) ** 2 for o in ob]
                    ob = [ob[k] for k in np.argsort(d2)[:n_obs]]
                infl = 0.5 * veh.width + cfg.obs_margin
                for j, o in enumerate(ob):
                    obs[j] = (o.x, o.y, o.heading, o.speed, 0.5 * o.length + infl, 0.5 * o.width + infl, 1.0)


def _buffer(f: ca.Function) -> tuple[Any, Any]:
    """Zero-copy evaluation buffer of a CasADi Function."""
    return f.buffer()


class OsqpController(Controller):
    """Production controller: Gauss–Newton SQP (``cfg.sqp_iterations``) on OSQP, values-only updates.

    Just over the limit: the SQP loop and its warm-start bookkeeping share the solver state.
    """

    name = "osqp"

    def __init__(self, vehicle: VehicleConfig, cfg: MpcConfig) -> None:
        import osqp

        super().__init__(vehicle, cfg)
        prob = self.prob
        self._osqp = osqp
        self._Px = np.zeros(prob.P_sparsity.nnz())
        self._q = np.zeros(prob.nu)
        self._Ug = np.zeros(prob.nu)
        self._qp_buf, self._qp_eval = _buffer(prob.f_qp)
        self._qp_buf.set_arg(0, memoryview(self._Ug))
        self._qp_buf.set_arg(1, memoryview(self.p))
        self._qp_buf.set_res(0, memoryview(self._Px))
        self._qp_buf.set_res(1, memoryview(self._q))
        colind, row = prob.P_sparsity.get_ccs()
        self._P_ind = (np.array(row, dtype=np.int64), np.array(colind, dtype=np.int64))
        self._A = sp.csc_matrix(prob.A)
        self._y_perm = self._dual_shift()
        self._x_last = np.zeros(prob.nu)
        self._y_last = np.zeros(prob.n_con)
        self.qp_iterations = 0
        self._setup()

    def _setup(self) -> None:
        prob, cfg = self.prob, self.cfg
        # a well-conditioned dummy P with the final sparsity; values are replaced every step
        Pd = np.ones(prob.P_sparsity.nnz())
        row, colind = self._P_ind
        P = sp.csc_matrix((Pd, row, colind), shape=(prob.nu, prob.nu))
        P = P + sp.csc_matrix(np.diag(np.full(prob.nu, float(prob.nu))))
        P = sp.csc_matrix(sp.triu(P))
        P.sort_indices()
        assert P.nnz == prob.P_sparsity.nnz()
        self._solver = self._osqp.OSQP()
        self._solver.setup(P, np.zeros(prob.nu), self._A, prob.l0.clip(-_INF, _INF), prob.u0.clip(-_INF, _INF),
                           verbose=False, eps_abs=cfg.osqp_eps, eps_rel=cfg.osqp_eps, max_iter=cfg.osqp_max_iter,
                           polishing=False, warm_starting=True, adaptive_rho=True, check_termination=5)
        self._solved = self._osqp.SolverStatus.OSQP_SOLVED
        self._inacc = self._osqp.SolverStatus.OSQP_SOLVED_INACCURATE
        # The public OSQP.solve() rebuilds a namespace of its info on every call (≈8 µs of a
        # ≈10 µs solve); the extension object behind it is used directly when it is there
        # (osqp 1.x). Fallback: the public API.
        raw = getattr(self._solver, "_solver", None)
        self._raw = raw if all(hasattr(raw, m) for m in ("update_data_vec", "update_data_mat", "solve",
                                                            "info", "solution")) else None

    def _dual_shift(self) -> np.ndarray:
        """Row permutation that shifts the constraint duals by one step (last kept)."""
        prob = self.prob
        hc, hp = prob.hc, prob.hp
        perm = np.arange(prob.n_con)
        for base, n in ((0, hc), (hc, hc), (2 * hc, hc), (prob.row_v, hp), (prob.row_d, hp)):
            perm[base:base + n] = base + np.minimum(np.arange(n) + 1, n - 1)
        return perm

    def _reset_solver(self) -> None:
        if hasattr(self, "_x_last"):
            self._x_last[:] = 0.0
            self._y_last[:] = 0.0

    def _solve(self, l: np.ndarray, u: np.ndarray) -> tuple[bool, str]:
        prob, s = self.prob, self._solver
        nu = prob.nu
        self._Ug[:] = self._guess
        x_ws = self._x_last
        x_ws[:] = self._guess
        y_ws = self._y_last[self._y_perm]
        raw = self._raw
        if raw is None:
            s.update(l=l, u=u)
        else:
            raw.update_data_vec(q=None, l=l, u=u)
        for it in range(self.cfg.sqp_iterations):
            self._qp_eval()
            if raw is None:
                s.update(Px=self._Px, q=self._q)
                if it == 0:
                    s.warm_start(x=x_ws, y=y_ws)
                res = s.solve(raise_error=False)
                info, x, y = res.info, res.x, res.y
            else:
                raw.update_data_mat(P_x=self._Px, P_i=None, A_x=None, A_i=None)
                raw.update_data_vec(q=self._q, l=None, u=None)
                if it == 0:
                    raw.warm_start(x_ws, y_ws)
                raw.solve()
                info, sol = raw.info, raw.solution
                x, y = sol.x, sol.y
            st = info.status_val
            self.qp_iterations += info.iter
            if st != self._solved and st != self._inacc:
                return False, f"osqp status {info.status}"
            self._Ug[:] = x[:nu]
        self._U[:] = self._Ug
        self._y_last[:] = y
        return True, "ok"


class IpoptController(Controller):
    """Reference controller: the exact NLP with CasADi nlpsol + IPOPT, warm-started primal and dual."""

    name = "ipopt"

    def __init__(self, vehicle: VehicleConfig, cfg: MpcConfig) -> None:
        super().__init__(vehicle, cfg)
        opts = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                "ipopt.tol": cfg.ipopt_tol, "ipopt.max_iter": cfg.ipopt_max_iter,
                "ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-3,
                "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_mult_bound_push": 1e-9}
        self._nlp = ca.nlpsol("mpc_ipopt", "ipopt", self.prob.nlp, opts)

    def _reset_solver(self) -> None:
        self._lam_g = None
        self._lam_x = None

    def _solve(self, l: np.ndarray, u: np.ndarray) -> tuple[bool, str]:
        prob = self.prob
        kw: dict[str, Any] = {"x0": self._guess, "p": self.p, "lbg": l, "ubg": u}
        if self._lam_g is not None:
            kw["lam_g0"] = self._lam_g
            kw["lam_x0"] = self._lam_x
        sol = self._nlp(**kw)
        st = self._nlp.stats()
        if not st.get("success", False):
            return False, f"ipopt {st.get('return_status', '?')}"
        x = np.asarray(sol["x"]).ravel()
        self._U[:] = x[:prob.nu]
        lg = np.asarray(sol["lam_g"]).ravel()
        self._lam_g = lg
        self._lam_x = np.asarray(sol["lam_x"]).ravel()
        return True, "ok"


def build_controller(vehicle: VehicleConfig, cfg: MpcConfig, solver: str | None = None) -> Controller:
    """Build the MPC for one vehicle (do it once, then call ``step`` every Ts).

    ``solver``: ``"osqp"`` (production) or ``"ipopt"`` (reference); ``None`` uses ``cfg.solver``.
    """
    name = cfg.solver if solver is None else solver
    if name == "osqp":
        return OsqpController(vehicle, cfg)
    if name == "ipopt":
        return IpoptController(vehicle, cfg)
    from avp_sumo.errors import ConfigError
    raise ConfigError(f"unknown MPC solver {name!r} (known: osqp, ipopt)")
