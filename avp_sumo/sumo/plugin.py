"""Plugin API for users' own TraCI / libsumo loops (in the spirit of SUMO's simpla).

Example::

    import libsumo as traci            # or: import traci (with sumo-gui)
    import avp_sumo

    traci.start(["sumo", "-c", "lot.sumocfg", "--step-length", "0.5"])
    avp = avp_sumo.attach(traci)       # registers a StepListener
    while traci.simulation.getMinExpectedNumber() > 0 and not avp.all_parked():
        traci.simulationStep()         # the plugin runs after every step
    print(avp.summary())
    traci.close()

From the call on, every AVP-tagged vehicle (``avp=true`` on it or its vType)
that departs is taken over; the user's loop and all other vehicles are left
alone. The plugin acts every Ts = 0.5 s of simulated time: with a SUMO step
length of 0.5 s at every step; with a shorter step length that divides 0.5 s
it acts every k-th step (and keeps its vehicles in place in between); any
other step length is refused with a clear error.
"""

from __future__ import annotations

from typing import Any

from avp_sumo.config import AvpConfig
from avp_sumo.infrastructure.netreader import Scenario, load_files, load_scenario
from avp_sumo.sumo.bridge import step_listener_base
from avp_sumo.sumo.orchestrator import Orchestrator


def _scenario_of(conn: Any) -> Scenario:
    opt = conn.simulation.getOption
    cfg = str(opt("configuration-file") or "")
    if cfg:
        return load_scenario(cfg)
    split = lambda s: [p for p in str(s).replace(" ", ",").split(",") if p]  # noqa: E731
    return load_files(opt("net-file"), split(opt("additional-files")), split(opt("route-files")))


class AvpHandle:
    """What :func:`attach` returns: live access to the controlled vehicles."""

    def __init__(self, conn: Any, orchestrator: Orchestrator, listener_id: int | None) -> None:
        self.conn = conn
        self.orchestrator = orchestrator
        self.listener_id = listener_id

    @property
    def agents(self) -> dict[str, Any]:
        """AVP id → :class:`avp_sumo.agent.AvpAgent` (state, plan, behaviour, metrics)."""
        return self.orchestrator.agents

    def modes(self) -> dict[str, str]:
        """Current FSM mode of each controlled AVP."""
        return {vid: ("parked" if a.parked else a.behaviour.mode.value) for vid, a in self.agents.items()}

    def phases(self) -> dict[str, str]:
        """Current mission phase of each controlled AVP (:class:`avp_sumo.mission.Phase` values)."""
        return {vid: a.phase.value for vid, a in self.agents.items()}

    def plans(self) -> dict[str, Any]:
        return {vid: a.plan for vid, a in self.agents.items()}

    def all_parked(self) -> bool:
        """True once every AVP of the scenario has been taken over and has parked (or was rejected)."""
        ids = set(self.orchestrator.scenario.avp_ids)
        done = {v for v, a in self.agents.items() if a.done} | set(self.orchestrator.failed)
        return bool(ids) and ids <= done

    def request_pickup(self, vehicle_id: str, at: float | None = None) -> None:
        """Summon ``vehicle_id`` at simulation time ``at`` (s; default now): it leaves its bay
        (once parked) and drives to the pick-up point. Raises KeyError for an unknown AVP id."""
        t = float(self.conn.simulation.getTime()) if at is None else float(at)
        self.orchestrator.agents[vehicle_id].request_pickup(t)

    def all_picked_up(self) -> bool:
        """True once every summoned AVP has reached its pick-up point (and there was one)."""
        asked = [a for a in self.agents.values() if a.pickup_at is not None]
        return bool(asked) and all(a.picked_up or a.status == "summon_failed" for a in asked)

    @property
    def events(self) -> list[dict[str, object]]:
        return self.orchestrator.events

    def summary(self) -> list[dict[str, object]]:
        """Per-AVP summaries (the ``avp`` list of ``summary.json``)."""
        return self.orchestrator.summaries()

    def detach(self) -> None:
        """Stop controlling (vehicles stay where they are)."""
        if self.listener_id is not None:
            self.conn.removeStepListener(self.listener_id)
            self.listener_id = None


def attach(conn: Any, config: AvpConfig | None = None, scenario: Scenario | None = None,
           register: bool = True) -> AvpHandle:
    """Attach avp_sumo to a running simulation on ``conn`` (libsumo, traci or a traci.Connection).

    ``scenario`` defaults to the files SUMO was started with. With
    ``register=False`` no StepListener is added: call
    ``handle.orchestrator.after_sumo_step()`` yourself after each step.
    """
    orch = Orchestrator(conn, scenario or _scenario_of(conn), config)
    lid = None
    if register:
        base = conn.StepListener if hasattr(conn, "StepListener") else step_listener_base()

        class _Listener(base):  # type: ignore[misc, valid-type]
            def step(self, t: float = 0.0) -> bool:
                orch.after_sumo_step()
                return True

        lid = conn.addStepListener(_Listener())
    return AvpHandle(conn, orch, lid)
