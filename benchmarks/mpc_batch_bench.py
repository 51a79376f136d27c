"""Batched MPC vs per-vehicle MPC: cost per vehicle per step for N vehicles, and OSQP's own floor.

    python benchmarks/mpc_batch_bench.py [--n 1 10 50 500] [--ticks 40]

N vehicles drive the standard closed-loop cases (avp_sumo/control/scenarios.py, cycled over
seeds) side by side. Each tick steps them once per vehicle (``Controller.step``) and once batched
(``BatchMpc.step`` on a twin set of controllers: the moves are identical, the test checks it).
Printed per N: µs per vehicle step for both, the batched split (params, bounds, QP data, OSQP
loop, finish) and OSQP's own solve time (its internal timer, summed over the 3 SQP solves).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.config import VehicleConfig  # noqa: E402
from avp_sumo.control import scenarios as S  # noqa: E402
from avp_sumo.control.batch import BatchMpc  # noqa: E402
from avp_sumo.control.config import MpcConfig, WeightTable  # noqa: E402
from avp_sumo.control.interface import MpcReference  # noqa: E402
from avp_sumo.control.model import step_model  # noqa: E402
from avp_sumo.control.mpc import build_controller  # noqa: E402


def run(n: int, ticks: int) -> dict[str, float]:
    veh, cfg = VehicleConfig(), MpcConfig()
    scs = []
    seed = 0
    while len(scs) < n:
        scs += [sc for sc in S.standard_scenarios(veh, seed) if sc.leader is None]
        seed += 1
    scs = scs[:n]
    single = [build_controller(veh, cfg) for _ in scs]
    twin = [build_controller(veh, cfg) for _ in scs]
    batch = BatchMpc()
    states = [sc.start for sc in scs]
    t_single = t_batch = 0.0
    count = 0
    w = WeightTable()
    for k in range(ticks):
        refs = []
        for sc, st in zip(scs, states, strict=True):
            if sc.policy is not None:
                wt, v_des, target = sc.policy(st, k * cfg.ts)
            else:
                wt, v_des, target = sc.weights or w.nominal, sc.v_des, sc.target
            refs.append(MpcReference(path=sc.path, weights=wt, v_des=v_des, lane_width=sc.lane_width,
                                     target=target, obstacles=sc.obstacles))
        t0 = time.perf_counter()
        ra = [c.step(s, r) for c, s, r in zip(single, states, refs, strict=True)]
        t1 = time.perf_counter()
        rb = batch.step(twin, states, refs)
        t2 = time.perf_counter()
        if k >= 2:  # the first steps are cold (many OSQP iterations): both see them, skip both
            t_single += t1 - t0
            t_batch += t2 - t1
            count += n
        assert all(a.a == b.a and a.w_delta == b.w_delta for a, b in zip(ra, rb, strict=True))
        states = [step_model(s, r.a, r.w_delta, cfg.ts, veh) for s, r in zip(states, ra, strict=True)]
    vs = batch.vehicle_steps
    out = {"single_us": 1e6 * t_single / count, "batch_us": 1e6 * t_batch / count,
           "osqp_own_us": 1e6 * batch.osqp_own / vs}
    out.update({f"{k}_us": 1e6 * v / vs for k, v in batch.times.items()})
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[1, 10, 50, 500])
    ap.add_argument("--ticks", type=int, default=40)
    args = ap.parse_args()
    for n in args.n:
        f = run(n, args.ticks)
        print(f"N = {n}: per vehicle step {f['single_us']:.1f} us single, {f['batch_us']:.1f} us batched "
              f"({f['single_us'] / f['batch_us']:.2f}x); OSQP own solve {f['osqp_own_us']:.1f} us "
              f"(batched / OSQP own = {f['batch_us'] / f['osqp_own_us']:.2f}); split: "
              + ", ".join(f"{k[:-3]} {v:.1f}" for k, v in f.items() if k not in ("single_us", "batch_us",
                                                                                   "osqp_own_us")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
