"""The parking manoeuvre's own-way check (``ParkingReference._own_way_blocked``): the car's footprint on its
present steering, not the plan's, against what stands near (throughput bench 240/h bay seed 9: a reverse leg
0.52 m off its curve crept into the parked car beside the bay while the plan's footprints stayed clear)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from avp_sumo.basetypes import VehicleConfig, VehicleState
from avp_sumo.behaviour.parking import OWN_WAY_EXTRA_M, ParkingReference, standing_near
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.planning.path import Path

VEH = VehicleConfig()


def _blocked(direction: float, state: VehicleState, objects: SimpleNamespace) -> bool:
    """The check as ParkingReference.reference calls it: on the vehicles standing near."""
    return _ref(direction)._own_way_blocked(state, standing_near(state, objects))


def _ref(direction: float) -> ParkingReference:
    r = ParkingReference.__new__(ParkingReference)
    n = 5
    seg = Path(np.linspace(0.0, -4.0 * direction, n), np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, direction),
               np.linspace(0.0, 4.0, n))
    r.tracker, r.vehicle, r.cfg, r.held = SimpleNamespace(segment=seg, index=0), VEH, ParkingConfig(), False
    return r


def _car_behind(gap: float) -> SimpleNamespace:
    """A 4.5 m car standing in line ``gap`` m behind the ego's rear bumper (ego rear axle at the origin, heading 0)."""
    x = -VEH.rear_overhang - gap - 2.25
    return SimpleNamespace(x=np.array([x]), y=np.array([0.0]), heading=np.array([0.0]), length=np.array([4.5]),
                           width=np.array([1.8]), speed=np.array([0.0]))


@pytest.mark.parametrize(("v", "gap", "blocked"), [(-0.5, 0.3, True), (-0.5, 1.2, False), (-1.0, 1.0, True),
                                                   (-1.0, 1.5, False)])
def test_reversing_towards_a_standing_car(v: float, gap: float, blocked: bool) -> None:
    # reach: max(|v|, 0.5) · 0.5 s + v²/2 + 0.2 m (0.575 m at 0.5 m/s, 1.2 m at 1 m/s)
    assert _blocked(-1.0, VehicleState(0.0, 0.0, 0.0, v), _car_behind(gap)) is blocked


def test_standing_it_looks_the_way_its_segment_goes() -> None:
    near = _car_behind(0.3)
    assert _blocked(-1.0, VehicleState(0.0, 0.0, 0.0, 0.0), near)  # about to reverse into it
    assert not _blocked(1.0, VehicleState(0.0, 0.0, 0.0, 0.0), near)  # about to drive away


def test_it_follows_the_present_steering_not_a_straight_line() -> None:
    """At full lock the rear swings round: a car where the arc's sweep ends is reached, and the same car is not
    on the straight way back (at 3 m/s the reach is 6.2 m: the arc turns 1 rad, 2.9 m off the straight line)."""
    v = -3.0
    st = VehicleState(0.0, 0.0, 0.0, v, VEH.max_steer)
    k = math.tan(VEH.max_steer) / VEH.wheelbase
    d = abs(v) * 0.5 + v * v / 2.0 + OWN_WAY_EXTRA_M
    th = -k * d  # the rear axle's heading after d m backwards on that arc
    x, y = math.sin(th) / k, -(math.cos(th) - 1.0) / k
    # a car overlapping the sweep's last footprint by 0.1 m behind its rear bumper, in the arc's heading
    c = VEH.rear_overhang + 2.25 - 0.1
    on_arc = SimpleNamespace(x=np.array([x - c * math.cos(th)]), y=np.array([y - c * math.sin(th)]),
                             heading=np.array([th]), length=np.array([4.5]), width=np.array([1.8]),
                             speed=np.array([0.0]))
    assert _blocked(-1.0, st, on_arc)
    assert not _blocked(-1.0, VehicleState(0.0, 0.0, 0.0, v, 0.0), on_arc)
