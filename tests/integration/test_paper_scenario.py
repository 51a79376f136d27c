"""The paper's scenario (section VI, Fig. 4-7) in headless SUMO: networks/paper_lot.

ego1 is given three bays; the Global Planner picks the bottom-aisle one; jam 1 (two standing cars on
both lanes, behind parked cars) stops it, it re-plans with a backward-turn connection; jam 2 (a group
of standing cars, in plain view) blocks bay 2; it re-plans again and parks in bay 3. ego2..ego4 enter
after it and meet it (precedence at the mandatory stop n1_1, left turns, ACC). The background cars are
SUMO flows from the start (0-60 s) whose headways and drivers SUMO draws from its --seed: seed N is
background variant N. SUMO's cars are held before ego1's reverse connection (traffic yield, the
default) and the reverse-speed floor keeps it at the paper's -1 m/s. Every simulation runs in a fresh
process (a second libsumo run in one process has crashed SUMO).
"""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import pytest

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.sumo.runner import run_isolated, run_scenario

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
EGO1_BAYS = ["pa_n0_1_n0_0:6", "pa_n2_1_n2_2:6", "pa_n3_1_n3_2:5"]
SEEDS = range(1, 21)
MARGIN = AvpConfig().mpc.reverse_speed_margin  # m/s: the reverse-speed floor's tolerance


def _cfg(seed: int) -> AvpConfig:
    return replace(AvpConfig(), sim=SimConfig(seed=seed, end_time=500.0))


def _check_all(s: dict) -> dict:
    """Issue 16's target for every seed: every AVP parked, 0 collisions (ours and SUMO's), 0
    violations, never faster backwards than the paper's -1 m/s plus the floor's margin."""
    assert s["complete"], s.get("error")
    avp = {a["id"]: a for a in s["avp"]}
    assert len(avp) >= 4, sorted(avp)
    for a in avp.values():
        assert a["parked"], (a["id"], a.get("status"))
        assert a["collisions"] == 0 and a["sumo_collisions"] == 0, (a["id"], a.get("collisions"))
        assert a["constraint_violations"] == 0, (a["id"], a.get("constraint_violation_notes"))
        assert a["bay"] in a["assigned_bays"]
        assert a["min_speed_kmh"] >= (-1.0 - MARGIN) * 3.6 - 1e-3, (a["id"], a["min_speed_kmh"])  # 1e-3: rounding
    return avp


def _check(s: dict) -> None:
    """The outcome the paper describes, for every AVP of one run."""
    avp = _check_all(s)
    e1 = avp["ego1"]
    assert e1["assigned_bays"] == EGO1_BAYS
    assert e1["first_bay"] == EGO1_BAYS[0], "the shortest route goes to bay 1"
    assert e1["bay"] == EGO1_BAYS[2], "ego1 parks at its third bay"
    assert e1["replans"] == 2
    assert {"stop", "path_recomputation", "precedence", "acc"} <= set(e1["modes_visited"])
    tr = [(t["from"], t["to"], t["number"]) for t in e1["transitions"]]
    assert tr.count(("stop", "path_recomputation", 7)) == 2  # each jam: stopped and confirmed
    assert ("nominal", "stop", 5) in tr and ("path_recomputation", "nominal", 8) in tr


def test_paper_scenario_default_seed(tmp_path: Path) -> None:
    """The README's first quick-start run: outcome, reverse connection, events and figures."""
    s = run_isolated(PAPER, tmp_path, _cfg(1), plots=True)
    _check(s)
    ev = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    replans = [e for e in ev if e["event"] == "replan" and e["vehicle"] == "ego1"]
    assert [(e["from_bay"], e["to_bay"]) for e in replans] == [tuple(EGO1_BAYS[:2]), tuple(EGO1_BAYS[1:])]
    assert replans[0]["reverse"], "jam 1 blocks both lanes: the connection backs up"
    # jam 1 stands on the bottom aisle, jam 2 on bay 2's aisle
    assert abs(replans[0]["jam"][1] - 0.0) < 2.0 and abs(replans[1]["jam"][1] - 43.0) < 2.0
    others = {a["id"]: a for a in s["avp"] if a["id"] != "ego1"}
    assert any("acc" in a["modes_visited"] for a in others.values()), "an AVP follows another (ACC)"
    assert sum("precedence" in a["modes_visited"] for a in others.values()) >= 2
    # the background traffic meets ego1's reverse connection and is held before it
    assert any(e["event"] == "traffic_held" for e in ev)
    for f in ("map.png", "ego1/speed_steering.png", "summary.json"):
        assert (tmp_path / f).stat().st_size > 0


def _one(seed: int) -> dict:
    return run_scenario(str(PAPER), None, _cfg(seed), plots=False)


@pytest.mark.slow
def test_paper_scenario_holds_for_background_seeds_1_to_20() -> None:
    """Issue 16's 20 seeds (the table: benchmarks/paper_seeds.py, docs/traffic.md): every AVP parked,
    0 collisions, 0 violations, reverse speed within the floor, and ego1 in bay 3 (the number of
    re-plans varies with the traffic: 2 on the default seed)."""
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx, max_tasks_per_child=1) as pool:
        results = list(pool.map(_one, SEEDS))
    for seed, s in zip(SEEDS, results, strict=True):
        assert s["seed"] == seed
        try:
            avp = _check_all(s)
            assert avp["ego1"]["bay"] == EGO1_BAYS[2]
        except AssertionError as exc:
            raise AssertionError(f"seed {seed}: {exc}") from None
