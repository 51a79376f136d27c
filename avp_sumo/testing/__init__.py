"""The SUMO-free test seam and the pytest plugin of avp_sumo.

* :class:`~avp_sumo.testing.agentworld.AgentWorld` — drives the real agents among scripted
  vehicles without SUMO (unit tests of the mission, the contract, parking);
* :mod:`avp_sumo.testing.world` — scripted vehicles, hand-built roads and the FSM-only loop;
* :mod:`avp_sumo.testing.lots` — hand-built V2I messages (grids of two-way roads);
* :mod:`avp_sumo.testing.summary` — the typed summary of a run (:class:`RunSummary`);
* :mod:`avp_sumo.testing.plugin` — the pytest plugin (entry point ``pytest11``): the fixture
  ``avp_run`` runs a scenario headless in a fresh process and returns its :class:`RunSummary`.

Imports are lazy: ``import avp_sumo.testing`` loads neither CasADi nor SUMO.
"""

from __future__ import annotations

from typing import Any

__all__ = ["AgentWorld", "AvpSummary", "RunSummary", "grid_message", "run_summary"]


def __getattr__(name: str) -> Any:
    if name == "AgentWorld":
        from avp_sumo.testing.agentworld import AgentWorld

        return AgentWorld
    if name == "grid_message":
        from avp_sumo.testing.lots import grid_message

        return grid_message
    if name in ("AvpSummary", "RunSummary", "run_summary"):
        from avp_sumo.testing import summary

        return getattr(summary, name)
    raise AttributeError(name)
