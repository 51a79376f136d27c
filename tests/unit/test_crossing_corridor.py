"""An AVP driving through a junction on its lanes announces the crossing to the simulator's traffic
(``AvpAgent._crossing_corridor``, ``StepResult.crossing``): the FSM yields only at a precedence node,
and SUMO's cars do not yield to an AVP whose link SUMO ranks below theirs (throughput bench 240/h:
four collisions at the lot's entry junction, a car leaving the lot turning left across the entering
AVP; ``tests/integration/test_traffic_yield.py`` has the SUMO side)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from avp_sumo.agent import CROSSING_ANNOUNCE_M, AvpAgent
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.config import AvpConfig
from avp_sumo.testing.lots import grid_message

# the drop-off west of junction (0, 1), the bay east of it: the plan crosses the junction straight
MSG, _ = grid_message(2, 3, bays=[((0, 1), (0, 2), 0.6, "pa:1")], drop=((0, 0), (0, 1), 0.05))


def _crossing(ag: AvpAgent, front_to_entry: float, v: float) -> np.ndarray | None:
    """The crossing corridor's points with the front bumper ``front_to_entry`` m before the junction's
    entry (negative: inside) at speed ``v`` (m/s)."""
    (jc,) = ag.behaviour.plan.junctions
    ag.behaviour.s_ego = jc.s_entry - front_to_entry - ag.cfg.vehicle.rear_to_front_bumper
    ag.state = replace(ag.state, v=v)
    c = ag._crossing_corridor()
    return None if c is None else c[0]


def test_the_crossing_is_announced_from_before_the_junction_until_the_rear_has_left() -> None:
    ag = AvpAgent(MSG, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)))
    (jc,) = ag.behaviour.plan.junctions
    veh, p = ag.cfg.vehicle, ag.behaviour.plan.path
    assert not jc.stop and jc.turn == "straight"  # no precedence manoeuvre here: the FSM drives through
    assert _crossing(ag, CROSSING_ANNOUNCE_M + 1.0, 2.78) is None  # far before it
    pts = _crossing(ag, CROSSING_ANNOUNCE_M - 1.0, 2.78)
    assert pts is not None
    # the whole crossing: from the front at the entry to the rear bumper out of the box
    x_in, x_out = (float(np.interp(s, p.s, p.x)) for s in (jc.s_entry, jc.s_exit))
    assert pts[:, 0].min() <= x_in - veh.length + 1.0 and pts[:, 0].max() >= x_out + veh.rear_to_front_bumper - 0.5
    assert _crossing(ag, 3.0, 0.0) is None  # standing before it: not crossing (yet)
    assert _crossing(ag, -2.0, 0.0) is not None  # standing inside it: in the way
    out = jc.s_exit - jc.s_entry + veh.length + 0.1  # rear bumper 0.1 m past the exit
    assert _crossing(ag, -out, 2.78) is None


def test_an_open_precedence_manoeuvre_is_not_announced(monkeypatch) -> None:
    """At a stop node or the across turn the FSM waits for the crossing area itself (Precedence); the
    crossing is announced once that manoeuvre is done."""
    ag = AvpAgent(MSG, replace(AvpConfig(), tracking=TrackingConfig(enabled=False)))
    monkeypatch.setattr(ag.behaviour, "precedence_open", lambda j: True)
    assert _crossing(ag, 2.0, 2.78) is None
    monkeypatch.setattr(ag.behaviour, "precedence_open", lambda j: False)
    assert _crossing(ag, 2.0, 2.78) is not None
