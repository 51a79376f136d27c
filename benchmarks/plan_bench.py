"""Global Planner time from scratch on a large generated lot: V2I -> graph build -> Dijkstra -> path.

The lot: 10 x 10 roads (aisles x cross-aisles), 12 bays per block side
(1944 bays), one AVP with the infrastructure's 3 assigned bays. The V2I message
holds access nodes only for the assigned bays, so the waypoint map has about
2 nodes per lane. Per repeat, timed separately:

* ``build_message`` — the infrastructure's V2I message (netreader; the scenario
  is loaded once, its lane graph is cached);
* ``graph`` — ``GlobalPlanner(msg, vehicle, cfg)``: WaypointGraph adjacency,
  eq.-(1) weights, junction clustering (turn curves are built, not sampled), from
  scratch (the process-wide graph cache of ``shared_graph`` is cleared first);
* ``search`` — sparse adjacency + Dijkstra from the drop-off (scipy) and the bay choice;
* ``path`` — the geometric path of the chosen route (arc sampling, concatenation);
* ``plan`` = search + path (``GlobalPlanner.plan()``), ``total`` = graph + plan.

A second line times the V2I message of a net with many parkingAreas (issue 13): a
``netgenerate`` grid (``--town-grid`` × ``--town-grid`` junctions, 60 m blocks, one lane per
direction) with a garage-style ``roadsideCapacity="1000"`` area on 10 m of every lane (spaces of
1 cm: none is a bay) and a 3-space area beside it: wall clock of ``load_scenario`` (net +
additional, gzipped) and of the first ``build_message`` (lane layout and drivable area built),
target < 5 s together.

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
from avp_sumo.planning import graph as graph_mod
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
            graph_mod._SHARED.clear()  # from scratch: the process-wide graph cache would make this a lookup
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
            graph_mod._SHARED.clear()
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


TOWN_TARGET_S = 5.0


def run_town(grid: int) -> dict[str, object]:
    """Time loading + the first V2I message of a generated town with many parkingAreas (gzipped files)."""
    import gzip
    import subprocess

    from avp_sumo.infrastructure.lotgen import sumo_binary

    with tempfile.TemporaryDirectory() as d:
        net = f"{d}/town.net.xml.gz"
        subprocess.run([sumo_binary("netgenerate"), "--grid", "--grid.number", str(grid), "--grid.length", "60",
                        "--default.lanenumber", "1", "--no-turnarounds", "true", "-o", net],
                       check=True, capture_output=True, timeout=300)
        import sumolib

        lanes = [ln.getID() for e in sumolib.net.readNet(net).getEdges() for ln in e.getLanes()]
        rows = []
        for i, lid in enumerate(lanes):
            rows.append(f'<parkingArea id="g{i}" lane="{lid}" startPos="5" endPos="15" roadsideCapacity="1000"/>')
            rows.append(f'<parkingArea id="s{i}" lane="{lid}" startPos="20" endPos="38" roadsideCapacity="3" '
                        'length="6"/>')
        with gzip.open(f"{d}/town.add.xml.gz", "wt") as fh:
            fh.write("<additional>\n" + "\n".join(rows) + "\n</additional>\n")
        with open(f"{d}/town.rou.xml", "w") as fh:
            fh.write('<routes><vType id="avp" length="4.5" width="1.8"><param key="avp" value="true"/></vType>'
                     f'<vehicle id="ego1" type="avp" depart="1"><route edges="{lanes[0].rsplit("_", 1)[0]}"/>'
                     '</vehicle></routes>')
        with open(f"{d}/town.sumocfg", "w") as fh:
            fh.write('<configuration><input><net-file value="town.net.xml.gz"/><route-files value="town.rou.xml"/>'
                     '<additional-files value="town.add.xml.gz"/></input></configuration>')
        t0 = time.perf_counter()
        sc = load_scenario(f"{d}/town.sumocfg")
        t1 = time.perf_counter()
        msg = build_message(sc, "ego1")
        t2 = time.perf_counter()
        import os

        size = os.path.getsize(f"{d}/town.add.xml.gz")
    return {"areas": len(sc.areas), "spaces": len(sc.bays), "lanes": len(lanes), "add_gz_bytes": size,
            "waypoints": len(msg.waypoints), "load_s": t1 - t0, "message_s": t2 - t1, "total_s": t2 - t0,
            "target_s": TOWN_TARGET_S, "meets_target": t2 - t0 < TOWN_TARGET_S}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=50)
    ap.add_argument("--aisles", type=int, default=10)
    ap.add_argument("--cross-aisles", type=int, default=10)
    ap.add_argument("--bays-per-side", type=int, default=12)
    ap.add_argument("--town-grid", type=int, default=11, help="junctions per side of the many-areas town")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    r = run(a.repeats, a.aisles, a.cross_aisles, a.bays_per_side)
    town = run_town(a.town_grid)
    if a.json:
        print(json.dumps({**r, "town": town}))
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
    print(f"town V2I: {town['areas']} parkingAreas ({town['spaces']} spaces) on {town['lanes']} lanes, "
          f"{town['waypoints']} waypoints: load_scenario {town['load_s']:.2f} s + first build_message "
          f"{town['message_s']:.2f} s = {town['total_s']:.2f} s (target < {TOWN_TARGET_S:.0f} s: "
          f"{'met' if town['meets_target'] else 'MISSED'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
