"""Nets nobody tidied for us: reachability of every bay, planner vs SUMO's own router (issue 13).

Each net is built here with netconvert from plain nod/edg XML, one per feature:
a 3-lane two-way aisle with its bays on the middle lane (lane changes needed),
curved edges (edge ``shape``), branches at 30°, 60° and 120°, netconvert's
default junction radii (a ring with a sidewalk that must stay out of the map),
a ``--lefthand`` copy, a gzipped copy (net and additional file) and an off-street
lot written by SUMO's own ``tools/generateParkingLots.py``. On each,
the V2I message lists every space as a bay (``bays=``) and the Global Planner's
graph must reach exactly the bays SUMO's router reaches from the drop-off.
SUMO runs in a fresh process (one libsumo simulation per process).
"""

from __future__ import annotations

import gzip
import math
import multiprocessing
import shutil
import subprocess
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from avp_sumo.binaries import sumo_home, sumo_tool
from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.lotgen import sumo_binary
from avp_sumo.infrastructure.netreader import build_message, load_scenario
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.graph import WaypointGraph

VEH = VehicleConfig()

RING_NOD = """<nodes>
  <node id="E" x="-40" y="0"/> <node id="A" x="0" y="0"/> <node id="B" x="70" y="0"/>
  <node id="C" x="70" y="50"/> <node id="D" x="0" y="50"/>
</nodes>"""
RING_EDG = """<edges>
  <edge id="EA" from="E" to="A" numLanes="1"/> <edge id="AE" from="A" to="E" numLanes="1"/>
  <edge id="AB" from="A" to="B" numLanes="1" sidewalkWidth="2"/> <edge id="BA" from="B" to="A" numLanes="1"/>
  <edge id="BC" from="B" to="C" numLanes="1"/> <edge id="CB" from="C" to="B" numLanes="1"/>
  <edge id="CD" from="C" to="D" numLanes="1"/> <edge id="DC" from="D" to="C" numLanes="1"/>
  <edge id="DA" from="D" to="A" numLanes="1"/> <edge id="AD" from="A" to="D" numLanes="1"/>
</edges>"""
RING_ADD = """<additional>
  <parkingArea id="pab" lane="{ab}" startPos="15" endPos="45" roadsideCapacity="4" length="6"/>
  <parkingArea id="pba" lane="BA_0" startPos="15" endPos="45" roadsideCapacity="4" length="6"/>
  <parkingArea id="pcd" lane="CD_0" startPos="15" endPos="45" roadsideCapacity="4" length="6"/>
  <parkingArea id="pbc" lane="BC_0" startPos="10" endPos="30" roadsideCapacity="3" length="6"/>
  <parkingArea id="ptiny" lane="DC_0" startPos="10" endPos="30" roadsideCapacity="200"/>
  <parkingArea id="pshort" lane="DC_0" startPos="35" endPos="47" roadsideCapacity="3"/>
</additional>"""

MULTI_EDG = """<edges>
  <edge id="EA" from="E" to="A" numLanes="1"/> <edge id="AE" from="A" to="E" numLanes="1"/>
  <edge id="AB" from="A" to="B" numLanes="3"/> <edge id="BA" from="B" to="A" numLanes="3"/>
  <edge id="BC" from="B" to="C" numLanes="1"/> <edge id="CB" from="C" to="B" numLanes="1"/>
  <edge id="CD" from="C" to="D" numLanes="3"/> <edge id="DC" from="D" to="C" numLanes="3"/>
  <edge id="DA" from="D" to="A" numLanes="1"/> <edge id="AD" from="A" to="D" numLanes="1"/>
</edges>"""
MULTI_ADD = """<additional>
  <parkingArea id="pab" lane="AB_1" startPos="25" endPos="55" roadsideCapacity="4" length="6"/>
  <parkingArea id="pba" lane="BA_1" startPos="15" endPos="45" roadsideCapacity="4" length="6"/>
  <parkingArea id="pcd" lane="CD_1" startPos="15" endPos="45" roadsideCapacity="4" length="6"/>
</additional>"""

CURVED_EDG = """<edges>
  <edge id="EA" from="E" to="A" numLanes="1"/> <edge id="AE" from="A" to="E" numLanes="1"/>
  <edge id="AB" from="A" to="B" numLanes="1" shape="{arc_ab}"/> <edge id="BA" from="B" to="A" numLanes="1"
      shape="{arc_ba}"/>
  <edge id="BC" from="B" to="C" numLanes="1"/> <edge id="CB" from="C" to="B" numLanes="1"/>
  <edge id="CD" from="C" to="D" numLanes="1"/> <edge id="DC" from="D" to="C" numLanes="1"/>
  <edge id="DA" from="D" to="A" numLanes="1"/> <edge id="AD" from="A" to="D" numLanes="1"/>
</edges>"""

ANGLES_NOD = """<nodes>
  <node id="W" x="-60" y="0"/> <node id="O" x="0" y="0"/> <node id="X" x="80" y="0"/>
  <node id="P30" x="{p30x}" y="{p30y}"/> <node id="P120" x="{p120x}" y="{p120y}"/>
  <node id="Q60" x="{q60x}" y="{q60y}"/>
</nodes>"""
ANGLES_EDG = """<edges>
  <edge id="WO" from="W" to="O"/> <edge id="OW" from="O" to="W"/> <edge id="OX" from="O" to="X"/>
  <edge id="XO" from="X" to="O"/> <edge id="OP30" from="O" to="P30"/> <edge id="P30O" from="P30" to="O"/>
  <edge id="OP120" from="O" to="P120"/> <edge id="P120O" from="P120" to="O"/>
  <edge id="XQ60" from="X" to="Q60"/> <edge id="Q60X" from="Q60" to="X"/>
</edges>"""
ANGLES_ADD = """<additional>
  <parkingArea id="p30" lane="OP30_0" startPos="8" endPos="32" roadsideCapacity="3" length="6"/>
  <parkingArea id="p30back" lane="P30O_0" startPos="10" endPos="34" roadsideCapacity="3" length="6"/>
  <parkingArea id="p120" lane="OP120_0" startPos="8" endPos="32" roadsideCapacity="3" length="6"/>
  <parkingArea id="p60" lane="XQ60_0" startPos="8" endPos="32" roadsideCapacity="3" length="6"/>
  <parkingArea id="pxo" lane="XO_0" startPos="20" endPos="44" roadsideCapacity="3" length="6"/>
</additional>"""

PLAIN_RING_EDG = RING_EDG.replace(' sidewalkWidth="2"', "")
# generateParkingLots.py: 8 perpendicular spaces (angle 0: the car faces south) 5 m apart south of
# lane AB_0 (its right edge at y = -3.2 m; a space's x, y is the parked car's front bumper, 5 m deep)
GEN_LOT_ARGS = ("-i", "plot", "-b", "15,-8.2,52,-8.2", "-n", "8", "-c", "AB_0", "-s", "10", "-e", "50",
                "-l", "5", "-a", "0")

ROU = """<routes>
  <vType id="avp" length="4.5" width="1.8"><param key="avp" value="true"/></vType>
  <vehicle id="ego1" type="avp" depart="1" departSpeed="0"><route edges="{edge}"/></vehicle>
</routes>"""


def _arc(cx: float, cy: float, r: float, a0: float, a1: float, n: int = 12) -> str:
    return " ".join(f"{cx + r * math.cos(a):.3f},{cy + r * math.sin(a):.3f}" for a in np.linspace(a0, a1, n))


def _build(d: Path, nod: str, edg: str, add: str, entry: str, extra: tuple[str, ...] = (),
           gz: bool = False, turnarounds: bool = False) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    (d / "n.nod.xml").write_text(nod)
    (d / "n.edg.xml").write_text(edg)
    net = d / ("n.net.xml.gz" if gz else "n.net.xml")
    subprocess.run([sumo_binary("netconvert"), "-n", str(d / "n.nod.xml"), "-e", str(d / "n.edg.xml"),
                    *(() if turnarounds else ("--no-turnarounds", "true")), "--offset.disable-normalization", "true",
                    *extra,
                    "-o", str(net)], check=True, capture_output=True, timeout=60)
    add_name = "n.add.xml.gz" if gz else "n.add.xml"
    if gz:
        with gzip.open(d / add_name, "wt") as fh:
            fh.write(add)
    else:
        (d / add_name).write_text(add)
    (d / "n.rou.xml").write_text(ROU.format(edge=entry))
    (d / "n.sumocfg").write_text(f'<configuration><input><net-file value="{net.name}"/>'
                                 f'<route-files value="n.rou.xml"/><additional-files value="{add_name}"/>'
                                 '</input></configuration>')
    return d / "n.sumocfg"


def _generated_lot_add(d: Path) -> str:
    """The additional file SUMO's generateParkingLots.py writes for :data:`GEN_LOT_ARGS`."""
    d.mkdir(parents=True, exist_ok=True)
    env = {"SUMO_HOME": sumo_home(), "PATH": "/usr/bin:/bin"}
    subprocess.run([sys.executable, sumo_tool("generateParkingLots.py"), *GEN_LOT_ARGS], cwd=d, env=env,
                   check=True, capture_output=True, timeout=60)
    return (d / "parking_plot.add.xml").read_text()


def _angle_pts() -> dict[str, str]:
    out = {}
    for name, (ox, a) in {"p30": (0.0, 30.0), "p120": (0.0, 120.0), "q60": (80.0, 60.0)}.items():
        out[name + "x"] = f"{ox + 60 * math.cos(math.radians(a)):.3f}"
        out[name + "y"] = f"{60 * math.sin(math.radians(a)):.3f}"
    return out


@pytest.fixture(scope="module")
def nets(tmp_path_factory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("anylot")
    ring_add = RING_ADD.format(ab="AB_1")  # AB_0 is the sidewalk
    # AB / BA bow 7.3 m south of the straight line (r = 87.3 m, ends 23.6° off the chord)
    r, a0, a1 = math.hypot(35.0, 80.0), math.atan2(-80.0, -35.0), math.atan2(-80.0, 35.0)
    arc_ab, arc_ba = _arc(35.0, 80.0, r, a0, a1), _arc(35.0, 80.0, r, a1, a0)
    return {
        "three_lane_aisle": _build(base / "multi", RING_NOD, MULTI_EDG, MULTI_ADD, "EA"),
        "curved": _build(base / "curved", RING_NOD, CURVED_EDG.format(arc_ab=arc_ab, arc_ba=arc_ba),
                         RING_ADD.format(ab="AB_0"), "EA"),
        "angles_30_60_120": _build(base / "angles", ANGLES_NOD.format(**_angle_pts()), ANGLES_EDG, ANGLES_ADD,
                                   "WO"),
        "default_radii": _build(base / "ring", RING_NOD, RING_EDG, ring_add, "EA"),
        "lefthand": _build(base / "left", RING_NOD, RING_EDG, ring_add, "EA", extra=("--lefthand", "true")),
        "gzipped": _build(base / "gz", RING_NOD, RING_EDG, ring_add, "EA", gz=True),
        "generated_lot": _build(base / "gen", RING_NOD, PLAIN_RING_EDG, _generated_lot_add(base / "gen"), "EA"),
    }


def _sumo_reach(net_file: str, start: str, targets: list[str]) -> list[bool]:
    import libsumo

    libsumo.start([sumo_binary("sumo"), "-n", net_file, "--no-step-log", "true"])
    try:
        return [bool(libsumo.simulation.findRoute(start, t, vType="DEFAULT_VEHTYPE").edges) for t in targets]
    finally:
        libsumo.close()


def sumo_reach(net_file: Path, start: str, targets: list[str]) -> list[bool]:
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(_sumo_reach, str(net_file), start, targets).result(timeout=120)


FEATURES = ["three_lane_aisle", "curved", "angles_30_60_120", "default_radii", "lefthand", "gzipped",
            "generated_lot"]


@pytest.mark.parametrize("name", FEATURES)
def test_planner_reaches_exactly_the_bays_sumo_reaches(nets, name: str) -> None:
    sc = load_scenario(nets[name])
    length, width = sc.vehicle_size("ego1")
    from avp_sumo.infrastructure.netreader import bay_rejection

    bays = [b for b in sc.bays.values() if bay_rejection(b, length, width) is None]
    assert bays
    msg = build_message(sc, "ego1", bays=bays, occupied=set(), rear_to_front=VEH.rear_to_front_bumper)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    dist = dijkstra(g.csr(), directed=True, indices=msg.drop_off_node)
    ours = {b.id: bool(np.isfinite(dist[b.access_node])) for b in msg.bays}
    start = sc.vehicles["ego1"].first_edge
    edges = [sc.net.getLane(sc.bays[b].lane).getEdge().getID() for b in ours]
    theirs = dict(zip(ours, sumo_reach(sc.net_file, start, edges), strict=True))
    assert ours == theirs, {b: (ours[b], theirs[b]) for b in ours if ours[b] != theirs[b]}
    assert any(theirs.values())
    if name == "angles_30_60_120":
        assert not all(theirs.values()), "the dead-end branches' return lanes are unreachable for both"
    # every arc a route to a bay can use keeps the footprint inside the drivable area (an arc into a
    # dead end, where the lane stops and the car's front would stick out, is on no such route)
    area = DrivableArea.from_message(msg)
    assert area is not None
    to_bay = np.isfinite(dijkstra(g.csr().T.tocsr(), directed=True, indices=[b.access_node for b in msg.bays])
                         .min(axis=0))
    for a in g.arcs:
        if not (to_bay[a.k] and np.isfinite(dist[a.j])):  # on some route from the drop-off to a bay
            continue
        p = g.arc_path(a.j, a.k)
        assert float(np.max(area.off_road(p.x, p.y, p.heading, VEH))) == 0.0, (name, a)
    # no waypoint on a lane the vehicle may not use (sidewalks)
    for w in msg.waypoints:
        for ln, _ in sc.net.getNeighboringLanes(w.x, w.y, 0.01, includeJunctions=False):
            assert ln.allows("passenger") or any(o.allows("passenger") for o, _ in
                                                 sc.net.getNeighboringLanes(w.x, w.y, 0.01))


def test_lane_changes_reach_the_middle_lane(nets) -> None:
    sc = load_scenario(nets["three_lane_aisle"])
    msg = build_message(sc, "ego1", bays=[sc.bays["pab:0"]], occupied=set(), rear_to_front=VEH.rear_to_front_bumper)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    assert any(a.kind == "change" for a in g.arcs)
    from avp_sumo.planning.global_planner import GlobalPlanner

    plan = GlobalPlanner(msg, VEH).plan()
    assert plan.bay.id == "pab:0"  # type: ignore[union-attr]
    assert float(np.max(np.abs(plan.path.curvature))) <= 1.03 / VEH.r_min  # type: ignore[union-attr]


def test_tiny_spaces_are_no_bays_and_say_why(nets) -> None:
    from avp_sumo.infrastructure.netreader import rejected_bays

    sc = load_scenario(nets["default_radii"])
    why = rejected_bays(sc, "ego1")
    assert set(why) == {"ptiny", "pshort:0", "pshort:1", "pshort:2"}
    assert "too small for any car" in why["ptiny"] and "ptiny:0" not in sc.bays
    assert "shorter than the vehicle" in why["pshort:1"]
    import subprocess as sp
    import sys

    res = sp.run([sys.executable, "-m", "avp_sumo.cli", "v2i", str(nets["default_radii"]), "--vehicle", "ego1"],
                 capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "pshort:1" in res.stderr and "not a bay" in res.stderr and "ptiny" in res.stderr


def test_gzipped_files_load_like_plain_ones(nets) -> None:
    a, b = load_scenario(nets["default_radii"]), load_scenario(nets["gzipped"])
    assert sorted(a.bays) == sorted(b.bays)
    ma = build_message(a, "ego1", rear_to_front=VEH.rear_to_front_bumper)
    mb = build_message(b, "ego1", rear_to_front=VEH.rear_to_front_bumper)
    assert ma.waypoints == mb.waypoints and ma.bays == mb.bays


def test_lefthand_net_is_flagged_and_penalises_right_turns(nets) -> None:
    sc = load_scenario(nets["lefthand"])
    msg = build_message(sc, "ego1", rear_to_front=VEH.rear_to_front_bumper)
    assert msg.lefthand
    g = WaypointGraph(msg, VEH, PlannerConfig())
    assert g.penalised == "right"
    for a in g.arcs:
        pen = a.weight - PlannerConfig().k1 * a.length
        assert pen < 1e-6 or a.kind == "right"


def test_cli_v2i_on_a_gzipped_net(nets, tmp_path) -> None:
    import json
    import sys

    res = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "v2i", str(nets["gzipped"]), "--vehicle", "ego1"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["bays"] and d["drivable"]
    shutil.rmtree(tmp_path, ignore_errors=True)


# ----------------------------------------------------------------------------- end to end
E2E = {  # net -> a bay SUMO reaches only through turns (and, on the 3-lane aisle, lane changes)
    "three_lane_aisle": "pcd:1", "curved": "pab:2", "angles_30_60_120": "p60:1", "default_radii": "pcd:2",
    "lefthand": "pcd:2", "gzipped": "pcd:2",
}  # the generated lot's in-bay run is test_gui_drawing_follows_the_plans_on_the_generated_lot


def _with_bay(cfg: Path, bay: str, tmp: Path, pickup_at: float | None = None) -> Path:
    """A copy of the scenario whose ego1 is given ``bay`` (avp.bays), summoned at ``pickup_at`` s."""
    d = cfg.parent
    pk = "" if pickup_at is None else f'<param key="avp.pickup_at" value="{pickup_at}"/>'
    rou = (d / "n.rou.xml").read_text().replace(
        'departSpeed="0">', f'departSpeed="0"><param key="avp.bays" value="{bay}"/>{pk}', 1)
    stem = f"e_{bay.replace(':', '_')}" + ("" if pickup_at is None else "_pk")
    (d / f"{stem}.rou.xml").write_text(rou)
    text = cfg.read_text().replace("n.rou.xml", f"{stem}.rou.xml")
    out = d / f"{stem}.sumocfg"
    out.write_text(text)
    return out


def _run(cfg: Path, out: Path, in_bay: bool, end: float) -> dict:
    from dataclasses import replace

    from avp_sumo.config import AvpConfig, SimConfig
    from avp_sumo.planning.parking_config import ParkingConfig
    from avp_sumo.sumo.runner import run_isolated

    c = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=end), parking=ParkingConfig(enabled=in_bay))
    (a,) = run_isolated(cfg, out, c, plots=False)["avp"]
    return a


@pytest.mark.parametrize("name", [*E2E, "generated_lot"])
def test_avp_parks_in_proximity_mode_on_the_road(nets, name: str, tmp_path: Path) -> None:
    """The paper's method on every net: it stops at the proximity pose and is placed in the bay."""
    bay = E2E.get(name, "plot:3")
    a = _run(_with_bay(nets[name], bay, tmp_path), tmp_path, False, 200.0)
    assert a["parked"] and a["bay"] == bay and a["parked_in"] == "proximity", (a.get("status"), a.get("bay"))
    assert a["proximity_error_m"] is not None and a["proximity_error_m"] <= 0.3
    assert a["collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0


@pytest.mark.parametrize("name", list(E2E))
def test_avp_parks_in_bay_on_the_road(nets, name: str, tmp_path: Path) -> None:
    """In-bay parking (parallel roadside bays, perpendicular generated ones) inside the drivable
    area: the AVP reaches the bay's proximity pose (as proximity mode ends), then manoeuvres into
    the bay. On the ring it is summoned too: out of the parallel bay and to a pick-up node where
    the whole car stands on the road (the exit lane ends in a dead end)."""
    cfg = _with_bay(nets[name], E2E[name], tmp_path, pickup_at=100.0 if name == "default_radii" else None)
    a = _run(cfg, tmp_path, True, 260.0 if name == "default_radii" else 200.0)
    assert a["bay"] == E2E[name] and a["parked_in"] == "bay", (a.get("status"), a.get("bay"), a.get("parking"))
    assert a["proximity_error_m"] is not None and a["proximity_error_m"] <= 0.3
    assert a["collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0
    if name == "default_radii":
        assert a["status"] == "picked_up", a["status"]
    else:
        assert a["parked"] and a["status"] == "parked"


def _drawn_run(cfg: str, draw: bool, end: float) -> dict:
    """In-bay run with the orchestrator driven here (as run_scenario does), recording what SUMO has
    drawn after every step: the path polygon against the agent's current path, the bay, the colour."""
    from dataclasses import replace

    import libsumo

    from avp_sumo.config import AvpConfig, SimConfig
    from avp_sumo.planning.parking_config import ParkingConfig
    from avp_sumo.sumo import bridge
    from avp_sumo.sumo.drawing import MODE_COLOURS, PHASE_COLOURS, PlanDrawer, bay_id, path_id
    from avp_sumo.sumo.orchestrator import Orchestrator

    c = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=end, draw_plans=draw), parking=ParkingConfig(enabled=True))
    sc = load_scenario(cfg)
    bridge.start(libsumo, cfg, seed=1)
    out: dict = {"ids": set(), "shapes": [], "mismatch": 0, "colours": set(), "colour_mismatch": 0, "steps": 0}
    try:
        orch = Orchestrator(libsumo, sc, c)
        while libsumo.simulation.getTime() < end:
            libsumo.simulationStep()
            orch.after_sumo_step()
            out["steps"] += 1
            out["ids"] |= set(libsumo.polygon.getIDList()) | set(libsumo.poi.getIDList())
            ag = orch.agents.get("ego1")
            if ag is None or not draw:
                if ag is not None and ag.parked:
                    break
                continue
            shape = np.array(libsumo.polygon.getShape(path_id("ego1")))
            p = PlanDrawer.current_path(ag)
            if not (np.allclose(shape[0], (p.x[0], p.y[0]), atol=1e-3)
                    and np.allclose(shape[-1], (p.x[-1], p.y[-1]), atol=1e-3)):
                out["mismatch"] += 1
            if not out["shapes"] or not np.array_equal(out["shapes"][-1], shape):
                out["shapes"].append(shape)
            col = tuple(libsumo.vehicle.getColor("ego1"))
            want = PHASE_COLOURS.get(ag.phase) or MODE_COLOURS[ag.behaviour.mode]
            out["colours"].add(col)
            out["colour_mismatch"] += col != want
            bx, by = libsumo.poi.getPosition(bay_id("ego1") + ".poi")
            out["bay_poi"] = (round(bx - ag.plan.bay.x, 6), round(by - ag.plan.bay.y, 6))
            if ag.parked:
                break
        out["avp"] = orch.summaries()
    finally:
        libsumo.close()
    out["shapes"] = len(out["shapes"])
    return out


def test_gui_drawing_follows_the_plans_on_the_generated_lot(nets) -> None:
    """With ``[sim] draw_plans`` (on with --gui) SUMO holds each AVP's path and bay as polygons /
    a POI, redrawn on every new plan (the route, then the parking manoeuvre), and the vehicle's
    colour is its mode's; headless without it nothing is drawn. The run is the generated lot's
    in-bay parking run too (SUMO's generateParkingLots.py lot)."""
    cfg = str(_with_bay(nets["generated_lot"], "plot:3", nets["generated_lot"].parent))
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        d = pool.submit(_drawn_run, cfg, True, 200.0).result(timeout=600)
        off = pool.submit(_drawn_run, cfg, False, 20.0).result(timeout=600)
    (a,) = d["avp"]
    assert a["parked"] and a["bay"] == "plot:3" and a["parked_in"] == "bay", (a.get("status"), a.get("parking"))
    assert a["proximity_error_m"] is not None and a["proximity_error_m"] <= 0.3
    assert a["collisions"] == 0 and a["constraint_violations"] == 0 and a["max_off_road_m"] == 0.0
    assert {"avp.ego1.path", "avp.ego1.bay", "avp.ego1.bay.poi"} <= d["ids"]
    assert d["mismatch"] == 0 and d["shapes"] >= 2  # the route, then the manoeuvre
    assert d["colour_mismatch"] == 0 and len(d["colours"]) >= 2
    assert d["bay_poi"] == (0.0, 0.0)
    assert off["steps"] > 0 and off["ids"] == set()
