"""End-to-end co-simulation benchmark: real-time factor, ratio to SUMO alone, cost per AVP per tick.

    python benchmarks/e2e_bench.py [--quick] [--no-big] [--tick batched] [--compare] [--sumo-starts 5] [--json] [--cpu]

Cases (each simulation in a fresh process: libsumo runs one simulation per process):

1. the paper scenario (networks/paper_lot, 4 AVPs, 2 jams);
2. scaling on a generated 6 × 6-road lot with 200 parked cars and arriving traffic:
   N = 1, 10, 50 AVPs entering 4 s apart through its one entry (at most 300 + 12 N s simulated);
3. the big case: N = 500 AVPs on the 10 × 10-road generated lot (1944 bays, 292 of them
   occupied by parked cars) with ``BIG_ENTRIES`` = 16 drop-off entries on the west and east
   sides (``make-lot --entries``), the AVPs entering 1.5 s apart over all of them (24 s apart at each
   entry; the last departs at 750.5 s), dealt round the entries from the seed; background cars
   arrive by every entry (240 an hour, between the AVPs at each entry), park and leave by the
   nearest exit. Admission: 4 AVPs on their way per entry (``max_active`` 64). Left out with
   ``--quick`` or ``--no-big``; ``--big-end S`` stops it after S s simulated (a prefix).

Each case runs with the orchestrator's ``--tick`` (default ``batched``, the default tick);
``--compare`` runs the per-vehicle tick on the same case too and prints the speed-up.
For every case SUMO alone runs the same files for the same simulated time in the same
benchmark run (the AVPs then drive under SUMO's own driver), ``--sumo-starts`` times (fresh
process each; first start and median printed), and the ratio RTF(co-simulation) / RTF(SUMO
alone, median) is printed.

``real_time_factor``: simulated time over the whole wall time (``--cpu``: CPU time) of the run (SUMO's start, every
AVP's stack built when it departs, everything). ``rtf_steady`` leaves out the membership part
(agent construction: graph, first plan, MPC set-up). Cost per AVP per tick: the orchestrator's
wall time (everything but SUMO's own step) per AVP-tick, where the AVP-ticks are the AVP steps
the orchestrator took (``tick_cost_s.avp_ticks``: the AVPs stepped at each control instant, from
each AVP's take-over to its parking; exact also for a run stopped early, and for the parked AVPs,
which are not stepped, none); the per-part split (ms per tick and µs per AVP-tick) follows.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.config import AvpConfig, SimConfig  # noqa: E402
from avp_sumo.infrastructure.admission import AdmissionConfig  # noqa: E402
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot  # noqa: E402
from avp_sumo.sumo.runner import run_isolated  # noqa: E402

TS = 0.5


def _cpu_clock(cpu: bool) -> None:
    # ``--cpu``: every stage timer of the stack (they all read time.perf_counter when they run) and
    # the run's wall time read this process's CPU time instead (figures that hold on a loaded machine)
    if cpu:
        time.perf_counter = time.process_time


def _run_case(sumocfg: str, cfg: AvpConfig, tick: str, cpu: bool, out: str | None) -> dict:
    """One co-simulation (in a fresh process: :func:`run_case`)."""
    _cpu_clock(cpu)
    from avp_sumo.sumo.runner import run_scenario

    return run_scenario(sumocfg, out, cfg, plots=False, tick=tick)


def run_case(sumocfg: Path, cfg: AvpConfig, tick: str, cpu: bool, out: Path | None = None) -> dict:
    """:func:`avp_sumo.sumo.runner.run_isolated` with the ``--cpu`` clock (libsumo: one simulation per process);
    ``out``: the run's output directory (summary.json, events.jsonl, telemetry), None = none."""
    if not cpu:
        return run_isolated(sumocfg, out, cfg, plots=False, tick=tick)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(_run_case, str(sumocfg), cfg, tick, cpu, None if out is None else str(out)).result()


def _sumo_alone(sumocfg: str, end: float, seed: int, cpu: bool = False) -> dict[str, float]:
    """SUMO by itself on ``sumocfg`` (same options as the co-simulation) up to ``end`` s."""
    _cpu_clock(cpu)
    from avp_sumo.sumo import bridge

    conn = bridge.connection(False)
    w0 = time.perf_counter()
    bridge.start(conn, sumocfg, seed=seed)
    t_step = 0.0
    sim_t = 0.0
    try:
        while sim_t < end and conn.simulation.getMinExpectedNumber() > 0:
            a = time.perf_counter()
            conn.simulationStep()
            t_step += time.perf_counter() - a
            sim_t = float(conn.simulation.getTime())
    finally:
        conn.close()
    wall = time.perf_counter() - w0
    return {"sim_time_s": sim_t, "wall_time_s": wall, "rtf": sim_t / wall, "step_s": t_step}


def sumo_alone(sumocfg: Path, end: float, seed: int, starts: int, cpu: bool = False) -> dict[str, float]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    runs = []
    for _ in range(starts):
        with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
            runs.append(pool.submit(_sumo_alone, str(sumocfg), end, seed, cpu).result())
    rtfs = [r["rtf"] for r in runs]
    return {"rtf_first": round(rtfs[0], 1), "rtf_median": round(statistics.median(rtfs), 1),
            "sim_time_s": runs[0]["sim_time_s"],
            "ms_per_tick_step": round(1e3 * statistics.median(r["step_s"] for r in runs)
                                      / max(1, runs[0]["sim_time_s"] / TS), 4)}


def figures(s: dict) -> dict:
    cost = dict(s.get("tick_cost_s", {}))
    counted = cost.pop("avp_ticks", None)  # the AVP steps the orchestrator took (a count)
    sim = float(s["sim_time_s"])
    ticks = max(1, int(sim / TS))
    setup = cost.get("membership", 0.0)
    wall = float(s["wall_time_s"])
    avp = s["avp"]
    avp_ticks = 0.0
    for a in avp:
        t = a.get("time_to_park_s")
        avp_ticks += (float(t) if t is not None else sim) / TS
    if counted is not None:  # exact, also for a run stopped before all have parked
        avp_ticks = float(counted)
    avp_ticks = max(avp_ticks, 1.0)
    ours = sum(v for k, v in cost.items() if k != "sumo_step" and not k.startswith("agent."))
    return {
        "sim_time_s": sim,
        "wall_time_s": wall,
        "real_time_factor": s["real_time_factor"],
        "rtf_steady": round(sim / max(wall - setup, 1e-9), 1),
        "complete": s.get("complete"),
        "error": s.get("error"),
        "avp": len(avp),
        "parked": sum(1 for a in avp if a.get("parked")),
        "collisions": sum(a.get("collisions", 0) for a in avp),
        "sumo_collisions": sum(a.get("sumo_collisions", 0) for a in avp),
        "not_handled": len(s.get("not_handled", [])),
        "constraint_violations": sum(a.get("constraint_violations", 0) for a in avp),
        "avp_ticks": round(avp_ticks),
        "us_per_avp_tick": round(1e6 * ours / avp_ticks, 1),
        "us_per_avp_tick_steady": round(1e6 * (ours - setup) / avp_ticks, 1),
        "ms_per_tick": {k: round(1e3 * v / ticks, 4) for k, v in cost.items()},
        "us_per_avp_tick_parts": {k: round(1e6 * v / avp_ticks, 1) for k, v in cost.items() if k != "sumo_step"},
    }


def scaling_lot(tmp: Path, n_avp: int) -> Path:
    p = LotParams(aisles=6, cross_aisles=6, occupancy=0.5, seed=11, arrivals_per_hour=120.0, duration=600.0)
    avp = [AvpSpec(f"avp{i:02d}", 2.0 + 4.0 * i) for i in range(n_avp)]
    return make_lot(p, tmp / f"scale{n_avp}", "lot", avp=avp).sumocfg


BIG_ENTRIES = 16  # drop-off entries of the big lot (at most 32 on a 10 × 10 lot)
# s between AVP departures over all entries, and AVPs on their way per entry before one waits at
# its drop-off (AdmissionConfig.max_active / BIG_ENTRIES). Tried on the first 200 AVPs, 250 s
# simulated: 1.0 s and 8 per entry (128) gave 4 AVPs that failed (no way to their bays) and a
# median 88.5 s to park; 1.5 s and 4 per entry (64): 104 parked, none failed, 0 collisions,
# median 73.5 s, at most 2 s waited at a drop-off
BIG_SPACING = 1.5
BIG_MAX_ACTIVE_PER_ENTRY = 4


def big_lot(tmp: Path, n_avp: int = 500, entries: int = BIG_ENTRIES, spacing: float = BIG_SPACING) -> Path:
    # one entry admits an AVP about every 4–5 s (it starts from standstill at the drop-off): with one
    # entry 500 AVPs took 3000 s simulated. Over 16 entries an AVP enters every 24 s at each; lotgen
    # keeps background arrivals 8 s away from the AVP departures at their own entry, so they come
    # in between the AVPs, at every entry
    # every AVP in the lot keeps its 3 assigned bays claimed (orchestrator._adopt): with half the bays
    # occupied (972 free) the 325th AVP was the last one a bay could be assigned to, the next ones were
    # rejected at their drop-offs and blocked them (1500 s, 321 parked). 15 % occupied: 1652 free bays
    p = LotParams(aisles=10, cross_aisles=10, aisle_length=50.0, bays_per_side=12, occupancy=0.15, seed=12,
                  arrivals_per_hour=240.0, duration=2.0 + spacing * n_avp + 300.0, entries=entries)
    avp = [AvpSpec(f"avp{i:03d}", 2.0 + spacing * i) for i in range(n_avp)]
    return make_lot(p, tmp / f"big{n_avp}", "lot", avp=avp).sumocfg


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="paper scenario and N = 1, 10 only")
    ap.add_argument("--no-big", action="store_true", help="leave out the N = 500 case")
    ap.add_argument("--only", nargs="+", help="run only these cases (paper_lot, scaling_N1, ..., big_N500)")
    ap.add_argument("--sumo-starts", type=int, default=5, help="SUMO-alone starts per case (median)")
    ap.add_argument("--tick", default="batched", choices=("batched", "batched_block", "per_vehicle"),
                    help="the orchestrator's tick (default: batched)")
    ap.add_argument("--compare", action="store_true", help="also run the per-vehicle tick on every case")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--save", type=Path, metavar="DIR",
                    help="write each case's run outputs (summary.json, events.jsonl) to DIR/CASE")
    ap.add_argument("--cpu", action="store_true",
                    help="time everything in CPU seconds of the simulation process (RTF = simulated time / CPU "
                         "time): for a loaded machine")
    ap.add_argument("--big-end", type=float, default=1500.0, metavar="S",
                    help="simulated time (s) the big case may run at most (default 1500; it ends when all have "
                         "parked)")
    args = ap.parse_args()
    out: dict[str, dict] = {}
    with tempfile.TemporaryDirectory() as td:
        tmp = Path(td)
        base = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=600.0))
        cases: list[tuple[str, Path, AvpConfig]] = [
            ("paper_lot", ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg", base)]
        for n in (1, 10) if args.quick else (1, 10, 50):
            # the run ends when all have parked; 300 + 4 N s (500 s at N = 50) is no longer enough for
            # the one entry: at 500 s 32 of 50 had parked, 10 were not inserted; all parked at 776.5 s
            cases.append((f"scaling_N{n}", scaling_lot(tmp, n), replace(base, sim=SimConfig(seed=1,
                                                                                      end_time=300.0 + 12.0 * n))))
        if not (args.quick or args.no_big) and (not args.only or "big_N500" in args.only):
            big = AdmissionConfig(max_active=BIG_MAX_ACTIVE_PER_ENTRY * BIG_ENTRIES)
            cases.append(("big_N500", big_lot(tmp), replace(base, sim=SimConfig(seed=1, end_time=args.big_end),
                                                            admission=big)))
        for name, sumocfg, cfg in cases:
            if args.only and name not in args.only:
                continue
            f = figures(run_case(sumocfg, cfg, args.tick, args.cpu, None if args.save is None else args.save / name))
            f["tick"] = args.tick
            alone = sumo_alone(sumocfg, f["sim_time_s"], cfg.sim.seed, args.sumo_starts, args.cpu)
            f["sumo_alone"] = alone
            f["ratio_to_sumo_alone"] = round(f["real_time_factor"] / alone["rtf_median"], 4)
            f["ratio_to_sumo_alone_steady"] = round(f["rtf_steady"] / alone["rtf_median"], 4)
            out[name] = f
            if not args.json:
                print_case(f"{name} [{args.tick}{', CPU time' if args.cpu else ''}]", f)
            if args.compare and args.tick != "per_vehicle":
                g = figures(run_case(sumocfg, cfg, "per_vehicle", args.cpu))
                g["tick"] = "per_vehicle"
                g["sumo_alone"] = alone
                g["ratio_to_sumo_alone"] = round(g["real_time_factor"] / alone["rtf_median"], 4)
                g["ratio_to_sumo_alone_steady"] = round(g["rtf_steady"] / alone["rtf_median"], 4)
                out[name + "_per_vehicle"] = g
                if not args.json:
                    print_case(f"{name} [per_vehicle]", g)
                    print(f"   batched / per-vehicle: RTF {f['real_time_factor'] / g['real_time_factor']:.2f}x, "
                          f"cost per AVP-tick {g['us_per_avp_tick'] / f['us_per_avp_tick']:.2f}x lower")
    if args.json:
        print(json.dumps(out))
        return 0
    rows = [(n, f) for n, f in out.items() if n.startswith(("scaling_", "big_")) and f.get("tick") == args.tick]
    if rows:
        print(f"cost per AVP-tick by N [{args.tick}]: " + ", ".join(
            f"N = {f['avp']}: {f['us_per_avp_tick']} us ({f['us_per_avp_tick_steady']} us without set-up)"
            for _, f in rows))
    return 0


def print_case(name: str, f: dict) -> None:
    a = f["sumo_alone"]
    print(f"{name}: sim {f['sim_time_s']} s, wall {f['wall_time_s']} s, RTF {f['real_time_factor']}x "
          f"(steady {f['rtf_steady']}x); SUMO alone {a['rtf_median']}x median (first start {a['rtf_first']}x), "
          f"ratio {f['ratio_to_sumo_alone']} (steady {f['ratio_to_sumo_alone_steady']}); "
          f"parked {f['parked']}/{f['avp']}, collisions {f['collisions']} (SUMO's own reports "
          f"{f['sumo_collisions']}), violations {f['constraint_violations']}, not handled {f['not_handled']}"
          + ("" if f["complete"] else f", INCOMPLETE ({f['error']})"))
    print(f"   per AVP-tick: {f['us_per_avp_tick']} us ({f['us_per_avp_tick_steady']} us without set-up) "
          f"over {f['avp_ticks']} AVP-ticks; SUMO alone's step {a['ms_per_tick_step']} ms per tick")
    print("   ms per tick: " + ", ".join(f"{k} {v}" for k, v in f["ms_per_tick"].items()))
    print("   us per AVP-tick: " + ", ".join(f"{k} {v}" for k, v in f["us_per_avp_tick_parts"].items()))
    sys.stdout.flush()


if __name__ == "__main__":
    sys.exit(main())
