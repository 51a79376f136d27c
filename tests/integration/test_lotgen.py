"""Integration tests of the lot generator: the generated files load and behave in SUMO 1.28 (libsumo)."""

from __future__ import annotations

import math
import re
import time
from pathlib import Path

import libsumo
import pytest
import sumolib

from avp_sumo.infrastructure.lotgen import (
    PAPER_EGO1_AREAS,
    PAPER_PARAMS,
    AvpSpec,
    LotParams,
    lot_layout,
    main,
    make_lot,
    right_turn_clearances,
    run_netconvert,
    sumo_binary,
)
from tests.sumohelp import headless

PAPER_DIR = Path(__file__).resolve().parents[2] / "networks" / "paper_lot"
PAPER_CFG = PAPER_DIR / "paper_lot.sumocfg"
SMALL = LotParams(aisles=3, cross_aisles=3, aisle_length=36.0, bays_per_side=6, occupancy=0.5, seed=3,
                  arrivals_per_hour=120.0, duration=120.0, park_time_min=20.0, park_time_max=40.0,
                  stop_junctions=("n1_1",))


@pytest.fixture(scope="module")
def small_lot(tmp_path_factory):
    d = tmp_path_factory.mktemp("small")
    bays = tuple(s.bay_id for s in lot_layout(SMALL).free_spaces("pa_n1_1_n1_2")[:1])
    return make_lot(SMALL, d, "small", avp=[AvpSpec("ego1", 3.0, bays)])


@pytest.fixture
def sumo(libsumo_sim):
    """Start libsumo on a config (tests/conftest.py: libsumo_sim); always closed."""
    return lambda cfg, *extra: libsumo_sim("-c", cfg, *extra)


def _spaces(add_file: Path) -> dict[str, list]:
    return {pa.id: list(pa.space or []) for pa in sumolib.xml.parse(str(add_file), "parkingArea")}


def _run(seconds: float) -> None:
    while libsumo.simulation.getTime() < seconds:
        libsumo.simulationStep()


def _check_parked_at_spaces(add_file: Path) -> int:
    """Every parked background car p_<area>_<k> sits at space k: front bumper = space x,y,
    compass angle = (180 - space angle) mod 360, i.e. nose-in (south bays: facing south)."""
    spaces = _spaces(add_file)
    n = 0
    for vid in libsumo.vehicle.getIDList():
        m = re.fullmatch(r"p_(pa_.+)_(\d+)", vid)
        if not m:
            continue
        sp = spaces[m.group(1)][int(m.group(2))]
        assert libsumo.vehicle.isStoppedParking(vid), vid
        x, y = libsumo.vehicle.getPosition(vid)
        assert x == pytest.approx(float(sp.x), abs=1e-6) and y == pytest.approx(float(sp.y), abs=1e-6), vid
        ang = libsumo.vehicle.getAngle(vid)
        assert ang == pytest.approx((180.0 - float(sp.angle)) % 360.0, abs=1e-6), vid
        # nose-in: a car in a bay south of its lane faces south (compass 180), north → 0
        lane_y = libsumo.lane.getShape(libsumo.parkingarea.getLaneID(m.group(1)))[0][1]
        assert ang == pytest.approx(180.0 if y < lane_y else 0.0, abs=1e-6), vid
        n += 1
    return n


@pytest.mark.parametrize("which", ["small", "paper"])
def test_loads_runs_and_parks(which, small_lot, sumo):
    cfg, add = (small_lot.sumocfg, small_lot.add) if which == "small" else (PAPER_CFG, PAPER_DIR / "paper_lot.add.xml")
    sumo(cfg)
    _run(60.0)
    assert libsumo.simulation.getTime() == pytest.approx(60.0)
    layout = lot_layout(SMALL if which == "small" else PAPER_PARAMS)
    parked = _check_parked_at_spaces(add)
    assert parked == layout.occupied_bays > 0
    assert libsumo.simulation.getCollidingVehiclesNumber() == 0


def test_front_bumper_is_at_the_bay_far_end():
    """SUMO's lot rectangle (length back from the space x, y) coincides with the bay."""
    layout = lot_layout(PAPER_PARAMS)
    p = PAPER_PARAMS
    for a in layout.areas:
        y_road = a.row * p.spacing
        for s in a.spaces:
            far = y_road - p.lane_width - p.bay_length if a.south else y_road + p.lane_width + p.bay_length
            assert abs(s.sy - far) == pytest.approx(0.0, abs=1e-9)
            assert s.heading == pytest.approx(-math.pi / 2 if a.south else math.pi / 2)
            assert abs(s.x - s.sx) < 1e-9


def test_lowest_free_space_index_is_taken(small_lot, sumo, tmp_path):
    """Space-order experiment: an area whose spaces are listed out of physical order; car a
    leaves at once, b, c stay; d arrives later and gets index 0 (a's), the lowest free one."""
    add = tmp_path / "order.add.xml"
    lane = "n1_1_n1_2_0"
    # file order deliberately not west-to-east; index 0 is the free space farthest from the stop
    # position (endPos, x = 61.8), so "nearest free" and "lowest free index" differ for d
    xs = [48.0, 60.0, 54.0, 51.0]
    spaces = "".join(f'<space x="{x}" y="{SMALL.spacing - 8.0}" angle="0"/>' for x in xs)
    add.write_text(f'<additional><parkingArea id="pa" lane="{lane}" startPos="2" endPos="18" '
                   f'roadsideCapacity="0">{spaces}</parkingArea></additional>')
    rou = tmp_path / "order.rou.xml"
    cars = [("a", 0, 2), ("b", 0, 1000), ("c", 0, 1000), ("d", 10, 1000)]
    rou.write_text('<routes><vType id="car" length="4.5" width="1.8"/>' + "".join(
        f'<vehicle id="{v}" type="car" depart="{t}" departPos="stop"><route edges="n1_1_n1_2"/>'
        f'<stop parkingArea="pa" duration="{dur}" parking="true"/></vehicle>' for v, t, dur in cars) + "</routes>")
    with headless("-n", small_lot.net, "-a", add, "-r", rou, "--step-length", "0.5"):
        _run(3.0)
        assert [libsumo.vehicle.getPosition(v)[0] for v in ("b", "c")] == pytest.approx([xs[1], xs[2]])
        _run(15.0)
        assert libsumo.vehicle.isStoppedParking("d")
        assert libsumo.vehicle.getPosition("d")[0] == pytest.approx(xs[0])


@pytest.mark.parametrize("which", ["small", "paper"])
def test_right_turns_admit_r_min(which, small_lot):
    net = small_lot.net if which == "small" else PAPER_DIR / "paper_lot.net.xml"
    p = SMALL if which == "small" else PAPER_PARAMS
    turns = right_turn_clearances(net)
    # every node with a right turn: corners 1, sides 2, interior 4-way 4, entry 4-way 4
    assert len(turns) >= 4 * (p.aisles - 2) * (p.cross_aisles - 2)
    bad = [t for t in turns if min(t[2], t[3]) < p.r_min]
    assert not bad, bad
    # the corner turns exist and are checked too
    assert any(t[0] == "n0_1_n0_0" and t[1] == "n0_0_n1_0" for t in turns)


@pytest.mark.parametrize("which", ["small", "paper"])
def test_bays_outside_junction_zones(which, small_lot):
    net_file, add = ((small_lot.net, small_lot.add) if which == "small"
                     else (PAPER_DIR / "paper_lot.net.xml", PAPER_DIR / "paper_lot.add.xml"))
    p = SMALL if which == "small" else PAPER_PARAMS
    net = sumolib.net.readNet(str(net_file))
    n = 0
    for pa in sumolib.xml.parse(str(add), "parkingArea"):
        lane = net.getLane(pa.lane)
        xs = [pt[0] for pt in lane.getShape()]
        assert 0.0 <= float(pa.startPos) < float(pa.endPos) <= lane.getLength() + 1e-6
        assert pa.roadsideCapacity == "0"
        for sp in pa.space:
            x = float(sp.x)
            assert min(xs) + p.bay_margin <= x - p.bay_width / 2 + 1e-6
            assert x + p.bay_width / 2 <= max(xs) - p.bay_margin + 1e-6
            n += 1
    assert n == lot_layout(p).total_bays


def test_rebuild_from_netccfg_is_reproducible(tmp_path):
    out = tmp_path / "rebuilt.net.xml"
    run_netconvert(PAPER_DIR / "paper_lot.netccfg", output=out)

    def body(f: Path) -> str:
        return re.sub(r"<!--.*?-->", "", f.read_text(encoding="utf-8"), count=1, flags=re.S)

    assert body(out) == body(PAPER_DIR / "paper_lot.net.xml")


def test_committed_paper_lot_matches_code(tmp_path):
    from avp_sumo.infrastructure.lotgen import make_paper_lot

    files = make_paper_lot(tmp_path)
    for f in (files.nod, files.edg, files.typ, files.netccfg, files.add, files.rou, files.sumocfg):
        assert f.read_text() == (PAPER_DIR / f.name).read_text(), f.name


def test_paper_lot_structure():
    net = sumolib.net.readNet(str(PAPER_DIR / "paper_lot.net.xml"))
    four_way = [n.getID() for n in net.getNodes() if len(n.getIncoming()) == 4]
    assert len(four_way) >= 4 and "n1_0" in four_way
    assert net.getNode("n1_1").getType() == "allway_stop"
    # the entry is a topological dead end (netconvert types it priority because of its turnaround)
    entry = net.getNode("entry")
    assert [e.getID() for e in entry.getIncoming()] == ["n1_0_entry"]
    assert [e.getID() for e in entry.getOutgoing()] == ["entry_n1_0"]
    assert net.getEdge("entry_n1_0").getToNode().getID() == "n1_0"
    assert net.getEdge("n1_0_entry").getToNode().getID() == "entry"
    # ego1 has three free bays in three different rows; ego2/ego3 none
    vehicles = {v.id: v for v in sumolib.xml.parse(str(PAPER_DIR / "paper_lot.rou.xml"), "vehicle")}
    assert {"ego1", "ego2", "ego3"} <= set(vehicles)
    ego1 = vehicles["ego1"]
    assert float(ego1.depart) == pytest.approx(5.0) and ego1.route[0].edges == "entry_n1_0"
    bays = {p.key: p.value for p in ego1.param}["avp.bays"].split()
    layout = lot_layout(PAPER_PARAMS)
    rows = set()
    for b in bays:
        aid, idx = b.split(":")
        area = layout.area(aid)
        assert int(idx) >= area.occupied  # free
        rows.add(area.row)
    assert len(bays) == 3 and len(rows) == 3 and {a.split(":")[0] for a in bays} == set(PAPER_EGO1_AREAS)
    # the other AVPs enter after ego1, one bay each (the paper scenario, docs/paper_scenario.md)
    others = [v for v in vehicles if v.startswith("ego") and v != "ego1"]
    assert len(others) >= 2 and all(float(vehicles[v].depart) > 5.0 for v in others)
    assert all(len({p.key: p.value for p in vehicles[v].param}["avp.bays"].split()) == 1 for v in others)
    # background demand: SUMO flows in a second route file (random headways from SUMO's --seed)
    flows = list(sumolib.xml.parse(str(PAPER_DIR / "paper_lot.bg.rou.xml"), "flow"))
    assert sum(int(f.number) for f in flows) >= 3 and all(f.period.startswith("exp(") for f in flows)


def test_paper_background_cars_park_leave_and_keep_ego_bays_free(sumo):
    """A 400 s run: the arrivals park and leave, nobody ever parks in ego1's bays."""
    vehicles = {v.id: v for v in sumolib.xml.parse(str(PAPER_DIR / "paper_lot.rou.xml"), "vehicle")}
    bays = {p.key: p.value for p in vehicles["ego1"].param}["avp.bays"].split()
    spaces = _spaces(PAPER_DIR / "paper_lot.add.xml")
    ego_xy = [(float(spaces[a][int(i)].x), float(spaces[a][int(i)].y)) for a, i in (b.split(":") for b in bays)]
    sumo(PAPER_CFG)
    parked_bg, left = set(), set()
    while libsumo.simulation.getTime() < 400.0:
        libsumo.simulationStep()
        for v in libsumo.vehicle.getIDList():
            if libsumo.vehicle.isStoppedParking(v):
                x, y = libsumo.vehicle.getPosition(v)
                assert all(math.hypot(x - ex, y - ey) > 0.5 for ex, ey in ego_xy), v
                if v.startswith("bg"):
                    parked_bg.add(v)
        left.update(v for v in libsumo.simulation.getArrivedIDList() if v.startswith("bg"))
    assert len(parked_bg) >= 3
    assert left >= parked_bg - {v for v in libsumo.vehicle.getIDList()}
    assert len(left) >= 3


def test_occupancy_fraction(tmp_path, sumo):
    p = LotParams(aisles=3, cross_aisles=4, bays_per_side=8, occupancy=0.3, seed=11)
    files = make_lot(p, tmp_path, "occ")
    total = sum(len(v) for v in _spaces(files.add).values())
    assert total == lot_layout(p).total_bays == 2 * 3 * 2 * 8 + 0  # rows 0 and 2: 1 side, row 1: 2 sides
    sumo(files.sumocfg)
    _run(10.0)
    parked = sum(1 for v in libsumo.vehicle.getIDList() if libsumo.vehicle.isStoppedParking(v))
    assert parked == round(0.3 * total)
    # seeded and deterministic; a different seed gives a different pattern
    assert lot_layout(p) == lot_layout(p)
    other = lot_layout(LotParams(aisles=3, cross_aisles=4, bays_per_side=8, occupancy=0.3, seed=12))
    assert [s.slot for a in other.areas for s in a.spaces] != [s.slot for a in lot_layout(p).areas for s in a.spaces]


def test_large_lot_10x10(tmp_path, capsys):
    p = LotParams(aisles=10, cross_aisles=10, aisle_length=50.0, bays_per_side=12, occupancy=0.6,
                  arrivals_per_hour=200.0, duration=600.0)
    t0 = time.perf_counter()
    files = make_lot(p, tmp_path, "big")
    dt = time.perf_counter() - t0
    total = sum(len(v) for v in _spaces(files.add).values())
    assert total == lot_layout(p).total_bays == 9 * 18 * 12
    with capsys.disabled():
        print(f"\n10x10 lot with {total} bays generated in {dt:.2f} s")
    assert not [t for t in right_turn_clearances(files.net) if min(t[2], t[3]) < p.r_min]


def test_cli_main(tmp_path, capsys):
    assert main([str(tmp_path / "c"), "--aisles", "3", "--cross-aisles", "3", "--stop-junctions", "n1_1",
                 "--name", "cli"]) == 0
    assert (tmp_path / "c" / "cli.net.xml").exists()
    assert main([str(tmp_path / "d"), "--aisle-length", "30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "do not fit in a 30 m aisle block" in err[0]


@pytest.mark.parametrize("junction_type", ["priority", "right_before_left", "allway_stop", "priority_stop"])
def test_junction_types_run_without_warnings(junction_type, tmp_path):
    import subprocess

    p = LotParams(aisles=3, cross_aisles=3, junction_type=junction_type, arrivals_per_hour=150.0, duration=150.0,
                  park_time_min=10.0, park_time_max=30.0, seed=2)
    files = make_lot(p, tmp_path, "jt")
    net = sumolib.net.readNet(str(files.net))
    assert {n.getType() for n in net.getNodes() if n.getID() != "entry"} == {junction_type}
    res = subprocess.run([sumo_binary("sumo"), "-c", str(files.sumocfg), "--end", "300"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "Warning" not in res.stderr and "Error" not in res.stderr, res.stderr


def test_avp_bay_errors(tmp_path):
    from avp_sumo.errors import ScenarioError

    lay = lot_layout(SMALL)
    area = next(a for a in lay.areas if a.occupied > 0)
    with pytest.raises(ScenarioError, match=f"bay '{area.id}:0' is occupied by a parked car"):
        make_lot(SMALL, tmp_path, "e", avp=[AvpSpec("ego1", 1.0, (f"{area.id}:0",))])
    with pytest.raises(ScenarioError, match="unknown bay 'pa_nowhere:1'"):
        make_lot(SMALL, tmp_path, "e", avp=[AvpSpec("ego1", 1.0, ("pa_nowhere:1",))])


def _body(net: Path) -> list[str]:
    """A net's lines without netconvert's header comment (build time, input paths)."""
    text = net.read_text(encoding="utf-8")
    return re.sub(r"<!--.*?-->", "", text, count=1, flags=re.S).splitlines()


def test_net_cache_reuses_a_net_of_the_same_geometry_only(tmp_path):
    from dataclasses import replace

    cache = tmp_path / "cache"
    a = make_lot(SMALL, tmp_path / "a", "small", net_cache=cache)
    b = make_lot(replace(SMALL, occupancy=0.8, seed=4, arrivals_per_hour=60.0), tmp_path / "b", "small",
                 net_cache=cache)
    assert len(list(cache.glob("*.net.xml"))) == 1  # only the demand changed: one netconvert
    plain = make_lot(SMALL, tmp_path / "plain", "small")
    assert _body(a.net) == _body(b.net) == _body(plain.net)
    assert a.rou.read_bytes() != b.rou.read_bytes()
    c = make_lot(replace(SMALL, aisle_length=40.0), tmp_path / "c", "small", net_cache=cache)
    assert len(list(cache.glob("*.net.xml"))) == 2  # another geometry: its own net
    assert _body(c.net) != _body(a.net)
