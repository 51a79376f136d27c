"""Co-simulation in real headless SUMO (libsumo): drive, park, replan, interact, determinism."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, ScriptedSpec, lot_layout, make_lot
from avp_sumo.sumo.runner import run_isolated as run_scenario

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
SMALL = LotParams(aisles=3, cross_aisles=3, occupancy=0.6, seed=3, stop_junctions=("n1_0",))


def cfg(end: float = 300.0, seed: int = 1) -> AvpConfig:
    return replace(AvpConfig(), sim=SimConfig(seed=seed, end_time=end))


def free_bay(area: str, east: bool) -> str:
    a = lot_layout(SMALL).area(area)
    free = a.spaces[a.occupied:]
    s = max(free, key=lambda sp: sp.x) if east else min(free, key=lambda sp: sp.x)
    return s.bay_id


def assert_clean(s: dict) -> None:
    assert s["complete"], s.get("error")
    for a in s["avp"]:
        assert a["parked"], a
        assert a["collisions"] == 0, a
        assert a["constraint_violations"] == 0, a["constraint_violation_notes"]


def telemetry(out: Path, vid: str) -> list[dict[str, str]]:
    with open(out / vid / "telemetry.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_paper_lot_every_avp_parks_cleanly(tmp_path: Path) -> None:
    s = run_scenario(PAPER, tmp_path, cfg(400.0), plots=True)
    assert_clean(s)
    assert {a["id"] for a in s["avp"]} >= {"ego1", "ego2", "ego3"}
    for a in s["avp"]:
        assert a["parked_in"] == "proximity" and a["bay"] in a["assigned_bays"]
        assert -7.0 - 1e-6 <= a["min_speed_kmh"] and a["max_speed_kmh"] <= 15.0 + 1e-6
        assert a["max_abs_steer_deg"] <= 24.5 + 1e-6
        rows = telemetry(tmp_path, a["id"])
        assert rows and float(rows[-1]["v"]) == pytest.approx(0.0, abs=0.06)
    for f in ("summary.json", "events.jsonl", "map.png", "ego1/speed_steering.png"):
        assert (tmp_path / f).stat().st_size > 0
    ev = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert sum(1 for e in ev if e["event"] == "parked") == len(s["avp"])


def test_generated_lot_and_same_seed_gives_identical_summaries(tmp_path: Path) -> None:
    files = make_lot(SMALL, tmp_path / "lot", avp=[AvpSpec("a1", 1.0, (free_bay("pa_n2_1_n2_2", True),)),
                                                   AvpSpec("a2", 12.0)])
    s1 = run_scenario(files.sumocfg, tmp_path / "r1", cfg(300.0), plots=False)
    assert_clean(s1)
    # the default valet cycle on a generated lot (no avp.parking param): into the bay (issue 16)
    assert [a["parked_in"] for a in s1["avp"]] == ["bay", "bay"]
    s2 = run_scenario(files.sumocfg, tmp_path / "r2", cfg(300.0), plots=False)
    strip = lambda s: {k: v for k, v in s.items() if k not in ("wall_time_s", "real_time_factor",  # noqa: E731
                                                               "tick_cost_s")}
    a1 = [{k: v for k, v in a.items() if not k.startswith("mpc_ms")} for a in s1["avp"]]
    a2 = [{k: v for k, v in a.items() if not k.startswith("mpc_ms")} for a in s2["avp"]]
    assert a1 == a2
    assert strip({**s1, "avp": None}) == strip({**s2, "avp": None})
    t1 = (tmp_path / "r1" / "a1" / "telemetry.csv").read_text().splitlines()
    t2 = (tmp_path / "r2" / "a1" / "telemetry.csv").read_text().splitlines()
    col = t1[0].split(",").index("mpc_ms")
    drop = lambda rows: [",".join(c for i, c in enumerate(r.split(",")) if i != col) for r in rows]  # noqa: E731
    assert drop(t1) == drop(t2)


def test_jam_on_route_makes_the_avp_stop_replan_and_park_elsewhere(tmp_path: Path) -> None:
    first = free_bay("pa_n1_0_n1_1", east=True)  # far end of the first aisle, behind the jam
    second = free_bay("pa_n2_0_n2_1", east=False)
    jams = [ScriptedSpec("jam_e", 0.0, ("n1_0_n1_1",), depart_pos=7.9, stop_lane="n1_0_n1_1_0", stop_pos=8.0),
            ScriptedSpec("jam_w", 0.0, ("n1_1_n1_0",), depart_pos=16.9, stop_lane="n1_1_n1_0_0", stop_pos=17.0)]
    files = make_lot(replace(SMALL, stop_junctions=()), tmp_path / "lot",
                     avp=[AvpSpec("a1", 2.0, (first, second))], scripted=jams)
    s = run_scenario(files.sumocfg, tmp_path / "run", cfg(300.0), plots=True)
    assert_clean(s)
    a = s["avp"][0]
    assert a["first_bay"] == first and a["bay"] == second and a["replans"] >= 1
    assert {"stop", "path_recomputation"} <= set(a["modes_visited"])
    ev = [json.loads(line) for line in (tmp_path / "run" / "events.jsonl").read_text().splitlines()]
    replans = [e for e in ev if e["event"] == "replan"]
    assert replans and replans[-1]["to_bay"] == second


def test_background_car_stops_behind_a_waiting_avp(tmp_path: Path) -> None:
    # the AVP stops at the mandatory stop of the entry junction; a SUMO car follows it on the drop-off lane
    follower = ScriptedSpec("follower", 4.0, ("entry_n1_0", "n1_0_n1_1", "n1_1_n1_2"))
    crossing = ScriptedSpec("cross", 0.0, ("n0_0_n1_0", "n1_0_n2_0"), depart_pos=1.0)
    files = make_lot(SMALL, tmp_path / "lot", avp=[AvpSpec("a1", 1.0, (free_bay("pa_n1_0_n1_1", True),))],
                     scripted=[follower, crossing])
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        summ, gaps = pool.submit(_follow_gaps, str(files.sumocfg)).result()
    assert summ[0]["parked"] and summ[0]["collisions"] == 0
    assert gaps and min(gaps) > 0.0, "the follower never drives into the AVP"


def _follow_gaps(sumocfg: str) -> tuple[list[dict], list[float]]:
    """A user loop with the plugin attached; gap (m) from the follower's front to the AVP's rear."""
    import libsumo

    from avp_sumo.infrastructure.netreader import load_scenario
    from avp_sumo.planning.parking_config import ParkingConfig
    from avp_sumo.sumo import bridge
    from avp_sumo.sumo.plugin import attach

    bridge.start(libsumo, sumocfg)
    try:
        # the proximity mode explicitly: this is about the follower behind the AVP that waits at the stop;
        # a SUMO car behind an AVP reversing into its bay is tests/integration/test_traffic_yield.py's
        h = attach(libsumo, replace(cfg(), parking=ParkingConfig(enabled=False)), load_scenario(sumocfg))
        gaps = []
        while libsumo.simulation.getTime() < 240 and not h.all_parked():
            libsumo.simulationStep()
            ids = libsumo.vehicle.getIDList()
            if "a1" in ids and "follower" in ids and "a1" in h.agents and not h.agents["a1"].parked:
                if libsumo.vehicle.getRoadID("follower") == libsumo.vehicle.getRoadID("a1"):
                    gaps.append(libsumo.vehicle.getLanePosition("a1") - 4.5 - libsumo.vehicle.getLanePosition(
                        "follower"))
        return h.summary(), gaps
    finally:
        libsumo.close()


def test_avp_waits_at_mandatory_stop_for_a_crossing_sumo_car(tmp_path: Path) -> None:
    bay = (free_bay("pa_n1_0_n1_1", True),)
    waits = {}
    for with_car in (False, True):
        crossing = [ScriptedSpec("cross", 8.0, ("n2_0_n1_0", "n1_0_n0_0"), depart_pos=1.0)] if with_car else []
        files = make_lot(SMALL, tmp_path / f"lot{with_car}", avp=[AvpSpec("a1", 1.0, bay)], scripted=crossing)
        s = run_scenario(files.sumocfg, tmp_path / f"run{with_car}", cfg(200.0), plots=False)
        assert_clean(s)
        rows = telemetry(tmp_path / f"run{with_car}", "a1")
        waits[with_car] = sum(0.5 for r in rows if r["mode"] == "precedence" and abs(float(r["v"])) < 0.1)
        assert "precedence" in s["avp"][0]["modes_visited"]
    assert waits[False] > 0.0, "type-1 precedence: a standstill at the stop line even with no traffic"
    assert waits[True] > waits[False] + 1.0, waits


@pytest.mark.parametrize("script", ["libsumo_loop.py", "traci_gui.py"])
def test_example_scripts_run_headless(script: str) -> None:
    args = [sys.executable, str(ROOT / "examples" / script)] + (["--nogui"] if "traci" in script else [])
    r = subprocess.run(args, capture_output=True, text=True, timeout=240, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(r.stdout.strip().splitlines()[-1])
    assert res and all(a["parked"] and a["collisions"] == 0 for a in res)
