"""What sumo-gui shows of each AVP (``[sim] draw_plans``; on by default with ``--gui``).

Each AVP's planned path (the Global Planner's route, or the parking / unparking manoeuvre while
it is driven) as a line, its target bay as a filled rectangle with a POI at its centre, and the
vehicle coloured by its FSM mode (or its parking phase). Updated whenever the path or the target
changes (every re-plan) and whenever the mode changes; erased once the AVP is handed back.
All SUMO calls go through :class:`~avp_sumo.sumo.bridge.SumoBridge` (polygons, POIs, setColor).
"""

from __future__ import annotations

import math

from avp_sumo.agent import AvpAgent
from avp_sumo.behaviour.fsm import Mode
from avp_sumo.mission import Phase
from avp_sumo.planning.path import Path
from avp_sumo.sumo.bridge import SumoBridge

RGBA = tuple[int, int, int, int]

#: vehicle colour per FSM mode while it drives
MODE_COLOURS: dict[Mode, RGBA] = {
    Mode.NOMINAL: (0, 200, 0, 255),
    Mode.ACC: (0, 120, 255, 255),
    Mode.STOP: (230, 0, 0, 255),
    Mode.PRECEDENCE: (255, 210, 0, 255),
    Mode.PATH_RECOMPUTATION: (200, 0, 200, 255),
    Mode.MINIMAL_RISK: (255, 120, 0, 255),
}
#: ... and per mission phase when it does not drive a route
PHASE_COLOURS: dict[Phase, RGBA] = {
    Phase.PARKING: (0, 220, 220, 255),
    Phase.UNPARKING: (0, 220, 220, 255),
    Phase.PARKED: (150, 150, 150, 255),
}
PATH_COLOUR: RGBA = (255, 0, 255, 255)
BAY_COLOUR: RGBA = (255, 0, 255, 90)
PATH_STEP_M = 1.0  # m between the drawn path's points


def path_id(vid: str) -> str:
    return f"avp.{vid}.path"


def bay_id(vid: str) -> str:
    return f"avp.{vid}.bay"


class PlanDrawer:
    """Keeps sumo-gui's picture of the AVPs in step with their plans and modes."""

    def __init__(self, bridge: SumoBridge) -> None:
        self.bridge = bridge
        self._path: dict[str, Path] = {}  # the path last drawn per AVP (compared by identity)
        self._bay: dict[str, tuple[str, float, float]] = {}
        self._colour: dict[str, RGBA] = {}
        self.updates: dict[str, int] = {}  # path redraws per AVP

    @staticmethod
    def current_path(ag: AvpAgent) -> Path:
        """The path the AVP follows now: its manoeuvre while it parks or leaves the bay, else its plan."""
        if ag.phase in (Phase.PARKING, Phase.UNPARKING) and ag.manoeuvre is not None:
            return ag.manoeuvre.path
        return ag.plan.path

    def update(self, vid: str, ag: AvpAgent) -> None:
        """Redraw what changed for ``vid`` (nothing when neither path, target nor mode did)."""
        path = self.current_path(ag)
        if self._path.get(vid) is not path:
            self._path[vid] = path
            n = max(2, int(path.length / PATH_STEP_M) + 1)
            idx = sorted({round(i * (len(path) - 1) / (n - 1)) for i in range(n)})
            self.bridge.draw_line(path_id(vid), path.x[idx], path.y[idx], PATH_COLOUR)
            self.updates[vid] = self.updates.get(vid, 0) + 1
        b = ag.plan.bay
        key = (b.id, b.x, b.y)
        if self._bay.get(vid) != key:
            self._bay[vid] = key
            c, s = math.cos(b.heading), math.sin(b.heading)
            hl, hw = 0.5 * b.length, 0.5 * b.width
            box = ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw))
            corners = [(b.x + u * c - v * s, b.y + u * s + v * c) for u, v in box]
            self.bridge.draw_area(bay_id(vid), corners, BAY_COLOUR)
            self.bridge.draw_point(bay_id(vid) + ".poi", b.x, b.y, PATH_COLOUR)
        colour = PHASE_COLOURS.get(ag.phase) or MODE_COLOURS.get(ag.behaviour.mode, MODE_COLOURS[Mode.NOMINAL])
        if self._colour.get(vid) != colour:
            self._colour[vid] = colour
            self.bridge.set_color(vid, colour)

    def erase(self, vid: str) -> None:
        """Remove the AVP's drawings (handed back, lost)."""
        self.bridge.erase(f"avp.{vid}.")
        self._path.pop(vid, None)
        self._bay.pop(vid, None)
