"""Global Planner time from scratch on a large generated lot: V2I -> graph build -> Dijkstra -> path.

The lot: 10 x 10 roads (aisles x cross-aisles), 12 bays per block side
(1944 bays), one AVP with the infrastructure's 3 assigned bays. The V2I message
holds access nodes only for the assigned bays, so the waypoint map has about
2 nodes per lane. Per repeat, timed separately:

* ``build_message`` — the infrastructure's V2I message (netreader; the scenario
  is loaded once, its lane graph is cached);
* ``graph`` — ``GlobalPlanner(msg, vehicle, cfg)``: WaypointGraph adjacency,
  eq.-(1) weights, junction clustering (turn curves are built, not sampled);
* ``search`` — sparse adjacency + Dijkstra from the drop-off (scipy) and the bay choice;
* ``path`` — the geometric path of the chosen route (arc sampling, concatenation);
* ``plan`` = search + path (``GlobalPlanner.plan()``), ``total`` = graph + plan.

Target: total < 50 ms. Prints median / p99 / min of wall clock in ms, and for graph / plan /
total also the thread CPU time (robust against other processes on a shared machine);
``--json`` prints one JSON object.

    python benchmarks/plan_bench.py [--repeats 50] [--aisles 10] [--cross-aisles 10] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time

from scipy.sparse.csgraph import dijkstra

from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.infrastructure.netreader import build_message, load_scenario
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.global_planner import GlobalPlanner, _walk

TARGET_MS = 50.0


def _stats(ms: list[float]) -> dict[str, float]:
    s = sorted(ms)
    return {"median_ms": statistics.median(s), "p99_ms": s[min(len(s) - 1, math.ceil(0.99 * len(s)) - 1)],
            "min_ms": s[0]}


def run(repeats: int, aisles: int, cross: int, bays_per_side: int) -> dict[str, object]:
    params = LotParams(aisles=aisles, cross_aisles=cross, aisle_length=48.0, bays_per_side=bays_per_side,
                       occupancy=0.5, seed=1)
    veh, cfg = VehicleConfig(), PlannerConfig()
    with tempfile.TemporaryDirectory() as d:
        files = make_lot(params, d, "bench", avp=[AvpSpec("ego1", 1.0)])
        t0 = time.perf_counter()
        sc = load_scenario(files.sumocfg)
        t_load = (time.perf_counter() - t0) * 1e3
        build_message(sc, "ego1", rear_to_front=veh.rear_to_front_bumper)  # warm the lane-graph cache
        times: dict[str, list[float]] = {k: [] for k in ("build_message", "graph", "search", "path", "plan",
                                                          "total")}
        cpu: dict[str, list[float]] = {"graph": [], "plan": [], "total": []}
        clock, tclock = time.perf_counter, time.thread_time
        for _ in range(repeats):
            t0 = clock()
            msg = build_message(sc, "ego1", rear_to_front=veh.rear_to_front_bumper)
            t1 = clock()
            c1 = tclock()
            gp = GlobalPlanner(msg, veh, cfg)
            c2 = tclock()
            t2 = clock()
            # plan() split into its two halves (same calls as GlobalPlanner.plan)
            dist, pred = dijkstra(gp.graph.csr(gp.blocked), directed=True, indices=msg.drop_off_node,
                                  return_predecessors=True)
            bay = min(msg.bays, key=lambda b: float(dist[b.access_node]))
            t3 = clock()
            plan = gp._assemble(_walk(pred, msg.drop_off_node, bay.access_node), bay, float(dist[bay.access_node]))
            t4 = clock()
            # and the public call on a fresh planner (arc paths not cached)
            gp2 = GlobalPlanner(msg, veh, cfg)
            t5 = clock()
            c5 = tclock()
            plan2 = gp2.plan()
            c6 = tclock()
            t6 = clock()
            cpu["graph"].append((c2 - c1) * 1e3)
            cpu["plan"].append((c6 - c5) * 1e3)
            cpu["total"].append((c2 - c1 + c6 - c5) * 1e3)
            assert plan2.bay.id == plan.bay.id  # type: ignore[union-attr]
            times["build_message"].append((t1 - t0) * 1e3)
            times["graph"].append((t2 - t1) * 1e3)
            times["search"].append((t3 - t2) * 1e3)
            times["path"].append((t4 - t3) * 1e3)
            times["plan"].append((t6 - t5) * 1e3)
            times["total"].append((t2 - t1 + t6 - t5) * 1e3)
        n_bays = len(sc.bays)
    out: dict[str, object] = {
        "lot": {"aisles": aisles, "cross_aisles": cross, "bays": n_bays, "waypoints": len(msg.waypoints),
                "arcs": len(gp.graph.arcs), "junctions": len(gp.graph.junctions), "assigned_bays": len(msg.bays)},
        "route": {"bay": plan.bay.id, "nodes": len(plan.route_nodes), "length_m": plan.length,
                  "path_samples": len(plan.path)},
        "load_scenario_ms": t_load,
        "repeats": repeats,
        "target_total_ms": TARGET_MS,
    }
    for k, v in times.items():
        out[k] = _stats(v)
    out["thread_cpu"] = {k: _stats(v) for k, v in cpu.items()}
    out["meets_target"] = out["total"]["median_ms"] < TARGET_MS  # type: ignore[index]
    out["meets_target_cpu"] = out["thread_cpu"]["total"]["median_ms"] < TARGET_MS  # type: ignore[index]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--aisles", type=int, default=10)
    ap.add_argument("--cross-aisles", type=int, default=10)
    ap.add_argument("--bays-per-side", type=int, default=12)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    r = run(a.repeats, a.aisles, a.cross_aisles, a.bays_per_side)
    if a.json:
        print(json.dumps(r))
        return 0
    lot, route = r["lot"], r["route"]
    print(f"lot {lot['aisles']}x{lot['cross_aisles']}: {lot['bays']} bays, {lot['waypoints']} waypoints, "  # type: ignore[index]
          f"{lot['arcs']} arcs, {lot['junctions']} junctions; route to {route['bay']}: "  # type: ignore[index]
          f"{route['nodes']} nodes, {route['length_m']:.1f} m, {route['path_samples']} samples")  # type: ignore[index]
    print(f"load_scenario (once): {r['load_scenario_ms']:.1f} ms; repeats: {r['repeats']}")
    for k in ("build_message", "graph", "search", "path", "plan", "total"):
        s = r[k]
        line = f"  {k:14s} median {s['median_ms']:7.2f} ms   p99 {s['p99_ms']:7.2f} ms   min {s['min_ms']:7.2f} ms"  # type: ignore[index]
        c = r["thread_cpu"].get(k)  # type: ignore[attr-defined]
        if c:
            line += f"   (thread CPU: median {c['median_ms']:.2f}, p99 {c['p99_ms']:.2f} ms)"
        print(line)
    print(f"target total < {TARGET_MS:.0f} ms: wall clock {'met' if r['meets_target'] else 'MISSED'}, "
          f"thread CPU {'met' if r['meets_target_cpu'] else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
