"""The reverse-speed floor of the MPC: an obstacle's repulsion cannot push a reverse run past v_des − margin."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.control import scenarios as S
from avp_sumo.control.config import MpcConfig, WeightTable
from avp_sumo.control.interface import Obstacle, VehicleState
from avp_sumo.control.mpc import build_controller
from avp_sumo.geometry import Pose

VEH = VehicleConfig()


def _reverse_with_a_car_at_the_nose(margin: float, solver: str) -> S.Trace:
    ctl = build_controller(VEH, replace(MpcConfig(), reverse_speed_margin=margin), solver)
    # reversing west along y = 0 (heading east, travel west); 4 m ahead of the nose a car drives
    # at it at 2 m/s (its predicted motion in the obstacle field pushes the ego backwards)
    nose = VEH.rear_to_front_bumper
    car = Obstacle(x=nose + 4.0 + 2.25, y=0.0, heading=math.pi, length=4.5, width=1.8, speed=2.0)
    sc = S.Scenario("reverse_pushed", S.straight_path(Pose(0, 0, 0), 30.0, direction=-1), VehicleState(0.0, 0.0, 0.0),
                    steps=24, obstacles=(car,), weights=WeightTable().jam_retro, v_des=-1.0)
    return S.run(ctl, sc, VEH, ctl.cfg.ts)


@pytest.mark.parametrize("solver", ["osqp", "ipopt"])
def test_reverse_floor_holds_the_papers_reverse_speed(solver: str) -> None:
    free = min(s.v for s in _reverse_with_a_car_at_the_nose(-1.0, solver).states)
    held = _reverse_with_a_car_at_the_nose(0.05, solver)
    v = [s.v for s in held.states]
    assert free < -1.08, free  # without the floor the repulsion pushes it faster than −1 m/s
    assert min(v) >= -1.05 - 1e-6, min(v)
    assert min(v) < -0.9  # and it does reverse at about −1 m/s
    assert not S.constraint_violations(held, VEH, MpcConfig().ts)
