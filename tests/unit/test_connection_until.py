"""After a connection manoeuvre that ends with the car inside a junction, the AVP stays "off its lanes"
(corridor and manoeuvring placement) until its rear has left that junction (issue 15, soak collision
``small_noise_0.5_a480_o0.5_s5``: ego1 restarted inside n1_1 after a reverse connection, SUMO had it on the
right turn's junction lane, the corridor hold ended with the connection, and bg4 drove into it;
``tests/integration/test_traffic_yield.py`` has the SUMO side)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from avp_sumo.agent import AvpAgent
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.behaviour.fsm import Mode
from avp_sumo.config import AvpConfig
from avp_sumo.testing.lots import grid_message

# the drop-off west of junction (0, 1), the bay east of it: the plan crosses the junction straight
MSG, _ = grid_message(2, 3, bays=[((0, 1), (0, 2), 0.6, "pa:1")], drop=((0, 0), (0, 1), 0.05))


def _agent(connection_end: float) -> tuple[AvpAgent, float, float]:
    """An agent in Nominal whose plan has a connection ending ``connection_end`` m (rear axle) past the
    junction's entry; the junction's entry and exit arc lengths."""
    ag = AvpAgent(MSG, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)))
    (jc,) = ag.plan.junctions
    ag.plan = replace(ag.plan, connection_s=jc.s_entry + connection_end)
    ag.last_mode = Mode.NOMINAL
    return ag, jc.s_entry, jc.s_exit


def _at(ag: AvpAgent, s: float) -> tuple[bool, np.ndarray | None]:
    ag.behaviour.s_ego = s
    off = ag.off_lanes
    c = ag._corridor() if off else None
    return off, (None if c is None else c[0])


def test_a_connection_ending_in_a_junction_keeps_the_corridor_until_the_car_has_crossed() -> None:
    ag, s_in, s_out = _agent(2.0)  # rear axle 2 m into the junction box: the body is inside it
    veh = ag.cfg.vehicle
    cs = ag.plan.connection_s
    off, pts = _at(ag, cs + 0.5)  # past the connection's end, restarting in the junction
    assert off and pts is not None
    # the corridor reaches over the rest of the crossing, to where the rear bumper leaves the box
    p = ag.plan.path
    ex = float(np.interp(s_out, p.s, p.x))
    assert pts[:, 0].max() >= ex + veh.rear_to_front_bumper - 1.0
    off, _ = _at(ag, s_out + veh.rear_overhang - 0.1)
    assert off, "the rear is still in the junction"
    off, _ = _at(ag, s_out + veh.rear_overhang + 0.1)
    assert not off, "crossed: on its lanes again"


@pytest.mark.parametrize("end", [-8.0, -20.0])
def test_a_connection_ending_before_a_junction_ends_where_it_ends(end: float) -> None:
    """The front short of the junction (or far from it): nothing changes, on its lanes past the end."""
    ag, _, _ = _agent(end)
    cs = ag.plan.connection_s
    assert cs + ag.cfg.vehicle.rear_to_front_bumper <= ag.plan.junctions[0].s_entry
    assert _at(ag, cs - 0.5)[0]
    assert not _at(ag, cs + 0.1)[0]

