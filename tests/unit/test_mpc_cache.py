"""The MPC problem restored from the on-disk cache is the problem that was built.

Two fresh processes with the same (empty, temporary) cache directory: the first builds the
problem and writes the cache, the second restores it. Every function of the problem gives the
same numbers at the same random inputs, and the IPOPT reference (whose NLP is rebuilt on demand
from a cached problem) solves.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

PROBE = r"""
import json
import numpy as np
from avp_sumo.config import AvpConfig
from avp_sumo.control.mpc import get_problem, build_controller
cfg = AvpConfig()
p = get_problem(cfg.vehicle, cfg.mpc)
rng = np.random.default_rng(7)
U = rng.normal(size=p.nu)
par = rng.normal(size=p.lay.n)
H, g = p.f_qp(U, par)
out = {
    "from_cache": p.from_cache, "jit": p.jit, "n_res": p.n_res, "nnz": p.P_sparsity.nnz(),
    "H": np.array(H.full()).ravel().tolist(), "g": np.array(g.full()).ravel().tolist(),
    "pred": np.array(p.f_pred(par, U).full()).ravel().tolist(),
    "cost": float(p.cost_fn(U, par)), "res": np.array(p.res_fn(U, par).full()).ravel().tolist(),
    "A": p.A.ravel().tolist(),
}
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import MpcReference, VehicleState
from avp_sumo.control.scenarios import straight_path
from avp_sumo.geometry import Pose
ref = MpcReference(path=straight_path(Pose(0.0, 0.0, 0.0), 40.0), weights=WeightTable().nominal, v_des=2.0,
                   lane_width=3.2)
for solver in ("ipopt", "osqp"):
    res = build_controller(cfg.vehicle, cfg.mpc, solver).step(VehicleState(0.0, 0.2, 0.05, 1.0), ref)
    out[solver] = [float(res.a), float(res.w_delta), bool(res.fallback)]
print(json.dumps(out))
"""


def _run(cache: Path) -> dict:
    env = {**os.environ, "AVP_SUMO_JIT_CACHE": str(cache)}
    r = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_cached_problem_equals_the_built_one(tmp_path: Path) -> None:
    first = _run(tmp_path)
    second = _run(tmp_path)
    assert first["from_cache"] is False
    if not first["jit"]:  # no C compiler on this machine: nothing is cached, nothing to compare
        assert second["from_cache"] is False
        return
    assert second["from_cache"] is True
    assert list(tmp_path.glob("mpc_problem_*.pkl"))
    assert first["ipopt"][2] is False and first["osqp"][2] is False  # real solves, no fallback
    for k in ("n_res", "nnz", "H", "g", "pred", "cost", "res", "A", "jit", "ipopt", "osqp"):
        assert first[k] == second[k], k
