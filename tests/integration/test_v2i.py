"""The V2I message built from real SUMO scenarios (paper lot and generated lots): contents and flags.

Every property is checked against the SUMO net itself (sumolib objects of the
loaded scenario), not against netreader's own intermediate structures:
access waypoints on aisle centrelines, waypoint headings = lane directions,
the 4-way list = junctions with 4 incoming and 4 outgoing edges, stop flags
exactly on lane ends entering allway_stop junctions (or ``avp.stop``
junctions), perimeter flags exactly on the outer ring.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, lot_layout, make_lot, sumo_binary
from avp_sumo.infrastructure.netreader import (
    assign_bays,
    build_message,
    drop_off_of,
    load_scenario,
    occupied_at,
)
from avp_sumo.infrastructure.v2i import V2IMessage, heading_difference

ROOT = Path(__file__).resolve().parents[2]
PAPER_CFG = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
EGO1_BAYS = ("pa_n0_1_n0_0:6", "pa_n2_1_n2_2:6", "pa_n3_1_n3_2:5")
TOL = 1e-6

# a 3 x 4 lot: interior 4-ways n1_1 (allway_stop) and n1_2 (allway_stop, but the junction
# carries avp.stop="false"), plus avp.stop="true" on the priority T-junction n0_1
GEN = LotParams(aisles=3, cross_aisles=4, aisle_length=36.0, bays_per_side=5, occupancy=0.5, seed=4,
                stop_junctions=("n1_1", "n1_2"))
GEN_STOP_NODES = {"n1_1", "n0_1"}


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def paper():
    return load_scenario(PAPER_CFG)


def _add_junction_param(net_file: Path, node: str, key: str, value: str) -> None:
    text = net_file.read_text(encoding="utf-8")
    pat = re.compile(rf'(<junction id="{re.escape(node)}" [^>]*[^/]>)')
    assert pat.search(text), node
    text = pat.sub(rf'\1\n        <param key="{key}" value="{value}"/>', text, count=1)
    net_file.write_text(text, encoding="utf-8")


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    d = tmp_path_factory.mktemp("gen")
    free = lot_layout(GEN).free_spaces("pa_n1_1_n1_2")
    files = make_lot(GEN, d, "gen", avp=[AvpSpec("egoA", 2.0), AvpSpec("egoB", 4.0, (free[0].bay_id,))])
    _add_junction_param(files.net, "n0_1", "avp.stop", "true")
    _add_junction_param(files.net, "n1_2", "avp.stop", "false")
    return files, load_scenario(files.sumocfg)


# ----------------------------------------------------------------------------- helpers
def _lanes(sc):
    """Passenger lanes of normal edges (sumolib objects)."""
    return [ln for e in sc.net.getEdges(withInternal=False) if e.getFunction() == ""
            for ln in e.getLanes() if ln.allows("passenger")]


def _on_lane(ln, x: float, y: float) -> tuple[float, float, float] | None:
    """(distance to centreline, arc length, segment heading) of the nearest point, if within TOL."""
    shape = ln.getShape()
    s0 = 0.0
    best = None
    for (ax, ay), (bx, by) in zip(shape[:-1], shape[1:], strict=True):
        dx, dy = bx - ax, by - ay
        L = math.hypot(dx, dy)
        t = min(max(((x - ax) * dx + (y - ay) * dy) / (L * L), 0.0), 1.0)
        d = math.hypot(ax + t * dx - x, ay + t * dy - y)
        if best is None or d < best[0] - 1e-9:
            best = (d, s0 + t * L, math.atan2(dy, dx))
        s0 += L
    return best if best is not None and best[0] < TOL else None


def _lane_ends(sc):
    """{(x, y): (lane, 'start'|'end')} for every passenger lane of a normal edge."""
    out = {}
    for ln in _lanes(sc):
        sh = ln.getShape()
        out.setdefault((round(sh[0][0], 6), round(sh[0][1], 6)), []).append((ln, "start"))
        out.setdefault((round(sh[-1][0], 6), round(sh[-1][1], 6)), []).append((ln, "end"))
    return out


def _key(w) -> tuple[float, float]:
    return (round(w.x, 6), round(w.y, 6))


def _ring(sc, aisles: int, cross: int) -> set[str]:
    out = set()
    for n in sc.net.getNodes():
        m = re.fullmatch(r"n(\d+)_(\d+)", n.getID())
        if m and (int(m[1]) in (0, aisles - 1) or int(m[2]) in (0, cross - 1)):
            out.add(n.getID())
    return out


def _check_message(sc, msg: V2IMessage, stop_nodes: set[str], ring: set[str]) -> None:
    lanes = _lanes(sc)
    ends = _lane_ends(sc)
    # every waypoint lies on a lane centreline with the lane's heading there; internal ones on internal lanes
    for w in msg.waypoints:
        if w.internal:
            near = sc.net.getNeighboringLanes(w.x, w.y, 0.05, includeJunctions=True)
            assert any(ln.getID().startswith(":") for ln, _ in near), f"internal waypoint {w.id} is off its lane"
            continue
        hits = [(ln, h) for ln in lanes if (h := _on_lane(ln, w.x, w.y)) is not None
                and abs(heading_difference(h[2], w.heading)) < 1e-6]
        assert hits, f"waypoint {w.id} ({w.x:.2f}, {w.y:.2f}, {w.heading:.3f} rad) is on no lane with that heading"
    # every lane start and end is a waypoint
    keys = {_key(w) for w in msg.waypoints}
    assert set(ends) <= keys
    # the 4-way list = exactly the lane starts/ends at junctions with 4 in / 4 out normal edges
    four = {n.getID() for n in sc.net.getNodes()
            if len([e for e in n.getIncoming() if e.getFunction() == ""]) == 4
            and len([e for e in n.getOutgoing() if e.getFunction() == ""]) == 4}
    assert four, "scenario without 4-way junctions"
    want_four = {k for k, v in ends.items()
                 if any((ln.getEdge().getToNode() if kind == "end" else ln.getEdge().getFromNode()).getID() in four
                        for ln, kind in v)}
    got_four = {_key(msg.waypoints[i]) for i in msg.four_way}
    assert got_four == want_four
    assert len(set(msg.four_way)) == len(msg.four_way)
    # stop flags exactly on the lane ends entering the stop junctions
    want_stop = {k for k, v in ends.items()
                 if any(kind == "end" and ln.getEdge().getToNode().getID() in stop_nodes for ln, kind in v)}
    got_stop = {_key(w) for w in msg.waypoints if w.stop}
    assert got_stop == want_stop
    assert len(got_stop) == sum(len([e for e in sc.net.getNode(n).getIncoming() if e.getFunction() == ""])
                                for n in stop_nodes)
    # perimeter flags exactly on the waypoints of outer-ring lanes
    for w in msg.waypoints:
        if w.internal:
            assert not (w.perimeter or w.stop)
            continue
        on = [ln for ln in lanes if _on_lane(ln, w.x, w.y) is not None]
        expect = any(ln.getEdge().getFromNode().getID() in ring and ln.getEdge().getToNode().getID() in ring
                     for ln in on)
        assert w.perimeter == expect, (w, [ln.getID() for ln in on])
    # bays: access node on the bay's aisle lane, lane heading, abreast of the bay centre
    for b in msg.bays:
        w = msg.waypoints[b.access_node]
        lane = sc.net.getLane(sc.bays[b.id].lane)
        hit = _on_lane(lane, w.x, w.y)
        assert hit is not None, f"access node of {b.id} is not on lane {lane.getID()}"
        assert abs(heading_difference(hit[2], w.heading)) < 1e-9
        along = (b.x - w.x) * math.cos(w.heading) + (b.y - w.y) * math.sin(w.heading)
        assert abs(along) < 1e-6, (b.id, along)
        # the bay is beside the lane, nose-in: heading points away from the aisle
        outward = (b.x - w.x) * math.cos(b.heading) + (b.y - w.y) * math.sin(b.heading)
        assert outward > 0.5 * b.length - 1e-6
    # drop-off on the departure lane, lane heading
    lane_id, pos = drop_off_of(sc, msg.vehicle_id)
    d = msg.waypoints[msg.drop_off_node]
    hit = _on_lane(sc.net.getLane(lane_id), d.x, d.y)
    assert hit is not None and abs(hit[1] - pos) < 1e-6
    assert abs(heading_difference(hit[2], d.heading)) < 1e-9
    # dimensions
    assert msg.lane_width == pytest.approx(sc.net.getLane(lane_id).getWidth())
    # JSON: plain types, round trip
    assert V2IMessage.from_json(msg.to_json()) == msg


# ----------------------------------------------------------------------------- paper lot
def test_paper_ego1_message_has_its_three_bays(paper):
    msg = build_message(paper, "ego1")
    assert tuple(b.id for b in msg.bays) == EGO1_BAYS
    for b in msg.bays:
        info = paper.bays[b.id]
        assert (b.x, b.y, b.heading, b.width, b.length) == pytest.approx(
            (info.x, info.y, info.heading, info.width, info.length))
    assert (msg.bay_width, msg.bay_length, msg.lane_width) == pytest.approx((2.5, 5.0, 3.2))


def test_paper_ego1_message_properties(paper):
    _check_message(paper, build_message(paper, "ego1"), {"n1_1"}, _ring(paper, 4, 4))


def test_paper_perimeter_includes_the_entry_side(paper):
    """The entry junction sticks out west of the lot; the west side road is still perimeter."""
    msg = build_message(paper, "ego1")
    west = [w for w in msg.waypoints if abs(w.x - 0.0) < 2.0 and 0.0 < w.y < 64.5 and not w.internal]
    assert west and all(w.perimeter for w in west)
    entry = [w for w in msg.waypoints if w.x < -10.0]
    assert entry and not any(w.perimeter for w in entry)


def test_cli_v2i_prints_the_paper_message():
    res = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "v2i", str(PAPER_CFG), "--vehicle", "ego1"],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert [b["id"] for b in d["bays"]] == list(EGO1_BAYS)
    assert V2IMessage.from_dict(d).bays[0].id == EGO1_BAYS[0]


def _driving_distance(sc, vid: str, bay_id: str) -> float:
    """Drop-off → bay distance (m) along the road, from sumolib's own shortest path."""
    lane_id, pos = drop_off_of(sc, vid)
    start = sc.net.getLane(lane_id).getEdge()
    info = sc.bays[bay_id]
    lane = sc.net.getLane(info.lane)
    # arc length of the bay centre's projection (the aisle lanes are straight)
    sh = lane.getShape()
    (ax, ay), (bx, by) = sh[0], sh[-1]
    L = math.hypot(bx - ax, by - ay)
    s_bay = ((info.x - ax) * (bx - ax) + (info.y - ay) * (by - ay)) / L
    if lane.getEdge() is start and s_bay >= pos:
        return s_bay - pos
    best = math.inf
    for conn_edge in start.getOutgoing():
        path, cost = sc.net.getShortestPath(conn_edge, lane.getEdge(), withInternal=True)
        if path is None:
            continue
        # cost counts conn_edge .. target edge fully (with internal lanes); remove the target's length
        link = min(c.getViaLaneID() and sc.net.getLane(c.getViaLaneID()).getLength() or 0.0
                   for c in start.getConnections(conn_edge))
        d = (start.getLength() - pos) + link + cost - lane.getEdge().getLength() + s_bay
        best = min(best, d)
    return best


def test_paper_ego2_gets_the_three_nearest_free_bays(paper):
    # the paper scenario names ego2's bay; without avp.bays the infrastructure assigns three
    import copy
    import dataclasses

    v = paper.vehicles["ego2"]
    paper = copy.copy(paper)
    paper.vehicles = {**paper.vehicles,
                      "ego2": dataclasses.replace(v, params={k: x for k, x in v.params.items() if k != "avp.bays"})}
    occ = occupied_at(paper, paper.vehicles["ego2"].depart)
    got = assign_bays(paper, "ego2")
    assert len(got) == 3 and len({b.id for b in got}) == 3
    assert not {b.id for b in got} & occ
    dist = {bid: _driving_distance(paper, "ego2", bid) for bid in paper.bays if bid not in occ}
    ranked = sorted(dist, key=dist.get)
    # the assigned bays are the three nearest (ties within 1 cm allowed)
    assert max(dist[b.id] for b in got) <= dist[ranked[2]] + 0.01
    msg = build_message(paper, "ego2")
    assert [b.id for b in msg.bays] == [b.id for b in got]
    _check_message(paper, msg, {"n1_1"}, _ring(paper, 4, 4))


# ----------------------------------------------------------------------------- generated lot
def test_generated_lot_messages(generated):
    _, sc = generated
    ring = _ring(sc, GEN.aisles, GEN.cross_aisles)
    for vid in ("egoA", "egoB"):
        _check_message(sc, build_message(sc, vid), GEN_STOP_NODES, ring)


def test_generated_lot_bays_match_the_layout(generated):
    _, sc = generated
    layout = lot_layout(GEN)
    n = 0
    for area in layout.areas:
        for sp in area.spaces:
            b = sc.bays[sp.bay_id]
            assert (b.x, b.y, b.heading) == pytest.approx((sp.x, sp.y, sp.heading), abs=1e-6)
            assert (b.width, b.length) == pytest.approx((GEN.bay_width, GEN.bay_length))
            n += 1
    assert n == len(sc.bays)


def test_generated_lot_assignment(generated):
    _, sc = generated
    msg = build_message(sc, "egoB")
    assert len(msg.bays) == 1 and msg.bays[0].id == sc.vehicles["egoB"].params["avp.bays"]
    a = build_message(sc, "egoA")
    assert len(a.bays) == 3
    assert not {b.id for b in a.bays} & occupied_at(sc, sc.vehicles["egoA"].depart)
    # an explicit occupancy overrides the static estimate
    taken = {b.id for b in a.bays}
    again = build_message(sc, "egoA", occupied=taken | occupied_at(sc, 0.0))
    assert not {b.id for b in again.bays} & taken


def test_cli_make_lot_writes_a_lot_sumo_loads(tmp_path):
    out = tmp_path / "lot"
    res = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "make-lot", str(out), "--aisles", "3",
                          "--cross-aisles", "3", "--bays-per-side", "4", "--aisle-length", "36",
                          "--stop-junctions", "n1_1", "--arrivals-per-hour", "60", "--duration", "60"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    cfg = Path(res.stdout.strip().splitlines()[-1])
    assert cfg.is_file()
    run = subprocess.run([sumo_binary("sumo"), "-c", str(cfg), "--end", "30", "--no-step-log", "true"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "Error" not in run.stderr
    sc = load_scenario(cfg)
    # 3 aisles x 2 blocks: bays on 1 + 2 + 1 aisle sides per block, 4 bays per side
    assert len(sc.bays) == 4 * 2 * 4
    assert sc.avp_ids == []  # make-lot writes no AVP vehicles (the API's make_lot(avp=...) does)


def test_avp_tag_from_vtype_in_additional_file_and_trips(tmp_path):
    """AVP tag on a vType defined in an additional file; a <trip> vehicle; a vehicle param overrides its vType."""
    d = PAPER_CFG.parent
    (tmp_path / "types.add.xml").write_text('<additional><vType id="valet"><param key="avp" value="true"/></vType>'
                                            '</additional>')
    (tmp_path / "t.rou.xml").write_text(
        '<routes><trip id="t1" type="valet" depart="3" from="entry_n1_0" to="n1_0_entry"/>'
        '<vehicle id="v2" type="valet" depart="4"><param key="avp" value="false"/>'
        '<route edges="entry_n1_0"/></vehicle>'
        '<vehicle id="v3" depart="6"><param key="avp" value="true"/><route edges="entry_n1_0"/></vehicle></routes>')
    (tmp_path / "t.sumocfg").write_text(
        f'<configuration><input><net-file value="{d / "paper_lot.net.xml"}"/>'
        f'<additional-files value="types.add.xml,{d / "paper_lot.add.xml"}"/>'
        f'<route-files value="{d / "paper_lot.rou.xml"} t.rou.xml"/></input></configuration>')
    sc = load_scenario(tmp_path / "t.sumocfg")
    assert "t1" in sc.avp_ids and "v3" in sc.avp_ids and "v2" not in sc.avp_ids
    msg = build_message(sc, "t1")
    assert len(msg.bays) == 3
    assert msg.waypoints[msg.drop_off_node].x < -10.0  # on the entry road


def test_the_scenario_chooses_the_valet_cycle_by_the_avp_parking_param(tmp_path, paper):
    """The paper lot's avp vType says avp.parking="proximity" (the paper's stop at the proximity pose);
    a vehicle's own param overrides its vType's; a value that is not bay/proximity is refused."""
    from avp_sumo.errors import ScenarioError

    assert build_message(paper, "ego1").parking == "proximity"
    d = PAPER_CFG.parent

    def scenario(veh_param: str) -> object:
        (tmp_path / "t.rou.xml").write_text(
            '<routes><vType id="valet"><param key="avp" value="true"/></vType>'
            f'<vehicle id="v1" type="valet" depart="4">{veh_param}<route edges="entry_n1_0"/></vehicle>'
            '<vehicle id="v2" type="avp" depart="6"><param key="avp.parking" value="Bay"/>'
            '<route edges="entry_n1_0"/></vehicle></routes>')
        (tmp_path / "t.sumocfg").write_text(
            f'<configuration><input><net-file value="{d / "paper_lot.net.xml"}"/>'
            f'<additional-files value="{d / "paper_lot.add.xml"}"/>'
            f'<route-files value="{d / "paper_lot.rou.xml"} t.rou.xml"/></input></configuration>')
        return load_scenario(tmp_path / "t.sumocfg")

    sc = scenario("")
    assert sc.vehicles["v1"].parking == "" and build_message(sc, "v1").parking == ""
    assert sc.vehicles["v2"].parking == "bay"  # the vehicle's param beats the paper's avp vType
    assert V2IMessage.from_json(build_message(sc, "v2").to_json()).parking == "bay"
    with pytest.raises(ScenarioError, match="avp.parking='proxy'"):
        scenario('<param key="avp.parking" value="proxy"/>')


def _responses(net_file: Path) -> dict[str, dict[int, str]]:
    """The junctions' request matrices as netconvert wrote them (``<request index response>``)."""
    import xml.etree.ElementTree as ET

    return {j.get("id"): {int(r.get("index")): r.get("response") for r in j.findall("request")}
            for j in ET.parse(net_file).getroot().findall("junction")}


def test_generated_lot_yields_follow_the_junction_logic(generated):
    """V2I ``yields``: exactly the links whose request response names a foe (SUMO makes them wait), the
    stop nodes (allway_stop, ``avp.stop``) excepted; each with one foe line per way onto each such foe. The entry's
    straight link gives way to the car turning left out of the lot; the perimeter's major link does not."""
    files, sc = generated
    msg = build_message(sc, "egoA")
    resp = _responses(files.net)
    wps = msg.waypoints
    ends = {(round(wps[y.entry].x, 2), round(wps[y.entry].y, 2), round(wps[y.exit].x, 2), round(wps[y.exit].y, 2)):
            y for y in msg.yields}
    want = set()
    for ln in _lanes(sc):
        node = ln.getEdge().getToNode()
        for c in ln.getOutgoing():
            if not c.getToLane().allows("passenger") or c.getDirection() == "t":
                continue
            r = resp[node.getID()].get(node.getLinkIndex(c), "")
            if "1" in r and c.getState() not in ("s", "w") and node.getID() not in GEN_STOP_NODES:
                a, b = ln.getShape()[-1], c.getToLane().getShape()[0]
                want.add((round(a[0], 2), round(a[1], 2), round(b[0], 2), round(b[1], 2)))
    assert set(ends) == want
    assert not any(wps[y.entry].stop for y in msg.yields)  # a stop node stays a stop node (type 1)
    net = sc.net

    def link(frm: str, to: str) -> tuple[tuple[float, float], tuple[float, float]]:
        return net.getLane(f"{frm}_0").getShape()[-1], net.getLane(f"{to}_0").getShape()[0]

    (ax, ay), (bx, by) = link("entry_n1_0", "n1_0_n1_1")
    straight = ends[(round(ax, 2), round(ay, 2), round(bx, 2), round(by, 2))]
    left_out_end = net.getLane("n1_0_entry_0").getShape()[0]
    lines = [msg.foe_lines[k] for k in straight.foes]
    left = [f for f in lines if math.dist(f.points[-1], left_out_end) < 0.05]
    assert left, [f.points[-1] for f in lines]
    for f in lines:
        assert 0.0 < f.box <= 40.0 + TOL
    (ax, ay), (bx, by) = link("n0_0_n1_0", "n1_0_n2_0")
    assert (round(ax, 2), round(ay, 2), round(bx, 2), round(by, 2)) not in ends
    assert V2IMessage.from_json(msg.to_json()) == msg
