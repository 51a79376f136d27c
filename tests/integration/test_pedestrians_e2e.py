"""An AVP among pedestrians, end to end (headless libsumo, the whole stack through ``avp_sumo.attach``).

A generated lot; one AVP drives east along the middle row to a bay in the second block. One SUMO
person is scripted (``person.moveToXY`` every step) relative to the AVP: crossing the aisle ahead
of it, stepping out from between two parked cars into its path, or walking ahead of it along the
aisle. The AVP must stop (or follow at walking pace), never touch the person (by our footprint
check and by SUMO's), and park. One libsumo simulation per process: each case runs in a fresh
spawned process.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from pathlib import Path

import pytest

from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, lot_layout, make_lot

PARAMS = LotParams(aisles=3, cross_aisles=3, aisle_length=60.0, bays_per_side=12, occupancy=0.9, seed=3)
BAY_AREA = "pa_n1_1_n1_2"  # beside the eastbound lane of the middle row, second block
GAP_AREA = "pa_n1_0_n1_1"  # the same side, first block: the person steps out between two of its cars


def _setup(tmp: Path) -> tuple[str, float, float, float]:
    layout = lot_layout(PARAMS)
    bay = max(layout.free_spaces(BAY_AREA), key=lambda s: s.x)
    area = layout.area(GAP_AREA)
    taken = sorted(area.spaces[:area.occupied], key=lambda s: s.slot)
    pair = next((a, b) for a, b in zip(taken, taken[1:], strict=False) if b.slot == a.slot + 1 and a.x > 20.0)
    gap_x = 0.5 * (pair[0].x + pair[1].x)
    files = make_lot(PARAMS, tmp, "lot", avp=[AvpSpec("avp", 2.0, (bay.bay_id,))])
    lane_y = PARAMS.entry * PARAMS.spacing - 0.5 * PARAMS.lane_width  # eastbound lane centre
    edge_y = lane_y - 0.5 * PARAMS.lane_width  # the bays' edge beside it (bays to the south)
    assert area.south
    return str(files.sumocfg), gap_x, lane_y, edge_y


def _case(sumocfg: str, kind: str, gap_x: float, lane_y: float, edge_y: float) -> dict[str, object]:
    import libsumo as conn

    import avp_sumo
    from avp_sumo.sumo.bridge import sumo_binary

    conn.start([sumo_binary(), "-c", sumocfg, "--step-length", "0.5", "--no-step-log", "true",
                "--time-to-teleport", "-1", "--collision.action", "warn", "--collision.check-junctions", "true",
                "--collision.mingap-factor", "0"])
    try:
        h = avp_sumo.attach(conn)
        conn.person.add("walker", "n2_0_n2_1", 1.0)  # waits on the top row until its cue
        conn.person.appendWaitingStage("walker", 10_000.0)
        cue = None
        hits = 0
        pose = None  # (x, y, SUMO angle)
        while conn.simulation.getTime() < 200.0 and not h.all_parked():
            if pose is not None:
                conn.person.moveToXY("walker", "", pose[0], pose[1], pose[2], 2)
            conn.simulationStep()
            hits += sum(1 for c in conn.simulation.getCollisions() if "walker" in (c.collider, c.victim))
            if "avp" not in conn.vehicle.getIDList():
                continue
            ax = conn.vehicle.getPosition("avp")[0]  # its front bumper
            t = conn.simulation.getTime()
            if kind == "crossing":  # walks north across the aisle, starting when the AVP is 14 m away
                x0 = 45.0
                if cue is None and ax > x0 - 14.0:
                    cue = t
                pose = (x0, edge_y - 1.0 + (0.0 if cue is None else 1.3 * (t - cue)), 0.0)
            elif kind == "step_out":  # walks north out of the gap, starting when the AVP is 20 m away
                # (it leaves the row 3.5 s later, ~10 m ahead of the AVP: late, but room to stop)
                if cue is None and ax > gap_x - 20.0:
                    cue = t
                pose = (gap_x, edge_y - 4.0 + (0.0 if cue is None else 1.0 * (t - cue)), 0.0)
            else:  # walks east along the eastbound lane ahead of the AVP for 30 s, then leaves north
                if cue is None and ax > -30.0:
                    cue = t
                if cue is not None:
                    dt = t - cue
                    x = ax + 15.0 if dt == 0.0 else pose[0] + (0.6 if dt <= 30.0 else 0.0)
                    pose = (x, lane_y if dt <= 30.0 else pose[1] + 0.6, 90.0 if dt <= 30.0 else 0.0)
        s = next((a for a in h.summary() if a.get("id") == "avp"), {})
        trans = [(e.get("number"), e.get("reason")) for e in h.events
                 if e.get("vehicle") == "avp" and e.get("event") == "transition"]
        return {"summary": s, "sumo_person_hits": hits, "transitions": trans}
    finally:
        conn.close()


@pytest.fixture(scope="module")
def lot(tmp_path_factory: pytest.TempPathFactory) -> tuple[str, float, float, float]:
    return _setup(tmp_path_factory.mktemp("peds"))


@pytest.mark.parametrize("kind", ["crossing", "step_out", "along"])
def test_avp_among_pedestrians(lot: tuple[str, float, float, float], kind: str) -> None:
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as ex:
        r = ex.submit(_case, *lot[:1], kind, *lot[1:]).result(timeout=300)
    s = r["summary"]
    assert s.get("parked"), (s, r["transitions"])
    assert s["pedestrian_collisions"] == 0 and r["sumo_person_hits"] == 0, (s, r["transitions"])
    assert s["min_pedestrian_clearance_m"] is not None and s["min_pedestrian_clearance_m"] > 0.5, s
    numbers = [n for n, _ in r["transitions"]]
    if kind == "along":
        assert 3 in numbers, r["transitions"]  # it followed the walker (ACC)
    else:
        assert (5, "close-range obstacle on the path") in r["transitions"], r["transitions"]
    assert 7 not in numbers  # never a re-plan around a person
