"""The V2I drop-off message: the only information the ego receives (paper section II).

This module holds the data model only and imports no SUMO code; the message
is *built* from a SUMO scenario by :mod:`avp_sumo.infrastructure.netreader`.

Contents, as in the paper's minimal list:

* lane width and bay dimensions;
* position and orientation of the bays assigned to the vehicle;
* the waypoint map: nodes with position and heading (lane starts and ends at
  junctions, bay access points on the aisles, the drop-off);
* the waypoints associated with 4-way intersections;
* a mandatory-stop flag per node (set on the junction-entry node before a
  stop line);
* and, for the left-turn penalty of eq. (1), which waypoints lie on the
  external perimeter.

Additions to the paper's list (the infrastructure knows its own lanes; see
docs/global_planner.md, "Any SUMO lot"):

* ``Waypoint.successors``: the waypoints a car may drive to next, as SUMO
  connects them (along the lane, through a junction along SUMO's internal
  lane, or a permitted lane change). When any waypoint has successors, the
  graph takes its arcs from them instead of the paper's geometric criterion.
* ``Waypoint.internal``: the waypoint samples a junction's internal lane;
  such nodes are never route nodes, they give a turn its SUMO shape.
* ``Waypoint.turnarounds``: those of a lane end's successors that begin one of
  SUMO's turnaround connections (direction ``t``; ``T`` in a left-hand net): the graph makes each a U-turn
  arc, a multi-point turn inside the drivable area, or lists it as infeasible.
* ``lefthand``: the net drives on the left (the turn that crosses oncoming
  traffic, and so carries the eq.-(1) penalty, is the right turn).
* ``drivable``: the drivable area as polygons, each a shell followed by its
  holes (rings of (x, y) in m): the lanes the vehicle may use and the junction
  shapes. Empty: unknown (the planner then keeps to the lane bands).
* ``yields``: the junction links SUMO ranks below some of their foes (the
  junction's request matrix): per link (entry node, exit node) the centre
  lines of the foe links it must yield to, each its approach lane's last
  metres and its internal lane, in driving direction (:class:`Yield`,
  :class:`FoeLine`). The
  paper's precedence nodes are the stop nodes and the left turn; a straight
  link that must give way to a car turning left out of the lot is one too.

All coordinates are in the internal frame (m, x east, y north, heading in rad
CCW from east).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from avp_sumo.errors import ScenarioError
from avp_sumo.geometry import Pose


@dataclass(frozen=True, slots=True)
class Waypoint:
    """A node of the waypoint map: position (m), heading (rad) and the paper's flags."""

    id: int
    x: float
    y: float
    heading: float
    stop: bool = False  # mandatory stop before the junction this node leads into
    perimeter: bool = False  # lies on the lot's external perimeter road
    successors: tuple[int, ...] = ()  # waypoints reachable next as SUMO connects them (addition)
    internal: bool = False  # samples a junction's internal lane: shape only, never a route node (addition)
    turnarounds: tuple[int, ...] = ()  # the successors that begin a turnaround (U-turn) connection (addition)

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.heading)


@dataclass(frozen=True, slots=True)
class Yield:
    """A junction link the AVP may drive only after its foes with right of way (addition).

    ``entry``: the waypoint at the end of the lane before the junction; ``exit``: the first
    waypoint of the lane after it (the link is the junction crossing ``entry`` → ``exit``);
    ``foes``: indices into the message's ``foe_lines`` of the ways onto the foe links SUMO ranks
    above this one.
    """

    entry: int
    exit: int
    foes: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class FoeLine:
    """A way onto a foe link (addition): its centre line (m, internal frame) in driving direction,
    from up to ``netreader.YIELD_APPROACH_M`` before the junction through the link's internal lane;
    ``box``: the arc length (m) along it where it enters the junction (before: approaching, after:
    inside)."""

    points: tuple[tuple[float, float], ...]
    box: float


@dataclass(frozen=True, slots=True)
class Bay:
    """An assigned parking bay.

    ``x``, ``y``: centre of the bay rectangle (m); ``heading``: the heading of a
    car parked nose-in, i.e. pointing from the aisle into the bay (rad);
    ``width`` across, ``length`` along ``heading`` (m). ``access_node`` is the
    id of the waypoint on the adjacent aisle lane from which the bay is entered
    (the parking proximity point). ``id`` is ``"parkingAreaId:spaceIndex"``.
    ``parking``: how to enter it, ``"forward"``, ``"reverse"`` or ``"auto"``; ``""`` (default)
    leaves the choice to the vehicle's ParkingConfig.mode.
    """

    id: str
    x: float
    y: float
    heading: float
    width: float
    length: float
    access_node: int
    parking: str = ""

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.heading)


@dataclass(frozen=True)
class V2IMessage:
    """Everything the infrastructure hands to one AVP vehicle at the drop-off.

    Long class: the message's fields, validation and JSON (de)serialisation stay together so that the format has one
    definition.
    """

    vehicle_id: str
    lane_width: float
    bay_width: float
    bay_length: float
    waypoints: tuple[Waypoint, ...]
    four_way: tuple[int, ...]  # ids of waypoints that belong to 4-way intersections
    bays: tuple[Bay, ...]  # the assigned bays, in the infrastructure's order
    drop_off_node: int  # the waypoint where the vehicle is handed over
    pickup_node: int = -1  # the waypoint where it is handed back when summoned; -1: the vehicle chooses
    lefthand: bool = False  # left-hand traffic (addition)
    drivable: tuple[tuple[tuple[tuple[float, float], ...], ...], ...] = ()  # polygons: shell, holes (addition)
    # the lot's valet cycle (addition; the scenario's avp.parking param): "bay" = drive into the bay,
    # "proximity" = stop at the parking proximity pose (the paper), "" = the vehicle's ParkingConfig decides
    parking: str = ""
    yields: tuple[Yield, ...] = ()  # links that give way to foes with right of way (addition)
    foe_lines: tuple[FoeLine, ...] = ()  # the ways onto those foes, shared by the yields (addition)

    def __post_init__(self) -> None:
        n = len(self.waypoints)
        for name in ("lane_width", "bay_width", "bay_length"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ScenarioError(f"V2I message: {name} must be a positive number (m), got {v!r}")
        for i, w in enumerate(self.waypoints):
            if w.id != i:
                raise ScenarioError(f"V2I message: waypoint at index {i} has id {w.id}")
            if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (w.x, w.y, w.heading)):
                raise ScenarioError(f"V2I message: waypoint {i} has a non-finite position or heading")
            for k in w.successors:
                if not 0 <= k < n or k == i:
                    raise ScenarioError(f"V2I message: waypoint {i} names invalid successor {k}")
            if not set(w.turnarounds) <= set(w.successors):
                raise ScenarioError(f"V2I message: waypoint {i} names a turnaround that is not a successor")
        for poly in self.drivable:
            if not poly or any(len(ring) < 3 for ring in poly):
                raise ScenarioError("V2I message: a drivable polygon has a ring with fewer than 3 points")
        for y in self.yields:
            if not (0 <= y.entry < n and 0 <= y.exit < n):
                raise ScenarioError(f"V2I message: a yield link names unknown waypoints {y.entry} -> {y.exit}")
            if not all(0 <= k < len(self.foe_lines) for k in y.foes):
                raise ScenarioError(f"V2I message: yield link {y.entry} -> {y.exit} names an unknown foe line")
        if any(len(f.points) < 2 for f in self.foe_lines):
            raise ScenarioError("V2I message: a foe line has fewer than 2 points")
        for i in self.four_way:
            if not 0 <= i < n:
                raise ScenarioError(f"V2I message: 4-way list names unknown waypoint {i}")
        seen: set[str] = set()
        for b in self.bays:
            if not 0 <= b.access_node < n:
                raise ScenarioError(f"V2I message: bay {b.id} names unknown access node {b.access_node}")
            if b.id in seen:
                raise ScenarioError(f"V2I message: bay {b.id} is listed twice")
            seen.add(b.id)
            if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (b.x, b.y, b.heading)) \
                    or not (b.width > 0 and b.length > 0):
                raise ScenarioError(f"V2I message: bay {b.id} has a non-finite pose or a non-positive size")
        if not 0 <= self.drop_off_node < n:
            raise ScenarioError(f"V2I message: unknown drop-off node {self.drop_off_node}")
        if not -1 <= self.pickup_node < n:
            raise ScenarioError(f"V2I message: unknown pick-up node {self.pickup_node}")
        if not self.bays:
            raise ScenarioError(f"V2I message for vehicle {self.vehicle_id!r} has no assigned bay")
        if self.parking not in ("", "bay", "proximity"):
            raise ScenarioError(f"V2I message: parking must be 'bay', 'proximity' or '', got {self.parking!r}")

    @property
    def drop_off(self) -> Pose:
        return self.waypoints[self.drop_off_node].pose

    def bay(self, bay_id: str) -> Bay:
        for b in self.bays:
            if b.id == bay_id:
                return b
        raise KeyError(bay_id)

    # -- serialisation -------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["waypoints"] = [asdict(w) for w in self.waypoints]
        d["bays"] = [asdict(b) for b in self.bays]
        for w in d["waypoints"]:
            w["successors"] = list(w["successors"])
            if w["turnarounds"]:
                w["turnarounds"] = list(w["turnarounds"])
            else:  # omitted when empty: a message without turnarounds reads as before
                del w["turnarounds"]
        d["four_way"] = list(self.four_way)
        d["drivable"] = [[[list(p) for p in ring] for ring in poly] for poly in self.drivable]
        d["yields"] = [{"entry": y.entry, "exit": y.exit, "foes": list(y.foes)} for y in self.yields]
        d["foe_lines"] = [{"points": [list(p) for p in f.points], "box": f.box} for f in self.foe_lines]
        return d

    def to_json(self, indent: int | None = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @staticmethod
    def from_dict(d: dict[str, Any]) -> V2IMessage:
        try:
            return V2IMessage(
                vehicle_id=str(d["vehicle_id"]),
                lane_width=float(d["lane_width"]),
                bay_width=float(d["bay_width"]),
                bay_length=float(d["bay_length"]),
                waypoints=tuple(_waypoint(w) for w in d["waypoints"]),
                four_way=tuple(_int(i, "four_way") for i in d["four_way"]),
                bays=tuple(_bay(b) for b in d["bays"]),
                drop_off_node=int(d["drop_off_node"]),
                pickup_node=int(d.get("pickup_node", -1)),
                lefthand=_flag(d.get("lefthand", False), "lefthand"),
                parking=str(d.get("parking", "")),
                drivable=tuple(tuple(tuple((_float(p[0], "drivable x"), _float(p[1], "drivable y")) for p in ring)
                                     for ring in poly) for poly in d.get("drivable", ())),
                yields=tuple(Yield(_int(y["entry"], "yield entry"), _int(y["exit"], "yield exit"),
                                   tuple(_int(k, "yield foe") for k in y["foes"])) for y in d.get("yields", ())),
                foe_lines=tuple(FoeLine(tuple((_float(p[0], "foe line x"), _float(p[1], "foe line y"))
                                              for p in f["points"]), _float(f["box"], "foe line box"))
                                for f in d.get("foe_lines", ())),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise ScenarioError(f"malformed V2I message: {exc}") from None

    @staticmethod
    def from_json(text: str) -> V2IMessage:
        try:
            return V2IMessage.from_dict(json.loads(text))
        except json.JSONDecodeError as exc:
            raise ScenarioError(f"malformed V2I message JSON: {exc}") from None


def _int(v: Any, what: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError(f"{what} must be an integer, got {v!r}")
    return v


def _float(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"{what} must be a number, got {v!r}")
    return float(v)


def _flag(v: Any, what: str) -> bool:
    if not isinstance(v, bool):
        raise ValueError(f"{what} must be true or false, got {v!r}")
    return v


def _waypoint(w: dict[str, Any]) -> Waypoint:
    w = dict(w)  # unknown keys fail in the constructor (TypeError)
    w["id"] = _int(w["id"], "waypoint id")
    for k in ("x", "y", "heading"):
        w[k] = _float(w[k], f"waypoint {k}")
    for k in ("stop", "perimeter", "internal"):
        if k in w:
            w[k] = _flag(w[k], f"waypoint {k}")
    for key in ("successors", "turnarounds"):
        if key in w:
            w[key] = tuple(_int(k, f"waypoint {key[:-1]}") for k in w[key])
    return Waypoint(**w)


def _bay(b: dict[str, Any]) -> Bay:
    b = dict(b)
    if not isinstance(b["id"], str):
        raise ValueError(f"bay id must be a string, got {b['id']!r}")
    for k in ("x", "y", "heading", "width", "length"):
        b[k] = _float(b[k], f"bay {k}")
    b["access_node"] = _int(b["access_node"], "bay access_node")
    return Bay(**b)


def heading_difference(a: float, b: float) -> float:
    """Signed difference b − a wrapped to [-pi, pi) (rad)."""
    return (b - a + math.pi) % (2.0 * math.pi) - math.pi
