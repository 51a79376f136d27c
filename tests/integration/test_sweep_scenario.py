"""``avp-sumo sweep`` on a lot that make-lot did not make: real SUMO runs, each in a fresh process.

The scenario is written here by hand (no NAME.params.json): its net is built with netconvert from
nod/edg XML (an entry, three road segments, an exit), one parkingArea with explicit ``<space>``
elements and one with ``roadsideCapacity``, an AVP vehicle and a SUMO car of its own. One sweep
of 2 arrival rates x 2 occupancies x 2 AVP shares x 2 seeds (both modes, 120 s) checks the
demand built from the scenario, the per-share outputs, resumption (with corrupt and incomplete
records) and determinism; smaller runs check --keep-demand, --avp/--drop-off and the refusal of
a lot no entry reaches.
"""

from __future__ import annotations

import csv
import json
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from avp_sumo.cli import main as cli_main
from avp_sumo.errors import ScenarioError
from avp_sumo.experiments.sweep import SweepSpec, run_sweep
from avp_sumo.infrastructure.lotgen import sumo_binary

ARRIVALS = (60.0, 240.0)
OCCUPANCY = (0.3, 0.6)
SHARES = (0.0, 0.5)
SEEDS = (1, 2)
N_BAYS = 8 + 6
WALL = {"wall_time_s", "real_time_factor", "mpc_ms_median", "mpc_ms_p99"}  # wall-clock figures


def write_scenario(d: Path) -> Path:
    """entry in_A -> A_B (8 explicit perpendicular spaces) -> B_C (6 roadside lots at 90°) -> C_out."""
    d.mkdir(parents=True, exist_ok=True)
    (d / "h.nod.xml").write_text(
        '<nodes><node id="in" x="-40" y="0" type="dead_end"/><node id="A" x="0" y="0"/>'
        '<node id="B" x="70" y="0"/><node id="C" x="130" y="0"/>'
        '<node id="out" x="170" y="0" type="dead_end"/></nodes>')
    (d / "h.edg.xml").write_text(
        '<edges>' + "".join(f'<edge id="{a}_{b}" from="{a}" to="{b}" numLanes="1" speed="4.17" width="3.2"/>'
                            for a, b in (("in", "A"), ("A", "B"), ("B", "C"), ("C", "out"))) + '</edges>')
    res = subprocess.run([sumo_binary("netconvert"), "-n", str(d / "h.nod.xml"), "-e", str(d / "h.edg.xml"),
                          "-o", str(d / "h.net.xml"), "--offset.disable-normalization", "--no-turnarounds"],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    # lane A_B_0 runs along y = -1.6 (right of the edge line); its right edge is y = -3.2. A space's x, y is
    # the parked car's front bumper, at the far end of a 5 m bay south of the lane (angle 0: facing south).
    spaces = "".join(f'<space x="{11.25 + 2.5 * i:g}" y="-8.2" angle="0" width="2.5" length="5"/>' for i in range(8))
    (d / "h.add.xml").write_text(
        '<additional>'
        f'<parkingArea id="pa_ab" lane="A_B_0" startPos="8" endPos="32" roadsideCapacity="0">{spaces}</parkingArea>'
        '<parkingArea id="pa_bc" lane="B_C_0" startPos="10" endPos="40" roadsideCapacity="6" angle="90" '
        'width="2.5" length="5"/>'
        '</additional>')
    (d / "h.rou.xml").write_text(
        '<routes>'
        '<vType id="avp" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" accel="1" decel="2.5" sigma="0">'
        '<param key="avp" value="true"/></vType>'
        '<vType id="car" length="4.5" width="1.8" minGap="1" maxSpeed="4.167" sigma="0"/>'
        '<vehicle id="own_car" type="car" depart="2"><route edges="in_A A_B B_C C_out"/></vehicle>'
        '<vehicle id="ego1" type="avp" depart="5" departSpeed="0"><route edges="in_A"/></vehicle>'
        '</routes>')
    (d / "h.sumocfg").write_text(
        '<configuration><input><net-file value="h.net.xml"/><route-files value="h.rou.xml"/>'
        '<additional-files value="h.add.xml"/></input>'
        '<time><begin value="0"/><step-length value="0.5"/></time></configuration>')
    return d / "h.sumocfg"


def _spec(cfg: Path, **kw) -> SweepSpec:
    base = dict(scenario=str(cfg), arrivals=ARRIVALS, occupancy=OCCUPANCY, seeds=SEEDS, shares=SHARES,
                end_time=120.0, warmup=20.0, dwell=(30.0, 90.0))
    return SweepSpec(**{**base, **kw})


def _csv(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> Path:
    return write_scenario(tmp_path_factory.mktemp("hand"))


@pytest.fixture(scope="module")
def sweep(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    files = {p.name: p.read_bytes() for p in scenario.parent.iterdir()}
    res = run_sweep(_spec(scenario), out, workers=2, progress=False)
    assert {p.name: p.read_bytes() for p in scenario.parent.iterdir()} == files  # nothing rewritten
    return out, res


def test_demand_is_built_from_the_scenario(sweep):
    out, res = sweep
    n = len(ARRIVALS) * len(OCCUPANCY) * len(SEEDS)
    assert (res.total, res.ran, res.errors) == (n, n, 0), [r["error"] for r in res.rows if r["status"] != "ok"]
    for name in ("runs.csv", "summary.csv", "traffic.csv", "density.png", "time_loss.png", "sweep.json"):
        assert (out / name).stat().st_size > 0, name
    for a in ARRIVALS:
        for o in OCCUPANCY:
            for s in SEEDS:
                key = f"a{a:g}_o{o:g}_s{s}"
                rec = json.loads((out / "runs" / f"{key}.json").read_text())
                # initial occupancy: round(o x bays) parked cars, placed by SUMO before the warm-up ends
                # (inserted at their stop from t = 0; SUMO fills a roadside area one lot after another)
                assert rec["lot"]["parked"] == round(o * N_BAYS)
                lot = out / "runs" / key / "lot"
                stops = ET.parse(out / "runs" / key / "sumo" / "stops.xml").getroot()
                placed = [e for e in stops.iter("stopinfo") if e.get("id", "").startswith("sw_p_")]
                assert len(placed) == rec["lot"]["parked"]
                assert all(float(e.get("started")) < 20.0 for e in placed)
                # the scenario's own AVP is the ego, 20 s later; its own SUMO car is not kept
                assert rec["vehicles"]["0"] == ["ego1"]
                assert "own_car" not in (lot / "sumo.rou.xml").read_text()
                # every arriving car is an AVP or a SUMO car on the same demand: same ids, times, entries
                sumo_rou = ET.parse(lot / "sumo.rou.xml").getroot()
                avp_rou = ET.parse(lot / "avp_s0.5.rou.xml").getroot()
                arr_s = {v.get("id"): v.get("depart") for v in sumo_rou.iter("vehicle")
                         if v.get("id").startswith("sw_a")}
                arr_a = {v.get("id"): (v.get("depart"), v.get("type")) for v in avp_rou.iter("vehicle")
                         if v.get("id").startswith("sw_a")}
                assert {k: d for k, (d, _) in arr_a.items()} == arr_s
                n_avp = sum(t == "avp" for _, t in arr_a.values())
                assert set(rec["vehicles"]["0.5"]) - {"ego1"} <= {k for k, (_, t) in arr_a.items() if t == "avp"}
                tr = {(t["mode"], t["share"]): t for t in rec["traffic"]}
                assert set(tr) == {(m, sh) for m in ("avp", "sumo") for sh in SHARES}
                assert len({t["n_arrivals"] for t in tr.values()}) == 1 and tr["avp", 0.0]["n_arrivals"] == len(arr_s)
                assert tr["avp", 0.5]["n_avp_arrivals"] == n_avp and tr["avp", 0.0]["n_avp_arrivals"] == 0
    # more arrivals, more cars: the higher rate brings more arrivals over the 4 points of each rate
    traffic = _csv(out / "traffic.csv")
    per_rate = {a: sum(int(t["n_arrivals"]) for t in traffic if float(t["arrivals"]) == a and t["mode"] == "sumo"
                       and float(t["share"]) == 0.0) for a in ARRIVALS}
    assert per_rate[240.0] > per_rate[60.0] > 0
    assert any(int(t["n_avp_arrivals"]) > 0 for t in traffic if float(t["share"]) == 0.5)


def test_rows_per_share_and_summary(sweep):
    out, res = sweep
    rows = _csv(out / "runs.csv")
    assert all(r["status"] == "ok" for r in rows)
    for r in rows:
        assert r["role"] == ("ego" if r["id"] == "ego1" else "arrival")
        if r["parked"] == "True":
            assert 0.0 < float(r["time_to_park_s"]) < 120.0
    # share 0: only the ego; both modes report on the same vehicles at every share
    assert {r["id"] for r in rows if float(r["share"]) == 0.0} == {"ego1"}
    for s in SEEDS:
        for a in ARRIVALS:
            for o in OCCUPANCY:
                pick = [r for r in rows if (float(r["arrivals"]), float(r["occupancy"]), int(r["seed"])) == (a, o, s)]
                for sh in SHARES:
                    ids = {m: sorted(r["id"] for r in pick if r["mode"] == m and float(r["share"]) == sh)
                           for m in ("avp", "sumo")}
                    assert ids["avp"] == ids["sumo"] and ids["avp"]
    summ = _csv(out / "summary.csv")
    assert len(summ) == 2 * len(SHARES) * len(ARRIVALS) * len(OCCUPANCY)
    for s in summ:
        assert int(s["runs"]) == len(SEEDS) and s["throughput_per_h"] != ""
        if float(s["share"]) == 0.0:
            assert int(s["n"]) == len(SEEDS)  # one ego per run
        assert float(s["success_lo"]) <= float(s["success_rate"]) <= float(s["success_hi"])
        assert s["sumo_time_loss_s"] != "" or float(s["share"]) > 0
    assert sum(r["parked"] == "True" for r in rows if r["mode"] == "avp") >= len(rows) // 4
    assert sum(r["parked"] == "True" for r in rows if r["mode"] == "sumo") >= len(rows) // 4


def test_resume_redoes_bad_records_and_is_deterministic(sweep, scenario, capsys):
    out, _ = sweep
    before = (out / "runs.csv").read_text()
    res = run_sweep(_spec(scenario), out, workers=2, progress=False, plots=False)
    assert res.ran == 0 and (out / "runs.csv").read_text() == before
    keys = ["a240_o0.6_s2", "a60_o0.3_s1"]  # (a record with a row lost: tests/unit/test_sweep_validation.py)
    old = {k: json.loads((out / "runs" / f"{k}.json").read_text()) for k in keys}
    (out / "runs" / f"{keys[0]}.json").write_text('{"key": "a240_o0.6_s2", "rows": [')  # cut short
    (out / "runs" / f"{keys[1]}.json").write_text(json.dumps({**old[keys[1]], "rows": []}))  # rows: [] is not done
    res = run_sweep(_spec(scenario), out, workers=2, progress=True, plots=False)
    assert res.ran == 2
    assert "2 run record(s) incomplete or corrupt" in capsys.readouterr().err
    for k in keys:
        new = json.loads((out / "runs" / f"{k}.json").read_text())
        assert [{f: v for f, v in r.items() if f not in WALL} for r in new["rows"]] == \
               [{f: v for f, v in r.items() if f not in WALL} for r in old[k]["rows"]]
        assert new["traffic"] == old[k]["traffic"]
    assert (out / "runs.csv").read_text().count("\n") == before.count("\n")
    # a corrupt sweep.json: one line, no traceback
    meta = out / "sweep.json"
    good = meta.read_text()
    meta.write_text("{garbage")
    try:
        assert cli_main(["sweep", str(scenario), "--out", str(out), "--seeds", "1,2", "--quiet"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "sweep.json is corrupt" in err[0]
    finally:
        meta.write_text(good)


def test_keep_demand_new_egos_and_drop_off(scenario, tmp_path):
    spec = _spec(scenario, arrivals=(120.0,), occupancy=(0.3,), seeds=(3,), shares=(0.0,), modes=("sumo",),
                 n_avp=2, drop_off="A_B", keep_demand=True)
    res = run_sweep(spec, tmp_path, workers=1, progress=False, plots=False)
    assert res.errors == 0
    rows = _csv(tmp_path / "runs.csv")
    assert sorted(r["id"] for r in rows) == ["sw_ego1", "sw_ego2"]
    assert all(r["parked"] == "True" for r in rows)
    lot = tmp_path / "runs" / "a120_o0.3_s3" / "lot"
    rou = ET.parse(lot / "sumo.rou.xml").getroot()
    assert [v.find("route").get("edges").split()[0] for v in rou.iter("vehicle") if v.get("id").startswith("sw_ego")] \
        == ["A_B", "A_B"]
    # the scenario's own car drove (kept), its AVP did not (K new ones replace it)
    trips = ET.parse(tmp_path / "runs" / "a120_o0.3_s3" / "sumo" / "tripinfo.xml").getroot()
    ids = {t.get("id") for t in trips.iter("tripinfo")}
    assert "own_car" in ids and "ego1" not in ids


def test_a_lot_no_entry_reaches_is_refused_in_one_line(scenario, tmp_path, capsys):
    with pytest.raises(ScenarioError, match="cannot be reached from any entry"):
        run_sweep(_spec(scenario, entries=("C_out",)), tmp_path / "o", progress=False)
    assert not (tmp_path / "o").exists()  # refused before it started
    assert cli_main(["sweep", str(scenario), "--entries", "C_out", "--out", str(tmp_path / "o2"), "--seeds", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "14 bays" in err[0] and "1 entry (C_out)" in err[0]
    # the found lot is printed before the sweep starts
    d = tmp_path / "copy"
    shutil.copytree(scenario.parent, d)
    spec = _spec(d / "h.sumocfg", arrivals=(0.0,), occupancy=(0.3,), seeds=(1,), shares=(0.0,), modes=("sumo",))
    run_sweep(spec, tmp_path / "o3", workers=1, progress=True, plots=False)
    first = capsys.readouterr().err.splitlines()[0]
    assert "14 bays in 2 parkingAreas" in first and "1 entry (in_A)" in first and "drop-off in_A" in first
