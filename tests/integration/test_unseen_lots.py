"""Nets probed after issue 13's own test nets (``test_any_lot.py``): regressions found on them.

* A roundabout (netconvert ``<roundabout>``, ring of 20 m radius drawn as a polyline
  with 11° kinks every 4.2 m) with parkingAreas on its approaches, exits and ring.
  Before, the ring had no arcs: nodes on the polyline with smoothed headings cannot be
  joined within 1/r_min (a chord heading over ±0.5 m turns by the kink per metre), so
  the planner reached only the bays before the ring while SUMO reached all of them.
  Curved lanes' nodes now lie on the filleted polyline (``netreader._fillet``).
* ``netgenerate --spider`` (5 arms, ring edges meeting the arms at 54°/126°): the left turn onto
  an arm is tighter than r_min; its turn at r_min tangent to the lane lines kept 2 cm from the
  drivable area's edge and the tracked car left the area by 4 cm (max_off_road_m 0.042). Tight
  turns now keep ``graph.TRACKING_MARGIN`` where some candidate does.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.netreader import bay_rejection, build_message, load_scenario
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.graph import TRACKING_MARGIN, WaypointGraph
from tests.integration.test_any_lot import ROU, _build, _run, _with_bay, sumo_reach

VEH = VehicleConfig()
RING_R, ARM = 20.0, 75.0


def _roundabout_xml() -> tuple[str, str]:
    nod, edg = ["<nodes>"], ["<edges>"]
    for i in range(4):
        a = math.radians(90 * i)
        nod.append(f'<node id="R{i}" x="{RING_R * math.cos(a):.3f}" y="{RING_R * math.sin(a):.3f}" type="priority"/>')
        nod.append(f'<node id="A{i}" x="{ARM * math.cos(a):.3f}" y="{ARM * math.sin(a):.3f}"/>')
    nod.append('<node id="X" x="115" y="0"/>')
    for i in range(4):
        j = (i + 1) % 4
        ts = np.linspace(math.radians(90 * i), math.radians(90 * i + 90), 9)  # 11.25° per vertex
        shape = " ".join(f"{RING_R * math.cos(t):.3f},{RING_R * math.sin(t):.3f}" for t in ts)
        edg.append(f'<edge id="R{i}R{j}" from="R{i}" to="R{j}" numLanes="1" shape="{shape}"/>')
        edg.append(f'<edge id="A{i}R{i}" from="A{i}" to="R{i}" numLanes="1"/>')
        edg.append(f'<edge id="R{i}A{i}" from="R{i}" to="A{i}" numLanes="1"/>')
    edg.append('<edge id="XA0" from="X" to="A0" numLanes="1"/><edge id="A0X" from="A0" to="X" numLanes="1"/>')
    edg.append('<roundabout nodes="R0 R1 R2 R3" edges="R0R1 R1R2 R2R3 R3R0"/>')
    return "\n".join([*nod, "</nodes>"]), "\n".join([*edg, "</edges>"])


ROUNDABOUT_ADD = """<additional>
  <parkingArea id="pin0" lane="A0R0_0" startPos="10" endPos="36" roadsideCapacity="4" length="6"/>
  <parkingArea id="pin2" lane="A2R2_0" startPos="10" endPos="36" roadsideCapacity="4" length="6"/>
  <parkingArea id="pout1" lane="R1A1_0" startPos="10" endPos="36" roadsideCapacity="4" length="6"/>
  <parkingArea id="pout2" lane="R2A2_0" startPos="10" endPos="36" roadsideCapacity="4" length="6"/>
  <parkingArea id="pout3" lane="R3A3_0" startPos="10" endPos="36" roadsideCapacity="4" length="6"/>
  <parkingArea id="pring" lane="R1R2_0" startPos="5" endPos="20" roadsideCapacity="2" length="6"/>
</additional>"""


@pytest.fixture(scope="module")
def roundabout(tmp_path_factory) -> Path:
    nod, edg = _roundabout_xml()
    return _build(tmp_path_factory.mktemp("roundabout"), nod, edg, ROUNDABOUT_ADD, "XA0")


def test_planner_reaches_the_bays_sumo_reaches_through_a_roundabout(roundabout: Path) -> None:
    sc = load_scenario(roundabout)
    length, width = sc.vehicle_size("ego1")
    bays = [b for b in sc.bays.values() if bay_rejection(b, length, width) is None]
    msg = build_message(sc, "ego1", bays=bays, occupied=set(), rear_to_front=VEH.rear_to_front_bumper)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    dist = dijkstra(g.csr(), directed=True, indices=msg.drop_off_node)
    ours = {b.id: bool(np.isfinite(dist[b.access_node])) for b in msg.bays}
    edges = [sc.net.getLane(sc.bays[b].lane).getEdge().getID() for b in ours]
    theirs = dict(zip(ours, sumo_reach(sc.net_file, "XA0", edges), strict=True))
    assert ours == theirs, {b: (ours[b], theirs[b]) for b in ours if ours[b] != theirs[b]}
    assert theirs["pout2:2"] and theirs["pring:1"] and not theirs["pin2:0"]  # pin2: the ring is one-way
    # the ring's arcs: within 1/r_min and the footprint inside the drivable area
    area = DrivableArea.from_message(msg)
    assert area is not None
    on_ring = [abs(math.hypot(*xy) - (RING_R + 1.6)) < 1.0 for xy in g.xy]
    ring = [a for a in g.arcs if np.isfinite(dist[a.j]) and np.isfinite(dist[a.k]) and on_ring[a.j] and on_ring[a.k]]
    assert len(ring) >= 20
    for a in ring:
        p = g.arc_path(a.j, a.k)
        assert float(np.max(np.abs(p.curvature))) <= 1.03 / VEH.r_min, a
        assert float(np.max(area.off_road(p.x, p.y, p.heading, VEH))) == 0.0, a


def test_avp_parks_beyond_the_roundabout(roundabout: Path, tmp_path: Path) -> None:
    """Into the roundabout, half way round, out on the third exit and into a parallel bay there."""
    a = _run(_with_bay(roundabout, "pout2:2", tmp_path), tmp_path, True, 200.0)
    assert a["parked"] and a["bay"] == "pout2:2" and a["parked_in"] == "bay", (a.get("status"), a.get("parking"))
    assert a["proximity_error_m"] is not None and a["proximity_error_m"] <= 0.3
    assert a["collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0


# ----------------------------------------------------------------------------- spider net
SPIDER_ADD = """<additional>
  <parkingArea id="pring" lane="B3B4_0" startPos="7.9" endPos="20.9" roadsideCapacity="2" length="6"/>
  <parkingArea id="pouter" lane="C3C4_0" startPos="22" endPos="41.5" roadsideCapacity="3" length="6"/>
  <parkingArea id="pspoke" lane="B3A1_0" startPos="6.4" endPos="12.9" roadsideCapacity="1" length="6"/>
</additional>"""


@pytest.fixture(scope="module")
def spider(tmp_path_factory) -> Path:
    """``netgenerate --spider``: 5 arms (72°), 2 rings 40 m apart, 1-lane two-way roads. The ring
    edges meet the arms at 54°/126°: the left turn from the inner ring onto an arm (108°) is tighter
    than r_min from the lane end."""
    import subprocess

    from avp_sumo.infrastructure.lotgen import sumo_binary

    d = tmp_path_factory.mktemp("spider")
    subprocess.run([sumo_binary("netgenerate"), "--spider", "--spider.arm-number", "5", "--spider.circle-number", "2",
                    "--spider.space-radius", "40", "--spider.attach-length", "40", "-L", "1",
                    "--no-turnarounds", "true", "--offset.disable-normalization", "true", "-o", str(d / "n.net.xml")],
                   check=True, capture_output=True, timeout=60)
    (d / "n.add.xml").write_text(SPIDER_ADD)
    (d / "n.rou.xml").write_text(ROU.format(edge="D1C1"))
    (d / "n.sumocfg").write_text('<configuration><input><net-file value="n.net.xml"/><route-files value="n.rou.xml"/>'
                                 '<additional-files value="n.add.xml"/></input></configuration>')
    return d / "n.sumocfg"


def test_tight_turns_keep_a_tracking_margin_on_the_spider_net(spider: Path, tmp_path: Path) -> None:
    """The planner reaches SUMO's bays; the AVP's left turn onto the inner ring's arm (108°, tighter than
    r_min) keeps the tracking margin where it can, and the tracked car stays inside the drivable area
    (before: the turn at r_min tangent to the lane lines kept 2 cm, the car left the area by 4 cm)."""
    sc = load_scenario(spider)
    msg = build_message(sc, "ego1", bays=list(sc.bays.values()), occupied=set(), rear_to_front=VEH.rear_to_front_bumper)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    dist = dijkstra(g.csr(), directed=True, indices=msg.drop_off_node)
    ours = {b.id: bool(np.isfinite(dist[b.access_node])) for b in msg.bays}
    edges = [sc.net.getLane(sc.bays[b].lane).getEdge().getID() for b in ours]
    assert ours == dict(zip(ours, sumo_reach(sc.net_file, "D1C1", edges), strict=True))
    assert all(ours.values())
    gp = GlobalPlanner(build_message(sc, "ego1", bays=[sc.bays["pring:1"]], rear_to_front=VEH.rear_to_front_bumper),
                       VEH)
    route = gp.plan().route_nodes
    area = gp.graph.drivable.eroded(TRACKING_MARGIN)  # type: ignore[union-attr]
    turns = [gp.graph.arcs[gp.graph.arc_index[(j, k)]] for j, k in zip(route[:-1], route[1:], strict=True)]
    left = [t for t in turns if t.kind == "left"]
    assert left and all(area.contains_path(gp.graph.arc_path(t.j, t.k), VEH) for t in left)
    a = _run(_with_bay(spider, "pring:1", tmp_path), tmp_path, True, 200.0)
    assert a["parked"] and a["bay"] == "pring:1" and a["parked_in"] == "bay", (a.get("status"), a.get("parking"))
    assert a["collisions"] == 0 and a["constraint_violations"] == 0
    assert a["max_off_road_m"] == 0.0


@pytest.mark.parametrize("which", ["roundabout", "spider"])
def test_the_message_area_contains_every_lane(which: str, request: pytest.FixtureRequest) -> None:
    """The message's drivable area (rounded to 1 cm) contains each usable lane at its width, exactly: a
    car whose rear stands at the start of a diagonal entry lane (netgenerate --rand's fringe) was 2 mm
    outside the rounded area before it was grown by netreader.ROUND_GROW."""
    import shapely

    sc = load_scenario(request.getfixturevalue(which))
    msg = build_message(sc, "ego1", rear_to_front=VEH.rear_to_front_bumper)
    area = DrivableArea.from_message(msg)
    assert area is not None
    lanes = [ln for e in sc.net.getEdges(withInternal=False) for ln in e.getLanes() if ln.allows("passenger")]
    polys = shapely.buffer([shapely.linestrings(ln.getShape()) for ln in lanes], [0.5 * ln.getWidth() for ln in lanes],
                           cap_style="flat", join_style="round", quad_segs=4)
    inside = shapely.contains(shapely.buffer(area.geom, 1e-6), polys)
    assert inside.all(), [ln.getID() for ln, ok in zip(lanes, inside, strict=True) if not ok]
    # the drop-off pose (rear bumper at the entry lane's start) is on the road
    w = msg.waypoints[msg.drop_off_node]
    assert float(area.off_road(np.array([w.x]), np.array([w.y]), np.array([w.heading]), VEH)[0]) == 0.0


SPIDER7_ADD = """<additional>
  <parkingArea id="pB3C3_1" lane="B3C3_1" startPos="6.8" endPos="13.3" roadsideCapacity="1" length="6"/>
  <parkingArea id="pC1C2_1" lane="C1C2_1" startPos="14.9" endPos="34.4" roadsideCapacity="3" length="6"/>
  <parkingArea id="pC2C1_0" lane="C2C1_0" startPos="14.9" endPos="34.4" roadsideCapacity="3" length="6"/>
  <parkingArea id="pC4C3_0" lane="C4C3_0" startPos="15.3" endPos="34.8" roadsideCapacity="3" length="6"/>
  <parkingArea id="pC5C4_1" lane="C5C4_1" startPos="18.9" endPos="38.4" roadsideCapacity="3" length="6"/>
  <parkingArea id="pC7C1_1" lane="C7C1_1" startPos="16.1" endPos="35.6" roadsideCapacity="3" length="6"/>
</additional>"""


def test_oblique_stop_lines_leave_no_gap_in_the_area(tmp_path: Path) -> None:
    """``netgenerate --spider`` with 7 arms and 2-lane roads: netconvert cuts the outer ring's stop lines
    obliquely (51° junctions), so a lane's perpendicular flat end and the junction's edge left a triangle
    outside the area that a car driving on along its lane crossed with a front corner (3.4 cm). Each
    junction's hull now includes its lanes' end corners: every arc on a route to a bay stays inside."""
    import subprocess

    from avp_sumo.infrastructure.lotgen import sumo_binary

    subprocess.run([sumo_binary("netgenerate"), "--spider", "--spider.arm-number", "7", "--spider.circle-number", "2",
                    "--spider.space-radius", "45", "--spider.attach-length", "30", "-L", "2",
                    "--no-turnarounds", "true", "--offset.disable-normalization", "true",
                    "-o", str(tmp_path / "n.net.xml")], check=True, capture_output=True, timeout=60)
    (tmp_path / "n.add.xml").write_text(SPIDER7_ADD)
    (tmp_path / "n.rou.xml").write_text(ROU.format(edge="D1C1"))
    cfg = tmp_path / "n.sumocfg"
    cfg.write_text('<configuration><input><net-file value="n.net.xml"/><route-files value="n.rou.xml"/>'
                   '<additional-files value="n.add.xml"/></input></configuration>')
    sc = load_scenario(cfg)
    msg = build_message(sc, "ego1", bays=list(sc.bays.values()), occupied=set(), rear_to_front=VEH.rear_to_front_bumper)
    g = WaypointGraph(msg, VEH, PlannerConfig())
    dist = dijkstra(g.csr(), directed=True, indices=msg.drop_off_node)
    ours = {b.id: bool(np.isfinite(dist[b.access_node])) for b in msg.bays}
    edges = [sc.net.getLane(sc.bays[b].lane).getEdge().getID() for b in ours]
    assert ours == dict(zip(ours, sumo_reach(sc.net_file, "D1C1", edges), strict=True)) and all(ours.values())
    area = DrivableArea.from_message(msg)
    assert area is not None
    to_bay = np.isfinite(dijkstra(g.csr().T.tocsr(), directed=True, indices=[b.access_node for b in msg.bays])
                         .min(axis=0))
    off = {}
    for a in g.arcs:
        if to_bay[a.k] and np.isfinite(dist[a.j]):
            p = g.arc_path(a.j, a.k)
            o = float(np.max(area.off_road(p.x, p.y, p.heading, VEH)))
            if o > 0.0:
                off[(a.j, a.k)] = o
    assert not off, off
