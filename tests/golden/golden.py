"""Golden runs: three scenarios whose summaries, events and telemetry were recorded before the
agent-core redesign (issue 14); the redesign must not change them.

    PYTHONPATH=. python tests/golden/golden.py record   # (re)write tests/golden/*.json

Cases: the paper scenario (default config; re-recorded for issue 16: background traffic from the
start, SUMO's cars yielding to manoeuvring AVPs, the reverse-speed floor), a generated 3 x 3 lot
with in-bay parking and summon of two AVPs, a generated 4 x 4 lot with five AVPs in background
traffic (in-bay parking, one summon, queues, re-plans and failed re-plans) and a 3 x 3 lot
whose bays are too narrow (every bay fails, back to the pick-up). The generated lots are
committed under ``tests/golden/lots/`` so that a change of the lot generator does not change the
golden runs. Only wall-clock figures are dropped (MPC and planning times, the tick cost split,
the real-time factor); everything else must be identical. Parking runs with
``ParkingConfig.perception = "ground_truth"``, the view it had before the redesign (the default
now is the sensor model's perception, a deliberate change). lot_multi's m0 ends on its way to
the pick-up: its ``bay`` is the bay it stood in (it was null then before; edited in the record, a
deliberate change).
Re-recorded for issue 13 (lot_summon, lot_multi, lot_narrow; the paper run is unchanged): the pick-up node is one where
the whole car stands inside the drivable area (it was the exit lane's end at a dead end, the nose 3.55 m past the net:
lot_summon's time_to_pickup_s 88.5/85.0 -> 75.0/71.5 s, distance 204 -> 172 m, sim 204.5 -> 191.0 s; lot_narrow's n0
returns to node 18 instead of 17), and parking manoeuvres stay inside the drivable area with the bay rows (lot_multi's
m1 parked at 74.5 s instead of 68.5 s, max_off_road_m 0.159 -> 0; m0 0.076 -> 0).
Re-recorded for the soak's dropout collisions (branch hsafe; every AVP ends as before, no collision, no new
failure): a track missed where it should be seen coasts whatever the health, the miss clock advances, a track taken
for a jump is reported for that step, and a car told to stop (v_des = 0) is never accelerated away from standstill
(design notes 9). paper: ego4 max_abs_accel 1.7458 -> 1.7526, max_speed 11.551 -> 11.559 km/h (a one-step phantom
of a jumped car). lot_summon: a1 max_abs_accel 1.691 -> 1.6917, max_speed 11.071 -> 11.073; a2 1.6674 -> 1.6675.
lot_multi: m1 saw the parked car p_pa_n1_0_n1_1_1 (missed while m0 parked beside it, taken for a jump) on its path
at 40.5 s, so its Stop behind m0 became a confirmed jam: 2 re-plans, parked at 100.5 s instead of 74.5 s (same bay),
max_speed 11.261 -> 10.14 km/h; m3 min_clearance 1.893 -> 2.006 m; m4 distance 22.973 -> 22.86 m; 861 -> 863 events.
lot_narrow: n0's jam 13.88 -> 13.86 m (x), n1 distance 51.513 -> 51.489 m.
Re-recorded for issue 16 (branch h16; throughput bench deadlock): a slow car on the path that faces the ego more
than ``parking_heading_max_deg`` (135 deg) is no parking leader. lot_narrow only: n0's stop at 34.0 s is reported as
"close-range obstacle on the path" instead of "parking leading vehicle" (the car ahead faces it); every time, pose,
event and figure else is identical (850 events). paper, lot_summon, lot_multi unchanged.
Re-recorded for issue 16 (branch h16y; the entry junction's collisions): an AVP whose link SUMO's junction logic ranks
below a foe link's (V2I ``yields``) enters Precedence there while it sees a vehicle on that foe link. paper only, ego4
only (ego1, ego2, ego3: events and telemetry identical; ego1 still ends in bay 3 after 2 re-plans): two new
Precedence episodes at links that give way (62.5-66.5 s, 113.0-117.5 s), parked at 136.5 s instead of 138.5 s
(time_to_park_s 83.5 -> 81.5, distance_m 152.326 -> 152.392, min_clearance_m 1.009 -> 1.007, max_speed_kmh 11.559 ->
11.753, max_abs_accel 1.7526 -> 1.6088, max_abs_steer_rate_deg_s 18.541 -> 17.712), 36 -> 42 events, and the speed
cap of bg_n1_2_n1_3.0 held for ego1 at 84.5 s 4.152 -> 4.33 m/s. lot_summon, lot_multi, lot_narrow unchanged.
Re-recorded for issue 16 (the 240/h proximity seed 1 collision): a vehicle standing with its front within
``yield_standing_m`` (3 m) of the junction on a foe link is a foe too. paper only, ego4 only: its Precedence at the
link that gives way ends at 118.5 s instead of 117.5 s; parked at the same time; max_abs_accel 1.6088 -> 1.5973,
max_abs_steer_rate_deg_s 17.712 -> 25.0 (the bound), max_speed_kmh 11.753 -> 11.735, distance_m 152.392 -> 152.353;
42 events as before. ego1-3 identical; lot_summon, lot_multi, lot_narrow unchanged.
"""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

# wall-clock fields: they differ from run to run
_DROP_SUMMARY = {"wall_time_s", "real_time_factor", "tick_cost_s",
                 # added after the recording (issue 15, honest runs; tests/integration/test_honest_runs.py)
                 "seeds", "interrupted", "rejected", "lost", "not_handled"}
_DROP_AVP = {"mpc_ms_median", "mpc_ms_p99"}
# fields added to summary.json after the recording (issue 15: faults, localisation, SUMO's collisions);
# their values in these fault-free runs are checked by tests/integration/test_faults.py
_NEW_AVP = {"collisions_between_instants", "sumo_collisions", "minimal_risk_stops", "perception_expected",
            "perception_missed", "localisation_error_max_m", "proximity_error_m",
            # issue 16: why an AVP is not done at the end (lot_multi's m0, on its way to the pick-up)
            "unfinished"}
_DROP_EVENT = {"plan_ms"}
# event kinds added after the recording (issue 15): SUMO's own collision reports, which the runner
# did not read before (docs/safety.md explains the one in lot_multi)
_NEW_EVENT_KINDS = {"sumo_collision"}
_DROP_COLUMN = "mpc_ms"


@dataclass(frozen=True)
class Case:
    name: str
    sumocfg: Path
    parking: bool
    end: float
    seed: int = 1


CASES = (
    Case("paper", ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg", parking=False, end=500.0),
    Case("lot_summon", HERE / "lots" / "lot_summon" / "lot.sumocfg", parking=True, end=400.0),
    Case("lot_multi", HERE / "lots" / "lot_multi" / "lot.sumocfg", parking=True, end=300.0),
    Case("lot_narrow", HERE / "lots" / "lot_narrow" / "lot.sumocfg", parking=True, end=300.0),
)


def config(case: Case):  # noqa: ANN201 - AvpConfig, imported lazily
    from avp_sumo.behaviour.config import BehaviourConfig
    from avp_sumo.behaviour.watchdog import WatchdogConfig
    from avp_sumo.config import AvpConfig, SimConfig
    from avp_sumo.infrastructure.admission import AdmissionConfig
    from avp_sumo.planning.parking_config import ParkingConfig

    # parking watched the ground truth before the redesign; it watches the sensor model's
    # perception by default since (ParkingConfig.perception): the golden runs keep the old view
    # the watchdog (issue 15) ends the re-plan loops of lot_multi and lot_narrow on purpose; the
    # golden runs record the behaviour before it (tests/integration/test_watchdog_sumo.py has it on)
    # issue 16 made SUMO's cars yield to manoeuvring AVPs and the reverse-speed floor the defaults and
    # re-recorded the paper case with them; the generated lots keep the behaviour they were recorded
    # with (no yielding, v_min only: tests/integration/test_traffic_yield.py covers the yielding)
    # admission at the drop-off (issue 16: in-bay AVPs wait while 4 are on their way) came after the
    # recording: off, every AVP is taken over when SUMO inserts it, as then
    c = AvpConfig()
    sim = SimConfig(seed=case.seed, end_time=case.end)
    mpc = c.mpc
    if case.name != "paper":
        sim = replace(sim, traffic_yield=False)
        mpc = replace(mpc, reverse_speed_margin=-1.0)
    return replace(c, sim=sim, mpc=mpc,
                   parking=ParkingConfig(enabled=case.parking, perception="ground_truth"),
                   behaviour=BehaviourConfig(watchdog=WatchdogConfig(enabled=False)),
                   admission=AdmissionConfig(max_active=0))


#: telemetry rows are stamped on SUMO's clock since issue 15 (row t = SUMO's FCD at t); the
#: golden runs were recorded with the model's (t + Ts): the digest restores that stamp
_CLOCK_SHIFT_S = 0.5


def _telemetry_digest(csv_path: Path) -> dict[str, object]:
    lines = csv_path.read_text(encoding="utf-8").splitlines()
    cols = lines[0].split(",")
    k = cols.index(_DROP_COLUMN)
    kt = cols.index("t")

    def cell(i: int, c: str, header: bool) -> str:
        return c if header or i != kt else f"{float(c) + _CLOCK_SHIFT_S:.6g}"

    rows = [",".join(cell(i, c, n == 0) for i, c in enumerate(line.split(",")) if i != k)
            for n, line in enumerate(lines)]
    return {"rows": len(rows) - 1, "sha256": hashlib.sha256("\n".join(rows).encode()).hexdigest()}


def run_case(case: Case, out: Path) -> dict[str, object]:
    """Run ``case`` in a fresh process; the comparable record (summary, events, telemetry digests)."""
    from avp_sumo.sumo.runner import run_isolated

    s = run_isolated(case.sumocfg, out, config(case), plots=False)
    s = {k: v for k, v in s.items() if k not in _DROP_SUMMARY}
    s["scenario"] = Path(str(s["scenario"])).relative_to(ROOT).as_posix()
    s["avp"] = [{k: v for k, v in a.items() if k not in _DROP_AVP | _NEW_AVP}
                for a in s["avp"]]  # type: ignore[union-attr]
    ev = [json.loads(line) for line in (out / "events.jsonl").read_text(encoding="utf-8").splitlines()]
    ev = [{k: v for k, v in e.items() if k not in _DROP_EVENT} for e in ev if e["event"] not in _NEW_EVENT_KINDS]
    tel = {p.parent.name: _telemetry_digest(p) for p in sorted(out.glob("*/telemetry.csv"))}
    return {"summary": s, "events": ev, "telemetry": tel}


def golden_path(case: Case) -> Path:
    return HERE / f"{case.name}.json"


def make_lots() -> None:
    """Generate the two lots once (committed; kept stable against changes of the generator)."""
    from avp_sumo.infrastructure.lotgen import AvpSpec, LotParams, make_lot
    from avp_sumo.testing.lots import with_pickups

    small = LotParams(aisles=3, cross_aisles=3, occupancy=0.6, seed=3, stop_junctions=("n1_0",))
    f = make_lot(small, HERE / "lots" / "lot_summon", "lot", avp=[AvpSpec("a1", 1.0), AvpSpec("a2", 12.0)])
    with_pickups(f.rou, {"a1": 90.0, "a2": 120.0})
    multi = LotParams(aisles=4, cross_aisles=4, occupancy=0.5, seed=11, arrivals_per_hour=120.0, duration=300.0)
    f = make_lot(multi, HERE / "lots" / "lot_multi", "lot", avp=[AvpSpec(f"m{i}", 2.0 + 4.0 * i) for i in range(5)])
    with_pickups(f.rou, {"m0": 120.0})
    # bays too narrow to park in: every assigned bay fails, the AVP returns to the pick-up
    narrow = LotParams(aisles=3, cross_aisles=3, occupancy=0.3, seed=3, bay_width=2.1)
    make_lot(narrow, HERE / "lots" / "lot_narrow", "lot", avp=[AvpSpec("n0", 1.0), AvpSpec("n1", 6.0)])


def main(argv: list[str]) -> int:
    import tempfile
    import time

    if argv[:1] == ["lots"]:
        make_lots()
        return 0
    if argv[:1] != ["record"]:
        print(__doc__)
        return 2
    names = set(argv[1:])
    for case in CASES:
        if names and case.name not in names:
            continue
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            rec = run_case(case, Path(d))
            golden_path(case).write_text(json.dumps(rec, indent=1, sort_keys=True) + "\n", encoding="utf-8")
            s = rec["summary"]
            print(f"{case.name}: {time.perf_counter() - t0:.1f} s wall, sim {s['sim_time_s']} s, "  # type: ignore[index]
                  f"complete={s['complete']}, {len(rec['events'])} events, "  # type: ignore[index]
                  + ", ".join(f"{a['id']}:{a.get('status')}" for a in s["avp"]))  # type: ignore[index]
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    raise SystemExit(main(sys.argv[1:]))
