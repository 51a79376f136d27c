"""The paper scenario with its background traffic from the start (issue 16), seeds 2 and 3.

The committed scenario's flows begin within 0-60 s, SUMO's cars yield to the manoeuvring AVPs
(``SimConfig.traffic_yield``, the default) and the MPC's reverse-speed floor is on
(``MpcConfig.reverse_speed_margin``, the default). Seed 1 (the default) is
tests/integration/test_paper_scenario.py; seed 2 is the one where ego4 used to take the queue
held for ego1's reverse connection for a jam, re-plan a reverse into the car behind it (a
collision in SUMO's eyes) and stand until the watchdog. Seeds 1-20: benchmarks/paper_seeds.py
and the slow test of test_paper_scenario.py. Each seed runs in a fresh process.
"""

from __future__ import annotations

import concurrent.futures
import json
import multiprocessing
from pathlib import Path

from avp_sumo.config import AvpConfig

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
GOLDEN = ROOT / "tests" / "golden" / "paper.json"  # seed 1 of the same scenario and configuration
MARGIN = AvpConfig().mpc.reverse_speed_margin  # m/s


def _run(sumocfg: str, out: str, seed: int) -> dict[str, object]:
    from dataclasses import replace

    from avp_sumo.sumo.runner import run_scenario

    c = AvpConfig()
    c = replace(c, sim=replace(c.sim, seed=seed, end_time=400.0))
    s = run_scenario(sumocfg, out, c, plots=False)
    ev = [json.loads(line) for line in Path(out, "events.jsonl").read_text().splitlines()]
    return {"summary": s, "held": sum(e["event"] == "traffic_held" for e in ev),
            "kinds": {e["event"] for e in ev if e.get("vehicle") == "ego4"}}


def test_busy_paper_scenario_seeds_2_and_3(tmp_path: Path) -> None:
    assert MARGIN >= 0.0, "the reverse-speed floor is on by default"
    seeds = (2, 3)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx, max_tasks_per_child=1) as ex:
        runs = list(ex.map(_run, [str(PAPER)] * len(seeds), [str(tmp_path / f"s{s}") for s in seeds], seeds,
                           timeout=600))
    seed1 = {a["id"]: a for a in json.loads(GOLDEN.read_text())["summary"]["avp"]}
    for seed, r in zip(seeds, runs, strict=True):
        s = r["summary"]
        assert s["complete"], (seed, s.get("error"))
        avp = {a["id"]: a for a in s["avp"]}  # type: ignore[union-attr]
        assert set(avp) == {"ego1", "ego2", "ego3", "ego4"}, seed
        for a in avp.values():
            assert a["parked"], (seed, a["id"], a["status"])
            assert a["collisions"] == 0 and a["sumo_collisions"] == 0, (seed, a["id"])
            assert a["constraint_violations"] == 0, (seed, a["id"], a["constraint_violation_notes"])
            # the paper's -1 m/s, within the floor's margin (+ the summary's 1e-3 km/h rounding)
            assert a["min_speed_kmh"] >= (-1.0 - MARGIN) * 3.6 - 1e-3, (seed, a["id"], a["min_speed_kmh"])
        assert avp["ego1"]["bay"] == "pa_n3_1_n3_2:5", seed
        assert r["held"] > 0, seed  # the traffic really met a manoeuvre and was held
        # the queue held for ego1 is no jam to ego4: no re-plan, no watchdog recovery
        assert avp["ego4"]["replans"] == 0 and "watchdog" not in r["kinds"], (seed, r["kinds"])
        # another seed, other traffic: the AVPs' results differ from seed 1's
        assert [avp[v]["time_to_park_s"] for v in sorted(avp)] != [seed1[v]["time_to_park_s"] for v in sorted(avp)]
