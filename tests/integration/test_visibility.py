"""An AVP manoeuvring across a lane stays visible to SUMO traffic on that lane (headless libsumo).

SUMO puts a vehicle on one lane, mapped from its front bumper (and off the net beyond ~2.45 m from
a lane centre). An AVP standing across the road, nose towards the bays and its rear in the far
lane, is seen by that lane's traffic only when the bridge gives SUMO a point of that lane
(``SumoBridge.reposition(..., manoeuvring=True)``). One libsumo simulation per process: each case
runs in a fresh spawned process.
"""

from __future__ import annotations

import concurrent.futures
import math
import multiprocessing
from pathlib import Path

import pytest

from avp_sumo.infrastructure.lotgen import LotParams, make_lot

EAST = "n1_0_n1_1"  # the eastbound lane of the middle row (the far lane for a car nosing north)


def _case(sumocfg: str, manoeuvring: bool) -> dict[str, object]:
    import libsumo as conn

    from avp_sumo.config import VehicleConfig
    from avp_sumo.control.interface import VehicleState
    from avp_sumo.sumo.bridge import SumoBridge

    conn.start(["sumo", "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true",
                "--collision.action", "warn", "--time-to-teleport", "-1"])
    try:
        veh = VehicleConfig()
        br = SumoBridge(conn, veh.rear_to_front_bumper)
        (x0, y0), (x1, y1) = conn.lane.getShape(f"{EAST}_0")[0], conn.lane.getShape(f"{EAST}_0")[-1]
        assert abs(y1 - y0) < 1e-6 and x1 > x0  # eastbound, straight
        conn.route.add("r_east", [EAST])
        conn.vehicle.add("avp", "r_east", departPos="20")
        conn.vehicle.add("car", "r_east", departPos="0", departSpeed="4")
        conn.simulationStep()
        br.update_membership()
        br.take_over("avp")
        # across the road 20 m in: nose north (towards the westbound lane and the bays beyond it),
        # rear bumper 0.3 m north of the eastbound lane's centre line
        xm = x0 + 20.0
        yr = y0 + veh.rear_overhang + 0.3  # rear axle
        st = VehicleState(xm, yr, math.pi / 2, 0.0)
        lanes, leaders, gaps = [], [], []
        for _ in range(16):
            br.reposition("avp", st, manoeuvring=manoeuvring)
            conn.simulationStep()
            br.update_membership()
            lanes.append(conn.vehicle.getLaneID("avp"))
            if "car" not in conn.vehicle.getIDList():  # it drove on to the end of its route
                leaders.append("")
                gaps.append(math.inf)
                continue
            lead = conn.vehicle.getLeader("car", 50.0)
            leaders.append(lead[0] if lead else "")
            gaps.append(conn.vehicle.getPosition("car")[0])
        return {"lanes": lanes, "leaders": leaders, "car_x": gaps, "avp_rear_x": xm - 0.5 * veh.width}
    finally:
        conn.close()


@pytest.fixture(scope="module")
def lot(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("vis")
    return make_lot(LotParams(aisles=3, cross_aisles=3, occupancy=0.0, seed=3), d, "lot").sumocfg


@pytest.mark.parametrize("manoeuvring", [True, False])
def test_traffic_sees_a_car_standing_across_its_lane(lot: Path, manoeuvring: bool) -> None:
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_case, str(lot), manoeuvring).result(timeout=120)
    if manoeuvring:
        assert all(lane == f"{EAST}_0" for lane in r["lanes"]), r["lanes"]
        assert "avp" in r["leaders"]
        # the car stops short of the AVP's body (its front bumper never reaches the AVP's side)
        assert max(r["car_x"]) < r["avp_rear_x"], (max(r["car_x"]), r["avp_rear_x"])
    else:
        # with its true pose SUMO maps it onto the near (westbound) lane or off the net: unseen
        assert all(lane != f"{EAST}_0" for lane in r["lanes"]), r["lanes"]
        assert "avp" not in r["leaders"]
        assert max(r["car_x"]) > r["avp_rear_x"]  # and the car drives through it
