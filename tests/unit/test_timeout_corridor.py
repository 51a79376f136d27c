"""An AVP whose parking manoeuvre timed out stays where it stopped, maybe across a lane, for good: its
footprint stays a corridor that SUMO's cars are held before (throughput bench 240/h bay seed 7 on the
yields' branch: avp012 timed out across the entry row and 8 SUMO cars drove into it). A car parked in its
bay (or placed at the proximity pose) announces nothing."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from avp_sumo.agent import AvpAgent
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.config import AvpConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.testing.lots import grid_message

MSG, _ = grid_message(2, 3, bays=[((0, 1), (0, 2), 0.6, "pa:1")], drop=((0, 0), (0, 1), 0.05))


@pytest.mark.parametrize("how", ["manoeuvre_timeout", "bay"])
def test_a_timed_out_manoeuvre_keeps_the_footprint_as_corridor(how: str) -> None:
    ag = AvpAgent(MSG, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)))
    ag.state = VehicleState(10.0, 5.0, math.radians(140.0), 0.0)
    ag._park(100.0, "test", how=how)
    c = ag._corridor()
    if how == "bay":
        assert c is None
        return
    assert c is not None
    pts, hw = c
    veh = ag.cfg.vehicle
    u = np.array([math.cos(ag.state.theta), math.sin(ag.state.theta)])
    along = (pts - np.array([ag.state.x, ag.state.y])) @ u
    assert along.min() == pytest.approx(-veh.rear_overhang) and along.max() == pytest.approx(veh.rear_to_front_bumper)
    assert hw >= 0.5 * veh.width
