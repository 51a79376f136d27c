"""The reverse-speed floor of the MPC: an obstacle's repulsion cannot push a reverse run past v_des − margin."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.control import scenarios as S
from avp_sumo.control.batch import BatchMpc
from avp_sumo.control.config import MpcConfig, WeightTable
from avp_sumo.control.interface import ControlResult, MpcReference, Obstacle, VehicleState
from avp_sumo.control.mpc import build_controller
from avp_sumo.geometry import Pose

VEH = VehicleConfig()


def _reverse_with_a_car_at_the_nose(margin: float, solver: str, wrap=None) -> S.Trace:  # noqa: ANN001
    ctl = build_controller(VEH, replace(MpcConfig(), reverse_speed_margin=margin), solver)
    # reversing west along y = 0 (heading east, travel west); 4 m ahead of the nose a car drives
    # at it at 2 m/s (its predicted motion in the obstacle field pushes the ego backwards)
    nose = VEH.rear_to_front_bumper
    car = Obstacle(x=nose + 4.0 + 2.25, y=0.0, heading=math.pi, length=4.5, width=1.8, speed=2.0)
    sc = S.Scenario("reverse_pushed", S.straight_path(Pose(0, 0, 0), 30.0, direction=-1), VehicleState(0.0, 0.0, 0.0),
                    steps=24, obstacles=(car,), weights=WeightTable().jam_retro, v_des=-1.0)
    return S.run(ctl if wrap is None else wrap(ctl), sc, VEH, ctl.cfg.ts)


@pytest.mark.parametrize("solver", ["osqp", "ipopt"])
def test_reverse_floor_holds_the_papers_reverse_speed(solver: str) -> None:
    free = min(s.v for s in _reverse_with_a_car_at_the_nose(-1.0, solver).states)
    held = _reverse_with_a_car_at_the_nose(0.05, solver)
    v = [s.v for s in held.states]
    assert free < -1.08, free  # without the floor the repulsion pushes it faster than −1 m/s
    assert min(v) >= -1.05 - 1e-6, min(v)
    assert min(v) < -0.9  # and it does reverse at about −1 m/s
    assert not S.constraint_violations(held, VEH, MpcConfig().ts)


class _Batched:
    """The batched tick's MPC step (``BatchMpc``) of one controller, with ``step(state, ref)``."""

    def __init__(self, ctl) -> None:  # noqa: ANN001
        self.ctl, self.batch, self.cfg = ctl, BatchMpc(), ctl.cfg

    def step(self, state: VehicleState, ref: MpcReference) -> ControlResult:
        return self.batch.step([self.ctl], [state], [ref])[0]


def test_the_batched_step_applies_the_reverse_floor_as_the_per_vehicle_step() -> None:
    """The orchestrator's default (batched) tick once solved without the floor: a reverse run pushed by a
    car at its nose went to −7 km/h in the busy paper scenario although ``reverse_speed_margin`` was set."""
    single = _reverse_with_a_car_at_the_nose(0.05, "osqp")
    batched = _reverse_with_a_car_at_the_nose(0.05, "osqp", wrap=_Batched)
    assert min(s.v for s in batched.states) >= -1.05 - 1e-6
    assert [(r.a, r.w_delta, r.status) for r in batched.results] == [(r.a, r.w_delta, r.status)
                                                                      for r in single.results]
