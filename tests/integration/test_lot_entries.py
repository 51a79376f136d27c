"""Generated lots with several drop-off entries (``LotParams.entries``, ``make-lot --entries K``).

The entries lie on the perimeter's T-junctions, each with its drop-off (in) edge and exit (out)
edge; the AVPs and the background arrivals are spread over them from the seed. Each AVP's V2I
message has its drop-off on its own entry, and AVPs from two entries park with 0 collisions.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import sumolib

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.lotgen import (
    AvpSpec,
    LotParams,
    avp_entries,
    load_lot_params,
    main,
    make_lot,
    right_turn_clearances,
    sumo_binary,
)
from avp_sumo.infrastructure.netreader import build_message, drop_off_of, load_scenario
from avp_sumo.sumo.runner import run_isolated

BASE = LotParams(aisles=4, cross_aisles=4, occupancy=0.5, seed=3, arrivals_per_hour=360.0, duration=200.0,
                 park_time_min=20.0, park_time_max=40.0)


def _routes(rou: Path) -> dict[str, list[str]]:
    return {v.id: v.route[0].edges.split() for v in sumolib.xml.parse(str(rou), "vehicle")}


@pytest.mark.parametrize("k", [2, 3, 4])
def test_a_lot_with_k_entries_builds_and_spreads_its_demand(k, tmp_path):
    p = replace(BASE, entries=k)
    avp = [AvpSpec(f"a{i}", 2.0 + 3.0 * i) for i in range(2 * k)]
    files = make_lot(p, tmp_path, "lot", avp=avp)
    net = sumolib.net.readNet(str(files.net))
    entries = p.entry_points
    assert [e.node for e in entries] == ["entry"] + [f"entry{i}" for i in range(1, k)]
    assert len({e.joins for e in entries}) == k and {e.side for e in entries} == {"west", "east"}
    for e in entries:  # a dead end outside the lot, joined to its perimeter node both ways
        node = net.getNode(e.node)
        assert [x.getID() for x in node.getOutgoing()] == [e.in_edge]
        assert [x.getID() for x in node.getIncoming()] == [e.out_edge]
        assert net.getEdge(e.in_edge).getToNode().getID() == e.joins
        assert net.getEdge(e.out_edge).getFromNode().getID() == e.joins
    assert not [t for t in right_turn_clearances(files.net) if min(t[2], t[3]) < p.r_min]
    routes = _routes(files.rou)
    ins = {e.in_edge: i for i, e in enumerate(entries)}
    outs = {e.out_edge for e in entries}
    # the AVPs: every entry gets every k-th of them, as avp_entries says
    got = [ins[routes[s.id][0]] for s in avp]
    assert got == avp_entries(p, avp) and sorted(got) == sorted(list(range(k)) * 2)
    # the background arrivals come in by several entries and leave by an exit
    bg = [r for v, r in routes.items() if v.startswith("bg")]
    assert len(bg) > 10 and all(r[0] in ins and r[-1] in outs for r in bg)
    assert len({r[0] for r in bg}) > 1 and len({r[-1] for r in bg}) > 1
    # SUMO runs the lot by itself (the AVPs under its driver) without a warning
    res = subprocess.run([sumo_binary("sumo"), "-c", str(files.sumocfg), "--end", "200"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert "Warning" not in res.stderr and "Error" not in res.stderr, res.stderr
    # the generator input round-trips (the lot can be regenerated)
    src = load_lot_params(files.sumocfg)
    assert src.params == p and src.avp == tuple(avp)


def test_avp_drop_offs_are_on_their_own_entries(tmp_path):
    p = replace(BASE, entries=2, arrivals_per_hour=0.0)
    files = make_lot(p, tmp_path, "lot", avp=[AvpSpec("w", 2.0, entry=0), AvpSpec("e", 2.0, entry=1)])
    sc = load_scenario(files.sumocfg)
    west, east = p.entry_points
    assert (west.side, east.side) == ("west", "east")
    for vid, en, heading in (("w", west, 0.0), ("e", east, math.pi)):
        lane, _ = drop_off_of(sc, vid)
        assert lane == f"{en.in_edge}_0"
        msg = build_message(sc, vid)
        d = msg.drop_off
        assert abs(math.remainder(d.theta - heading, 2.0 * math.pi)) < 1e-6  # driving into the lot
        assert d.x < 0.0 if vid == "w" else d.x > (p.cross_aisles - 1) * p.aisle_length
        # the bays nearest its own drop-off: on its side of the lot
        mid = 0.5 * (p.cross_aisles - 1) * p.aisle_length
        near = [b for b in msg.bays[:1]]
        assert all((b.x < mid) == (vid == "w") for b in near), [b.id for b in msg.bays]


def test_avps_from_two_entries_park_without_collisions(tmp_path):
    p = replace(BASE, entries=2, arrivals_per_hour=120.0, duration=120.0)
    avp = [AvpSpec(f"a{i}", 1.0 + 2.0 * i) for i in range(4)]
    files = make_lot(p, tmp_path / "lot", "lot", avp=avp)
    assert sorted(avp_entries(p, avp)) == [0, 0, 1, 1]
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=150.0))
    s = run_isolated(files.sumocfg, tmp_path / "run", cfg, plots=False)
    assert s["complete"], s.get("error")
    by = {a["id"]: a for a in s["avp"]}
    assert sorted(by) == [a.id for a in avp]
    assert all(a["parked"] and a["parked_in"] == "bay" for a in by.values()), by
    assert sum(a["collisions"] for a in by.values()) == 0
    assert sum(a["constraint_violations"] for a in by.values()) == 0
    assert len({a["bay"] for a in by.values()}) == 4


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(entries=0), "LotParams.entries = 0 must be 1..4 for a 4 x 4 lot"),
    (dict(entries=5), "LotParams.entries = 5 must be 1..4 for a 4 x 4 lot"),
    (dict(aisles=10, cross_aisles=10, entries=17), "LotParams.entries = 17 must be 1..16 for a 10 x 10 lot"),
    (dict(aisles=3, cross_aisles=2, entries=3), "LotParams.entries = 3 must be 1..2 for a 3 x 2 lot"),
    (dict(entries=2.0), "LotParams.entries must be an integer"),
])
def test_invalid_entries(kwargs, message):
    from avp_sumo.errors import ConfigError

    with pytest.raises(ConfigError) as exc:
        LotParams(**kwargs)
    assert message in str(exc.value) and "\n" not in str(exc.value)


def test_avp_entry_out_of_range(tmp_path):
    from avp_sumo.errors import ConfigError

    with pytest.raises(ConfigError, match=r"AVP 'a': entry = 2 is not an entry of the lot \(0..1\)"):
        make_lot(replace(BASE, entries=2), tmp_path, "x", avp=[AvpSpec("a", 1.0, entry=2)])


def test_cli_entries(tmp_path, capsys):
    assert main([str(tmp_path / "ok"), "--entries", "3", "--arrivals-per-hour", "120"]) == 0
    net = sumolib.net.readNet(str(tmp_path / "ok" / "lot.net.xml"))
    assert sorted(n.getID() for n in net.getNodes() if n.getID().startswith("entry")) == ["entry", "entry1", "entry2"]
    capsys.readouterr()
    for bad in ("0", "5"):
        assert main([str(tmp_path / f"bad{bad}"), "--entries", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("make-lot: error: LotParams.entries = "), err
    res = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "make-lot", str(tmp_path / "c"), "--entries", "0"],
                         capture_output=True, text=True)
    assert res.returncode != 0 and len(res.stderr.strip().splitlines()) == 1, res.stderr
