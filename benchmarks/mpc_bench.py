"""Closed-loop MPC benchmark without SUMO: production (OSQP SQP) against the reference (IPOPT).

Runs the cases of :mod:`avp_sumo.control.scenarios` (straight, 90° turn, passing a parked car,
stop at a target pose with a Nominal→Stop switch, ACC behind a slower leader, reverse) for
several seeds of initial offsets, with both solvers in the same process, and prints the median
and p99 step time per solver (a step = APF/parameter work + QP build + solve), their ratio and
the largest distance between the two closed-loop paths. Wall-clock figures come from
``ControlResult.solve_time_s``; the ``cpu`` figures are the thread CPU time of the same steps,
which a loaded machine's preemption does not inflate.

    /work/venv/bin/python benchmarks/mpc_bench.py [--seeds 5] [--sqp 3] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import numpy as np

from avp_sumo.config import VehicleConfig
from avp_sumo.control import scenarios as S
from avp_sumo.control.config import MpcConfig
from avp_sumo.control.mpc import build_controller


class _CpuTimed:
    """Wraps a controller: records the thread CPU time of each step (immune to preemption)."""

    def __init__(self, inner: object) -> None:
        self.inner = inner
        self.cpu: list[float] = []

    def step(self, state, ref):  # noqa: ANN001, ANN201
        t0 = time.thread_time()
        res = self.inner.step(state, ref)  # type: ignore[attr-defined]
        self.cpu.append(time.thread_time() - t0)
        return res


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5, help="number of initial-offset seeds")
    ap.add_argument("--sqp", type=int, default=None, help="SQP iterations of the OSQP controller")
    ap.add_argument("--no-jit", action="store_true", help="interpreted CasADi QP function")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    veh = VehicleConfig()
    cfg = MpcConfig()
    if args.sqp is not None:
        cfg = dataclasses.replace(cfg, sqp_iterations=args.sqp)
    if args.no_jit:
        cfg = dataclasses.replace(cfg, jit=False)
    ctrl = {name: build_controller(veh, cfg, name) for name in ("osqp", "ipopt")}
    times: dict[str, list[float]] = {name: [] for name in ctrl}
    cpu: dict[str, list[float]] = {name: [] for name in ctrl}
    per_case: dict[str, float] = {}
    max_dv = 0.0
    violations = 0
    for seed in range(args.seeds):
        for sc in S.standard_scenarios(veh, seed):
            traces = {}
            for name, c in ctrl.items():
                c.reset()
                timed = _CpuTimed(c)
                tr = S.run(timed, sc, veh, cfg.ts)
                times[name] += [r.solve_time_s for r in tr.results]
                cpu[name] += timed.cpu
                violations += len(S.constraint_violations(tr, veh, cfg.ts))
                traces[name] = tr
            d = float(np.max(np.hypot(*(traces["osqp"].xy() - traces["ipopt"].xy()).T)))
            dv = max(abs(a.v - b.v) for a, b in zip(traces["osqp"].states, traces["ipopt"].states, strict=True))
            per_case[sc.name] = max(per_case.get(sc.name, 0.0), d)
            max_dv = max(max_dv, dv)
    out: dict[str, object] = {"seeds": args.seeds, "sqp_iterations": cfg.sqp_iterations,
                              "jit": ctrl["osqp"].prob.jit, "steps_per_solver": len(times["osqp"])}
    for name, t in times.items():
        a = np.array(t) * 1e3
        out[f"{name}_median_ms"] = round(float(np.median(a)), 4)
        out[f"{name}_p99_ms"] = round(float(np.percentile(a, 99)), 4)
        b = np.array(cpu[name]) * 1e3
        out[f"{name}_cpu_median_ms"] = round(float(np.median(b)), 4)
        out[f"{name}_cpu_p99_ms"] = round(float(np.percentile(b, 99)), 4)
        out[f"{name}_fallbacks"] = ctrl[name].fallbacks
    out["ratio_median"] = round(out["ipopt_median_ms"] / out["osqp_median_ms"], 2)  # type: ignore[operator]
    out["max_path_distance_m"] = round(max(per_case.values()), 4)
    out["max_speed_difference_mps"] = round(max_dv, 4)
    out["path_distance_per_case_m"] = {k: round(v, 4) for k, v in per_case.items()}
    out["constraint_violations"] = violations
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:28s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
