"""U-turns (issue 13): a net built by netconvert with its DEFAULT turnarounds (connections of direction ``t``).

A main two-lane two-way road W–J–E with a dead-end branch J–B, all lanes 4.5 m wide (a road of 9 m;
in 6.4 m this car, r_min 5.9 m, has no multi-point turn, and SUMO's router would reach more than the
planner). SUMO's router reaches every lane through a turnaround: the branch's return lane B→J only by
the U-turn at B, the far side of the main road (J→W, E→J) by the U-turns at E, J or B. Before, the
planner dropped turnarounds and reached none of those bays. Now each turnaround is a U-turn arc, a
multi-point turn at r_min inside the drivable area (``planning/uturn.py``): the planner reaches exactly
SUMO's bays, and the AVP parks in a bay behind the U-turn at the dead end.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.netreader import bay_rejection, build_message, load_scenario
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.graph import UTURN_CUSP_PENALTY, UTURN_PENALTY, WaypointGraph
from tests.integration.test_any_lot import _build, _run, _with_bay, sumo_reach

VEH = VehicleConfig()

NOD = """<nodes>
  <node id="W" x="0" y="0"/> <node id="J" x="100" y="0"/> <node id="E" x="170" y="0"/> <node id="B" x="100" y="-70"/>
</nodes>"""
EDG = """<edges>
  <edge id="WJ" from="W" to="J" numLanes="1" width="4.5"/> <edge id="JW" from="J" to="W" numLanes="1" width="4.5"/>
  <edge id="JE" from="J" to="E" numLanes="1" width="4.5"/> <edge id="EJ" from="E" to="J" numLanes="1" width="4.5"/>
  <edge id="JB" from="J" to="B" numLanes="1" width="4.5"/> <edge id="BJ" from="B" to="J" numLanes="1" width="4.5"/>
</edges>"""
ADD = """<additional>
  <parkingArea id="pjb" lane="JB_0" startPos="15" endPos="39" roadsideCapacity="3" length="6"/>
  <parkingArea id="pbj" lane="BJ_0" startPos="20" endPos="44" roadsideCapacity="3" length="6"/>
  <parkingArea id="pjw" lane="JW_0" startPos="20" endPos="44" roadsideCapacity="3" length="6"/>
  <parkingArea id="pej" lane="EJ_0" startPos="20" endPos="44" roadsideCapacity="3" length="6"/>
  <parkingArea id="pwj" lane="WJ_0" startPos="40" endPos="64" roadsideCapacity="3" length="6"/>
</additional>"""
BEHIND_UTURN = "pbj:1"  # on the branch's return lane: only through the U-turn at the dead end B


@pytest.fixture(scope="module")
def net(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("uturn"), NOD, EDG, ADD, "WJ", turnarounds=True)


@pytest.fixture(scope="module")
def left_net(tmp_path_factory) -> Path:
    return _build(tmp_path_factory.mktemp("uturn_left"), NOD, EDG, ADD, "WJ", extra=("--lefthand", "true"),
                  turnarounds=True)


def _message(cfg: Path):
    sc = load_scenario(cfg)
    length, width = sc.vehicle_size("ego1")
    bays = [b for b in sc.bays.values() if bay_rejection(b, length, width) is None]
    return sc, build_message(sc, "ego1", bays=bays, occupied=set(), rear_to_front=VEH.rear_to_front_bumper)


def test_turnarounds_are_marked_successors(net: Path) -> None:
    sc, msg = _message(net)
    ends = [w for w in msg.waypoints if w.turnarounds]
    # one per turnaround connection netconvert made: the dead ends W, E, B and J's three arms
    assert len(ends) == 6
    assert all(set(w.turnarounds) <= set(w.successors) for w in ends)
    assert type(msg).from_json(msg.to_json()).waypoints == msg.waypoints


@pytest.mark.parametrize("hand", ["right", "left"])
def test_planner_reaches_exactly_the_bays_sumo_reaches_with_turnarounds(net: Path, left_net: Path,
                                                                         hand: str) -> None:
    """In the --lefthand copy every U-turn is a right one (the return lane lies right of the car), and
    it carries the k2 penalty there."""
    sc, msg = _message(net if hand == "right" else left_net)
    assert msg.lefthand == (hand == "left")
    g = WaypointGraph(msg, VEH, PlannerConfig())
    assert g.uturns and not g.infeasible
    dist = dijkstra(g.csr(), directed=True, indices=msg.drop_off_node)
    ours = {b.id: bool(np.isfinite(dist[b.access_node])) for b in msg.bays}
    edges = [sc.net.getLane(sc.bays[b].lane).getEdge().getID() for b in ours]
    theirs = dict(zip(ours, sumo_reach(sc.net_file, sc.vehicles["ego1"].first_edge, edges), strict=True))
    assert ours == theirs, {b: (ours[b], theirs[b]) for b in ours if ours[b] != theirs[b]}
    assert all(theirs.values())
    # without the U-turn arcs the return lane and the far side are out of reach (as before)
    no_u = g.csr(blocked=set(g.uturns))
    d2 = dijkstra(no_u, directed=True, indices=msg.drop_off_node)
    lost = {b.id for b in msg.bays if not np.isfinite(d2[b.access_node])}
    assert {"pbj:0", "pbj:1", "pbj:2", "pjw:0", "pej:0"} <= lost
    # every U-turn: a multi-point turn at r_min with the whole footprint inside the drivable area
    area = DrivableArea.from_message(msg)
    assert area is not None
    cfg = PlannerConfig()
    for (p, q), cusps in g.uturns.items():
        path = g.arc_path(p, q)
        # the weight (graph._add_uturns): L + UTURN_PENALTY + UTURN_CUSP_PENALTY per cusp, + k2 across the
        # oncoming lane (a left U-turn here): a loop round a block up to that much longer is preferred
        arc = g.arc(p, q)
        assert arc.kind == ("left" if hand == "right" else "right") and not arc.crossing
        assert arc.weight == pytest.approx(cfg.k1 * (arc.length + UTURN_PENALTY + UTURN_CUSP_PENALTY * cusps)
                                           + cfg.k2)
        assert float(np.max(area.off_road(path.x, path.y, path.heading, VEH))) == 0.0, (p, q)
        assert float(np.max(np.abs(path.curvature))) <= 1.0 / VEH.r_min + 1e-9
        assert len(path.cusps()) == cusps and cusps >= 2  # 9 m: no one-sweep U-turn
        assert set(np.unique(path.direction)) == {-1.0, 1.0}
        start, end = msg.waypoints[p], msg.waypoints[q]
        assert np.hypot(path.x[0] - start.x, path.y[0] - start.y) < 1e-6
        assert np.hypot(path.x[-1] - end.x, path.y[-1] - end.y) < 1e-3
        assert abs(np.cos(path.heading[-1] - end.heading) - 1.0) < 1e-6


def test_the_route_behind_the_dead_end_takes_the_u_turn(net: Path) -> None:
    _sc, msg = _message(net)
    gp = GlobalPlanner(replace(msg, bays=tuple(b for b in msg.bays if b.id == BEHIND_UTURN)), VEH)
    plan = gp.plan()
    arcs = set(zip(plan.route_nodes[:-1], plan.route_nodes[1:], strict=True))
    assert arcs & set(gp.graph.uturns)
    assert len(plan.path.cusps()) >= 2


@pytest.mark.parametrize("in_bay", [False, True], ids=["proximity", "in_bay"])
def test_avp_parks_behind_the_u_turn(net: Path, tmp_path: Path, in_bay: bool) -> None:
    """Drop-off on W→J, right into the branch, a multi-point turn at its dead end (stops at every
    cusp, reverses at −1 m/s), back up the return lane to the bay."""
    a = _run(_with_bay(net, BEHIND_UTURN, tmp_path), tmp_path, in_bay, 260.0)
    assert a["bay"] == BEHIND_UTURN and a["parked"], (a.get("status"), a.get("parking"))
    assert a["parked_in"] == ("bay" if in_bay else "proximity")
    assert a["proximity_error_m"] is not None and a["proximity_error_m"] <= 0.3
    assert a["collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0


# -- among SUMO traffic: flows out of the dead ends, where the AVP's U-turns sweep the lanes -------------------
def _busy(cfg: Path, period: float) -> Path:
    """``cfg``'s scenario with flows inserted at the dead ends E and B and arriving from W (all through J)."""
    rou = cfg.parent / next(w for w in cfg.read_text().split('"') if w.endswith(".rou.xml"))
    txt = rou.read_text().replace(
        '  <vehicle id="ego1"',
        f'  <flow id="fe" begin="0" end="400" period="{period}" from="EJ" to="JW" departSpeed="max"/>\n'
        '  <vehicle id="ego1"', 1).replace(
        "</routes>",
        f'  <flow id="fb" begin="3" end="400" period="{2 * period}" from="BJ" to="JW" departSpeed="max"/>\n'
        f'  <flow id="fw" begin="{period / 2}" end="400" period="{period}" from="WJ" to="JE" departSpeed="max"/>\n'
        "</routes>")
    rou.write_text(txt)
    return cfg


@pytest.mark.parametrize(("bay", "in_bay"), [("pej:0", False), ("pbj:1", True)], ids=["dead_end_E", "dead_end_B"])
def test_u_turn_at_a_dead_end_among_traffic(net: Path, tmp_path: Path, bay: str, in_bay: bool) -> None:
    """The U-turn at a dead end that is also a source of SUMO traffic (a flow every 8 s inserted on the
    return lane, right where the turn sweeps), with cars following the AVP and coming towards it.
    Before: SUMO inserted cars into the turning AVP (2 collisions, ours and SUMO's) and a follower 2.5 m
    behind the turn held it for the horizon (117 re-plans). Now the turn is a hold corridor, the
    insertion gate keeps new cars out of it, and the car parks without contact, reversing at −1 m/s."""
    import shutil

    d = tmp_path / "lot"
    shutil.copytree(net.parent, d)
    cfg = _busy(_with_bay(d / net.name, bay, d), 8.0)
    a = _run(cfg, tmp_path / "out", in_bay, 300.0)
    assert a["bay"] == bay and a["parked"], (a.get("status"), a.get("unfinished"))
    assert a["collisions"] == 0 and a["sumo_collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0
    assert a["min_speed_kmh"] >= -1.0 * 3.6 - 0.2  # the paper's −1 m/s (plus the MPC's 0.05 m/s)
    assert a["replans"] == 0


def _gate_case(sumocfg: str) -> dict[str, object]:
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action",
                "warn", "--time-to-teleport", "-1"])
    try:
        br = SumoBridge(conn, VehicleConfig().rear_to_front_bumper)
        x0, y0 = conn.lane.getShape("EJ_0")[0]
        corridor = {"avp": (np.array([[x0 - 2.0 * k, y0] for k in range(6)]), 1.2)}  # EJ's first 10 m
        conn.route.add("r_fe", ["EJ", "JW"])
        for k in range(4):  # inserted at EJ's start, inside the corridor, at full speed
            conn.vehicle.add(f"fe{k}", "r_fe", depart=str(2.0 + 6.0 * k), departSpeed="max")
        gated, ids_while, route_after = set(), set(), {}
        for _ in range(60):  # 30 s with the corridor: every fe car SUMO inserts is taken back
            conn.simulationStep()
            br.update_membership()
            br.hold_traffic(corridor)
            gated |= set(br.gated)
            ids_while |= {v for v in conn.vehicle.getIDList() if v.startswith("fe")}
        br.hold_traffic({})
        for _ in range(20):  # released: back with the same id and route
            conn.simulationStep()
            br.update_membership()
            br.hold_traffic({})
            for v in gated:
                if v in conn.vehicle.getIDList():
                    route_after[v] = tuple(conn.vehicle.getRoute(v))
        return {"gated": sorted(gated), "ids_while": sorted(ids_while), "route_after": route_after,
                "left": list(br.gated)}
    finally:
        conn.close()


def test_the_insertion_gate_holds_new_cars_out_of_a_corridor_and_lets_them_in_after(net: Path) -> None:
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        r = pool.submit(_gate_case, str(net)).result(timeout=120)
    assert r["gated"] == ["fe0", "fe1", "fe2", "fe3"]  # every car SUMO inserted there was taken back
    assert r["ids_while"] == []  # none was left in the simulation while the corridor stood
    assert not r["left"]
    assert set(r["route_after"]) == set(r["gated"])
    assert all(rt == ("EJ", "JW") for rt in r["route_after"].values())


def _still_case(sumocfg: str) -> dict[str, float]:
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true"])
    try:
        br = SumoBridge(conn, VehicleConfig().rear_to_front_bumper)
        conn.route.add("r_w", ["WJ", "JE"])
        conn.vehicle.add("w", "r_w", depart="0", departPos="10", departSpeed="0")
        conn.simulationStep()
        br.update_membership()
        br.hold_still("w")  # an AVP waiting at the drop-off for admission
        x0, y0 = conn.lane.getShape("WJ_0")[0]
        corridor = {"avp": (np.array([[x0 + 14.5 + k, y0] for k in range(6)]), 1.2)}  # covered from 2.3 m ahead
        out = {}
        for step in range(40):
            conn.simulationStep()
            br.update_membership()
            br.hold_traffic(corridor if step < 10 else {})  # the corridor comes and goes
            out["v_max"] = max(out.get("v_max", 0.0), float(conn.vehicle.getSpeed("w")))
        out["pos"] = float(conn.vehicle.getLanePosition("w"))
        return out
    finally:
        conn.close()


def test_an_avp_waiting_for_admission_is_never_released_by_the_traffic_hold(net: Path) -> None:
    """hold_traffic caps and then releases (setSpeed -1) the SUMO cars heading for a corridor; an AVP that
    SUMO's driver keeps standing at the drop-off for admission is not one of them (the N = 500 case: two
    waiting AVPs were released that way and SUMO drove them off)."""
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        r = pool.submit(_still_case, str(net)).result(timeout=120)
    assert r["v_max"] == 0.0 and r["pos"] == pytest.approx(10.0, abs=0.01), r


def _body_case(sumocfg: str, fixed: bool) -> dict[str, float]:
    import libsumo as conn
    import numpy as np

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.metrics import clearances, footprint
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true", "--collision.action",
                "warn", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        conn.route.add("r_a", ["WJ"])
        conn.vehicle.add("a", "r_a", depart="0", departPos="40")
        conn.route.add("r_c", ["WJ", "JE"])
        conn.vehicle.add("c", "r_c", depart="0", departPos="5", departSpeed="5")
        while not {"a", "c"} <= set(conn.vehicle.getIDList()):
            conn.simulationStep()
            br.update_membership()
        br.take_over("a")
        x0, y0 = conn.lane.getShape("WJ_0")[0]
        st = VehicleState(x0 + 40.0 - veh.rear_to_front_bumper, y0, 0.0, 0.0)  # standing on WJ, front at 40 m
        # the rest of its manoeuvre covers WJ from 0 to 45 m: the car at 5 m is inside that corridor
        corridor = {"a": (np.array([[x0 + k, y0] for k in range(0, 46)]), 1.2)}
        worst = np.inf
        for _ in range(40):
            br.reposition("a", st, manoeuvring=True)
            # SUMO's image of the AVP elsewhere (as when it maps a manoeuvring AVP onto the other lane)
            conn.vehicle.moveToXY("a", "", -1, x0 + 40.0, y0 + 4.5, 270.0, 2)
            conn.simulationStep()
            br.update_membership()
            br._true["a"] = (x0 + 40.0, y0, 90.0, 0.0)  # the true front bumper, compass angle (east)
            if fixed:
                br.hold_traffic(corridor)
            if "c" not in conn.vehicle.getIDList():  # drove through (the image was elsewhere) and on to its end
                break
            cx, cy = conn.vehicle.getPosition("c")
            ch = np.radians(90.0 - conn.vehicle.getAngle("c"))
            # c's centre from its front bumper
            ego = footprint(st.x, st.y, st.theta, veh)
            ccx, ccy = np.array([cx - 2.25 * np.cos(ch)]), np.array([cy - 2.25 * np.sin(ch)])
            worst = min(worst, float(clearances(ego, ccx, ccy, np.array([ch]), np.array([4.5]), np.array([1.8])).min()))
        return {"clearance": worst}
    finally:
        conn.close()


def test_a_car_inside_a_corridor_is_held_before_the_avps_true_body() -> None:
    """A car inside the corridor of a manoeuvring AVP is not held for the corridor (it must clear it), but it
    must not drive into the AVP's body when SUMO's image of the AVP is elsewhere (240/h bay seed 10)."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        cfg = _build(Path(d), NOD, EDG, ADD, "WJ", turnarounds=True)
        with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
            without = pool.submit(_body_case, str(cfg), False).result(timeout=120)
            held = pool.submit(_body_case, str(cfg), True).result(timeout=120)
    assert without["clearance"] <= 0.0  # the control: a real conflict
    assert held["clearance"] >= 1.0, held
