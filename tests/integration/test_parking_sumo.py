"""Parking manoeuvre into the bay and summon back to the pick-up, in headless SUMO (libsumo).

Every simulation runs in a fresh spawned process (runner.run_isolated). Pick-up requests come
from the vehicle param ``avp.pickup_at`` written into a copy of the route file.
"""

from __future__ import annotations

import json
import math
import re
import shutil
from dataclasses import replace
from pathlib import Path

import pytest

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.sumo.runner import run_isolated
from avp_sumo.testing.lots import with_pickups

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot"
SMALL = LotParams(aisles=3, cross_aisles=3, occupancy=0.6, seed=3, stop_junctions=("n1_0",))
TOL = ParkingConfig()


def events(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]


def assert_parked_in_bay(a: dict) -> None:
    assert a["parked"] and a["parked_in"] == "bay", a
    err = a["parking"]["pose_error"]
    assert abs(err["lateral_m"]) <= TOL.tol_lateral
    assert abs(err["longitudinal_m"]) <= TOL.tol_longitudinal
    assert abs(err["heading_deg"]) <= TOL.tol_heading_deg
    assert a["collisions"] == 0, a
    assert a["constraint_violations"] == 0, a.get("constraint_violation_notes")


def test_generated_lot_park_in_bay_and_summon(tmp_path: Path) -> None:
    files = make_lot(SMALL, tmp_path / "lot", avp=[AvpSpec("a1", 1.0), AvpSpec("a2", 12.0)])
    with_pickups(Path(files.rou), {"a1": 90.0, "a2": 120.0})
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=500.0), parking=ParkingConfig(enabled=True))
    s = run_isolated(files.sumocfg, tmp_path / "out", cfg, plots=False)
    assert s["complete"] and s["error"] is None, s.get("error")
    ev = events(tmp_path / "out")
    for a in s["avp"]:
        assert_parked_in_bay(a)
        assert a["picked_up"] is True and a["status"] == "picked_up", a
        assert a["time_to_pickup_s"] is not None and 0.0 < a["time_to_pickup_s"] < 400.0
        mine = [e for e in ev if e.get("vehicle") == a["id"]]
        kinds = [e["event"] for e in mine]
        # the order of the phases: manoeuvre in, parked in the bay, summoned, out of the bay, picked up
        order = [kinds.index(k) for k in ("parking_manoeuvre", "parked", "summon", "left_bay", "picked_up")]
        assert order == sorted(order), kinds
        man = next(e for e in mine if e["event"] == "parking_manoeuvre")
        assert man["direction"] in ("forward", "reverse") and man["cusps"] <= TOL.max_cusps
        parked = next(e for e in mine if e["event"] == "parked")
        assert parked["bay"] in a["assigned_bays"]
    # the two AVPs are in different bays
    bays = [next(e["bay"] for e in ev if e["event"] == "parked" and e["vehicle"] == a["id"]) for a in s["avp"]]
    assert len(set(bays)) == len(bays)


def test_paper_lot_reverse_in(tmp_path: Path) -> None:
    # the default "auto" prefers forward-in (see ParkingConfig.forward_bonus): reverse-in explicitly
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=400.0),
                  parking=ParkingConfig(enabled=True, mode="reverse"))
    s = run_isolated(PAPER / "paper_lot.sumocfg", tmp_path / "out", cfg, plots=False)
    assert s["complete"], s.get("error")
    assert len(s["avp"]) >= 3
    for a in s["avp"]:
        assert_parked_in_bay(a)
        assert a["bay"] in a["assigned_bays"]
    ev = events(tmp_path / "out")
    man = [e for e in ev if e["event"] == "parking_manoeuvre"]
    assert {e["vehicle"] for e in man} == {a["id"] for a in s["avp"]}
    assert all(e["direction"] == "reverse" for e in man)
    assert all(math.isfinite(e["plan_ms"]) for e in man)


@pytest.mark.slow
def test_paper_lot_park_in_bay_and_summon(tmp_path: Path) -> None:
    d = tmp_path / "paper"
    shutil.copytree(PAPER, d)
    ids = re.findall(r'<vehicle id="(ego\d+)"', (d / "paper_lot.rou.xml").read_text())
    assert len(ids) >= 3
    with_pickups(d / "paper_lot.rou.xml", dict.fromkeys(ids, 250.0))
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=700.0), parking=ParkingConfig(enabled=True))
    s = run_isolated(d / "paper_lot.sumocfg", tmp_path / "out", cfg, plots=False)
    assert s["complete"] and s["error"] is None, s.get("error")
    assert {a["id"] for a in s["avp"]} == set(ids)
    for a in s["avp"]:
        assert_parked_in_bay(a)
        assert a["picked_up"] is True, a["status"]
        assert a["time_to_pickup_s"] is not None and a["time_to_pickup_s"] > 0.0
    ev = events(tmp_path / "out")
    assert sum(e["event"] == "picked_up" for e in ev) == len(ids)
