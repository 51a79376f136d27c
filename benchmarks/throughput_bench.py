"""Throughput of the valet cycle: AVPs parked per hour against AVPs arriving per hour.

    python benchmarks/throughput_bench.py [--rates 60,120,240,480,900] [--end 600] [--measure 300]
        [--seeds 1] [--modes bay,proximity,sumo] [--workers 2] [--out out/throughput] [--png FILE]

For each rate and seed one 6 x 6-road lot is generated (the lot of benchmarks/parking_traffic_bench.py:
50 % occupied, 120 background arrivals per hour) with AVPs scheduled at the drop-off at Poisson times at
that rate over the whole run (seeded; ``--window`` ends them earlier); the run ends at ``--end`` s. The
same lot runs in these modes:

* ``bay``: the default valet cycle (into the bay, ``[parking] enabled`` left to the scenario) with the
  default admission at the drop-off (``[admission] max_active``; ``--max-active`` overrides it);
* ``bay0``: into the bay without admission control (``max_active = 0``: every AVP taken over when
  SUMO inserts it, the behaviour before issue 16);
* ``proximity``: the paper's cycle (stop at the proximity pose, placed in the bay; never held);
* ``sumo``: the same vehicles as plain SUMO cars driven by SUMO's own model to a parkingArea with a free
  bay (a random free bay's area, seeded), parked by SUMO.

Figures per (rate, mode): ``parked_per_h``, parkings in the last ``--measure`` s of the run per hour
(the throughput once the lot has filled up with traffic); ``early_share``: of the AVPs scheduled before
``end - measure``, the share parked by the end (the ">= 95 % by the horizon" target; an AVP that SUMO
could not even insert counts as not parked); AVPs scheduled, inserted, parked; the median time to park
(s, from take-over: waiting at the drop-off not included) and the median admission wait; AVPs waiting
at the drop-off or unfinished at the end; collisions (ours; SUMO's own reports in brackets) and the wall
time. A table and a PNG of parked/h against arrivals/h are written (rows of earlier invocations into the
same ``--out`` are kept unless rerun). Each co-simulation runs in a fresh process (``run_isolated``);
``--workers`` of them at a time.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from avp_sumo.config import AvpConfig  # noqa: E402
from avp_sumo.infrastructure import lotgen  # noqa: E402
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot  # noqa: E402

MODES = ("bay", "bay0", "proximity", "sumo")
LABELS = {"bay": "in the bay (default; admission, max_active 8)", "bay0": "in the bay, no admission",
          "proximity": "proximity pose (the paper's cycle)", "sumo": "SUMO's own parking"}


def _arrivals(rate: float, window: float, seed: int) -> list[float]:
    rng = random.Random(seed * 1009 + int(rate))
    t, out = 2.0, []
    while True:
        t += rng.expovariate(rate / 3600.0)
        if t > window:
            return out
        out.append(round(t, 1))


def build(out: Path, rate: float, seed: int, window: float) -> tuple[object, list[AvpSpec], list[AvpSpec]]:
    """The lot of one (rate, seed): its files, the AVP specs (bays left to the infrastructure) and, for the
    SUMO baseline, the same vehicles each with one random free bay (its area is where SUMO drives it)."""
    p = LotParams(aisles=6, cross_aisles=6, occupancy=0.5, seed=seed, arrivals_per_hour=120.0, duration=window)
    specs = [AvpSpec(f"avp{i:03d}", t) for i, t in enumerate(_arrivals(rate, window, seed))]
    files = make_lot(p, out / f"lot_r{rate:g}_s{seed}", "lot", avp=specs)
    layout = lotgen.lot_layout(p)
    free = [sp for a in layout.areas for sp in a.spaces[a.occupied:]]
    rng = random.Random(seed * 7919 + 11)
    bays = rng.sample(free, min(len(free), len(specs)))
    sumo_specs = [AvpSpec(s.id, s.depart, (b.bay_id,)) for s, b in zip(specs, bays, strict=False)]
    return files, specs, sumo_specs


def run_avp(files, specs: list[AvpSpec], mode: str, end: float, seed: int, out: Path,
            max_active: int | None) -> dict:
    from avp_sumo.sumo.runner import run_isolated

    cfg = AvpConfig()
    parking = replace(cfg.parking, enabled=False) if mode == "proximity" else cfg.parking
    adm = cfg.admission if max_active is None else replace(cfg.admission, max_active=max_active)
    if mode == "bay0":
        adm = replace(cfg.admission, max_active=0)
    cfg = replace(cfg, parking=parking, admission=adm, sim=replace(cfg.sim, end_time=end, seed=seed))
    w0 = time.perf_counter()
    s = run_isolated(files.sumocfg, out, cfg, plots=False)
    wall = time.perf_counter() - w0
    parked = [a for a in s["avp"] if a.get("parked")]
    times = [a["time_to_park_s"] for a in parked if a.get("time_to_park_s") is not None]
    waits = [a["admission_wait_s"] for a in s["avp"] if a.get("admission_wait_s") is not None]
    ev = [json.loads(x) for x in (out / "events.jsonl").read_text(encoding="utf-8").splitlines()]
    ok = {a["id"] for a in parked}
    return {
        "parked_at": {e["vehicle"]: float(e["t"]) for e in ev if e["event"] == "parked" and e["vehicle"] in ok},
        "inserted": len(s["avp"]), "parked": len(parked),  # waiting ones were inserted too
        "in_bay": sum(1 for a in parked if a.get("parked_in") == "bay"),
        "t_park_median_s": round(statistics.median(times), 1) if times else None,
        "wait_median_s": round(statistics.median(waits), 1) if waits else None,
        "waiting_at_end": sum(1 for a in s["avp"] if a.get("status") == "waiting_admission"),
        "not_handled": {n["id"]: n["status"] for n in s.get("not_handled", [])},
        "collisions": sum(a.get("collisions", 0) for a in s["avp"]),
        "sumo_collisions": sum(a.get("sumo_collisions", 0) or 0 for a in s["avp"]),
        "wall_s": round(wall, 1), "real_time_factor": s.get("real_time_factor"),
    }


def run_sumo(files, sumo_specs: list[AvpSpec], end: float, seed: int, out: Path) -> dict:
    from avp_sumo.experiments.runone import (
        _lot_targets,
        _parking_stops,
        run_sumo_sim,
        sumo_baseline_files,
        sumo_rows,
    )

    cfg = sumo_baseline_files(files, sumo_specs)
    task = {"key": out.name, "arrivals": 0.0, "occupancy": 0.5, "seed": seed, "end_time": end, "timeout": 3600.0}
    w0 = time.perf_counter()
    wall = run_sumo_sim(task, cfg, out)
    rows = sumo_rows(task, out, _lot_targets(sumo_specs), wall)
    parked = [r for r in rows if r["parked"]]
    times = [r["time_to_park_s"] for r in parked]
    stops = _parking_stops(out / "stops.xml")
    return {"parked_at": {r["id"]: float(stops[r["id"]][0]["started"]) for r in parked},
            "inserted": None, "parked": len(parked), "in_bay": len(parked),
            "t_park_median_s": round(statistics.median(times), 1) if times else None, "wait_median_s": None,
            "waiting_at_end": None, "not_handled": {}, "collisions": sum(r["collisions"] for r in rows),
            "sumo_collisions": None, "wall_s": round(time.perf_counter() - w0, 1), "real_time_factor": None}


def job(out: Path, rate: float, seed: int, mode: str, a: argparse.Namespace) -> dict:
    window = a.window if a.window is not None else a.end
    files, specs, sumo_specs = build(out / mode, rate, seed, window)
    run_dir = out / mode / f"run_r{rate:g}_s{seed}"
    r = (run_sumo(files, sumo_specs, a.end, seed, run_dir) if mode == "sumo"
         else run_avp(files, specs, mode, a.end, seed, run_dir, a.max_active))
    parked_at = r.pop("parked_at")
    early = [s.id for s in specs if s.depart <= a.end - a.measure]
    return {"rate": rate, "seed": seed, "mode": mode, "scheduled": len(specs), **r,
            "parked_per_h": round(sum(1 for t in parked_at.values() if a.end - a.measure < t <= a.end)
                                  / a.measure * 3600.0, 1),
            "early": len(early),
            "early_share": round(sum(1 for v in early if v in parked_at) / len(early), 3) if early else None}


def plot(rows: list[dict], path: Path, a: argparse.Namespace) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    rates = sorted({r["rate"] for r in rows})
    for mode, style in (("bay", "o-"), ("bay0", "x-."), ("proximity", "s--"), ("sumo", "^:")):
        xs = [x for x in rates if any(r["rate"] == x and r["mode"] == mode for r in rows)]
        ys = [statistics.mean(r["parked_per_h"] for r in rows if r["rate"] == x and r["mode"] == mode) for x in xs]
        if xs:
            ax.plot(xs, ys, style, label=LABELS[mode])
    ax.plot(rates, rates, color="0.8", lw=1, label="demand")
    ax.set_xlabel("AVPs arriving per hour")
    ax.set_ylabel(f"AVPs parked per hour ({a.end - a.measure:g}-{a.end:g} s)")
    ax.set_title("6 x 6 lot, 50 % occupied, 120 background cars/h")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rates", default="60,120,240,480,900", help="AVP arrivals per hour, comma-separated")
    ap.add_argument("--window", type=float, default=None, help="s during which AVPs arrive (default: --end)")
    ap.add_argument("--end", type=float, default=600.0, help="s simulated")
    ap.add_argument("--measure", type=float, default=None, help="throughput over the last MEASURE s (default end/2)")
    ap.add_argument("--seeds", type=int, default=1, help="seeds 1..N")
    ap.add_argument("--modes", default="bay,proximity,sumo", help=f"a subset of {','.join(MODES)}")
    ap.add_argument("--max-active", type=int, default=None, help="override [admission] max_active (bay mode)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="out/throughput")
    ap.add_argument("--png", default=None, help="figure (default OUT/throughput.png)")
    a = ap.parse_args()
    a.measure = a.measure if a.measure is not None else a.end / 2.0
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rates = [float(x) for x in a.rates.split(",") if x.strip()]
    modes = [m.strip() for m in a.modes.split(",") if m.strip()]
    bad = [m for m in modes if m not in MODES]
    if bad:
        ap.error(f"unknown mode(s) {', '.join(bad)} (known: {', '.join(MODES)})")
    jobs = [(r, s, m) for r in sorted(rates, reverse=True) for s in range(1, a.seeds + 1) for m in modes]
    store = out / "throughput.json"
    rows: list[dict] = json.loads(store.read_text(encoding="utf-8")) if store.is_file() else []
    rows = [r for r in rows if (r["rate"], r["seed"], r["mode"]) not in set(jobs)]
    with ThreadPoolExecutor(max_workers=max(1, a.workers)) as pool:
        futs = [pool.submit(job, out, r, s, m, a) for r, s, m in jobs]
        for f in futs:
            row = f.result()
            rows.append(row)
            print(" ".join(f"{k}={v}" for k, v in row.items() if k != "not_handled"), flush=True)
    rows.sort(key=lambda r: (r["rate"], MODES.index(r["mode"]), r["seed"]))
    store.write_text(json.dumps(rows, indent=1), encoding="utf-8")
    png = Path(a.png) if a.png else out / "throughput.png"
    plot(rows, png, a)
    print(f"\n| arrivals/h | mode | parked/h ({a.end - a.measure:g}-{a.end:g} s) | scheduled before "
          f"{a.end - a.measure:g} s: parked by {a.end:g} s | scheduled / inserted / parked | median time to park "
          "| median admission wait | waiting / unfinished at end | collisions (SUMO's reports) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        unfinished = len(r["not_handled"]) if r["mode"] != "sumo" else r["scheduled"] - r["parked"]
        early = "n/a" if r["early_share"] is None else f"{r['early_share'] * r['early']:.0f}/{r['early']}"
        ins = "-" if r["inserted"] is None else r["inserted"]
        print(f"| {r['rate']:g} | {r['mode']} | {r['parked_per_h']:g} | {early} | {r['scheduled']} / {ins} / "
              f"{r['parked']} | {r['t_park_median_s']} s | {r['wait_median_s']} s | {r['waiting_at_end']} / "
              f"{unfinished} | {r['collisions']} ({r['sumo_collisions']}) |")
    print(f"figure: {png}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
