"""A parking manoeuvre told to stand (v_des = 0: held for something in its way, or presteering) stands,
whatever the controller does (issue 15, soak collision ``small_noise_0.1_a480_o0.5_s6``).

There, ego1's reverse segment was held for ego2 standing in the aisle behind it (the tracker's
``_path_blocked``), but the held reference is only v_des = 0 with no target: the MPC let the car creep on
backwards at -0.07 m/s for 14 s, 1 m into ego2. The agent now clips a standing manoeuvre's acceleration
as the FSM's hold and brake do (docs/behaviour.md, design notes 8 and 9). The SUMO-free agent world runs
the real agent; its controller is wrapped to push the car on along the segment whenever v_des = 0 (what
the MPC did), so the test does not depend on when the MPC happens to creep.
"""

from __future__ import annotations

import math
from dataclasses import replace

from avp_sumo.agent import HOLD_SLACK
from avp_sumo.behaviour.config import TrackingConfig
from avp_sumo.config import AvpConfig
from avp_sumo.mission import Phase
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.testing.agentworld import AgentWorld
from avp_sumo.testing.lots import grid_message
from avp_sumo.testing.world import Mover

BAYS = [((0, 0), (0, 1), 0.6, "pa:0"), ((0, 1), (0, 2), 0.5, "pa:1")]
MSG, _ = grid_message(2, 3, bays=BAYS, drop=((0, 0), (0, 1), 0.05))
CREEP = 0.4  # m/s² the misbehaving controller accelerates along the segment while v_des = 0
STILL = 0.01  # m/s: standing


def _creeping(ag, log: list, held: list) -> None:  # noqa: ANN001 - the agent, (v_des, x, y, v) before each step
    real = ag.controller.step

    def step(state, ref):  # noqa: ANN001, ANN202
        res = real(state, ref)
        log.append((ref.v_des, state.x, state.y, state.v))
        held.append(ag.tracker is not None and ag.tracker.held)
        if ref.v_des == 0.0 and ag.phase is Phase.PARKING:
            return replace(res, a=float(ref.path.direction[-1]) * CREEP)
        return res

    ag.controller.step = step


def test_a_held_or_presteering_manoeuvre_stands_whatever_the_controller_does() -> None:
    cfg = replace(AvpConfig(), parking=ParkingConfig(enabled=True), tracking=TrackingConfig(enabled=False))
    w = AgentWorld([MSG], cfg)
    ag = w.agents["ego"]
    w.run(100.0, until=lambda w: w.agents["ego"].phase is Phase.PARKING)
    log: list[tuple[float, float, float, float]] = []
    held: list[bool] = []
    _creeping(ag, log, held)
    # on the reverse run into pa:0 (a forward run, then backwards into the bay), a car arrives and stands
    # in the bay's mouth behind the reversing AVP, as ego2 stood behind ego1
    w.run(w.t + 30.0, until=lambda w: (tr := w.agents["ego"].tracker) is not None and tr.tracker.k == 1
          and w.agents["ego"].state.v < -0.9)
    s = ag.state
    back = 2.5 + cfg.vehicle.rear_overhang + 2.25  # m from the rear axle to the blocker's centre
    at = (s.x - back * math.cos(s.theta), s.y - back * math.sin(s.theta))
    w.actors.append(Mover("blocker", [(at[0] + 300.0, at[1] + 300.0), at], speed=1e4, t_start=w.t - 0.5))
    w.run(w.t + 20.0)
    assert sum(held) > 10, "the blocker held the manoeuvre"
    assert w.safety["ego"].collisions == 0
    # every stretch of v_des = 0 once the car stands (the clip anchors below v_stopped and brakes within the
    # jerk bound: measured from where it has come to rest): it stays within HOLD_SLACK of where it stood
    anchor = None
    worst = 0.0
    held_steps = 0
    for (v_des, x, y, v), nxt in zip(log, log[1:] + [(None, ag.state.x, ag.state.y, ag.state.v)], strict=True):
        if v_des != 0.0:
            anchor = None
            continue
        if anchor is None and abs(v) < STILL:
            anchor = (x, y)
        if anchor is not None:
            held_steps += 1
            worst = max(worst, math.hypot(nxt[1] - anchor[0], nxt[2] - anchor[1]))
    assert held_steps > 10, "the manoeuvre stood (presteering and held) for a while"
    assert worst <= HOLD_SLACK + 1e-6, f"rolled {worst:.3f} m while told to stand"
