"""The subscription-based snapshots against the getter-based one, in real headless SUMO (libsumo).

The paper lot runs with its AVPs taken over by the orchestrator (so the controlled vehicles'
true poses, parked background cars and arriving traffic all appear); at every tick
``snapshot_batched`` must equal ``snapshot`` bit for bit, and both must equal the snapshot rebuilt
from one getter call per vehicle and variable.

Found on the way and left alone (``snapshot`` is not this test's to change): in the step in which
a background car starts parking, ``snapshot`` lists it twice (SUMO still returns its last
subscription result after ``unsubscribe``, and its parked pose is already stored). The getter
comparison uses the first of the two rows; ``snapshot_batched`` reproduces the quirk so the
batched tick sees exactly what the per-vehicle tick sees.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from avp_sumo.config import AvpConfig, SimConfig

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
FIELDS = ("x", "y", "heading", "length", "width", "speed", "parked")


def _compare(sumocfg: str, ticks: int) -> dict[str, object]:
    from avp_sumo.infrastructure.netreader import load_scenario
    from avp_sumo.sumo import bridge
    from avp_sumo.sumo.orchestrator import Orchestrator

    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=ticks * 0.5))
    conn = bridge.connection(False)
    bridge.start(conn, sumocfg, seed=1)
    try:
        orch = Orchestrator(conn, load_scenario(sumocfg), cfg)
        bad: list[str] = []
        sizes: list[int] = []
        controlled = 0
        dups: set[str] = set()
        for k in range(ticks):
            conn.simulationStep()
            orch.after_sumo_step()
            b = orch.bridge
            a, fast, slow = b.snapshot(), b.snapshot_batched(), b.snapshot_from_getters()
            sizes.append(len(a))
            controlled = max(controlled, sum(1 for v in a.ids if v in orch.agents))
            if a.ids != fast.ids or a.t != fast.t:
                bad.append(f"tick {k}: ids or time differ (batched)")
            elif any(not np.array_equal(getattr(a, f), getattr(fast, f)) for f in FIELDS):
                bad.append(f"tick {k}: batched values differ")
            # known quirk of snapshot() (kept, see the module docstring): a car that starts parking in
            # this step is listed twice, its last subscription result and its stored parked pose
            first = [i for i, v in enumerate(a.ids) if i == 0 or a.ids[i - 1] != v]
            dups.update(v for i, v in enumerate(a.ids) if i and a.ids[i - 1] == v)
            if tuple(a.ids[i] for i in first) != slow.ids:
                bad.append(f"tick {k}: ids differ (getters): {sorted(set(a.ids) ^ set(slow.ids))}")
            else:
                for f in FIELDS:
                    if not np.allclose(getattr(a, f)[first], getattr(slow, f), rtol=0.0, atol=1e-9):
                        bad.append(f"tick {k}: {f} differs from the getters")
        return {"bad": bad, "max_size": max(sizes), "controlled": controlled,
                "parked": int(a.parked.sum()), "dups": sorted(dups),
                "parked_ids": sorted(b._parked)}
    finally:
        conn.close()


def test_subscription_snapshots_equal_the_getter_snapshot() -> None:
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        r = pool.submit(_compare, str(PAPER), 160).result()
    assert r["bad"] == []
    assert set(r["dups"]) <= set(r["parked_ids"]), r["dups"]  # only cars parked in bays
    assert r["controlled"] >= 2 and r["parked"] >= 5 and r["max_size"] >= 10, r


def _bay_flag(sumocfg: str) -> dict[str, list[bool]]:
    """The snapshots' parked flag of a taken-over AVP as the infrastructure is told it parked / left."""
    from avp_sumo.basetypes import VehicleState
    from avp_sumo.config import VehicleConfig
    from avp_sumo.sumo import bridge

    conn = bridge.connection(False)
    bridge.start(conn, sumocfg, seed=1)
    try:
        br = bridge.SumoBridge(conn, VehicleConfig().rear_to_front_bumper)
        east = "n1_0_n1_1"
        conn.route.add("r_avp", [east])
        conn.vehicle.add("avp", "r_avp", departPos="5")
        conn.simulationStep()
        br.update_membership()
        br.take_over("avp")
        (x0, y0) = conn.lane.getShape(f"{east}_0")[0]
        out: dict[str, list[bool]] = {}

        def flags() -> list[bool]:
            br.reposition("avp", VehicleState(x0 + 8.0, y0, 0.0, 0.0), in_bay=True)
            conn.simulationStep()
            br.update_membership()
            snaps = (br.snapshot(), br.snapshot_batched(), br.snapshot_from_getters())
            return [bool(s.parked[s.ids.index("avp")]) for s in snaps]

        out["driving"] = flags()
        bay = next(iter(conn.parkingarea.getIDList())) + ":0"
        br.notify_parked("avp", bay, "manoeuvre_timeout")
        out["timed_out"] = flags()
        br.notify_parked("avp", bay, "bay")
        out["in_bay"] = flags()
        br.not_in_bay("avp")
        out["unparking"] = flags()
        br.notify_parked("avp", bay, "proximity")
        br.notify_left("avp", bay)
        out["left"] = flags()
        return out
    finally:
        conn.close()


def test_an_avp_standing_in_its_bay_is_a_parked_car_in_every_snapshot(tmp_path: Path) -> None:
    """As SUMO's own parked cars: else one standing in a bay beside a junction blocks its crossing
    area for good (the detections ignore parked cars there; seen at the throughput lot's entry)."""
    from avp_sumo.infrastructure.lotgen import LotParams, make_lot

    lot = make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.0, seed=3), tmp_path, "lot").sumocfg
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
        r = pool.submit(_bay_flag, str(lot)).result()
    no, yes = [False] * 3, [True] * 3
    assert r == {"driving": no, "timed_out": no, "in_bay": yes, "unparking": no, "left": no}, r
