"""Parking-lot generator: plain SUMO files (nodes, edges, types, net, parkingAreas, routes, config).

A lot is a rectangular grid of two-way roads with perpendicular bays along the
horizontal roads, an entry with a drop-off zone on the west side, parked
background cars in a seeded random pattern and optional background demand and
AVP vehicles. Every file is plain SUMO XML; ``netconvert -c NAME.netccfg``
rebuilds ``NAME.net.xml`` from the committed sources.

Conventions (the V2I reader and the tests rely on them; units m, frame x east, y north)
-----------------------------------------------------------------------------------------
* Horizontal roads ("aisles") ``i = 0 .. aisles-1`` at ``y = i * row_spacing`` (``i = 0`` at
  the bottom); vertical roads ("cross-aisles") ``j = 0 .. cross_aisles-1`` at
  ``x = j * aisle_length``. The outer rectangle is the perimeter road.
* Node ``n{i}_{j}`` at every crossing (corners L, sides T, interior 4-way). Every road
  segment is two one-lane edges, one per direction, id ``{from}_{to}`` (e.g. ``n1_0_n1_1``
  eastbound, ``n1_1_n1_0`` westbound); lane id ``{edge}_0``. Right-hand traffic: the
  eastbound lane centre is at ``y - w/2``, the westbound at ``y + w/2`` (w = lane width).
* Junction geometry is set explicitly: every node gets a custom ``shape`` (a square of
  half-size ``cut`` around the node, clipped to the road's outer edge on the perimeter),
  so netconvert cuts every lane exactly ``cut`` from the node centre, also at corners
  (netconvert's ``radius`` does not cut L-corners). ``cut = ceil10(w/2 + r_min + turn_margin)``
  guarantees that for each right turn the outgoing lane start lies at least
  ``r_min`` ahead of and ``r_min`` to the right of the incoming lane end
  (``cut - w/2 >= r_min``; 7.8 m for w = 3.2, r_min = 5.93 m).
* Entry / drop-off: dead-end node ``entry`` at ``(-entry_length, y_e)``, ``y_e`` the row
  ``entry_row`` (an interior row, default ``(aisles-1)//2``), so ``n{e}_0`` is a 4-way.
  Inbound edge ``entry_n{e}_0`` (drop-off zone: AVPs and arriving cars depart here),
  outbound edge ``n{e}_0_entry`` (exit).
* Several entries (``entries = K > 1``, ``make-lot --entries K``): the first is the one above;
  the others, ``entry1 .. entry{K-1}``, join the perimeter's other T-junctions on the west and
  east sides (the interior rows: at most ``2 (aisles - 2)`` entries), evenly spaced counter-clockwise round them,
  each ``entry_length`` outside the lot with its drop-off edge ``entry{k}_{node}`` and exit
  ``{node}_entry{k}``. AVPs without an ``entry`` are dealt round the entries (:func:`avp_entries`),
  each background arrival draws its entry from a stream of its own and leaves by the exit nearest
  its bay, a pedestrian walks to or from the entry nearest the bay. ``entries = 1`` writes the
  files of a one-entry lot byte for byte as before.
* Bays (``bay_width`` x ``bay_length``, perpendicular) only along horizontal roads, on the
  right-hand side of each lane: the eastbound lane has bays south of the road, the westbound
  lane north of it; perimeter roads only on the inner side. A bay starts at the road edge
  (``|dy| = w`` from the centreline) and extends ``bay_length`` outward. The
  ``bays_per_side`` bays of a block side are centred in the block and lie between the lane
  cuts plus ``bay_margin`` (1 m). ``row_spacing`` is at least ``2w + 2 bay_length + row_gap``
  (back-to-back bay rows) and ``2 cut + min_link_length`` (a car fits between junctions on
  a vertical link), rounded up to 0.5 m, unless given explicitly.
* parkingArea ``pa_{edge}`` per (lane, block) with bays, ``roadsideCapacity="0"``,
  startPos/endPos covering the bays and one ``<space>`` per bay. SUMO 1.28 reports a parked
  car's position as its front bumper at the space's x, y and its compass angle as
  ``(180 - space angle) mod 360``; so a space is written at bay centre +
  ``(bay_length/2) * u`` (u: unit vector from the aisle into the bay) — SUMO's lot
  rectangle, which reaches ``length`` back from (x, y), is then exactly the bay — with space
  angle 0 for bays south of the road (car faces south, nose-in) and 180 for bays north.
  Bay ids for ``avp.bays`` are ``"pa_{edge}:{index}"`` with index = order in the file.
* Occupancy: SUMO gives an arriving car the lowest free space index (checked in
  tests/integration/test_lotgen.py). The spaces of each area are written occupied-first in
  a seeded random permutation of the physical slots, and one parked car per occupied space
  (``p_{area}_{index}``, ``departPos="stop"``, long stop) fills indices ``0..k-1``. Exactly
  ``round(occupancy * total bays)`` bays are occupied.
* Background arrivals ``bg{n}`` (Poisson, seeded) drive from ``entry_n{e}_0`` to an area
  with free capacity, park ``park_time_min..park_time_max`` s, leave via ``n{e}_0_entry``.
  Capacity is tracked conservatively, and AVP bays named in ``avp.bays`` are never reached
  by background cars (they use at most the spaces below the lowest reserved index).
* Vehicle types: ``car`` and ``avp`` (same size, 4.5 x 1.8 m, minGap 1 m, 15 km/h);
  ``avp`` carries ``<param key="avp" value="true"/>``.
* The .sumocfg sets net/route/additional files, begin 0, step-length 0.5, no-step-log and
  the seed; it sets no end time (parked cars stay for 10^6 s; the caller decides when to
  stop), and no time-to-teleport / collision options (the bridge adds those).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from avp_sumo.basetypes import VehicleConfig, make_bay_id
from avp_sumo.binaries import sumo_binary
from avp_sumo.configtools import check_int, check_range
from avp_sumo.errors import AvpError, ConfigError, ScenarioError

JUNCTION_TYPES = ("priority", "right_before_left", "allway_stop", "priority_stop")
ENTRY_NODE = "entry"
PARKED_STOP_DURATION = 1_000_000.0  # s: background parked cars never leave in practice
CAR_LENGTH = 4.5
CAR_WIDTH = 1.8
CAR_MIN_GAP = 1.0
FRONT_INSET = 0.0  # m between a parked car's front bumper and the bay's far end (SUMO lot = bay)

_DEFAULT_R_MIN = VehicleConfig().r_min


@dataclass(frozen=True)
class LotParams:
    """Parameters of a generated lot (m, s; counts are numbers of roads / bays).

    Long because it is a flat list of parameters, each with its range check; a split would change the names callers
    pass and the ``params.json`` files.
    """

    aisles: int = 4  # horizontal roads, including the two perimeter ones
    cross_aisles: int = 4  # vertical roads, including the two perimeter ones
    aisle_length: float = 40.0  # distance between vertical road centrelines
    bays_per_side: int = 8  # bays along one side of one block
    lane_width: float = 3.2
    bay_width: float = 2.5
    bay_length: float = 5.0
    row_gap: float = 1.0  # minimum gap between back-to-back bay rows
    row_spacing: float = 0.0  # distance between horizontal roads; 0 = the minimum (see module doc)
    junction_type: str = "priority"
    stop_junctions: tuple[str, ...] = ()  # node ids made allway_stop
    occupancy: float = 0.75  # fraction of bays occupied by parked background cars
    seed: int = 1
    arrivals_per_hour: float = 0.0  # background cars that arrive, park and leave
    duration: float = 600.0  # s over which arrivals are generated
    pedestrians_per_hour: float = 0.0  # drivers walking between a bay and the lot's entry (0 = none)
    park_time_min: float = 60.0
    park_time_max: float = 300.0
    entry_row: int = -1  # row of the entry; -1 = (aisles - 1) // 2
    entry_length: float = 40.0
    speed: float = 15.0 / 3.6  # m/s, edge speed limit and vType maxSpeed
    r_min: float = _DEFAULT_R_MIN  # minimum turning radius the junctions must admit
    turn_margin: float = 0.25
    bay_margin: float = 1.0  # clearance between a lane cut and the first bay
    min_link_length: float = CAR_LENGTH + CAR_MIN_GAP  # shortest lane between two junctions
    # the lot's valet cycle, written as the avp vType's avp.parking param: "bay", "proximity" (the
    # paper lot: stop at the proximity pose) or "" (no param: ParkingConfig decides, in the bay by default)
    avp_parking: str = ""
    # drop-off entries (each with its exit) on the west and east sides; the first is the west one at entry_row
    entries: int = 1

    def __post_init__(self) -> None:
        for name in ("aisles", "cross_aisles", "bays_per_side", "seed", "entry_row", "entries"):
            check_int(self, name)
        check_range(self, "aisles", 3, 50)
        check_range(self, "cross_aisles", 2, 50)
        check_range(self, "bays_per_side", 1, 200)
        check_range(self, "lane_width", 3.2, 3.5)
        check_range(self, "aisle_length", 10.0, 1000.0)
        check_range(self, "bay_width", 1.8, 5.0)
        check_range(self, "bay_length", 4.5, 8.0)
        check_range(self, "row_gap", 0.0, 50.0)
        check_range(self, "row_spacing", 0.0, 1000.0)
        check_range(self, "occupancy", 0.0, 1.0)
        check_range(self, "arrivals_per_hour", 0.0, 3600.0)
        check_range(self, "duration", 0.0, 1e6)
        check_range(self, "pedestrians_per_hour", 0.0, 3600.0)
        check_range(self, "park_time_min", 0.0, 1e5)
        check_range(self, "park_time_max", 0.0, 1e5)
        check_range(self, "entry_length", 10.0, 1000.0)
        check_range(self, "speed", 0.5, 30.0)
        check_range(self, "r_min", 1.0, 30.0)
        check_range(self, "turn_margin", 0.0, 5.0)
        check_range(self, "bay_margin", 0.0, 10.0)
        check_range(self, "min_link_length", 0.0, 100.0)
        if self.avp_parking not in ("", "bay", "proximity"):
            raise ConfigError(f"LotParams.avp_parking must be 'bay', 'proximity' or '', got {self.avp_parking!r}")
        if self.park_time_max < self.park_time_min:
            raise ConfigError(f"LotParams.park_time_max = {self.park_time_max} is below "
                              f"park_time_min = {self.park_time_min}")
        if self.junction_type not in JUNCTION_TYPES:
            raise ConfigError(f"LotParams.junction_type = {self.junction_type!r} is not one of "
                              f"{', '.join(JUNCTION_TYPES)}")
        if not isinstance(self.stop_junctions, tuple):
            raise ConfigError("LotParams.stop_junctions must be a tuple of node ids")
        nodes = {f"n{i}_{j}" for i in range(self.aisles) for j in range(self.cross_aisles)}
        for nid in self.stop_junctions:
            if nid not in nodes:
                raise ConfigError(f"LotParams.stop_junctions: unknown node id {nid!r} "
                                  f"(nodes are n0_0 .. n{self.aisles - 1}_{self.cross_aisles - 1})")
        if self.entry_row != -1 and not 1 <= self.entry_row <= self.aisles - 2:
            raise ConfigError(f"LotParams.entry_row = {self.entry_row} must be an interior row "
                              f"(1..{self.aisles - 2}) or -1")
        slots = len(self._perimeter_slots())
        if not 1 <= self.entries <= slots:
            raise ConfigError(f"LotParams.entries = {self.entries} must be 1..{slots} for a {self.aisles} x "
                              f"{self.cross_aisles} lot (one entry per interior row on the west and east sides)")
        need = self.block_min_length
        if self.aisle_length < need - 1e-9:
            raise ConfigError(f"{self.bays_per_side} bays of {self.bay_width:g} m do not fit in a "
                              f"{self.aisle_length:g} m aisle block (needs >= {need:g} m)")
        if self.row_spacing and self.row_spacing < self.min_row_spacing - 1e-9:
            raise ConfigError(f"LotParams.row_spacing = {self.row_spacing:g} m is too small "
                              f"(needs >= {self.min_row_spacing:g} m for back-to-back bays and links)")

    # -- derived geometry ------------------------------------------------------------
    @property
    def cut(self) -> float:
        """Distance from a node centre to the lane ends at it (m), rounded up to 0.1 m."""
        return math.ceil((0.5 * self.lane_width + self.r_min + self.turn_margin) * 10.0 - 1e-9) / 10.0

    @property
    def block_min_length(self) -> float:
        """Smallest aisle_length that holds bays_per_side bays plus cuts and margins (m)."""
        return round(self.bays_per_side * self.bay_width + 2.0 * (self.cut + self.bay_margin), 6)

    @property
    def min_row_spacing(self) -> float:
        """Smallest distance between horizontal roads (m), rounded up to 0.5 m."""
        need = max(2.0 * self.lane_width + 2.0 * self.bay_length + self.row_gap,
                   2.0 * self.cut + self.min_link_length)
        return math.ceil(need * 2.0 - 1e-9) / 2.0

    @property
    def spacing(self) -> float:
        """The row spacing actually used (m)."""
        return self.row_spacing or self.min_row_spacing

    @property
    def entry(self) -> int:
        """Row index of the entry."""
        return self.entry_row if self.entry_row != -1 else (self.aisles - 1) // 2

    @property
    def entry_in_edge(self) -> str:
        """The edge from the (first) entry node into the lot (to node ``n<entry>_0``, the drop-off)."""
        return f"{ENTRY_NODE}_n{self.entry}_0"

    @property
    def entry_out_edge(self) -> str:
        """The edge out of the lot to the (first) entry node (the way home after a pick-up)."""
        return f"n{self.entry}_0_{ENTRY_NODE}"

    def _perimeter_slots(self) -> list[tuple[str, int, int]]:
        """(side, row i, column j) of every place an entry can join the lot, once round the perimeter.

        The places are the perimeter road's T-junctions on the west and east sides (the interior
        rows, where an aisle with bays begins), counter-clockwise from the west side's ``entry``
        row: west going south, east going north, then the west side's rows above ``entry``.
        Entries on the south and north sides (into a cross-aisle) build and SUMO drives them, but
        an AVP dropped off there, facing the bay rows across the perimeter road, stayed in the
        sensor-health start-up check (minimal-risk stop, ``behaviour/tracking.py``) on the 4 x 4
        and 10 x 10 lots: they are not offered.
        """
        last_i, last_j = self.aisles - 1, self.cross_aisles - 1
        e = self.entry
        return ([("west", i, 0) for i in range(e, 0, -1)]
                + [("east", i, last_j) for i in range(1, last_i)]
                + [("west", i, 0) for i in range(last_i - 1, e, -1)])

    @property
    def entry_points(self) -> tuple[Entry, ...]:
        """The lot's ``entries`` entries, evenly spaced along the perimeter places (the first: the west one
        at ``entry``, named ``entry``; the others ``entry1``, ``entry2``, ... counter-clockwise)."""
        slots = self._perimeter_slots()
        out = []
        for k in range(self.entries):
            side, i, j = slots[(k * len(slots)) // self.entries]
            x, y = j * self.aisle_length, i * self.spacing
            dx, dy = {"west": (-1.0, 0.0), "east": (1.0, 0.0), "south": (0.0, -1.0), "north": (0.0, 1.0)}[side]
            out.append(Entry(ENTRY_NODE if k == 0 else f"{ENTRY_NODE}{k}", node_id(i, j), side,
                             x + dx * self.entry_length, y + dy * self.entry_length))
        return tuple(out)


@dataclass(frozen=True)
class Entry:
    """One entry of a generated lot: the dead-end node ``node`` at (x, y) (m) outside the lot, joined to
    the perimeter node ``joins`` on side ``side``; ``in_edge`` is its drop-off, ``out_edge`` its exit."""

    node: str
    joins: str
    side: str  # "west", "east", "south" or "north"
    x: float
    y: float

    @property
    def in_edge(self) -> str:
        return f"{self.node}_{self.joins}"

    @property
    def out_edge(self) -> str:
        return f"{self.joins}_{self.node}"


def first_lane(edge: str) -> str:
    """The id of lane 0 (the rightmost) of SUMO edge ``edge``."""
    return f"{edge}_0"


@dataclass(frozen=True)
class AvpSpec:
    """An AVP vehicle: id, departure time (s), optional assigned bays ``"pa:idx"`` and optional entry.

    ``entry``: index into ``LotParams.entry_points`` of its drop-off; None = spread over the entries
    (see :func:`avp_entries`).
    """

    id: str
    depart: float
    bays: tuple[str, ...] | None = None
    entry: int | None = None


@dataclass(frozen=True)
class ScriptedSpec:
    """A plain SUMO vehicle with a fixed route, e.g. a jam or a crossing car.

    ``edges``: its route; ``depart_pos`` (m on the first edge, None = SUMO's
    default); ``stop_lane``/``stop_pos``/``stop_duration``: an optional stop on
    a lane (``<stop lane=… endPos=… duration=…/>``; a long duration makes a
    jam). ``depart_speed`` in m/s or None.
    """

    id: str
    depart: float
    edges: tuple[str, ...]
    depart_pos: float | None = None
    stop_lane: str | None = None
    stop_pos: float | None = None
    stop_duration: float | None = None
    depart_speed: float | None = None


@dataclass(frozen=True)
class LotFiles:
    """Paths of the files of one generated lot."""

    nod: Path
    edg: Path
    typ: Path | None
    netccfg: Path
    net: Path
    add: Path
    rou: Path
    sumocfg: Path
    params: Path | None = None  # NAME.params.json: what make_lot was called with (see load_lot_params)


@dataclass(frozen=True)
class Space:
    """One bay: ``slot`` is its physical order west to east, ``index`` its order in the file.

    ``x, y`` bay centre (m), ``heading`` nose-in heading (rad), ``sx, sy, sangle`` the
    SUMO ``<space>`` attributes (front bumper position, SUMO space angle in degrees).
    """

    area: str
    index: int
    slot: int
    x: float
    y: float
    heading: float
    sx: float
    sy: float
    sangle: float

    @property
    def bay_id(self) -> str:
        return make_bay_id(self.area, self.index)


@dataclass(frozen=True)
class Area:
    """A parkingArea: one lane of one block, spaces in file order, first ``occupied`` taken."""

    id: str
    edge: str
    row: int
    block: int
    south: bool  # bays south of the road (eastbound lane)
    x_min: float  # bay span along the road (m)
    x_max: float
    spaces: tuple[Space, ...]
    occupied: int

    @property
    def lane(self) -> str:
        """The SUMO lane the area lies on: the edge's only lane (generated aisles have one per direction)."""
        return first_lane(self.edge)


@dataclass(frozen=True)
class LotLayout:
    """The pure-geometry part of a lot (no SUMO needed): areas and the occupied pattern."""

    params: LotParams
    areas: tuple[Area, ...] = field(default_factory=tuple)

    @property
    def total_bays(self) -> int:
        return sum(len(a.spaces) for a in self.areas)

    @property
    def occupied_bays(self) -> int:
        return sum(a.occupied for a in self.areas)

    def area(self, area_id: str) -> Area:
        for a in self.areas:
            if a.id == area_id:
                return a
        raise ScenarioError(f"unknown parkingArea id {area_id!r}")

    def free_spaces(self, area_id: str) -> tuple[Space, ...]:
        a = self.area(area_id)
        return a.spaces[a.occupied:]


def node_id(i: int, j: int) -> str:
    return f"n{i}_{j}"


def edge_id(a: str, b: str) -> str:
    return f"{a}_{b}"


def lot_layout(p: LotParams) -> LotLayout:
    """Bays, parkingAreas and the seeded occupied pattern of lot ``p``."""
    rng = random.Random(p.seed)
    w, bl, bw = p.lane_width, p.bay_length, p.bay_width
    raw: list[tuple[str, str, int, int, bool, list[tuple[float, float, float, float, float, float]]]] = []
    span = p.bays_per_side * bw
    for i in range(p.aisles):
        y = i * p.spacing
        for j in range(p.cross_aisles - 1):
            x0 = j * p.aisle_length
            xa = x0 + 0.5 * (p.aisle_length - span)
            for south in (True, False):
                if south and i == 0:
                    continue  # bottom perimeter: bays only on the inner (north) side
                if not south and i == p.aisles - 1:
                    continue  # top perimeter: bays only on the inner (south) side
                a, b = (node_id(i, j), node_id(i, j + 1)) if south else (node_id(i, j + 1), node_id(i, j))
                eid = edge_id(a, b)
                sgn = -1.0 if south else 1.0  # direction from the aisle into the bays
                cy = y + sgn * (w + 0.5 * bl)
                heading = -0.5 * math.pi if south else 0.5 * math.pi
                sangle = 0.0 if south else 180.0
                slots = []
                for k in range(p.bays_per_side):
                    cx = xa + (k + 0.5) * bw
                    sy = cy + sgn * (0.5 * bl - FRONT_INSET)
                    slots.append((cx, cy, heading, cx, sy, sangle))
                raw.append((f"pa_{eid}", eid, i, j, south, slots))
    total = sum(len(r[5]) for r in raw)
    k_occ = round(p.occupancy * total)
    occupied = set(rng.sample(range(total), k_occ))
    areas: list[Area] = []
    g = 0
    for aid, eid, i, j, south, slots in raw:
        occ = [s for s in range(len(slots)) if g + s in occupied]
        free = [s for s in range(len(slots)) if g + s not in occupied]
        g += len(slots)
        rng.shuffle(occ)
        rng.shuffle(free)
        spaces = tuple(Space(aid, idx, slot, *slots[slot]) for idx, slot in enumerate(occ + free))
        xs = [s[0] for s in slots]
        areas.append(Area(aid, eid, i, j, south, min(xs) - 0.5 * bw, max(xs) + 0.5 * bw, spaces, len(occ)))
    return LotLayout(p, tuple(areas))


# -- XML writers --------------------------------------------------------------------------
def _fmt(v: float) -> str:
    s = f"{v:.3f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _write_xml(root: ET.Element, path: Path) -> None:
    ET.indent(root, space="    ")
    text = ET.tostring(root, encoding="unicode")
    path.write_text('<?xml version="1.0" encoding="UTF-8"?>\n' + text + "\n", encoding="utf-8")


def _node_shape(p: LotParams, i: int, j: int, entry_sides: frozenset[tuple[str, str]]) -> str:
    x, y, c, w = j * p.aisle_length, i * p.spacing, p.cut, p.lane_width
    nid = node_id(i, j)
    west = c if (j > 0 or (nid, "west") in entry_sides) else w
    east = c if (j < p.cross_aisles - 1 or (nid, "east") in entry_sides) else w
    south = c if (i > 0 or (nid, "south") in entry_sides) else w
    north = c if (i < p.aisles - 1 or (nid, "north") in entry_sides) else w
    pts = [(x - west, y - south), (x + east, y - south), (x + east, y + north), (x - west, y + north)]
    return " ".join(f"{_fmt(a)},{_fmt(b)}" for a, b in pts)


def _road_edges(p: LotParams) -> list[tuple[str, str, str]]:
    """(edge id, from, to, type) of every road edge, then the entry edges."""
    out = []
    last_i, last_j = p.aisles - 1, p.cross_aisles - 1
    for i in range(p.aisles):
        for j in range(p.cross_aisles - 1):
            t = "perimeter" if i in (0, last_i) else "aisle"
            a, b = node_id(i, j), node_id(i, j + 1)
            out += [(edge_id(a, b), a, b, t), (edge_id(b, a), b, a, t)]
    for j in range(p.cross_aisles):
        for i in range(p.aisles - 1):
            t = "perimeter" if j in (0, last_j) else "cross"
            a, b = node_id(i, j), node_id(i + 1, j)
            out += [(edge_id(a, b), a, b, t), (edge_id(b, a), b, a, t)]
    for en in p.entry_points:
        out += [(en.in_edge, en.node, en.joins, "entry"), (en.out_edge, en.joins, en.node, "entry")]
    return out


def _write_net_sources(p: LotParams, d: Path, name: str) -> tuple[Path, Path, Path, Path]:
    nod, edg, typ, cfg = (d / f"{name}.nod.xml", d / f"{name}.edg.xml", d / f"{name}.typ.xml",
                          d / f"{name}.netccfg")
    stops = set(p.stop_junctions)
    entries = p.entry_points
    sides = frozenset((en.joins, en.side) for en in entries)
    nodes = ET.Element("nodes")
    for i in range(p.aisles):
        for j in range(p.cross_aisles):
            nid = node_id(i, j)
            ET.SubElement(nodes, "node", id=nid, x=_fmt(j * p.aisle_length), y=_fmt(i * p.spacing),
                          type="allway_stop" if nid in stops else p.junction_type, shape=_node_shape(p, i, j, sides))
    for en in entries:
        ET.SubElement(nodes, "node", id=en.node, x=_fmt(en.x), y=_fmt(en.y), type="dead_end")
    _write_xml(nodes, nod)
    types = ET.Element("types")
    for tid, prio in (("perimeter", 2), ("entry", 2), ("aisle", 1), ("cross", 1)):
        ET.SubElement(types, "type", id=tid, numLanes="1", priority=str(prio), speed=_fmt(p.speed),
                      width=_fmt(p.lane_width))
    _write_xml(types, typ)
    edges = ET.Element("edges")
    for eid, a, b, t in _road_edges(p):
        ET.SubElement(edges, "edge", id=eid, attrib={"from": a, "to": b, "type": t})
    _write_xml(edges, edg)
    conf = ET.Element("configuration")
    inp = ET.SubElement(conf, "input")
    ET.SubElement(inp, "node-files", value=nod.name)
    ET.SubElement(inp, "edge-files", value=edg.name)
    ET.SubElement(inp, "type-files", value=typ.name)
    out = ET.SubElement(conf, "output")
    ET.SubElement(out, "output-file", value=f"{name}.net.xml")
    proc = ET.SubElement(conf, "processing")
    ET.SubElement(proc, "offset.disable-normalization", value="true")
    ET.SubElement(proc, "no-turnarounds.except-deadend", value="true")
    rep = ET.SubElement(conf, "report")
    ET.SubElement(rep, "no-warnings", value="false")
    _write_xml(conf, cfg)
    return nod, edg, typ, cfg


def run_netconvert(netccfg: Path, output: Path | None = None) -> None:
    """Run ``netconvert -c netccfg`` (optionally redirecting the output net)."""
    cmd = [sumo_binary("netconvert"), "-c", str(netccfg)]
    if output is not None:
        cmd += ["--output-file", str(output)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        msg = (res.stderr.strip().splitlines() or ["no message"])[-1]
        raise ScenarioError(f"netconvert failed on {netccfg}: {msg}")


def cached_netconvert(netccfg: Path, net: Path, cache: Path) -> None:
    """:func:`run_netconvert` for ``netccfg`` (output ``net``), through a directory of nets built before.

    The key is a SHA-256 of netconvert's inputs (the configuration and the node, edge and type
    files it names, by content) and of the netconvert binary's path; a hit copies the stored net
    (the same net: only its header comment, with the build time and input paths, is that of the
    first build). Several processes may share ``cache``: a net is stored under a temporary name
    and renamed into place.
    """
    import hashlib
    import shutil

    h = hashlib.sha256(sumo_binary("netconvert").encode())
    h.update(netccfg.read_bytes())
    for el in ET.parse(netccfg).getroot().iter():
        if el.tag in ("node-files", "edge-files", "type-files"):
            for f in el.get("value", "").split(","):
                h.update(f.encode() + b"\0" + (netccfg.parent / f.strip()).read_bytes())
    hit = cache / f"{h.hexdigest()}.net.xml"
    if hit.is_file():
        shutil.copyfile(hit, net)
        return
    run_netconvert(netccfg)
    cache.mkdir(parents=True, exist_ok=True)
    tmp = cache / f".{hit.name}.{os.getpid()}.tmp"
    shutil.copyfile(net, tmp)
    os.replace(tmp, hit)


# -- demand ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Trip:
    depart: float
    xml: ET.Element
    order: int


def _shortest(net, a: str, b: str) -> tuple[list[str], float]:
    path, cost = net.getShortestPath(net.getEdge(a), net.getEdge(b))
    if path is None:
        raise ScenarioError(f"no route from edge {a!r} to edge {b!r} in the generated net")
    return [e.getID() for e in path], float(cost)


def _vehicle(vid: str, vtype: str, depart: float, edges: Sequence[str], **attrs: str) -> ET.Element:
    v = ET.Element("vehicle", id=vid, type=vtype, depart=_fmt(depart), **attrs)
    ET.SubElement(v, "route", edges=" ".join(edges))
    return v


def avp_entries(p: LotParams, avp: Sequence[AvpSpec]) -> list[int]:
    """The entry (index into ``p.entry_points``) of each AVP: its ``entry`` if given, else spread.

    The AVPs without one are dealt round the entries in the order given, in an order of the entries
    drawn from ``p.seed`` (their own random stream: the rest of the demand does not change with it),
    so consecutive AVPs enter by different entries and each entry gets every K-th of them.
    """
    k = p.entries
    for spec in avp:
        if spec.entry is not None and (isinstance(spec.entry, bool) or not isinstance(spec.entry, int)
                                       or not 0 <= spec.entry < k):
            raise ConfigError(f"AVP {spec.id!r}: entry = {spec.entry!r} is not an entry of the lot (0..{k - 1})")
    if k == 1:
        return [0] * len(avp)
    order = list(range(k))
    random.Random(p.seed * 1_000_003 + 43).shuffle(order)
    out, n = [], 0
    for spec in avp:
        if spec.entry is not None:
            out.append(spec.entry)
        else:
            out.append(order[n % k])
            n += 1
    return out


def _write_routes(p: LotParams, layout: LotLayout, net, avp: Sequence[AvpSpec], path: Path,
                  scripted: Sequence[ScriptedSpec] = ()) -> None:
    # AVP bays: validated free, and reserved against background arrivals.
    """Write the ``.rou.xml`` of a generated lot: the AVPs (bays validated free and reserved), the background arrivals
    and the scripted vehicles.

    One function on purpose: it writes the file in the order its elements stand, and generated files must stay byte-
    identical (``tests/integration/test_lotgen.py``).
    """
    areas = {a.id: a for a in layout.areas}
    reserved_min: dict[str, int] = {}
    for spec in avp:
        for bay in spec.bays or ():
            aid, _, idx_s = bay.rpartition(":")
            if aid not in areas or not idx_s.isdigit() or int(idx_s) >= len(areas[aid].spaces):
                raise ScenarioError(f"AVP {spec.id!r}: unknown bay {bay!r} (expected 'pa_<edge>:<index>')")
            idx = int(idx_s)
            if idx < areas[aid].occupied:
                raise ScenarioError(f"AVP {spec.id!r}: bay {bay!r} is occupied by a parked car "
                                    f"(indices 0..{areas[aid].occupied - 1} of {aid} are taken)")
            reserved_min[aid] = min(reserved_min.get(aid, idx), idx)
    trips: list[_Trip] = []
    n = 0
    for a in layout.areas:
        for sp in a.spaces[:a.occupied]:
            v = _vehicle(f"p_{a.id}_{sp.index}", "car", 0.0, [a.edge], departPos="stop")
            ET.SubElement(v, "stop", parkingArea=a.id, duration=_fmt(PARKED_STOP_DURATION), parking="true")
            trips.append(_Trip(0.0, v, n))
            n += 1
    entries = p.entry_points
    at = avp_entries(p, avp)
    for spec, ei in zip(avp, at, strict=True):
        v = _vehicle(spec.id, "avp", spec.depart, [entries[ei].in_edge], departSpeed="0")
        if spec.bays:
            ET.SubElement(v, "param", key="avp.bays", value=" ".join(spec.bays))
        trips.append(_Trip(spec.depart, v, n))
        n += 1
    for sc in scripted:
        for e in sc.edges:
            if not net.hasEdge(e):
                raise ScenarioError(f"scripted vehicle {sc.id!r}: unknown edge {e!r}")
        attrs: dict[str, str] = {}
        if sc.depart_pos is not None:
            attrs["departPos"] = _fmt(sc.depart_pos)
        if sc.depart_speed is not None:
            attrs["departSpeed"] = _fmt(sc.depart_speed)
        v = _vehicle(sc.id, "car", sc.depart, list(sc.edges), **attrs)
        if sc.stop_lane is not None:
            ET.SubElement(v, "stop", lane=sc.stop_lane, endPos=_fmt(sc.stop_pos or 0.0),
                          duration=_fmt(sc.stop_duration if sc.stop_duration is not None else PARKED_STOP_DURATION))
        trips.append(_Trip(sc.depart, v, n))
        n += 1
    if p.arrivals_per_hour > 0.0:
        rng = random.Random(p.seed * 1_000_003 + 17)
        cap = {a.id: reserved_min.get(a.id, len(a.spaces)) - a.occupied for a in layout.areas}
        busy: dict[str, list[tuple[float, float]]] = {a.id: [] for a in layout.areas}
        routes: dict[tuple[int, str], tuple[list[str], float]] = {}
        exits: dict[str, tuple[list[str], float]] = {}
        v_est = 0.6 * p.speed  # conservative mean speed for the capacity bookkeeping
        # with several entries each arrival draws its entry from a stream of its own (the arrival
        # times, bays and parking times keep the one-entry stream) and leaves by the exit nearest its bay
        erng = random.Random(p.seed * 1_000_003 + 47)
        t, k = 0.0, 0
        while True:
            t += rng.expovariate(p.arrivals_per_hour / 3600.0)
            ei = erng.randrange(len(entries)) if len(entries) > 1 else 0
            for spec, sei in zip(avp, at, strict=True):  # keep the drop-off lane clear around AVP departures
                if sei == ei and abs(t - spec.depart) < 8.0:
                    t = spec.depart + 8.0
            if t >= p.duration:
                break
            park = rng.uniform(p.park_time_min, p.park_time_max)
            cands = []
            for a in layout.areas:
                if cap[a.id] <= 0:
                    continue
                if (ei, a.id) not in routes:
                    r_in, l_in = _shortest(net, entries[ei].in_edge, a.edge)
                    if a.id not in exits:
                        exits[a.id] = min((_shortest(net, a.edge, en.out_edge) for en in entries),
                                          key=lambda r: r[1])  # the first of equally near exits
                    r_out, l_out = exits[a.id]
                    routes[(ei, a.id)] = (r_in + r_out[1:], l_in + l_out)
                t_end = t + routes[(ei, a.id)][1] / v_est + park + 30.0
                overlap = sum(1 for s, e in busy[a.id] if s < t_end and e > t)
                if overlap < cap[a.id]:
                    cands.append((a.id, t_end))
            if not cands:
                continue  # lot full for now: this arrival is dropped
            aid, t_end = cands[rng.randrange(len(cands))]
            busy[aid].append((t, t_end))
            v = _vehicle(f"bg{k}", "car", t, routes[(ei, aid)][0])
            ET.SubElement(v, "stop", parkingArea=aid, duration=_fmt(park), parking="true")
            trips.append(_Trip(t, v, n))
            n += 1
            k += 1
    for tr in _pedestrian_trips(p, layout, net, n):
        trips.append(tr)
        n += 1
    root = ET.Element("routes")
    car = dict(length=_fmt(CAR_LENGTH), width=_fmt(CAR_WIDTH), minGap=_fmt(CAR_MIN_GAP), maxSpeed=_fmt(p.speed),
               accel="1.0", decel="2.5", sigma="0", speedDev="0")
    ET.SubElement(root, "vType", id="car", **car)
    avp_t = ET.SubElement(root, "vType", id="avp", color="0,0,255", **car)
    ET.SubElement(avp_t, "param", key="avp", value="true")
    if p.avp_parking:
        ET.SubElement(avp_t, "param", key="avp.parking", value=p.avp_parking)
    for tr in sorted(trips, key=lambda x: (x.depart, x.order)):
        root.append(tr.xml)
    _write_xml(root, path)


def _pedestrian_trips(p: LotParams, layout: LotLayout, net, order0: int) -> list[_Trip]:
    """SUMO persons for ``p.pedestrians_per_hour``: drivers walking between their bay and the lot's entry.

    Poisson departures over ``p.duration`` from their own random stream (the vehicle demand
    of a seed is the same with and without pedestrians). Each walker picks a bay uniformly
    and, with equal odds, walks from the bay's lane position to the entry (a driver who has
    parked) or from the entry to the bay (one coming back for the car). The lot's lanes allow
    pedestrians, so they walk on the aisles themselves, in either direction, and across the
    junctions, as people do in a car park.
    """
    if p.pedestrians_per_hour <= 0.0:
        return []
    from sumolib.geomhelper import polygonOffsetWithMinimumDistanceToPoint

    rng = random.Random(p.seed * 1_000_003 + 29)
    spaces = [(a, sp) for a in layout.areas for sp in a.spaces]
    if not spaces:
        return []
    entries = p.entry_points
    out: list[_Trip] = []
    t, k = 0.0, 0
    while True:
        t += rng.expovariate(p.pedestrians_per_hour / 3600.0)
        if t >= p.duration:
            break
        a, sp = spaces[rng.randrange(len(spaces))]
        lane = net.getLane(a.lane)
        pos = polygonOffsetWithMinimumDistanceToPoint((sp.x, sp.y), lane.getShape())
        pos = min(max(pos, 0.1), lane.getLength() - 0.1)
        # the entry nearest the bay (straight line; the first of equally near ones)
        en = min(entries, key=lambda e: math.hypot(e.x - sp.x, e.y - sp.y)) if len(entries) > 1 else entries[0]
        entry_in, entry_out = net.getEdge(en.in_edge), net.getEdge(en.out_edge)
        if rng.random() < 0.5:  # parked: from the bay to the entry
            person = ET.Element("person", id=f"ped{k}", depart=_fmt(round(t, 1)), departPos=_fmt(round(pos, 2)))
            ET.SubElement(person, "walk", attrib={"from": a.edge, "to": entry_out.getID(),
                                                  "arrivalPos": _fmt(round(entry_out.getLength() - 1.0, 2))})
        else:  # back for the car: from the entry to the bay
            person = ET.Element("person", id=f"ped{k}", depart=_fmt(round(t, 1)), departPos="1")
            ET.SubElement(person, "walk", attrib={"from": entry_in.getID(), "to": a.edge,
                                                  "arrivalPos": _fmt(round(pos, 2))})
        out.append(_Trip(round(t, 1), person, order0 + k))
        k += 1
    return out


def _write_additional(layout: LotLayout, net, path: Path) -> None:
    root = ET.Element("additional")
    for a in layout.areas:
        lane = net.getLane(a.lane)
        (lx0, _), (lx1, _) = lane.getShape()[0], lane.getShape()[-1]
        length = lane.getLength()
        # the bays must lie between the lane cuts plus the margin (no bay in a junction zone)
        m = layout.params.bay_margin - 1e-6
        if a.x_min < min(lx0, lx1) + m or a.x_max > max(lx0, lx1) - m or (lx1 - lx0) * (1 if a.south else -1) <= 0:
            raise ScenarioError(f"parkingArea {a.id}: bays [{a.x_min:g}, {a.x_max:g}] do not lie on lane {a.lane} "
                                f"with {layout.params.bay_margin:g} m margin")
        # positions along the lane of the bay span (the lane runs east or west)
        p0, p1 = sorted((abs(a.x_min - lx0), abs(a.x_max - lx0)))
        pa = ET.SubElement(root, "parkingArea", id=a.id, lane=a.lane, startPos=_fmt(p0), endPos=_fmt(min(p1, length)),
                           roadsideCapacity="0", friendlyPos="false")
        for sp in a.spaces:
            ET.SubElement(pa, "space", x=_fmt(sp.sx), y=_fmt(sp.sy), angle=_fmt(sp.sangle),
                          width=_fmt(layout.params.bay_width), length=_fmt(layout.params.bay_length))
    _write_xml(root, path)


def _write_sumocfg(p: LotParams, files: LotFiles) -> None:
    conf = ET.Element("configuration")
    inp = ET.SubElement(conf, "input")
    ET.SubElement(inp, "net-file", value=files.net.name)
    ET.SubElement(inp, "route-files", value=files.rou.name)
    ET.SubElement(inp, "additional-files", value=files.add.name)
    tm = ET.SubElement(conf, "time")
    ET.SubElement(tm, "begin", value="0")
    ET.SubElement(tm, "step-length", value="0.5")
    rep = ET.SubElement(conf, "report")
    ET.SubElement(rep, "no-step-log", value="true")
    rnd = ET.SubElement(conf, "random_number")
    ET.SubElement(rnd, "seed", value=str(p.seed))
    _write_xml(conf, files.sumocfg)


# -- public entry points ------------------------------------------------------------------------
def make_lot(params: LotParams, out_dir: str | Path, name: str = "lot",
             avp: Sequence[AvpSpec] = (), scripted: Sequence[ScriptedSpec] = (),
             net_cache: str | Path | None = None) -> LotFiles:
    """Write all files of lot ``params`` into ``out_dir`` (created) and build the net.

    ``avp``: AVP vehicles; ``scripted``: plain SUMO vehicles with fixed routes (jams, crossing cars).
    ``net_cache``: a directory of nets built before (:func:`cached_netconvert`), for many lots
    with the same geometry (a sweep regenerates one lot per point, only its demand changes).
    """
    import sumolib  # only avp_sumo.infrastructure may import sumolib

    if not name or any(c in name for c in "/\\ "):
        raise ConfigError(f"invalid lot name {name!r}")
    ids = [s.id for s in avp] + [s.id for s in scripted]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"duplicate AVP vehicle ids in {ids}")
    for spec in avp:
        if not spec.id or spec.id.startswith(("p_", "bg")) or " " in spec.id:
            raise ConfigError(f"invalid AVP vehicle id {spec.id!r} (non-empty, no spaces, not p_* or bg*)")
        if not (math.isfinite(spec.depart) and spec.depart >= 0.0):
            raise ConfigError(f"AVP {spec.id!r}: depart = {spec.depart} must be a finite time >= 0 s")
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    nod, edg, typ, cfg = _write_net_sources(params, d, name)
    files = LotFiles(nod, edg, typ, cfg, d / f"{name}.net.xml", d / f"{name}.add.xml", d / f"{name}.rou.xml",
                     d / f"{name}.sumocfg")
    if net_cache is None:
        run_netconvert(cfg)
    else:
        cached_netconvert(cfg, files.net, Path(net_cache))
    net = sumolib.net.readNet(str(files.net))
    layout = lot_layout(params)
    _write_additional(layout, net, files.add)
    _write_routes(params, layout, net, avp, files.rou, scripted)
    _write_sumocfg(params, files)
    pfile = d / f"{name}{PARAMS_SUFFIX}"
    _write_params(pfile, params, avp, scripted)
    return LotFiles(*(getattr(files, f.name) for f in fields(LotFiles) if f.name != "params"), params=pfile)


PARAMS_SUFFIX = ".params.json"


def _write_params(path: Path, params: LotParams, avp: Sequence[AvpSpec], scripted: Sequence[ScriptedSpec]) -> None:
    lot = asdict(params)
    if not lot["pedestrians_per_hour"]:
        del lot["pedestrians_per_hour"]  # lots without pedestrians keep their files byte for byte
    if not lot["avp_parking"]:
        del lot["avp_parking"]
    if lot["entries"] == 1:
        del lot["entries"]  # one-entry lots likewise
    avps = [asdict(a) for a in avp]
    for a in avps:
        if a["entry"] is None:
            del a["entry"]
    doc = {"format": 1, "lot": lot, "avp": avps,
           "scripted": [asdict(s) for s in scripted]}
    path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n", encoding="utf-8")


@dataclass(frozen=True)
class LotSource:
    """What a generated lot was made from: ``make_lot(params, dir, name, avp, scripted)``."""

    params: LotParams
    name: str
    avp: tuple[AvpSpec, ...] = ()
    scripted: tuple[ScriptedSpec, ...] = ()


def load_lot_params(sumocfg: str | Path) -> LotSource:
    """The generator input of a lot written by :func:`make_lot`, from ``NAME.params.json``
    next to ``NAME.sumocfg``. Raises :class:`ScenarioError` if there is none (not a generated lot)."""
    cfg = Path(sumocfg)
    name = cfg.name[:-len(".sumocfg")] if cfg.name.endswith(".sumocfg") else cfg.stem
    pfile = cfg.with_name(name + PARAMS_SUFFIX)
    if not pfile.is_file():
        raise ScenarioError(f"{cfg}: the scenario has no lot parameters ({pfile.name} not found; "
                            f"only lots generated by make-lot can be regenerated)")
    try:
        doc = json.loads(pfile.read_text(encoding="utf-8"))
        lot = dict(doc["lot"])
        lot["stop_junctions"] = tuple(lot.get("stop_junctions", ()))
        params = LotParams(**lot)
        avp = tuple(AvpSpec(a["id"], float(a["depart"]), None if a.get("bays") is None else tuple(a["bays"]),
                            a.get("entry")) for a in doc.get("avp", ()))
        scripted = tuple(ScriptedSpec(**{**s, "edges": tuple(s["edges"])}) for s in doc.get("scripted", ()))
    except (ValueError, KeyError, TypeError) as exc:
        raise ScenarioError(f"{pfile}: invalid lot parameters ({exc})") from None
    return LotSource(params, name, avp, scripted)


def shortest_route(net_file: str | Path, from_edge: str, to_edge: str) -> list[str]:
    """Edge ids of the shortest route (by length) between two edges of a net."""
    import sumolib

    net = sumolib.net.readNet(str(net_file))
    for e in (from_edge, to_edge):
        if not net.hasEdge(e):
            raise ScenarioError(f"{net_file}: unknown edge {e!r}")
    return _shortest(net, from_edge, to_edge)[0]


def right_turn_clearances(net_file: str | Path) -> list[tuple[str, str, float, float]]:
    """(from edge, to edge, forward, lateral) in m for every right-turn connection of a net.

    forward / lateral: the outgoing lane's start in the frame of the incoming lane's end
    (forward along its heading, lateral to the right). A turn of radius R fits as
    straight + arc + straight when both are >= R.
    """
    import sumolib

    net = sumolib.net.readNet(str(net_file), withInternal=True)
    out = []
    for e in net.getEdges(withInternal=False):
        for lane in e.getLanes():
            for c in lane.getOutgoing():
                if c.getDirection() not in ("r", "R"):
                    continue
                a = lane.getShape()
                (x0, y0), (x1, y1) = a[-2], a[-1]
                h = math.atan2(y1 - y0, x1 - x0)
                bx, by = c.getToLane().getShape()[0]
                dx, dy = bx - x1, by - y1
                fwd = math.cos(h) * dx + math.sin(h) * dy
                lat = math.sin(h) * dx - math.cos(h) * dy
                out.append((e.getID(), c.getTo().getID(), fwd, lat))
    return out


# -- the paper's lot ------------------------------------------------------------------------------
# The scenario of section VI (Fig. 4-7). Background demand is not in the fixed trips of make_lot
# (arrivals_per_hour = 0) but in PAPER_BG_FILE as SUMO flows with exponentially distributed
# headways and imperfect drivers (sigma, speedFactor): SUMO draws them from its --seed, so
# ``avp-sumo run --seed N`` runs background-traffic variant N of the same committed scenario.
PAPER_PARAMS = LotParams(aisles=4, cross_aisles=4, aisle_length=40.0, bays_per_side=8, occupancy=0.75,
                         seed=6, stop_junctions=("n1_1",), arrivals_per_hour=0.0, duration=300.0,
                         park_time_min=60.0, park_time_max=150.0, entry_row=1,
                         avp_parking="proximity")  # the paper's cycle ends at the proximity pose
# ego1's three bays: after a right turn on the bottom aisle, a middle aisle, the uppermost aisle
PAPER_EGO1_AREAS = ("pa_n0_1_n0_0", "pa_n2_1_n2_2", "pa_n3_1_n3_2")
# the other AVPs, in order of entry: (id, depart s, bay). ego2 follows ego1 to the mandatory stop
# n1_1 (ACC), turns left there (precedence type 1) and left again at n2_1 (type 2); ego3 turns left
# at n1_0 (type 2), reaches the top aisle ahead of ego1 (ego1 follows it) and parks at its far end;
# ego4 comes to n1_1 while ego1's connection manoeuvre is in it, goes straight and turns right twice
PAPER_OTHER_AVPS = (("ego2", 20.0, "pa_n2_1_n2_0:7"), ("ego3", 40.0, "pa_n3_2_n3_3:3"),
                    ("ego4", 55.0, "pa_n0_2_n0_1:7"))
# standing vehicles (id, edge, stop position = front bumper along the lane, m). Jam 1: both lanes of
# the bottom aisle between the turn and bay 1, behind the parked cars of pa_n0_1_n0_0 as seen from
# the cross-aisle; jam 2: a group on the aisle of bay 2, in plain view from the cross-aisle.
PAPER_JAMS = (("jam1_w", "n0_1_n0_0", 12.45), ("jam1_e", "n0_0_n0_1", 16.45),
              ("jam2_a", "n2_1_n2_2", 7.7), ("jam2_b", "n2_1_n2_2", 13.2), ("jam2_c", "n2_2_n2_1", 19.2))
PAPER_BG_FILE = "paper_lot.bg.rou.xml"
PAPER_BG_AREAS = 4  # parkingAreas that receive background flows
PAPER_BG_PER_AREA = 2  # cars per flow (never more than the area's free, unreserved spaces)
PAPER_BG_MEAN_HEADWAY = 40.0  # s, mean of the exponential headways of each flow
# s, window of the flow begins: from the start, so the background cars meet the AVPs at the entry,
# the junctions and in the aisles, also while ego1 reverses through the mandatory-stop junction n1_1
# (50-90 s): SUMO's cars are held before its corridor (SimConfig.traffic_yield, docs/traffic.md)
PAPER_BG_BEGIN = (0.0, 60.0)


def _middle_free_bay(layout: LotLayout, area_id: str) -> str:
    a = layout.area(area_id)
    free = a.spaces[a.occupied:]
    if not free:
        raise ScenarioError(f"parkingArea {area_id} has no free bay")
    mid = 0.5 * (len(a.spaces) - 1)
    return min(free, key=lambda s: (abs(s.slot - mid), s.slot)).bay_id


def _route_avoiding(net, a: str, b: str, avoid: set[str]) -> tuple[list[str], float] | None:
    """Shortest edge route (by length) from edge ``a`` to edge ``b`` using no edge in ``avoid``."""
    import heapq

    if a in avoid or b in avoid:
        return None
    dist, prev = {a: 0.0}, {}
    heap = [(0.0, a)]
    while heap:
        d, e = heapq.heappop(heap)
        if e == b:
            out = [b]
            while out[-1] != a:
                out.append(prev[out[-1]])
            return out[::-1], d
        if d > dist.get(e, math.inf):
            continue
        for nxt in net.getEdge(e).getOutgoing():
            nid = nxt.getID()
            nd = d + nxt.getLength()
            if nid not in avoid and nd < dist.get(nid, math.inf):
                dist[nid], prev[nid] = nd, e
                heapq.heappush(heap, (nd, nid))
    return None


def _write_paper_background(p: LotParams, layout: LotLayout, net, reserved: dict[str, int],
                            avoid: set[str], path: Path, begin_window: tuple[float, float] = PAPER_BG_BEGIN) -> None:
    """SUMO flows of background cars: arrive at the drop-off, park, leave; never through ``avoid``."""
    rng = random.Random(p.seed * 7919 + 3)
    cands = []
    for a in layout.areas:
        cap = reserved.get(a.id, len(a.spaces)) - a.occupied
        if cap <= 0:
            continue
        r_in = _route_avoiding(net, p.entry_in_edge, a.edge, avoid)
        r_out = _route_avoiding(net, a.edge, p.entry_out_edge, avoid)
        if r_in and r_out:
            cands.append((a.id, min(cap, PAPER_BG_PER_AREA), r_in[0] + r_out[0][1:]))
    root = ET.Element("routes")
    ET.SubElement(root, "vType", id="bg", length=_fmt(CAR_LENGTH), width=_fmt(CAR_WIDTH), minGap=_fmt(CAR_MIN_GAP),
                  maxSpeed=_fmt(p.speed), accel="1.0", decel="2.5", sigma="0.5", speedFactor="normc(1,0.1,0.8,1.2)")
    flows = []
    for aid, n, edges in rng.sample(cands, min(PAPER_BG_AREAS, len(cands))):
        begin = round(rng.uniform(*begin_window), 1)
        park = round(rng.uniform(p.park_time_min, p.park_time_max), 1)
        flows.append((begin, aid, n, edges, park))
    for begin, aid, n, edges, park in sorted(flows):
        f = ET.SubElement(root, "flow", id=f"bg_{aid[3:]}", type="bg", begin=_fmt(begin),
                          period=f"exp({_fmt(1.0 / PAPER_BG_MEAN_HEADWAY)})", number=str(n))
        ET.SubElement(f, "route", edges=" ".join(edges))
        ET.SubElement(f, "stop", parkingArea=aid, duration=_fmt(park), parking="true")
    _write_xml(root, path)


def make_paper_lot(out_dir: str | Path, background_begin: tuple[float, float] = PAPER_BG_BEGIN) -> LotFiles:
    """The lot and scenario of the paper's simulation (section VI, Fig. 4-7): ``paper_lot.*``.

    ego1 gets three bays (the Global Planner picks the bottom-aisle one, blocked by jam 1 behind
    parked cars; then the middle-aisle one, blocked by jam 2; it parks in the uppermost one);
    ego2..ego4 enter after it; the background cars are SUMO flows in ``PAPER_BG_FILE``.
    ``background_begin``: the window (s) the flows' begin times are drawn from (the committed
    scenario: ``PAPER_BG_BEGIN`` = 0-60 s, the traffic among the AVPs from the start; until issue 16
    it was 75-150 s, after ego1's critical events, docs/traffic.md).
    """
    import sumolib

    layout = lot_layout(PAPER_PARAMS)
    ego1 = tuple(_middle_free_bay(layout, aid) for aid in PAPER_EGO1_AREAS)
    avp = [AvpSpec("ego1", 5.0, ego1)] + [AvpSpec(v, t, (bay,)) for v, t, bay in PAPER_OTHER_AVPS]
    jams = [ScriptedSpec(vid, 0.0, (edge,), depart_pos=round(pos - 0.2, 3), stop_lane=first_lane(edge), stop_pos=pos)
            for vid, edge, pos in PAPER_JAMS]
    files = make_lot(PAPER_PARAMS, out_dir, "paper_lot", avp, jams)
    net = sumolib.net.readNet(str(files.net))
    reserved: dict[str, int] = {}
    for spec in avp:
        for bay in spec.bays or ():
            aid, _, idx = bay.rpartition(":")
            reserved[aid] = min(reserved.get(aid, int(idx)), int(idx))
    bg = files.sumocfg.with_name(PAPER_BG_FILE)
    # background cars keep off the jammed lanes (they would queue there for good) and off the lanes of
    # the AVPs' bays (a SUMO car does not see an AVP that leaves its lane to manoeuvre into a bay)
    avoid = {e for _, e, _ in PAPER_JAMS} | {layout.area(r).edge for r in reserved}
    _write_paper_background(PAPER_PARAMS, layout, net, reserved, avoid, bg, background_begin)
    conf = ET.parse(files.sumocfg).getroot()
    conf.find("input/route-files").set("value", f"{files.rou.name},{bg.name}")  # type: ignore[union-attr]
    _write_xml(conf, files.sumocfg)
    return files


# -- CLI ------------------------------------------------------------------------------------------
def _add_args(ap: argparse.ArgumentParser) -> None:
    d = LotParams()
    ap.add_argument("out_dir", metavar="OUT_DIR", help="directory to write the lot files into")
    ap.add_argument("--paper", action="store_true", help="write the paper's lot (ignores the other options)")
    ap.add_argument("--name", default="lot", help="base name of the files (default: lot)")
    ap.add_argument("--aisles", type=int, default=d.aisles, help="horizontal roads incl. perimeter")
    ap.add_argument("--cross-aisles", type=int, default=d.cross_aisles, help="vertical roads incl. perimeter")
    ap.add_argument("--aisle-length", type=float, default=d.aisle_length, help="block length (m)")
    ap.add_argument("--bays-per-side", type=int, default=d.bays_per_side)
    ap.add_argument("--lane-width", type=float, default=d.lane_width, help="m (3.2-3.5)")
    ap.add_argument("--bay-width", type=float, default=d.bay_width, help="m")
    ap.add_argument("--bay-length", type=float, default=d.bay_length, help="m")
    ap.add_argument("--row-spacing", type=float, default=0.0, help="m between horizontal roads (0 = minimum)")
    ap.add_argument("--junction-type", default=d.junction_type, choices=JUNCTION_TYPES)
    ap.add_argument("--stop-junctions", default="", help="comma-separated node ids made allway_stop")
    ap.add_argument("--occupancy", type=float, default=d.occupancy, help="fraction of bays occupied")
    ap.add_argument("--seed", type=int, default=d.seed)
    ap.add_argument("--arrivals-per-hour", type=float, default=d.arrivals_per_hour)
    ap.add_argument("--duration", type=float, default=d.duration, help="s over which arrivals are generated")
    ap.add_argument("--pedestrians", type=float, default=d.pedestrians_per_hour, metavar="PER_HOUR",
                    help="drivers walking between their bays and the entry, per hour (default 0: none)")
    ap.add_argument("--entries", type=int, default=d.entries, metavar="K",
                    help="drop-off entries, each with its exit, on the west and east sides (default 1: the west "
                         "one at the middle row); background arrivals are spread over them from --seed")
    ap.add_argument("--avp-parking", choices=("bay", "proximity"), default=None,
                    help="the AVPs' valet cycle, written as the avp vType's avp.parking param: into the bay, "
                         "or stop at the proximity pose (the paper's); default: no param (in the bay unless "
                         "the run's [parking] enabled says otherwise)")


def register_cli(subparsers) -> argparse.ArgumentParser:
    """Add the ``make-lot`` subcommand to an argparse subparsers object."""
    ap = subparsers.add_parser("make-lot", help="generate a parking lot (SUMO files)",
                               description="Generate a parking lot as plain SUMO files and build its net.")
    _add_args(ap)
    ap.set_defaults(func=run_cli)
    return ap


def run_cli(args: argparse.Namespace) -> int:
    """Run ``make-lot``; returns the exit status (errors: one line on stderr, status 2)."""
    try:
        if args.paper:
            files = make_paper_lot(args.out_dir)
        else:
            stops = tuple(s.strip() for s in args.stop_junctions.split(",") if s.strip())
            params = LotParams(aisles=args.aisles, cross_aisles=args.cross_aisles, aisle_length=args.aisle_length,
                               bays_per_side=args.bays_per_side, lane_width=args.lane_width,
                               bay_width=args.bay_width, bay_length=args.bay_length, row_spacing=args.row_spacing,
                               junction_type=args.junction_type, stop_junctions=stops, occupancy=args.occupancy,
                               seed=args.seed, arrivals_per_hour=args.arrivals_per_hour, duration=args.duration,
                               pedestrians_per_hour=args.pedestrians, avp_parking=args.avp_parking or "",
                               entries=args.entries)
            files = make_lot(params, args.out_dir, args.name)
    except AvpError as exc:
        print(f"make-lot: error: {exc}", file=sys.stderr)
        return 2
    print(files.sumocfg)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m avp_sumo.infrastructure.lotgen", description=__doc__.splitlines()[0])
    _add_args(ap)
    return run_cli(ap.parse_args(argv))


if __name__ == "__main__":
    raise SystemExit(main())
