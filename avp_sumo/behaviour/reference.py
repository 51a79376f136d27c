"""The one protocol of the behaviour layer's outputs: where the MPC reference of a step comes from.

Two sources implement it: the behavioural FSM while the vehicle drives on its lanes
(:class:`~avp_sumo.behaviour.fsm.BehaviourLogic`) and the parking behaviour while it manoeuvres
into or out of a bay (:class:`~avp_sumo.behaviour.parking.ParkingReference`). Both decide from
what the vehicle perceives (the sensor model's :class:`~avp_sumo.behaviour.sensing.Perception`),
never from the ground-truth snapshot, and both are pure Python (no SUMO).

A new source (another mode of operation, a learned policy, …) implements :meth:`reference`
and is picked by the agent's handler of the mission phase it serves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

if TYPE_CHECKING:
    from avp_sumo.basetypes import VehicleState
    from avp_sumo.behaviour.sensing import Perception
    from avp_sumo.control.interface import MpcReference


@runtime_checkable
class ReferenceSource(Protocol):
    """Gives the MPC reference for one control step."""

    def reference(self, t: float, state: VehicleState, perception: Perception) -> MpcReference:
        """The reference at time ``t`` (s) for the ego ``state`` (rear axle, internal frame) and
        what the ego perceives."""
        ...
