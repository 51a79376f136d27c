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
