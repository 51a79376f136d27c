"""A link that gives way (V2I ``yields``, SUMO's junction logic): Precedence at a straight crossing whose
link SUMO ranks below a foe's, only while the ego's sensors see a vehicle on that foe link.

The junction of :func:`junction_scenario` (box ±LANE at the origin); the ego drives straight east. Its
link's foe is the northbound lane x = +LANE/2 (a car from the south that has the right of way), given
as the V2I foe line: 40 m of approach, then through the box.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from avp_sumo.behaviour.config import BehaviourConfig, SensorConfig
from avp_sumo.behaviour.detections import Detector
from avp_sumo.behaviour.fsm import BehaviourLogic, Mode
from avp_sumo.behaviour.sensing import Perception
from avp_sumo.behaviour.testworld import LANE, Mover, TestWorld, junction_scenario, run
from avp_sumo.config import VehicleConfig
from avp_sumo.control.config import WeightTable
from avp_sumo.control.interface import VehicleState
from avp_sumo.metrics import clearances, footprint

VEH = VehicleConfig()
LANE_Y = -0.5 * LANE
FOE_X = 0.5 * LANE  # the northbound lane
FOE_LINE = np.array([[FOE_X, -LANE - 40.0], [FOE_X, -LANE], [FOE_X, LANE]])
START = VehicleState(-40.0, LANE_Y, 0.0, 2.5)


def _scenario(foes: bool = True):
    sc = junction_scenario("straight")
    jc = sc.plan.junctions[0]
    if foes:
        jc = replace(jc, foes=(FOE_LINE,), foe_box=(40.0,))
    return sc, replace(sc.plan, junctions=(jc,))


def _logic() -> BehaviourLogic:
    return BehaviourLogic(BehaviourConfig(), SensorConfig(), VEH, WeightTable())


def _northbound(t_start: float = 0.0, y0: float = -60.0) -> Mover:
    return Mover("F", np.array([[FOE_X, y0], [FOE_X, 80.0]]), 4.0, t_start=t_start, vanish=True)


def _min_clearance(tr, foe: Mover) -> float:
    out = np.inf
    for t, s in zip(tr.t, tr.states, strict=True):
        st = foe.state(t)
        if st is None:
            continue
        x, y, h, _ = st
        d = clearances(footprint(s.x, s.y, s.theta, VEH), np.array([x]), np.array([y]), np.array([h]),
                       np.array([foe.length]), np.array([foe.width]))[0]
        out = min(out, float(d))
    return out


def test_the_ego_gives_way_to_a_car_on_a_foe_link_then_drives_on() -> None:
    sc, plan = _scenario()
    bl = _logic()
    foe = _northbound()
    tr = run(bl, TestWorld([foe]), plan, START, 45.0)
    nums = [r.number for r in bl.transitions]
    assert nums[:2] == [2, 1], bl.transitions
    assert bl.transitions[0].reason == "next route node is a precedence node (its link gives way)"
    prec = [d for d in tr.decisions if d.mode is Mode.PRECEDENCE]
    assert all(d.precedence_type == 2 for d in prec)
    assert any(d.detections.foes == ("F",) for d in prec)
    t = np.array(tr.t)
    t1 = bl.transitions[1].t
    front = np.array([s.x for s in tr.states]) + VEH.rear_to_front_bumper
    assert np.all(front[t < t1] < -sc.half + 0.05), "waited outside the box"
    assert foe.state(t1) is None or foe.state(t1)[1] > LANE, "released only once the car had left the box"
    assert _min_clearance(tr, foe) > 1.0
    assert tr.decisions[-1].mode is Mode.NOMINAL and front[-1] > sc.half


def test_without_a_car_on_a_foe_link_the_ego_does_not_slow_down() -> None:
    """No change where nobody has the right of way: the same run as on a link without foes."""
    _, plan = _scenario()
    _, plain = _scenario(foes=False)
    far = _northbound(y0=-200.0)  # arrives long after the ego has crossed (beyond yield_time_gap)
    runs = []
    for p, world in ((plan, TestWorld([])), (plan, TestWorld([far])), (plain, TestWorld([]))):
        bl = _logic()
        tr = run(bl, world, p, START, 30.0)
        assert bl.transitions == (), bl.transitions
        runs.append([(s.x, s.y, s.v) for s in tr.states])
    assert runs[0] == runs[1] == runs[2]


def _perceive(x: float, y: float, heading: float, speed: float, parked: bool = False) -> Perception:
    return Perception(0.0, START, np.zeros(1, dtype=int), ("F",), np.array([x]), np.array([y]), np.array([heading]),
                      np.array([4.5]), np.array([1.8]), np.array([speed]), np.array([parked]),
                      np.ones(1, dtype=np.uint8))


def test_foe_detection_rules() -> None:
    """On a foe line: inside the box (moving or standing), reaching it within yield_time_gap, or standing
    within yield_standing_m before it; not when standing further back, parked, driving the other way, or off
    the line."""
    _, plan = _scenario()
    det = Detector(BehaviourConfig(), VEH, LANE)
    n = np.pi / 2

    def foes(*args: object, **kw: object) -> tuple[str, ...]:
        return det._foes(_perceive(*args, **kw), plan.junctions[0], np.zeros(1, dtype=bool))  # type: ignore[arg-type]

    gap = BehaviourConfig().yield_time_gap
    assert foes(FOE_X, -LANE - 2.25 - 4.0 * gap + 1.0, n, 4.0) == ("F",)  # arrives within the gap
    assert foes(FOE_X, -LANE - 2.25 - 4.0 * gap - 1.0, n, 4.0) == ()  # later
    stand = BehaviourConfig().yield_standing_m
    assert foes(FOE_X, -LANE - 3.0, n, 0.0) == ("F",)  # standing at the head of the foe link (front 0.75 m before)
    assert foes(FOE_X, -LANE - 2.25 - stand - 1.0, n, 0.0) == ()  # standing further back (a queue's)
    assert foes(FOE_X, 0.0, n, 0.0) == ("F",)  # standing inside on the foe link
    assert foes(FOE_X, -10.0, n, 4.0, parked=True) == ()
    assert foes(FOE_X, -10.0, -n, 4.0) == ()  # the other way
    assert foes(FOE_X + 3.0, -10.0, n, 4.0) == ()  # off the line
