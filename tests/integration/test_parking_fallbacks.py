"""When no manoeuvre into any assigned bay exists (headless SUMO, libsumo).

The AVP is never placed into a bay it could not get into: with no assigned bay left it drives
back to the pick-up point and is handed back, reported as not parked.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.sumo.runner import run_isolated


def test_bays_too_narrow_send_the_avp_back_to_the_pick_up(tmp_path: Path) -> None:
    # 2.1 m bays: narrower than the car (1.8 m) with the planner's margins on both sides
    lot = make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.3, seed=3, bay_width=2.1), tmp_path / "lot",
                   "lot", avp=[AvpSpec("avp0", 1.0)])
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=300.0), parking=ParkingConfig(enabled=True))
    out = tmp_path / "out"
    s = run_isolated(lot.sumocfg, out, cfg, plots=False)
    assert s["complete"], s.get("error")
    (a,) = s["avp"]
    assert a.get("parked") is False and a.get("picked_up") is True, a
    assert a["collisions"] == 0 and a["constraint_violations"] == 0, a
    ev = [json.loads(x) for x in (out / "events.jsonl").read_text().splitlines()]
    failed = [e for e in ev if e["event"] == "parking_failed"]
    assert [e["bay"] for e in failed] == a["assigned_bays"]  # each assigned bay tried, in turn
    assert failed[-1]["next_bay"] is None and all("narrow" in e["reason"] for e in failed), failed
    assert [e["event"] for e in ev if e["event"] in ("return_to_pickup", "picked_up")] == ["return_to_pickup",
                                                                                            "picked_up"]
    assert not [e for e in ev if e["event"] == "parked"]
