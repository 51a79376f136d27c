"""SUMO's cars are kept out of the AVPs' bays (headless SUMO through libsumo).

SUMO 1.28 cannot reserve a space: an arriving car takes the lowest free index of its
parkingArea, and a bay an AVP drives to (or stands in, under remote control) counts as free.
"""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
from avp_sumo.sumo.runner import run_isolated

AREA = "pa_n1_0_n1_1"
BAY = f"{AREA}:0"  # the lowest index of an empty area: the space SUMO gives the next arrival


def test_a_sumo_car_heading_for_the_avps_bay_is_sent_elsewhere(tmp_path: Path) -> None:
    lot = make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.0, seed=3), tmp_path / "lot", "lot",
                   avp=[AvpSpec("avp0", 1.0, (BAY,))])
    rou = tmp_path / "lot" / "lot.rou.xml"
    s = rou.read_text()
    # the AVP is summoned at 120 s; a SUMO car follows it to park in the same area (end 300 s: in this
    # empty lot the start-up check holds the AVP for its full startup_time, 120 s, so bg_take meets it on
    # its way to the bay and the summon comes on arrival)
    s = s.replace('<vehicle id="avp0" type="avp" depart="1" departSpeed="0">',
                  '<vehicle id="avp0" type="avp" depart="1" departSpeed="0"><param key="avp.pickup_at" value="120"/>')
    s = s.replace("</routes>", f'    <trip id="bg_take" type="car" depart="3" from="entry_n1_0" to="n1_0_n1_1">\n'
                                f'        <stop parkingArea="{AREA}" duration="300"/>\n    </trip>\n</routes>')
    rou.write_text(s)
    cfg = replace(AvpConfig(), sim=SimConfig(seed=1, end_time=300.0))
    out = tmp_path / "out"
    summary = run_isolated(lot.sumocfg, out, cfg, plots=False)
    assert summary["complete"], summary.get("error")
    (avp,) = summary["avp"]
    assert avp["parked"] and avp["bay"] == BAY and avp["picked_up"] is True
    # without the reservation guard bg_take parks in the AVP's bay (our footprint check: a collision)
    assert avp["collisions"] == 0, avp
    ev = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    rr = [e for e in ev if e["event"] == "background_rerouted"]
    assert rr and rr[0]["vehicle"] == "bg_take" and rr[0]["area"] == AREA and rr[0]["reserved_bay"] == BAY
    assert rr[0]["to"] != AREA
    assert not [e for e in ev if e["event"] == "reservation_at_risk"]
