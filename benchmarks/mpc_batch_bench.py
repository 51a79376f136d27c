"""Batched MPC vs per-vehicle MPC: cost per vehicle per step for N vehicles, and OSQP's own floor.

    python benchmarks/mpc_batch_bench.py [--n 1 10 50 500] [--ticks 40]

N vehicles drive the standard closed-loop cases (avp_sumo/control/scenarios.py, cycled over
seeds) side by side. Each tick steps them once per vehicle (``Controller.step``), once batched
with ``solver="loop"`` on a twin set of controllers (moves identical: asserted) and once with
``solver="block"`` on a third set (one block-diagonal OSQP problem; it drives its own closed
loop, within tolerance of the others). Printed per N: µs per vehicle step for each, the batched
split (params, bounds, QP data, OSQP, finish) and OSQP's own time (its internal
solve_time + update_time, summed over the 3 SQP solves: the floor of the OSQP part).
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
    third = [build_controller(veh, cfg) for _ in scs]
    batch = BatchMpc("loop")
    blockb = BatchMpc("block")
    states = [sc.start for sc in scs]
    states_b = list(states)
    t_single = t_batch = t_block = 0.0
    count = 0
    w = WeightTable()

    def refs_for(sts: list) -> list[MpcReference]:
        refs = []
        for sc, st in zip(scs, sts, strict=True):
            if sc.policy is not None:
                wt, v_des, target = sc.policy(st, k * cfg.ts)
            else:
                wt, v_des, target = sc.weights or w.nominal, sc.v_des, sc.target
            refs.append(MpcReference(path=sc.path, weights=wt, v_des=v_des, lane_width=sc.lane_width,
                                     target=target, obstacles=sc.obstacles))
        return refs

    warm = 2  # the first steps are cold (many OSQP iterations): every variant sees them, skipped
    for k in range(ticks):
        refs = refs_for(states)
        refs_b = refs_for(states_b)
        if k == warm:
            for b in (batch, blockb):
                b.times = dict.fromkeys(b.times, 0.0)
                b.osqp_own = 0.0
                b.vehicle_steps = 0
        t0 = time.perf_counter()
        ra = [c.step(s, r) for c, s, r in zip(single, states, refs, strict=True)]
        t1 = time.perf_counter()
        rb = batch.step(twin, states, refs)
        t2 = time.perf_counter()
        rc = blockb.step(third, states_b, refs_b)
        t3 = time.perf_counter()
        if k >= warm:
            t_single += t1 - t0
            t_batch += t2 - t1
            t_block += t3 - t2
            count += n
        assert all(a.a == b.a and a.w_delta == b.w_delta for a, b in zip(ra, rb, strict=True))
        states = [step_model(s, r.a, r.w_delta, cfg.ts, veh) for s, r in zip(states, ra, strict=True)]
        states_b = [step_model(s, r.a, r.w_delta, cfg.ts, veh) for s, r in zip(states_b, rc, strict=True)]
    out = {"single_us": 1e6 * t_single / count, "loop_us": 1e6 * t_batch / count,
           "block_us": 1e6 * t_block / count}
    for name, b in (("loop", batch), ("block", blockb)):
        vs = b.vehicle_steps
        out[f"{name}_own_us"] = 1e6 * b.osqp_own / vs
        out[f"{name}_parts"] = {k: 1e6 * v / vs for k, v in b.times.items()}
    out["block_failures"] = blockb.block_failures
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[1, 10, 50, 500])
    ap.add_argument("--ticks", type=int, default=40)
    args = ap.parse_args()
    for n in args.n:
        f = run(n, args.ticks)
        print(f"N = {n}: us per vehicle step: per-vehicle {f['single_us']:.1f}, batched loop {f['loop_us']:.1f} "
              f"({f['single_us'] / f['loop_us']:.2f}x), batched block {f['block_us']:.1f} "
              f"({f['single_us'] / f['block_us']:.2f}x); block failures {f['block_failures']}")
        for name in ("loop", "block"):
            parts = f[f"{name}_parts"]
            solve = parts["qp_data"] + parts["osqp"]
            print(f"   {name}: " + ", ".join(f"{k} {v:.1f}" for k, v in parts.items())
                  + f"; OSQP own {f[f'{name}_own_us']:.1f}: OSQP part / own = {parts['osqp'] / f[f'{name}_own_us']:.2f}"
                  f", (QP data + OSQP) / own = {solve / f[f'{name}_own_us']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
