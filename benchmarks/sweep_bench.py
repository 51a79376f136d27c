"""Sweep throughput: runs per minute with 1 and 2 local workers (and optionally a Dask cluster).

A "run" is one (arrivals, occupancy, seed) point: a regenerated lot, the SUMO-driver baseline
and the co-simulated AVP run, in one process of its own (forked from its worker's server, which
imported the stack once; CPU s/run counts the servers too). Defaults: the paper lot, 3 AVPs, 300 s.

    python benchmarks/sweep_bench.py [--runs 20] [--avp 3] [--end 300] [--workers 1,2] [--dask]
                                     [--scenario-demand [--avp-share 0,1]]

``--scenario-demand`` sweeps the lot as a plain SUMO scenario (demand built from the scenario,
its params.json not read; ``--avp`` then adds K new AVPs, 0 = the scenario's own), with one
co-simulation per AVP share in each run.

Prints wall time, runs/min, speed-up over 1 worker and the projected time for 200 runs. The
first run of a machine compiles the MPC function once (cached on disk afterwards); a warm-up
run is done first so that this one-off cost is not measured.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.experiments.sweep import SweepSpec, run_sweep  # noqa: E402


def _spec(args: argparse.Namespace, n: int) -> SweepSpec:
    arrivals = (0.0, 60.0, 120.0, 240.0, 480.0)
    occ = (0.5, 0.8)
    per = len(arrivals) * len(occ)
    seeds = tuple(range(1, max(1, -(-n // per)) + 1))
    return SweepSpec(scenario=args.scenario, arrivals=arrivals, occupancy=occ, seeds=seeds, n_avp=args.avp or None,
                     end_time=args.end, warmup=args.warmup, scenario_demand=args.scenario_demand,
                     shares=args.shares)


def _one(args: argparse.Namespace, workers: int, scheduler: str | None, label: str) -> float:
    spec = _spec(args, args.runs)
    with tempfile.TemporaryDirectory() as d:
        ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        res = run_sweep(spec, d, workers=workers, scheduler=scheduler, progress=False, plots=False)
        wall = time.perf_counter() - t0
        ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    rate = 60.0 * res.total / wall
    # CPU of the run processes (reaped children; not counted for Dask workers): load-independent cost
    cpu = (ru1.ru_utime + ru1.ru_stime - ru0.ru_utime - ru0.ru_stime) / res.total
    cpu_s = f", {cpu:4.2f} CPU s/run" if scheduler is None else ""
    print(f"{label:>10s}: {res.total} runs (AVP + SUMO simulation each) in {wall:6.1f} s = {rate:5.1f} runs/min"
          f"{cpu_s}, {res.errors} error rows; 200 runs would take {200 / rate:4.1f} min "
          f"(load average now {os.getloadavg()[0]:.1f})", flush=True)
    return rate


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"))
    ap.add_argument("--runs", type=int, default=20, help="runs per measurement (rounded up to 10s)")
    ap.add_argument("--avp", type=int, default=3)
    ap.add_argument("--end", type=float, default=300.0)
    ap.add_argument("--warmup", type=float, default=60.0)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--dask", action="store_true", help="also through a LocalCluster with 2 worker processes")
    ap.add_argument("--scenario-demand", action="store_true", help="demand built from the scenario (any-lot path)")
    ap.add_argument("--avp-share", dest="shares", default="0",
                    type=lambda t: tuple(float(x) for x in t.split(",")), help="AVP shares (with --scenario-demand)")
    args = ap.parse_args()
    print(f"CPUs: {os.cpu_count()}, load average: {os.getloadavg()[0]:.2f}; scenario {args.scenario}, "
          f"{args.avp} AVP, {args.end:g} s simulated"
          + (f", demand from the scenario, AVP shares {args.shares}" if args.scenario_demand else ""), flush=True)
    with tempfile.TemporaryDirectory() as d:  # warm-up: MPC compile cache, OS file cache
        run_sweep(SweepSpec(scenario=args.scenario, arrivals=(0.0,), occupancy=(0.5,), seeds=(1,),
                            n_avp=args.avp or None, end_time=args.end, warmup=args.warmup,
                            scenario_demand=args.scenario_demand), d, progress=False, plots=False)
    rates = {}
    for w in (int(x) for x in args.workers.split(",")):
        rates[w] = _one(args, w, None, f"{w} worker{'s' if w > 1 else ''}")
    if 1 in rates:
        for w, r in rates.items():
            if w > 1:
                print(f"speed-up with {w} workers: {r / rates[1]:.2f}x (linear = {w}x)")
    if args.dask:
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cl:
            _one(args, 1, cl.scheduler_address, "dask x2")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
