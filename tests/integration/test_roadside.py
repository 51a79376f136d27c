"""roadsideCapacity parkingAreas: netreader's bay poses against where SUMO 1.28 really parks cars.

A small net (eastbound, northbound and a diagonal lane, a lane for on-road
parking, plus a long approach lane) gets ``roadsideCapacity`` areas at several
angles and sizes, as SUMO's generateParkingAreas.py writes them. Cars are parked with libsumo (in a fresh
spawned process: one libsumo simulation per process) and each car's reported
front bumper and compass angle is compared with the ``BayInfo`` of the space
index it took.

Which index a car takes: a car that can still brake for the lowest free lot
takes it (checked with cars driving in from far upstream). Cars inserted with
``departPos="stop"`` fill the lots in an order that depends on SUMO internals,
so for those each car is matched to the nearest bay (one car per bay).
"""

from __future__ import annotations

import math
import subprocess
from pathlib import Path

import pytest

from avp_sumo.frames import sumo_angle_to_heading
from avp_sumo.infrastructure.lotgen import sumo_binary
from avp_sumo.infrastructure.netreader import build_message, load_files
from avp_sumo.infrastructure.v2i import heading_difference
from tests.sumohelp import headless, in_fresh_process

CAP = 3
# (lane, angle, extra attributes); three areas per lane in separate stretches
AREAS: list[tuple[str, float, str]] = [
    ("E_0", 0.0, ""), ("E_0", 90.0, ""), ("E_0", 270.0, ""),
    ("N_0", 0.0, 'width="2.5" length="5"'), ("N_0", 90.0, 'width="2.5" length="5"'),
    ("N_0", 270.0, 'width="2.5" length="5"'),
    ("D_0", 45.0, ""), ("D_0", 180.0, 'width="2.2" length="9"'), ("D_0", 300.0, 'length="4"'),
    # on-road parking (generateParkingAreas.py --on-road): cars stop on the lane whatever the angle
    ("R_0", 0.0, 'onRoad="true"'), ("R_0", 90.0, 'onRoad="true" length="4"'),
]
SPANS = ((3.0, 31.0), (35.0, 63.0), (67.0, 97.0))
APPROACH = "pa_L_90"  # on the long lane L: cars drive in from its start


def _write_net(d: Path) -> None:
    (d / "rs.nod.xml").write_text(
        '<nodes><node id="a" x="0" y="0"/><node id="b" x="100" y="0"/>'
        '<node id="c" x="200" y="0"/><node id="d" x="200" y="100"/>'
        '<node id="e" x="300" y="0"/><node id="f" x="380" y="60"/>'
        '<node id="g" x="0" y="-100"/><node id="h" x="250" y="-100"/>'
        '<node id="i" x="0" y="-200"/><node id="j" x="100" y="-200"/></nodes>')
    (d / "rs.edg.xml").write_text(
        '<edges><edge id="E" from="a" to="b" numLanes="1" width="3.2"/>'
        '<edge id="N" from="c" to="d" numLanes="1" width="3.2"/>'
        '<edge id="D" from="e" to="f" numLanes="1" width="3.2"/>'
        '<edge id="L" from="g" to="h" numLanes="1" width="3.2"/>'
        '<edge id="R" from="i" to="j" numLanes="1" width="3.2"/></edges>')
    res = subprocess.run([sumo_binary("netconvert"), "-n", str(d / "rs.nod.xml"), "-e", str(d / "rs.edg.xml"),
                          "-o", str(d / "rs.net.xml"), "--offset.disable-normalization", "--no-turnarounds"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    add = ["<additional>"]
    veh: list[tuple[float, str]] = []
    per_lane: dict[str, int] = {}
    for lane, ang, extra in AREAS:
        k = per_lane.get(lane, 0)
        per_lane[lane] = k + 1
        s, e = SPANS[k]
        aid = f"pa_{lane[0]}_{int(ang)}"
        add.append(f'<parkingArea id="{aid}" lane="{lane}" startPos="{s}" endPos="{e}" '
                   f'roadsideCapacity="{CAP}" angle="{ang:g}" {extra}/>')
        for i in range(CAP):
            veh.append((float(i), f'<vehicle id="v_{aid}_{i}" type="t" depart="{i}" departPos="stop">'
                                  f'<route edges="{lane[0]}"/><stop parkingArea="{aid}" duration="1000" '
                                  f'parking="true"/></vehicle>'))
    # drive-in: two cars from the start of L (250 m) into an area near its end; time to brake
    add.append(f'<parkingArea id="{APPROACH}" lane="L_0" startPos="200" endPos="230" '
               f'roadsideCapacity="{CAP}" angle="90"/>')
    for i, t in enumerate((0.0, 30.0)):
        veh.append((t, f'<vehicle id="w{i}" type="t" depart="{t}" departPos="0" departSpeed="0">'
                       f'<route edges="L"/><stop parkingArea="{APPROACH}" duration="1000" parking="true"/>'
                       f'</vehicle>'))
    add.append("</additional>")
    (d / "rs.add.xml").write_text("\n".join(add))
    veh.sort(key=lambda v: v[0])
    (d / "rs.rou.xml").write_text('<routes><vType id="t" length="4.5" width="1.8" minGap="1" maxSpeed="8"/>'
                                  + "\n".join(v for _, v in veh) + "</routes>")


def _park(d: str) -> dict[str, tuple[float, float, float]]:
    """Run SUMO until every car is parked; (x, y, compass angle) per parked car. Runs in a fresh process."""
    with headless("-n", f"{d}/rs.net.xml", "-a", f"{d}/rs.add.xml", "-r", f"{d}/rs.rou.xml", "--step-length", "0.5",
                  "--no-warnings", "true") as sim:
        out: dict[str, tuple[float, float, float]] = {}
        for _ in range(240):
            sim.simulationStep()
            for v in sim.vehicle.getIDList():
                if v not in out and sim.vehicle.isStoppedParking(v):
                    x, y = sim.vehicle.getPosition(v)
                    out[v] = (x, y, sim.vehicle.getAngle(v))
        return out


@pytest.fixture(scope="module")
def parked(tmp_path_factory):
    d = tmp_path_factory.mktemp("roadside")
    _write_net(d)
    res = in_fresh_process(_park, str(d), timeout=120)
    sc = load_files(d / "rs.net.xml", [d / "rs.add.xml"], [d / "rs.rou.xml"])
    return sc, res


def _check(bay, got) -> None:
    x, y, compass = got
    assert math.hypot(x - bay.front_x, y - bay.front_y) < 0.01, (bay.id, (x, y), (bay.front_x, bay.front_y))
    assert abs(heading_difference(sumo_angle_to_heading(compass), bay.heading)) < 1e-3, (bay.id, compass)
    # the centre is length/2 behind the front bumper
    assert bay.x == pytest.approx(bay.front_x - 0.5 * bay.length * math.cos(bay.heading), abs=1e-9)
    assert bay.y == pytest.approx(bay.front_y - 0.5 * bay.length * math.sin(bay.heading), abs=1e-9)


@pytest.mark.parametrize("area", [f"pa_{lane[0]}_{int(ang)}" for lane, ang, _ in AREAS])
def test_roadside_bays_match_sumo(parked, area):
    """Every car of the area sits exactly at one of netreader's bays, one car per bay."""
    sc, res = parked
    bays = sc.areas[area]
    assert [b.index for b in bays] == list(range(CAP))
    taken = set()
    for k in range(CAP):
        got = res.get(f"v_{area}_{k}")
        assert got is not None, f"SUMO did not park v_{area}_{k}"
        bay = min(bays, key=lambda b: math.hypot(got[0] - b.front_x, got[1] - b.front_y))
        _check(bay, got)
        taken.add(bay.id)
    assert len(taken) == CAP


def test_drive_in_takes_lowest_free_index(parked):
    sc, res = parked
    _check(sc.bays[f"{APPROACH}:0"], res["w0"])
    _check(sc.bays[f"{APPROACH}:1"], res["w1"])


def test_roadside_bay_rectangles_touch_the_lane_edge(parked):
    """The nearest corner of every angled lot lies on the lane's right edge, none inside the lane."""
    sc, _ = parked
    for b in sc.bays.values():
        lane = sc.net.getLane(b.lane)
        (x0, y0), (x1, y1) = lane.getShape()[0], lane.getShape()[-1]
        h = math.atan2(y1 - y0, x1 - x0)
        rx, ry = math.sin(h), -math.cos(h)  # right normal
        if b.area.startswith("pa_R_"):  # on-road: on the centreline, lane heading
            assert (b.x - x0) * rx + (b.y - y0) * ry == pytest.approx(0.0, abs=1e-6)
            assert b.heading == pytest.approx(h)
            continue
        c, s = math.cos(b.heading), math.sin(b.heading)
        offs = []
        for dl in (-0.5 * b.length, 0.5 * b.length):
            for dw in (-0.5 * b.width, 0.5 * b.width):
                px, py = b.x + dl * c - dw * s, b.y + dl * s + dw * c
                offs.append((px - x0) * rx + (py - y0) * ry)
        assert min(offs) == pytest.approx(0.5 * lane.getWidth(), abs=1e-6), b.id


def test_message_bays_point_into_the_bay(parked, tmp_path):
    """In the V2I message a bay's heading points from the aisle into the bay, also for angle 270."""
    sc, _ = parked
    d = Path(sc.net_file).parent
    rou = tmp_path / "ego.rou.xml"
    rou.write_text('<routes><vehicle id="ego" depart="0"><param key="avp" value="true"/>'
                   '<param key="avp.bays" value="pa_E_90:1 pa_E_270:1 pa_N_270:0 pa_E_0:2"/>'
                   '<route edges="E"/></vehicle></routes>')
    sc2 = load_files(d / "rs.net.xml", [d / "rs.add.xml"], [rou])
    msg = build_message(sc2, "ego")
    lane_h = {"E": 0.0, "N": 0.5 * math.pi}
    for b in msg.bays:
        info = sc2.bays[b.id]
        assert (b.x, b.y, b.width, b.length) == pytest.approx((info.x, info.y, info.width, info.length))
        w = msg.waypoints[b.access_node]
        assert w.heading == pytest.approx(lane_h[b.id[3]])
        if b.id.startswith("pa_E_0"):
            assert b.heading == pytest.approx(info.heading)  # parallel: SUMO's heading
        else:
            # perpendicular, right of the lane: heading = lane heading - 90 deg, whichever way SUMO's car faces
            assert abs(heading_difference(b.heading, w.heading - 0.5 * math.pi)) < 1e-9, b.id
        assert (b.x - w.x) * math.cos(w.heading) + (b.y - w.y) * math.sin(w.heading) == pytest.approx(0.0, abs=1e-9)
    assert msg.bay("pa_E_270:1").heading != pytest.approx(sc2.bays["pa_E_270:1"].heading)
