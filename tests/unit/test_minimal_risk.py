"""The minimal-risk stop (FSM rows 9 and 10, issue 15) on the SUMO-free test world."""

from __future__ import annotations

import math

import numpy as np

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig, TrackingConfig
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.behaviour.sensing import SensorModel
from avp_sumo.behaviour.testworld import LANE, Parked, TestWorld, junction_scenario, make_plan, run, straight
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.testing.world import ScriptedDriver

VEH = VehicleConfig()
W = WeightTable()
LANE_Y = -0.5 * LANE
ALL = ("long_radar", "short_radar", "camera", "surround")


def scene() -> TestWorld:
    """A car standing in the lane 45 m ahead, parked cars along the aisle on both sides."""
    bays = [Parked(f"p{i}{s}", 6.0 + 2.6 * i, s * 6.0, math.pi / 2, parked=True) for i in range(20) for s in (-1, 1)]
    return TestWorld([Parked("jam", 45.0, LANE_Y, 0.0), *bays])


TRACK = TrackingConfig()


def logic(sensors: SensorConfig, tracking: TrackingConfig | None = TRACK) -> BehaviourLogic:
    return BehaviourLogic(BehaviourConfig(), sensors, VEH, W, tracking=tracking)


def gap_to_jam(states: list[VehicleState]) -> float:
    return min(45.0 - 2.25 - (s.x + VEH.rear_to_front_bumper) for s in states)


def test_healthy_sensors_decide_exactly_as_without_tracking() -> None:
    plan = make_plan(straight(0.0, LANE_Y, 0.0, 120.0))
    a = run(logic(SensorConfig(), None), scene(), plan, VehicleState(0.0, LANE_Y, 0.0), 40.0)
    b = run(logic(SensorConfig()), scene(), plan, VehicleState(0.0, LANE_Y, 0.0), 40.0)
    assert [(d.mode, d.v_des, d.target) for d in a.decisions] == [(d.mode, d.v_des, d.target) for d in b.decisions]
    assert Mode.MINIMAL_RISK not in {d.mode for d in b.decisions}


def test_dropout_and_blind_sensors_stop_short_of_the_jam() -> None:
    plan = make_plan(straight(0.0, LANE_Y, 0.0, 120.0))
    for sensors in (SensorConfig(dropout=0.99, seed=2), SensorConfig(blind=ALL)):
        # without tracking the ego drives into the car it cannot see
        raw = run(logic(sensors, None), scene(), plan, VehicleState(0.0, LANE_Y, 0.0), 60.0)
        assert gap_to_jam(raw.states) < 0.0
        bl = logic(sensors)
        tr = run(bl, scene(), plan, VehicleState(0.0, LANE_Y, 0.0), 60.0)
        assert gap_to_jam(tr.states) > 1.0
        stops = [r for r in bl.transitions if r.dst is Mode.MINIMAL_RISK]
        assert stops and stops[0].number == 9 and stops[0].reason
        assert all(d.v_des == 0.0 for d in tr.decisions if d.mode is Mode.MINIMAL_RISK)
        assert abs(tr.states[-1].v) < 0.05


def test_resumes_when_perception_is_healthy_again_and_brakes_comfortably() -> None:
    plan = make_plan(straight(0.0, LANE_Y, 0.0, 200.0))
    world = scene()
    bl = logic(SensorConfig())
    bl.set_plan(plan, 0.0)
    drv = ScriptedDriver(VEH)
    drv.reset(plan.path, VehicleState(0.0, LANE_Y, 0.0))
    ego = VehicleState(0.0, LANE_Y, 0.0)
    modes, speeds = [], []
    for k in range(80):
        t = 0.5 * k
        if k == 16:  # at 8 s every sensor goes blind (the tracker sees its returns stop)
            bl.sensor_model = SensorModel(SensorConfig(blind=ALL), VEH)
        if k == 40:  # at 20 s they work again
            bl.sensor_model = SensorModel(SensorConfig(), VEH)
        d = bl.step(t, ego, world.snapshot(t))
        modes.append(d.mode)
        speeds.append(ego.v)
        ego = drv.advance(ego, d, 0.5)
    assert Mode.MINIMAL_RISK not in modes[:16]
    assert Mode.MINIMAL_RISK in modes[16:24]
    k0 = modes.index(Mode.MINIMAL_RISK)
    assert all(m is Mode.MINIMAL_RISK for m in modes[k0:40])
    assert min(abs(v) for v in speeds[k0:40]) < 0.05  # it came to a stop
    assert np.all(np.diff(speeds[k0:40]) <= 1e-9)  # braking only
    back = [r for r in bl.transitions if r.src is Mode.MINIMAL_RISK]
    assert back and back[0].number == 10 and back[0].dst is modes[k0 - 1]
    assert 40 * 0.5 + bl.tracking.resume_time - 1e-9 <= back[0].t <= 40 * 0.5 + bl.tracking.resume_time + 1.0


def _precedence_run(replan_in: Mode) -> tuple[BehaviourLogic, list[Mode]]:
    """A mandatory stop junction; a localisation fault (row 9) once the ego is in Precedence; a new plan
    (the watchdog's re-plan from where the car stands, same route) adopted while in ``replan_in``; then the
    fault clears. Returns the logic and the mode of every step."""
    sc = junction_scenario("straight", stop=True)
    bl = logic(SensorConfig(), tracking=None)  # the fault comes from the localiser (agent), not the tracker
    bl.set_plan(sc.plan, 0.0)
    drv = ScriptedDriver(VEH)
    ego = VehicleState(-40.0, LANE_Y, 0.0, 2.5)
    drv.reset(sc.plan.path, ego)
    world = TestWorld([])
    modes: list[Mode] = []
    replanned = False
    for k in range(120):
        t = 0.5 * k
        if bl.mode is Mode.PRECEDENCE and bl.localisation_fault is None and not replanned:
            bl.localisation_fault = "localisation uncertain: position sigma 0.90 m"
        if bl.mode is replan_in and bl.localisation_fault is not None and not replanned:
            bl.set_plan(sc.plan, t)
            replanned = True
            bl.localisation_fault = None
        d = bl.step(t, ego, world.snapshot(t))
        modes.append(d.mode)
        ego = drv.advance(ego, d, 0.5)
    assert replanned
    return bl, modes


def test_a_new_plan_during_a_minimal_risk_stop_from_precedence_resumes_in_nominal() -> None:
    """The precedence manoeuvre belongs to the plan it was entered on: a new plan adopted during the
    minimal-risk stop drops it, row 10 returns to Nominal and row 2 enters Precedence again on the new
    plan (the mandatory stop is made again), never Precedence without its junction."""
    bl, modes = _precedence_run(Mode.MINIMAL_RISK)
    seq = [(r.src, r.dst, r.number) for r in bl.transitions]
    assert seq == [(Mode.NOMINAL, Mode.PRECEDENCE, 2), (Mode.PRECEDENCE, Mode.MINIMAL_RISK, 9),
                   (Mode.MINIMAL_RISK, Mode.NOMINAL, 10), (Mode.NOMINAL, Mode.PRECEDENCE, 2),
                   (Mode.PRECEDENCE, Mode.NOMINAL, 1)]
    assert modes[-1] is Mode.NOMINAL


def test_a_new_plan_in_precedence_leaves_precedence() -> None:
    """Adopted directly in Precedence (no fault), a new plan ends the old route's precedence manoeuvre
    (recorded as transition 1 with its own reason); row 2 enters it again on the new plan."""
    bl, modes = _precedence_run(Mode.PRECEDENCE)
    seq = [(r.number, r.reason) for r in bl.transitions]
    assert seq == [(2, "next route node is a precedence node"),
                   (1, "new plan: the precedence manoeuvre is taken up on it again"),
                   (2, "next route node is a precedence node"), (1, "no further detection in the crossing area")]
    assert modes[-1] is Mode.NOMINAL
