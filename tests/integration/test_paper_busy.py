"""The paper scenario with its background flows from the start (0-60 s instead of 75-150 s), SUMO cars
yielding to the manoeuvring AVPs (``SimConfig.traffic_yield``) and the MPC's reverse-speed floor.

Without the hold and the floor, a SUMO car approaching ego1 while it reverses drives its speed to
-7 km/h (docs/traffic.md). Seeds 1 and 3 are run here; seeds 2 and 6 of 1-6 leave ego4 stuck (a queue
held for ego1's manoeuvre is a jam to ego4, docs/traffic.md, open problem), so this test does not claim
the 20-seed target of issue 16. Each seed runs in a fresh process.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from dataclasses import replace
from pathlib import Path

import pytest

from avp_sumo.infrastructure.lotgen import make_paper_lot

MARGIN = 0.05  # m/s, MpcConfig.reverse_speed_margin


def _run(sumocfg: str, out: str, seed: int) -> dict[str, object]:
    import json

    from avp_sumo.config import AvpConfig
    from avp_sumo.sumo.runner import run_scenario

    c = AvpConfig()
    c = replace(c, sim=replace(c.sim, seed=seed, traffic_yield=True, end_time=400.0),
                mpc=replace(c.mpc, reverse_speed_margin=MARGIN))
    s = run_scenario(sumocfg, out, c, plots=False)
    held = sum(1 for line in Path(out, "events.jsonl").read_text().splitlines()
               if json.loads(line)["event"] == "traffic_held")
    return {"summary": s, "held": held}


@pytest.fixture(scope="module")
def busy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_paper_lot(tmp_path_factory.mktemp("busy"), background_begin=(0.0, 60.0)).sumocfg


def test_busy_paper_scenario_keeps_the_papers_outcome(busy: Path, tmp_path: Path) -> None:
    seeds = (1, 3)
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=ctx, max_tasks_per_child=1) as ex:
        runs = list(ex.map(_run, [str(busy)] * len(seeds), [str(tmp_path / f"s{s}") for s in seeds], seeds,
                           timeout=600))
    for seed, r in zip(seeds, runs, strict=True):
        s = r["summary"]
        avp = {a["id"]: a for a in s["avp"]}  # type: ignore[union-attr]
        assert set(avp) == {"ego1", "ego2", "ego3", "ego4"}, seed
        assert all(a["parked"] and a["collisions"] == 0 for a in avp.values()), (seed, avp)
        e1 = avp["ego1"]
        assert e1["bay"] == "pa_n3_1_n3_2:5" and e1["replans"] == 2, (seed, e1)
        assert {"stop", "path_recomputation", "precedence", "acc"} <= set(e1["modes_visited"]), (seed, e1)
        # reverse at the paper's -1 m/s, within the floor's margin (+ the solver's 1e-3 km/h rounding)
        assert e1["min_speed_kmh"] >= (-1.0 - MARGIN) * 3.6 - 1e-3, (seed, e1["min_speed_kmh"])
        assert r["held"] > 0, seed  # the traffic really met ego1's manoeuvre and was held
