"""Build the V2I drop-off message from a SUMO scenario (the infrastructure side).

This is the only module of avp_sumo that reads SUMO networks (with sumolib).
It turns a ``.sumocfg`` (net + additional + route files) into a
:class:`Scenario`, and a scenario plus a vehicle id into the
:class:`~avp_sumo.infrastructure.v2i.V2IMessage` that the ego receives.

Waypoint map. For every lane of every normal edge that passenger cars may use:

* a node at the lane start and one at the lane end (heading of the first /
  last shape segment); a lane end is a junction entry (stop line), a lane
  start a junction exit;
* a node at each further shape vertex where the lane bends (none on the
  straight lanes of generated lots);
* one *bay access* node per bay whose parkingArea lies on that lane: the
  projection of the bay centre onto the lane centreline, lane heading;
* the vehicle's drop-off node at its departure position.

Flags. ``stop`` is set on a lane-end node whose outgoing links are stop or
all-way-stop links (link state ``s``/``w``), or whose junction carries
``<param key="avp.stop" value="true"/>`` (``"false"`` clears it).
``perimeter`` is set on the nodes of edges that run along the boundary of
the convex hull of the junctions (both junctions and the edge's midpoint on
it), after pruning spurs (junctions with at most one neighbour, such as the
entry road's far end, whatever its SUMO junction type): the outer ring.
The 4-way list holds the lane-start/-end nodes at junctions with 4 incoming
and 4 outgoing normal edges.

Bays. Explicit ``<space x y angle width length/>``: SUMO places a parked car's
front bumper at (x, y) with compass angle (180 − angle) mod 360, i.e. internal
heading ``angle − 90°``; the bay rectangle is SUMO's lot rectangle, extending
``length`` back from (x, y). ``roadsideCapacity`` areas are laid out as SUMO 1.28
does (measured with libsumo, see :func:`_roadside_bays`): ``capacity`` lots of
equal length (endPos − startPos)/capacity along the lane, each rectangle
rotated clockwise by ``angle`` from the lane direction and touching the lane's
right edge. Bay heading in the message is the heading a car parked in the bay
faces.
"""

from __future__ import annotations

import gzip
import heapq
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from avp_sumo.basetypes import make_bay_id
from avp_sumo.configtools import parse_sumo_bool
from avp_sumo.errors import NoFreeBayError, ScenarioError, UnknownIdError
from avp_sumo.infrastructure.v2i import Bay, FoeLine, V2IMessage, Waypoint, Yield

DEFAULT_BAYS = 3  # bays assigned when the vehicle has no avp.bays param
_DEPART_LANES = {"random", "free", "allowed", "best", "first"}
_DEPART_POSITIONS = {"random", "free", "random_free", "base", "last", "stop", "splitFront"}
LC_STEP = 5.0  # m between lane-change nodes on lanes with a neighbour lane
LC_MIN, LC_MAX = 5.0, 40.0  # m: lane-change successors are offered this far ahead on the neighbour lane
TIGHT_TURN_RADIUS = 6.3  # m: SUMO turns tighter than this get approach nodes (a car's r_min is ~5.9 m)
APPROACH = (2.0, 4.0, 6.0, 8.0, 10.0, 12.0)  # m before a lane end / after a lane start: where a turn may begin
MAX_SAMPLE_DS = 5.0  # m: largest spacing of the samples of a curved lane
MAX_SAMPLE_DH = math.radians(8.0)  # largest heading change between consecutive samples (tolerance: 10°)
ROUND_GROW = 0.0075  # m: the drivable area grows by this before its 1 cm rounding (half a cell's diagonal)
FILLET_DEV = 0.25  # lane widths: how far a curved lane's rounded vertex may cut its polyline corner
MIN_SPACE_LENGTH, MIN_SPACE_WIDTH = 2.0, 1.0  # m: roadside spaces below either fit no car (not laid out)
BAY_MARGIN_LENGTH = 0.0  # m a bay must exceed the vehicle's length by (SUMO parks a 5 m car in a 5 m space)
BAY_MARGIN_WIDTH = 0.2  # m ... and its width
_STOP_STATES = {"s", "w"}
YIELD_APPROACH_M = 40.0  # m of a foe's approach lane (before the junction) in a Yield's foe line


@dataclass(frozen=True, slots=True)
class BayInfo:
    """One parking space as laid out in SUMO, in the internal frame (m, rad)."""

    id: str  # "parkingAreaId:spaceIndex"
    area: str
    index: int
    lane: str
    x: float  # bay rectangle centre
    y: float
    heading: float  # the heading a parked car faces
    width: float
    length: float
    front_x: float  # where SUMO puts a parked car's front bumper
    front_y: float


@dataclass(frozen=True, slots=True)
class VehicleInfo:
    """A vehicle from the route files, as far as the infrastructure cares."""

    id: str
    type: str
    depart: float
    first_edge: str
    depart_lane: int
    depart_pos: float | None
    params: dict[str, str]
    is_avp: bool
    stop_area: str | None  # parkingArea of its first stop, if any
    stop_until: float | None  # when that stop ends (s); None = open-ended
    depart_lane_spec: str = "first"  # SUMO's departLane as written (default "first")
    depart_pos_spec: str = "base"  # SUMO's departPos as written (default "base")
    depart_speed_spec: str = "0"  # SUMO's departSpeed as written (default 0)
    route: tuple[str, ...] = ()  # the route's edges
    # the scenario's valet cycle for an AVP (the avp.parking param of the vehicle, else of its vType):
    # "bay" (the manoeuvre into the bay), "proximity" (stop at the proximity pose, as the paper), "" (not said)
    parking: str = ""


@dataclass
class Scenario:
    """A loaded SUMO scenario: files, net, parking areas, vehicles."""

    sumocfg: Path
    net_file: Path
    additional_files: tuple[Path, ...]
    route_files: tuple[Path, ...]
    net: object  # sumolib.net.Net
    bays: dict[str, BayInfo]
    areas: dict[str, tuple[BayInfo, ...]]
    vehicles: dict[str, VehicleInfo]
    vtypes: dict[str, dict[str, str]] = field(default_factory=dict)
    vtype_attrs: dict[str, dict[str, str]] = field(default_factory=dict)  # vType XML attributes (vClass, length…)
    lefthand: bool = False  # the net's lefthand="true"
    lane_changes: dict[str, tuple[str | None, str | None]] = field(default_factory=dict)  # changeLeft/Right
    rejected_areas: dict[str, str] = field(default_factory=dict)  # area id -> why its spaces are no bays
    _graphs: dict[str, _LaneGraph] = field(default_factory=dict)

    @property
    def avp_ids(self) -> list[str]:
        """Ids of the AVP-tagged vehicles, in departure order."""
        return [v.id for v in sorted(self.vehicles.values(), key=lambda v: (v.depart, v.id)) if v.is_avp]

    def lane_graph(self, vclass: str = "passenger") -> _LaneGraph:
        """Lane topology for the lanes ``vclass`` may use (cached per class)."""
        g = self._graphs.get(vclass)
        if g is None:
            g = self._graphs[vclass] = _LaneGraph(self, vclass)
        return g

    def vclass_of(self, vehicle_id: str) -> str:
        """SUMO vehicle class of a vehicle (its vType's ``vClass``; SUMO's default is passenger)."""
        v = vehicle(self, vehicle_id)
        return self.vtype_attrs.get(v.type, {}).get("vClass", "passenger") or "passenger"

    def vehicle_size(self, vehicle_id: str) -> tuple[float, float]:
        """(length, width) in m of a vehicle's vType (SUMO's passenger defaults 5.0 × 1.8)."""
        v = vehicle(self, vehicle_id)
        a = self.vtype_attrs.get(v.type, {})
        try:
            return float(a.get("length", 5.0)), float(a.get("width", 1.8))
        except ValueError:
            raise ScenarioError(f"vType {v.type!r} has a non-numeric length or width") from None


# ----------------------------------------------------------------------------- loading
def _read_xml(path: Path, what: str) -> ET.Element:
    """Parse an XML file, gzipped or not (SUMO reads both; it tells them by the gzip magic bytes)."""
    if not path.is_file():
        raise ScenarioError(f"{what} not found: {path}")
    try:
        with open(path, "rb") as fh:
            gz = fh.read(2) == b"\x1f\x8b"
        if gz:
            with gzip.open(path, "rb") as fh:
                return ET.parse(fh).getroot()
        return ET.parse(path).getroot()
    except (gzip.BadGzipFile, EOFError) as exc:
        raise ScenarioError(f"cannot read {what} {path}: broken gzip data ({exc})") from None
    except ET.ParseError as exc:
        raise ScenarioError(f"malformed XML in {path}: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"cannot read {what} {path}: {exc.strerror or exc}") from None


def _cfg_files(root: ET.Element, key: str, base: Path) -> tuple[Path, ...]:
    out: list[Path] = []
    for el in root.iter(key):
        value = el.get("value", "")
        for part in value.replace(" ", ",").split(","):
            if part:
                p = Path(part)
                out.append(p if p.is_absolute() else (base / p))
    return tuple(out)


def load_scenario(sumocfg: str | os.PathLike[str]) -> Scenario:
    """Load a scenario from a ``.sumocfg``; raises :class:`ScenarioError` on bad input."""
    cfg = Path(sumocfg)
    root = _read_xml(cfg, "scenario file")
    if root.tag != "configuration":
        raise ScenarioError(f"{cfg} is not a SUMO configuration (root element <{root.tag}>)")
    base = cfg.parent
    nets = _cfg_files(root, "net-file", base)
    if not nets:
        raise ScenarioError(f"{cfg} names no net-file")
    adds = _cfg_files(root, "additional-files", base)
    routes = _cfg_files(root, "route-files", base)
    return load_files(nets[0], adds, routes, sumocfg=cfg)


def _read_vtypes(root: ET.Element, vtypes: dict[str, dict[str, str]],
                 vtype_attrs: dict[str, dict[str, str]]) -> None:
    """Add the ``<vType>`` elements of ``root`` to ``vtypes`` (their params) and ``vtype_attrs``."""
    for vt in root.iter("vType"):
        vtypes[vt.get("id", "")] = {p.get("key", ""): p.get("value", "") for p in vt.iter("param")}
        vtype_attrs[vt.get("id", "")] = dict(vt.attrib)


def load_files(net_file: Path, additional_files: Iterable[Path], route_files: Iterable[Path],
               sumocfg: Path | None = None) -> Scenario:
    """Load a scenario from explicit net, additional and route files.

    Long: one pass over each file in SUMO's order (net, additionals, routes), each part short;
    the net is read once by sumolib and once as XML for what sumolib drops (lefthand, changeLeft/Right).
    """
    import sumolib  # the only sumolib user of the package

    net_file = Path(net_file)
    adds = tuple(Path(p) for p in additional_files)
    routes = tuple(Path(p) for p in route_files)
    root = _read_xml(net_file, "net file")  # clear errors for missing / malformed files
    if root.tag != "net":
        raise ScenarioError(f"{net_file} is not a SUMO network (root element <{root.tag}>)")
    try:
        net = sumolib.net.readNet(str(net_file), withInternal=True, withPedestrianConnections=False)
    except Exception as exc:  # sumolib raises assorted errors on broken nets
        raise ScenarioError(f"cannot read net {net_file}: {exc}") from None
    lefthand = (root.get("lefthand", "false") or "false").lower() in ("true", "1", "yes", "on", "x")
    lane_changes: dict[str, tuple[str | None, str | None]] = {}
    for ln_el in root.iter("lane"):
        cl, cr = ln_el.get("changeLeft"), ln_el.get("changeRight")
        if cl is not None or cr is not None:
            lane_changes[ln_el.get("id", "")] = (cl, cr)
    del root
    bays: dict[str, BayInfo] = {}
    areas: dict[str, tuple[BayInfo, ...]] = {}
    vtypes: dict[str, dict[str, str]] = {}
    vtype_attrs: dict[str, dict[str, str]] = {}
    rejected_areas: dict[str, str] = {}
    for add in adds:
        root = _read_xml(add, "additional file")
        _read_vtypes(root, vtypes, vtype_attrs)  # SUMO also takes vTypes from additional files
        for pa in root.iter("parkingArea"):
            aid = pa.get("id", "")
            if aid in areas:
                raise ScenarioError(f"{add}: parkingArea id {aid!r} is defined twice")
            area_bays = _area_bays(net, pa, add, lefthand, rejected_areas)
            for b in area_bays:
                bays[b.id] = b
            areas[aid] = tuple(area_bays)  # linear in the file: no scan of all bays per area
    if not areas or not bays:
        raise ScenarioError(f"scenario {sumocfg or net_file} has no parkingArea with bays")
    vehicles: dict[str, VehicleInfo] = {}
    named_routes: dict[str, list[str]] = {}
    for rf in routes:
        root = _read_xml(rf, "route file")
        _read_vtypes(root, vtypes, vtype_attrs)
        for r in root.iter("route"):
            if r.get("id"):
                named_routes[r.get("id", "")] = r.get("edges", "").split()
        for v in root:
            if v.tag not in ("vehicle", "trip"):
                continue
            info = _vehicle_info(v, vtypes, named_routes, rf, net, areas)
            if info.id in vehicles:
                raise ScenarioError(f"{rf}: vehicle id {info.id!r} is defined twice")
            vehicles[info.id] = info
    sc = Scenario(sumocfg or net_file, net_file, adds, routes, net, bays, areas, vehicles, vtypes,
                  vtype_attrs, lefthand, lane_changes, rejected_areas)
    return sc


def _area_bays(net: object, pa: ET.Element, add: Path, lefthand: bool = False,
               rejected: dict[str, str] | None = None) -> list[BayInfo]:
    aid = pa.get("id")
    if not aid:
        raise ScenarioError(f"{add}: a parkingArea has no id")
    lane_id = pa.get("lane", "")
    try:
        lane = net.getLane(lane_id)  # type: ignore[attr-defined]
    except KeyError:
        raise UnknownIdError(f"{add}: parkingArea {aid!r} is on unknown lane {lane_id!r}") from None
    try:
        width = float(pa.get("width", "0") or 0)
        length = float(pa.get("length", "0") or 0)
        angle = float(pa.get("angle", "0") or 0)
        start = float(pa.get("startPos", "0") or 0)
        end = float(pa.get("endPos", str(lane.getLength())) or lane.getLength())
        capacity = int(pa.get("roadsideCapacity", "0") or 0)
        on_road = (pa.get("onRoad", "false") or "false").lower() in ("true", "1", "yes", "on", "x")
    except ValueError as exc:
        raise ScenarioError(f"{add}: parkingArea {aid!r} has a non-numeric attribute ({exc})") from None
    lane_len = lane.getLength()  # type: ignore[attr-defined]
    if start < 0:
        start += lane_len
    if end < 0:
        end += lane_len
    if (pa.get("friendlyPos", "false") or "false").lower() in ("true", "1", "yes", "on", "x"):
        start, end = max(start, 0.0), min(end, lane_len)
    if not (0.0 <= start < end <= lane_len + 1e-3):  # SUMO refuses such an area ("Invalid position")
        raise ScenarioError(f"{add}: parkingArea {aid!r} has invalid startPos/endPos {start:g}/{end:g} "
                            f"on lane {lane_id!r} of length {lane_len:g} m")
    if capacity < 0 or width < 0 or length < 0:
        raise ScenarioError(f"{add}: parkingArea {aid!r} has a negative roadsideCapacity, width or length")
    if width == 0:
        width = 3.2  # SUMO_const_laneWidth
    out: list[BayInfo] = []
    default_len = length if length > 0 else ((end - start) / capacity if capacity > 0 else 7.5)
    if capacity > 0 and (default_len < MIN_SPACE_LENGTH or width < MIN_SPACE_WIDTH):
        # a garage-style area (roadsideCapacity 1000 on 10 m): its spaces fit no car; laying out
        # thousands of centimetre "bays" would only cost time
        if rejected is not None:
            rejected[aid] = (f"parkingArea {aid!r}: its {capacity} roadside spaces are {default_len:.2f} m long and "
                             f"{width:.2f} m wide, too small for any car: no bays")
        capacity = 0
    if capacity > 0:
        out.extend(_roadside_bays(aid, lane, start, end, capacity, width, default_len, angle, on_road, lefthand))
    for el in pa.iter("space"):
        try:
            sx, sy = float(el.get("x", "nan")), float(el.get("y", "nan"))
            sa = float(el.get("angle", str(angle)))
            sw = float(el.get("width", str(width)))
            sl = float(el.get("length", str(default_len)))
        except ValueError as exc:
            raise ScenarioError(f"{add}: a space of parkingArea {aid!r} has a non-numeric attribute ({exc})") from None
        if not (math.isfinite(sx) and math.isfinite(sy)):
            raise ScenarioError(f"{add}: a space of parkingArea {aid!r} lacks x or y")
        out.append(_bay(aid, len(out), lane_id, sx, sy, sa, sw, sl))
    return out


def _bay(aid: str, idx: int, lane: str, fx: float, fy: float, rotation_deg: float, w: float, l: float) -> BayInfo:
    # SUMO: vehicle angle = rotation − 90° in its internal (math) frame; (fx, fy) is the front bumper.
    h = math.radians(rotation_deg - 90.0)
    h = (h + math.pi) % (2 * math.pi) - math.pi
    cx, cy = fx - 0.5 * l * math.cos(h), fy - 0.5 * l * math.sin(h)
    return BayInfo(make_bay_id(aid, idx), aid, idx, lane, cx, cy, h, w, l, fx, fy)


def _roadside_bays(aid: str, lane: object, start: float, end: float, capacity: int, width: float,
                   length: float, angle: float, on_road: bool = False, lefthand: bool = False) -> list[BayInfo]:
    """Lots of a ``roadsideCapacity`` area as SUMO 1.28 lays them out (right-hand traffic).

    Measured against libsumo (tests/integration/test_roadside.py): the area's lane
    stretch is moved right by (lane width + area width)/2; lot ``i`` has its mid point
    ``m`` at (i + 0.5)·(endPos − startPos)/capacity along it. A parked car faces the
    lane direction rotated *clockwise* by ``angle``; its ``width`` × ``length`` rectangle
    is centred abreast of ``m`` and pushed away from the lane until its nearest corner
    touches the lane's right edge, i.e. its centre lies
    ``length/2·|sin a| + width/2·|cos a| − width/2`` right of ``m``. The front bumper
    (SUMO's reported position) is ``length/2`` ahead of that centre, except for
    ``angle == 0`` where SUMO puts it at the lot's downstream end. ``onRoad``
    areas: the car stops on the lane centreline, front at the lot's end, facing
    the lane direction (whatever ``angle``). In a left-hand net everything is
    mirrored: the lots lie left of the lane, rotated counter-clockwise by ``angle``.
    """
    side = -1.0 if lefthand else 1.0  # +1: lots right of the lane
    shape = np.asarray(lane.getShape(), dtype=float)  # type: ignore[attr-defined]
    # lane positions → shape positions (SUMO's interpolateLanePosToGeometryPos)
    geom = float(_cumlen(shape)[-1]) / (lane.getLength() or 1.0)  # type: ignore[attr-defined]
    shape = _subpart(shape, start * geom, end * geom)
    if not on_road:
        shape = _move_right(shape, side * (0.5 * lane.getWidth() + 0.5 * width))  # type: ignore[attr-defined]
    dim = (end - start) / capacity * geom
    a = math.radians(angle)
    push = 0.5 * length * abs(math.sin(a)) + 0.5 * width * abs(math.cos(a)) - 0.5 * width
    out = []
    for i in range(capacity):
        f = _position_at(shape, dim * i)
        s = _position_at(shape, dim * (i + 1))
        lane_h = math.atan2(s[1] - f[1], s[0] - f[0])
        mid = _position_at(shape, dim * (i + 0.5))
        right = side * np.array([math.sin(lane_h), -math.cos(lane_h)])
        h = lane_h - side * a
        centre = mid + push * right
        front = centre + 0.5 * length * np.array([math.cos(h), math.sin(h)])
        if angle == 0.0 or on_road:
            front = s  # SUMO special-cases angle 0: the front bumper sits at the lot's end
        if on_road:
            h = lane_h
        # _bay takes SUMO's space rotation (internal heading + 90°)
        out.append(_bay(aid, i, lane.getID(), float(front[0]), float(front[1]),  # type: ignore[attr-defined]
                        math.degrees(h) + 90.0, width, length))
    return out


def _cumlen(shape: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(shape, axis=0).T))])


def _position_at(shape: np.ndarray, s: float) -> np.ndarray:
    cl = _cumlen(shape)
    s = min(max(s, 0.0), cl[-1])
    return np.array([np.interp(s, cl, shape[:, 0]), np.interp(s, cl, shape[:, 1])])


def _subpart(shape: np.ndarray, a: float, b: float) -> np.ndarray:
    cl = _cumlen(shape)
    inner = [shape[i] for i in range(len(shape)) if a < cl[i] < b]
    return np.array([_position_at(shape, a), *inner, _position_at(shape, b)])


def _move_right(shape: np.ndarray, d: float) -> np.ndarray:
    out = shape.copy()
    for i in range(len(shape)):
        j0, j1 = max(i - 1, 0), min(i + 1, len(shape) - 1)
        t = shape[j1] - shape[j0]
        t = t / (np.hypot(*t) or 1.0)
        out[i] = shape[i] + d * np.array([t[1], -t[0]])
    return out


def _vehicle_info(v: ET.Element, vtypes: dict[str, dict[str, str]], named: dict[str, list[str]],
                  rf: Path, net: object, areas: dict[str, tuple[BayInfo, ...]]) -> VehicleInfo:
    vid = v.get("id", "")
    if not vid:
        raise ScenarioError(f"{rf}: a vehicle has no id")
    vtype = v.get("type", "DEFAULT_VEHTYPE")
    params = {p.get("key", ""): p.get("value", "") for p in v.findall("param")}
    tparams = vtypes.get(vtype, {})
    is_avp = _avp_tag(vid, vtype, params, tparams, rf)
    try:
        depart = float(v.get("depart", "0"))
    except ValueError:
        depart = 0.0
    edges: list[str] = []
    r = v.find("route")
    if r is not None:
        edges = r.get("edges", "").split()
    elif v.get("route"):
        edges = named.get(v.get("route", ""), [])
    elif v.get("from"):
        edges = [v.get("from", "")]
    if not edges:
        raise ScenarioError(f"{rf}: vehicle {vid!r} has no route")
    for e in edges:
        if not net.hasEdge(e):  # type: ignore[attr-defined]
            raise UnknownIdError(f"{rf}: vehicle {vid!r} has unknown edge {e!r} in its route")
    dl = v.get("departLane", "first") or "first"
    dp = v.get("departPos")
    if not (dl.isdigit() or dl in _DEPART_LANES):
        raise ScenarioError(f"{rf}: vehicle {vid!r} has invalid departLane {dl!r}")
    if dp is not None and not (_is_number(dp) or dp in _DEPART_POSITIONS):
        raise ScenarioError(f"{rf}: vehicle {vid!r} has invalid departPos {dp!r}")
    for st in v.iter("stop"):
        pa = st.get("parkingArea")
        if pa is not None and pa not in areas:
            raise UnknownIdError(f"{rf}: vehicle {vid!r} stops at unknown parkingArea {pa!r}")
    stop = v.find("stop")
    area = stop.get("parkingArea") if stop is not None else None
    until: float | None = None
    if stop is not None:
        try:
            if stop.get("until"):
                until = float(stop.get("until", "0"))
            elif stop.get("duration"):
                until = depart + float(stop.get("duration", "0"))
        except ValueError:
            raise ScenarioError(f"{rf}: vehicle {vid!r} has a stop with a non-numeric until/duration") from None
    if is_avp:
        _check_avp_departure(vid, rf, dl, dp, edges[0], net)
    return VehicleInfo(vid, vtype, depart, edges[0], int(dl) if dl.isdigit() else 0,
                       float(dp) if dp is not None and _is_number(dp) else None, params, is_avp, area, until,
                       dl, dp or "base", v.get("departSpeed", "0") or "0", tuple(edges),
                       _avp_parking(vid, vtype, params, tparams, rf) if is_avp else "")


def _avp_tag(vid: str, vtype: str, params: dict[str, str], tparams: dict[str, str], rf: Path) -> bool:
    """The ``avp`` param of the vehicle (else of its vType) as SUMO reads a boolean; ScenarioError otherwise."""
    where, raw = (f"vehicle {vid!r}", params["avp"]) if "avp" in params else (f"vType {vtype!r}", tparams.get("avp"))
    if raw is None:
        return False
    val = parse_sumo_bool(raw)
    if val is None:
        raise ScenarioError(f"{rf}: {where}: param avp={raw!r} is not a boolean (true/false, 1/0, yes/no)")
    return val


#: values of the ``avp.parking`` param (ParkingConfig.enabled unset lets the scenario choose)
AVP_PARKING = ("bay", "proximity")


def _avp_parking(vid: str, vtype: str, params: dict[str, str], tparams: dict[str, str], rf: Path) -> str:
    """The ``avp.parking`` param of the vehicle (else of its vType): ``"bay"``, ``"proximity"`` or ``""``."""
    key = "avp.parking"
    where, raw = (f"vehicle {vid!r}", params[key]) if key in params else (f"vType {vtype!r}", tparams.get(key))
    if raw is None:
        return ""
    val = raw.strip().lower()
    if val not in AVP_PARKING:
        raise ScenarioError(f"{rf}: {where}: param avp.parking={raw!r} is not one of {', '.join(AVP_PARKING)}")
    return val


def _check_avp_departure(vid: str, rf: Path, lane: str, pos: str | None, edge_id: str, net: object) -> None:
    """An AVP's drop-off comes from departLane / departPos: only values that name one place are accepted."""
    edge = net.getEdge(edge_id)  # type: ignore[attr-defined]
    n = len(edge.getLanes())
    if lane not in ("first",) and not (lane.isdigit() and int(lane) < n):
        raise ScenarioError(f"{rf}: AVP vehicle {vid!r}: departLane={lane!r} is not supported "
                            f"(a lane index 0..{n - 1} of edge {edge_id!r}, or 'first')")
    if pos is None or pos == "base":
        return
    length = float(edge.getLength())
    if not _is_number(pos) or not math.isfinite(float(pos)):
        raise ScenarioError(f"{rf}: AVP vehicle {vid!r}: departPos={pos!r} is not supported "
                            f"(a position in m on edge {edge_id!r}, or 'base')")
    if not -length <= float(pos) <= length:
        raise ScenarioError(f"{rf}: AVP vehicle {vid!r}: departPos={pos} is off edge {edge_id!r} "
                            f"(length {length:.2f} m)")


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


# ----------------------------------------------------------------------------- waypoint map
class _LaneGraph:
    """Lane-level topology used to lay out waypoints and to measure driving distance.

    ``lanes``: the normal lanes ``vclass`` may use; ``succ``: per lane its SUMO
    connections to such lanes (U-turns excluded) as (to lane, internal length m,
    internal lane chain); ``turnarounds``: per lane its turnaround connections
    (SUMO direction ``t``, ``T`` in a left-hand net) in the same form, kept apart so that distances, approach
    nodes and the drivable area stay as without them (the graph makes them U-turn
    arcs, a multi-point turn inside the area); ``changes``: per lane the neighbour lanes of the same
    edge a car may change to (both allow ``vclass`` and the lane's
    ``changeLeft``/``changeRight`` permits it).

    Long class: its topology queries share the index maps built once from the net.
    """

    def __init__(self, sc: Scenario, vclass: str = "passenger") -> None:
        net = sc.net
        self._net = net
        self.vclass = vclass
        self.lanes: dict[str, object] = {}
        for e in net.getEdges(withInternal=False):  # type: ignore[attr-defined]
            if e.getFunction() != "":
                continue
            for ln in e.getLanes():
                if ln.allows(vclass):
                    self.lanes[ln.getID()] = ln
        # lane-level successor map with connection lengths (via internal lanes)
        self.succ: dict[str, list[tuple[str, float, tuple[object, ...]]]] = {lid: [] for lid in self.lanes}
        self.turnarounds: dict[str, list[tuple[str, float, tuple[object, ...]]]] = {lid: [] for lid in self.lanes}
        for lid, ln in self.lanes.items():
            for c in ln.getOutgoing():  # type: ignore[attr-defined]
                to = c.getToLane().getID()
                if to not in self.lanes:
                    continue
                via_len = 0.0
                chain: list[object] = []
                via = c.getViaLaneID()
                while via and len(chain) < 16:
                    vl = net.getLane(via)  # type: ignore[attr-defined]
                    chain.append(vl)
                    via_len += vl.getLength()
                    outs = vl.getOutgoing()
                    # internal lanes can chain (":n_8_0 -> :n_13_0") before the target lane: sumolib
                    # lists the internal lane's connection to the target with the next internal lane as via
                    via = outs[0].getViaLaneID() if outs else ""
                # turnarounds: "t", and "T" in a left-hand net (it was a plain connection here before)
                turnaround = c.getDirection() in ("t", "T")
                (self.turnarounds if turnaround else self.succ)[lid].append((to, via_len, tuple(chain)))
        self.changes: dict[str, list[str]] = {lid: [] for lid in self.lanes}
        for lid, ln in self.lanes.items():
            lanes = ln.getEdge().getLanes()  # type: ignore[attr-defined]
            i = ln.getIndex()  # type: ignore[attr-defined]
            perm = sc.lane_changes.get(lid, (None, None))
            for j, allowed in ((i + 1, perm[0]), (i - 1, perm[1])):  # SUMO: left = index + 1
                if 0 <= j < len(lanes) and lanes[j].getID() in self.lanes and _change_allowed(allowed, vclass):
                    self.changes[lid].append(lanes[j].getID())
        # lanes ending in / starting from a junction turn SUMO draws tighter than TIGHT_TURN_RADIUS
        self.tight_end: set[str] = set()
        self.tight_start: set[str] = set()
        for lid, conns in self.succ.items():
            for to, vl, chain in conns:
                if chain and _needs_approach(self.lanes[lid], self.lanes[to], vl, sc.lefthand):
                    self.tight_end.add(lid)
                    self.tight_start.add(to)
        self.perimeter_nodes, self._hull = self._perimeter_junctions(self.lanes.values())

    def yield_foes(self, lid: str, to: str) -> tuple[tuple[tuple[tuple[float, float], ...], float], ...]:
        """The foe links the connection ``lid`` → ``to`` must give way to, by its junction's logic.

        SUMO's request matrix (sumolib ``Node.forbids``): a foe link prohibits this one when the
        link must wait for vehicles approaching or on it (a minor link against the major road, the
        left of two equal-priority links in right-before-left). Per foe: its centre line (m) in
        driving direction, the last ``YIELD_APPROACH_M`` of its approach lane and its internal
        lanes, and the arc length (m) where it enters the junction. A stop link (state ``s`` or
        ``w``) gives () (it is a stop node, precedence type 1); so does a link without foes. Cached.
        """
        cache: dict[tuple[str, str], tuple] = self.__dict__.setdefault("_yield_foes", {})
        key = (lid, to)
        if key in cache:
            return cache[key]
        out: list[tuple[tuple[tuple[float, float], ...], float]] = []
        ln = self.lanes[lid]
        conn = next((c for c in ln.getOutgoing() if c.getToLane().getID() == to), None)  # type: ignore[attr-defined]
        node = ln.getEdge().getToNode()  # type: ignore[attr-defined]
        if conn is not None and conn.getState() not in _STOP_STATES and hasattr(node, "forbids"):
            links = self._links(node)
            me = links.get(conn, -1)
            resp = getattr(node, "_prohibits", {}).get(me, "")
            for foe, k in links.items():
                # sumolib's Node.forbids(foe, conn), with the link indices computed once per node
                if foe is conn or foe.getFromLane() is ln or not 0 <= k < len(resp) or resp[-(k + 1)] != "1":
                    continue
                for item in self._foe_lines(foe):
                    if item not in out:  # ways that differ only further back are one
                        out.append(item)
        cache[key] = tuple(out)
        return cache[key]

    def _links(self, node: object) -> dict[object, int]:
        """The connections through ``node`` with their link index (sumolib ``Node.getLinkIndex``), cached."""
        cache: dict[str, dict[object, int]] = self.__dict__.setdefault("_link_cache", {})
        nid = node.getID()  # type: ignore[attr-defined]
        if nid not in cache:
            conns = [c for e in node.getIncoming() for fl in e.getLanes() for c in fl.getOutgoing()]  # type: ignore[attr-defined]
            cache[nid] = {c: node.getLinkIndex(c) for c in conns}  # type: ignore[attr-defined]
        return cache[nid]

    def _foe_lines(self, foe: object) -> list[tuple[tuple[tuple[float, float], ...], float]]:
        """The ways onto the connection ``foe`` (see :meth:`yield_foes`), cached per connection."""
        cache: dict[object, list[tuple[tuple[tuple[float, float], ...], float]]] = \
            self.__dict__.setdefault("_foe_line_cache", {})
        if foe in cache:
            return cache[foe]
        out: list[tuple[tuple[tuple[float, float], ...], float]] = []
        inner = [np.zeros((0, 2))]
        via = foe.getViaLaneID()  # type: ignore[attr-defined]
        while via and len(inner) < 16:  # internal lanes can chain (":n_8_0 -> :n_13_0")
            vl = self._net.getLane(via)  # type: ignore[attr-defined]
            inner.append(ln_shape(vl))
            outs = vl.getOutgoing()
            via = outs[0].getViaLaneID() if outs else ""
        for approach in self._approaches(foe.getFromLane()):  # type: ignore[attr-defined]
            total = float(_cumlen(approach)[-1])
            pts = _subpart(approach, total - YIELD_APPROACH_M, total) if total > YIELD_APPROACH_M else approach
            line = np.concatenate([pts, *inner])
            line = line[np.r_[True, np.hypot(*np.diff(line, axis=0).T) > 1e-6]]
            item = (tuple((round(float(x), 2), round(float(y), 2)) for x, y in line),
                    round(min(total, YIELD_APPROACH_M), 2))
            if len(line) >= 2 and item not in out:  # ways that differ only further back are one
                out.append(item)
        cache[foe] = out
        return out

    def _approaches(self, lane: object) -> list[np.ndarray]:
        """The ways (m, driving direction) onto ``lane``'s end: the lane itself, preceded through
        SUMO's connections (and their internal lanes) by the lanes before it until each reaches
        ``YIELD_APPROACH_M`` (at most 3 lanes back; U-turns left out)."""
        cache: dict[str, list[np.ndarray]] = self.__dict__.setdefault("_approach_cache", {})
        hit = cache.get(lane.getID())  # type: ignore[attr-defined]
        if hit is not None:
            return hit
        done: list[np.ndarray] = []
        cache[lane.getID()] = done  # type: ignore[attr-defined]
        todo = [(lane, ln_shape(lane), 0)]
        while todo:
            head, pts, depth = todo.pop()
            if float(_cumlen(pts)[-1]) >= YIELD_APPROACH_M or depth >= 3:
                done.append(pts)
                continue
            preds = [c for cs in head.getEdge().getIncoming().values() for c in cs  # type: ignore[attr-defined]
                     if c.getToLane() is head and c.getDirection() != "t"]
            if not preds:
                done.append(pts)
            for c in preds:
                parts = [ln_shape(c.getFromLane())]
                via = c.getViaLaneID()
                while via and len(parts) < 16:
                    vl = self._net.getLane(via)  # type: ignore[attr-defined]
                    parts.append(ln_shape(vl))
                    outs = vl.getOutgoing()
                    via = outs[0].getViaLaneID() if outs else ""
                todo.append((c.getFromLane(), np.concatenate([*parts, pts]), depth + 1))
        return done

    @staticmethod
    def _perimeter_junctions(lanes: Iterable[object]) -> tuple[set[str], list[tuple[np.ndarray, np.ndarray]]]:
        """Junctions on the outer ring: on the convex hull of the road graph's core.

        The core drops spurs: junctions with at most one neighbouring junction
        (the entry road's far end, whatever its SUMO type), repeatedly.
        """
        from scipy.spatial import ConvexHull, QhullError

        nbrs: dict[str, set[str]] = {}
        coords: dict[str, tuple[float, float]] = {}
        for ln in lanes:
            e = ln.getEdge()  # type: ignore[attr-defined]
            a, b = e.getFromNode(), e.getToNode()
            if a.getID() == b.getID():
                continue
            for n, m in ((a, b), (b, a)):
                nbrs.setdefault(n.getID(), set()).add(m.getID())
                coords[n.getID()] = tuple(n.getCoord()[:2])
        changed = True
        while changed:
            changed = False
            for nid in [k for k, v in nbrs.items() if len(v) <= 1]:
                for m in nbrs.pop(nid):
                    if m in nbrs:
                        nbrs[m].discard(nid)
                changed = True
        ids = sorted(nbrs)
        if len(ids) < 3:
            return set(ids), []
        pts = np.array([coords[i] for i in ids], dtype=float)
        try:
            hull = ConvexHull(pts)
        except (QhullError, ValueError):  # collinear or too few points: everything is "outer"
            return set(ids), []
        hv = pts[hull.vertices]
        segs = list(zip(hv, np.roll(hv, -1, axis=0), strict=True))
        out = {nid for nid, p in zip(ids, pts, strict=True) if _on_segments(p, segs)}
        return out, segs

    def on_perimeter(self, edge: object) -> bool:
        """True if the edge runs along the outer ring: both junctions and its midpoint on the hull."""
        a, b = edge.getFromNode(), edge.getToNode()  # type: ignore[attr-defined]
        if a.getID() not in self.perimeter_nodes or b.getID() not in self.perimeter_nodes:
            return False
        if not self._hull:
            return True
        mid = 0.5 * (np.asarray(a.getCoord()[:2], dtype=float) + np.asarray(b.getCoord()[:2], dtype=float))
        return _on_segments(mid, self._hull)

    def driving_distances(self, lane: str, pos: float) -> dict[str, float]:
        """Driving distance (m) from lane position ``pos`` to the *start* of every reachable lane."""
        dist: dict[str, float] = {}
        start_len = self.lanes[lane].getLength()  # type: ignore[attr-defined]
        heap: list[tuple[float, str]] = []
        for to, vl, _ in self.succ[lane]:
            heapq.heappush(heap, (start_len - pos + vl, to))
        for nb in self.changes[lane]:  # a lane change along the rest of the drop-off lane
            if start_len - pos > LC_MIN:
                for to, vl, _ in self.succ[nb]:
                    heapq.heappush(heap, (start_len - pos + vl, to))
        while heap:
            d, lid = heapq.heappop(heap)
            if lid in dist:
                continue
            dist[lid] = d
            ll = self.lanes[lid].getLength()  # type: ignore[attr-defined]
            for to, vl, _ in self.succ[lid]:
                if to not in dist:
                    heapq.heappush(heap, (d + ll + vl, to))
            for nb in self.changes[lid]:  # the neighbour lane's start is abreast of ours
                if nb not in dist and ll > LC_MIN:
                    heapq.heappush(heap, (d, nb))
        return dist


def _on_segments(p: np.ndarray, segs: list[tuple[np.ndarray, np.ndarray]], tol: float = 0.5) -> bool:
    """True if point p (m) lies within tol of one of the segments."""
    for a, b in segs:
        ab = b - a
        t = np.clip(np.dot(p - a, ab) / max(float(np.dot(ab, ab)), 1e-12), 0.0, 1.0)
        if float(np.hypot(*(a + t * ab - p))) < tol:
            return True
    return False


def _lane_pose_at(shape: np.ndarray, s: float) -> tuple[float, float, float]:
    cl = _cumlen(shape)
    s = min(max(s, 0.0), cl[-1])
    i = int(np.clip(np.searchsorted(cl, s, side="right") - 1, 0, len(shape) - 2))
    t = shape[i + 1] - shape[i]
    p = _position_at(shape, s)
    return float(p[0]), float(p[1]), math.atan2(t[1], t[0])


def _project(shape: np.ndarray, x: float, y: float) -> tuple[float, float]:
    """(arc length along the polyline, distance) of the nearest point to (x, y); the first segment wins ties."""
    a, b = shape[:-1], shape[1:]
    ab = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-24)
    t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / L2, 0.0, 1.0)
    qx, qy = a[:, 0] + t * ab[:, 0], a[:, 1] + t * ab[:, 1]
    d = np.hypot(x - qx, y - qy)
    i = int(np.argmin(d))
    seg = np.sqrt(L2)
    return float(np.sum(seg[:i]) + t[i] * seg[i]), float(d[i])


@dataclass
class _MapBuild:
    waypoints: list[Waypoint]
    access: dict[str, int]  # bay id -> waypoint id
    four_way: list[int]
    drop_off: int
    yields: list[Yield]
    foe_lines: list[FoeLine]


def ln_shape(lane: object) -> np.ndarray:
    return np.asarray(lane.getShape(), dtype=float)  # type: ignore[attr-defined]


def _turn_radius(src: np.ndarray, dst: np.ndarray, length: float) -> float:
    """Mean turning radius (m) of a connection: internal length over the heading change from the source
    lane's end to the target lane's start (inf when it turns by less than 20°)."""
    if len(src) < 2 or len(dst) < 2:
        return math.inf
    h0 = math.atan2(*(src[-1] - src[-2])[::-1])
    h1 = math.atan2(*(dst[1] - dst[0])[::-1])
    dh = abs((h1 - h0 + math.pi) % (2 * math.pi) - math.pi)
    return length / dh if dh > math.radians(20.0) else math.inf


def _needs_approach(src: object, dst: object, length: float, lefthand: bool) -> bool:
    """Whether a turning connection gets approach nodes (a turn that may have to begin before the lane end).

    All turns except the plain kind a lot generator makes: a right-hand net, single-lane
    edges, a turn of 80–100° whose SUMO shape has a mean radius of at least TIGHT_TURN_RADIUS.
    """
    a, b = ln_shape(src), ln_shape(dst)
    if len(a) < 2 or len(b) < 2:
        return False
    h0 = math.atan2(*(a[-1] - a[-2])[::-1])
    h1 = math.atan2(*(b[1] - b[0])[::-1])
    dh = abs((h1 - h0 + math.pi) % (2 * math.pi) - math.pi)
    if dh < math.radians(20.0):
        return False  # straight on: no turn
    multi = len(src.getEdge().getLanes()) > 1 or len(dst.getEdge().getLanes()) > 1  # type: ignore[attr-defined]
    plain = math.radians(80.0) <= dh <= math.radians(100.0) and _turn_radius(a, b, length) >= TIGHT_TURN_RADIUS
    return lefthand or multi or not plain


def _change_allowed(perm: str | None, vclass: str) -> bool:
    """SUMO's changeLeft/changeRight: the vehicle classes that may change (absent: all)."""
    if perm is None:
        return True
    toks = perm.split()
    return "all" in toks or vclass in toks


def _bends(shape: np.ndarray) -> bool:
    """True if the polyline changes heading anywhere by more than 0.5°."""
    if len(shape) < 3:
        return False
    d = np.diff(shape, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    return bool(np.any(np.abs((np.diff(h) + np.pi) % (2 * np.pi) - np.pi) > math.radians(0.5)))


def _smooth_pose(shape: np.ndarray, cl: np.ndarray, s: float) -> tuple[float, float, float]:
    """Position on the polyline at arc length s, heading of the chord over ±0.5 m (a vertex has no tangent)."""
    x, y, h = _smooth_poses(shape, cl, np.array([s]))
    return float(x[0]), float(y[0]), float(h[0])


def _lane_poses(shape: np.ndarray, cl: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions at arc lengths s and the heading of the shape segment there (vectorised _lane_pose_at)."""
    s = np.clip(s, 0.0, float(cl[-1]))
    i = np.clip(np.searchsorted(cl, s, side="right") - 1, 0, len(shape) - 2)
    d = shape[i + 1] - shape[i]
    return np.interp(s, cl, shape[:, 0]), np.interp(s, cl, shape[:, 1]), np.arctan2(d[:, 1], d[:, 0])


def _smooth_poses(shape: np.ndarray, cl: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_smooth_pose` for an array of arc lengths."""
    total = float(cl[-1])
    s = np.clip(s, 0.0, total)
    a, b = np.maximum(s - 0.5, 0.0), np.minimum(s + 0.5, total)
    x, y = np.interp(s, cl, shape[:, 0]), np.interp(s, cl, shape[:, 1])
    h = np.arctan2(np.interp(b, cl, shape[:, 1]) - np.interp(a, cl, shape[:, 1]),
                   np.interp(b, cl, shape[:, 0]) - np.interp(a, cl, shape[:, 0]))
    return x, y, h


def _fillet(shape: np.ndarray, max_dev: float, step: float = 0.25) -> np.ndarray:
    """The polyline with each vertex rounded by a circular arc tangent to its two segments (dense points).

    SUMO draws curved lanes as polylines (a roundabout: 11° kinks every 4 m); a car
    following the polyline itself would turn infinitely sharply at each vertex, and
    nodes on it with smoothed headings cannot be joined within 1/r_min. Each fillet
    is as large as fits: its tangent points at most half way along each segment (the
    whole first and last segment), and it cuts the corner by at most ``max_dev`` m.
    A polyline approximating an arc becomes (nearly) that arc; the ends, and the
    headings there, are the polyline's. Points at most ``step`` m apart on the arcs.
    """
    keep = np.r_[True, np.hypot(*np.diff(shape, axis=0).T) > 1e-6]
    pts = shape[keep]
    if len(pts) < 3:
        return pts
    d = np.diff(pts, axis=0)
    seg_len = np.hypot(d[:, 0], d[:, 1])
    u = d / seg_len[:, None]
    n = len(pts)
    out = [pts[0]]
    for i in range(1, n - 1):
        turn = math.atan2(u[i - 1, 0] * u[i, 1] - u[i - 1, 1] * u[i, 0], float(u[i - 1] @ u[i]))
        half = 0.5 * abs(turn)
        if half < 1e-4:
            out.append(pts[i])
            continue
        room = min(seg_len[i - 1] * (1.0 if i == 1 else 0.5), seg_len[i] * (1.0 if i == n - 2 else 0.5))
        radius = min(room / math.tan(half), max_dev / (1.0 / math.cos(half) - 1.0))
        t = radius * math.tan(half)
        a = pts[i] - t * u[i - 1]  # tangent points on the incoming / outgoing segment
        side = 1.0 if turn > 0 else -1.0
        centre = a + side * radius * np.array([-u[i - 1, 1], u[i - 1, 0]])
        k = max(2, int(math.ceil(radius * abs(turn) / step)) + 1)
        phi0 = math.atan2(a[1] - centre[1], a[0] - centre[0])
        phis = phi0 + np.linspace(0.0, turn, k)
        out.extend(np.column_stack([centre[0] + radius * np.cos(phis), centre[1] + radius * np.sin(phis)]))
    out.append(pts[-1])
    res = np.array(out)
    return res[np.r_[True, np.hypot(*np.diff(res, axis=0).T) > 1e-6]]


def _curve_samples(shape: np.ndarray, cl: np.ndarray) -> list[float]:
    """Arc lengths (0, L) exclusive at which a curved polyline is sampled.

    Consecutive samples are at most MAX_SAMPLE_DS apart and their headings differ
    by at most MAX_SAMPLE_DH, well inside the graph's heading tolerance (greedy
    on a 0.25 m grid).
    """
    total = float(cl[-1])
    grid = np.arange(0.0, total, 0.25)
    _, _, h = _smooth_poses(shape, cl, grid)
    hl = np.unwrap(h).tolist()
    g = grid.tolist()
    out: list[float] = []
    last_s, last_h = 0.0, hl[0]
    for i in range(1, len(g)):
        if g[i] >= total - 0.3:
            break
        if abs(hl[i] - last_h) > MAX_SAMPLE_DH or g[i] - last_s > MAX_SAMPLE_DS:
            j = i - 1 if i - 1 > 0 and g[i - 1] > last_s else i  # the last grid point still within bounds
            out.append(g[j])
            last_s, last_h = g[j], hl[j]
    return out


def _static_layout(lane_graph: _LaneGraph) -> tuple[dict, dict, dict, dict]:
    """Per lane the nodes that do not depend on the vehicle (start, bends, lane-change and approach
    nodes, end), the lane shapes, and per connection (then per turnaround connection) its internal-lane
    samples; cached on the lane graph."""
    cached = getattr(lane_graph, "_layout", None)
    if cached is not None:
        return cached
    static: dict[str, list[tuple[float, float, float, float, str]]] = {}  # s, x, y, heading, tag
    shapes: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for lid, ln in lane_graph.lanes.items():
        shape = np.asarray(ln.getShape(), dtype=float)  # type: ignore[attr-defined]
        bends = _bends(shape)
        pts = [(0.0, *_lane_pose_at(shape, 0.0), "start")]
        end = _lane_pose_at(shape, _cumlen(shape)[-1])
        h_end = math.atan2(*(shape[-1] - shape[-2])[::-1])
        if bends:  # nodes on the filleted line (same ends and end headings): drivable at the lane's curvature
            shape = _fillet(shape, FILLET_DEV * ln.getWidth())  # type: ignore[attr-defined]
        cl = _cumlen(shape)
        shapes[lid] = (shape, cl)
        if bends:
            ss = np.array(_curve_samples(shape, cl))
            if len(ss):
                xs, ys, hs = _smooth_poses(shape, cl, ss)
                pts.extend(zip(ss.tolist(), xs.tolist(), ys.tolist(), hs.tolist(), ["sample"] * len(ss), strict=True))
        appr: list[float] = []
        if lid in lane_graph.tight_end:  # room to start a turn before a tight junction
            appr.extend(float(cl[-1]) - d for d in APPROACH
                        if cl[-1] - d > 1.0 + (APPROACH[-1] if lid in lane_graph.tight_start else 0.0))
        if lid in lane_graph.tight_start:
            appr.extend(d for d in APPROACH if d < cl[-1] - 1.0)
        if appr:  # on a curved lane with the samples' headings (a segment's heading beside a sample is a kink)
            xs, ys, hs = (_smooth_poses if bends else _lane_poses)(shape, cl, np.array(appr))
            pts.extend(zip(appr, xs.tolist(), ys.tolist(), hs.tolist(), ["approach"] * len(appr), strict=True))
        if lane_graph.changes[lid]:
            ss = np.arange(LC_STEP, cl[-1] - 0.3, LC_STEP)
            if len(ss):
                xs, ys, hs = _smooth_poses(shape, cl, ss)
                pts.extend(zip(ss.tolist(), xs.tolist(), ys.tolist(), hs.tolist(), ["lc"] * len(ss), strict=True))
        pts.append((float(cl[-1]), end[0], end[1], h_end, "end"))
        static[lid] = pts
    internal: dict[str, list[list[tuple[float, float, float]]]] = {}
    turnaround: dict[str, list[list[tuple[float, float, float]]]] = {}
    for lid in lane_graph.lanes:
        internal[lid] = [_chain_samples(chain) for _to, _vl, chain in lane_graph.succ[lid]]
        turnaround[lid] = [_chain_samples(chain) for _to, _vl, chain in lane_graph.turnarounds[lid]]
    lane_graph._layout = (static, shapes, internal, turnaround)  # type: ignore[attr-defined]
    return lane_graph._layout  # type: ignore[attr-defined]


def _chain_samples(chain: tuple[object, ...]) -> list[tuple[float, float, float]]:
    """(x, y, heading) samples along a connection's internal lanes where they bend (none when straight)."""
    if not chain:
        return []
    shape = np.vstack([np.asarray(vl.getShape(), dtype=float) for vl in chain])  # type: ignore[attr-defined]
    shape = shape[np.r_[True, np.hypot(*np.diff(shape, axis=0).T) > 1e-6]]
    if len(shape) >= 2 and _bends(shape):
        cl = _cumlen(shape)
        ss = np.array(_curve_samples(shape, cl))
        if len(ss):
            xs, ys, hs = _smooth_poses(shape, cl, ss)
            return list(zip(xs.tolist(), ys.tolist(), hs.tolist(), strict=True))
    return []


def _build_waypoints(sc: Scenario, lane_graph: _LaneGraph, bays: Iterable[BayInfo],
                     drop_lane: str, drop_pos: float) -> _MapBuild:
    """Waypoints along every usable lane, junction internal lanes, and their SUMO successors.

    Per normal lane, in driving order: its start, samples where it bends (curved
    lanes, following the shape), samples every LC_STEP on lanes with a neighbour
    lane one may change to, the bay access points, the drop-off, its end. Then
    the samples of each connection's internal lanes (``internal`` nodes, after
    all lane nodes so that a lot of straight lanes keeps its numbering).
    Successors: the next node along the lane; from a lane end, the first node of
    each connection (internal samples, then the target lane's start); from each
    lane node, the nodes of each permitted neighbour lane LC_MIN..LC_MAX ahead.
    Turnaround connections come last, their internal nodes numbered after all
    others, and the lane end lists their first nodes in ``turnarounds`` too.

    One pass on purpose: the node numbering follows the order in which lanes and internal lanes are sampled, so
    sampling and successors stay together.
    """
    static, shapes, internal, turnaround = _static_layout(lane_graph)
    per_lane = {lid: list(pts) for lid, pts in static.items()}
    for b in bays:
        if b.lane not in per_lane:
            continue
        shape, cl = shapes[b.lane]
        s, _ = _project(shape, b.x, b.y)
        x, y, h = _smooth_pose(shape, cl, s) if _bends(shape) else _lane_pose_at(shape, s)
        per_lane[b.lane].append((s, x, y, h, "bay:" + b.id))
    if drop_lane in per_lane:
        shape, cl = shapes[drop_lane]
        x, y, h = _smooth_pose(shape, cl, drop_pos) if _bends(shape) else _lane_pose_at(shape, drop_pos)
        per_lane[drop_lane].append((drop_pos, x, y, h, "drop"))
    waypoints: list[Waypoint] = []
    access: dict[str, int] = {}
    four_way: list[int] = []
    drop_id = -1
    lane_nodes: dict[str, list[tuple[float, int]]] = {}  # lane -> (s, waypoint id) in driving order
    for lid in sorted(per_lane):
        flags = lane_graph.__dict__.setdefault("_flags", {})
        if lid not in flags:
            ln = lane_graph.lanes[lid]
            edge = ln.getEdge()  # type: ignore[attr-defined]
            fn, tn = edge.getFromNode(), edge.getToNode()
            flags[lid] = (lane_graph.on_perimeter(edge), _lane_stop_flag(ln, tn), _is_four_way(fn), _is_four_way(tn))
        perim, stop, four_from, four_to = flags[lid]
        # merge points closer than 5 cm (a bay exactly at a lane end shares the node)
        pts = sorted(per_lane[lid], key=lambda p: (p[0], p[4] != "start"))
        merged: list[tuple[float, float, float, float, list[str]]] = []
        for s, x, y, h, tag in pts:
            if merged and abs(s - merged[-1][0]) < 0.05:
                if tag == "end":  # the lane end keeps its own heading
                    merged[-1] = (merged[-1][0], merged[-1][1], merged[-1][2], h, merged[-1][4])
                merged[-1][4].append(tag)
            else:
                merged.append((s, x, y, h, [tag]))
        lane_nodes[lid] = []
        for s, x, y, h, tags in merged:
            wid = len(waypoints)
            is_end = "end" in tags
            is_start = "start" in tags
            waypoints.append(Waypoint(wid, float(x), float(y), float(h), stop=bool(is_end and stop),
                                      perimeter=bool(perim)))
            lane_nodes[lid].append((s, wid))
            for t in tags:
                if t.startswith("bay:"):
                    access[t[4:]] = wid
                elif t == "drop":
                    drop_id = wid
            if (is_end and four_to) or (is_start and not is_end and four_from):
                four_way.append(wid)
    succ: dict[int, list[int]] = {w.id: [] for w in waypoints}
    for lid, nodes in lane_nodes.items():
        for (_, a), (_, b) in zip(nodes[:-1], nodes[1:], strict=True):
            succ[a].append(b)
        for nb in lane_graph.changes[lid]:
            other = lane_nodes[nb]
            for s, a in nodes[:-1]:
                succ[a].extend(b for sb, b in other if s + LC_MIN <= sb <= s + LC_MAX)
    def chain(end_id: int, to_first: int, samples: list[tuple[float, float, float]]) -> int:
        """Append ``samples`` as internal nodes from lane end ``end_id`` to the target lane's first node
        ``to_first``; returns the first node after the lane end."""
        prev = first = end_id
        for x, y, h in samples:
            wid = len(waypoints)
            waypoints.append(Waypoint(wid, x, y, h, internal=True))
            succ[wid] = []
            succ[prev].append(wid)
            first = wid if prev == end_id else first
            prev = wid
        succ[prev].append(to_first)
        return to_first if first == end_id else first

    # internal lanes: shape samples of each connection, chained from the lane end to the target's start
    for lid, nodes in lane_nodes.items():
        for (to, _vl, _chain), samples in zip(lane_graph.succ[lid], internal[lid], strict=True):
            chain(nodes[-1][1], lane_nodes[to][0][1], samples)
    # turnaround connections last (a net without them, or with them at dead ends only, keeps every other
    # node's number); the lane end marks the first node of each as a turnaround
    uturn: dict[int, list[int]] = {}
    for lid, nodes in lane_nodes.items():
        for (to, _vl, _chain), samples in zip(lane_graph.turnarounds[lid], turnaround[lid], strict=True):
            uturn.setdefault(nodes[-1][1], []).append(chain(nodes[-1][1], lane_nodes[to][0][1], samples))
    waypoints = [Waypoint(w.id, w.x, w.y, w.heading, w.stop, w.perimeter, tuple(dict.fromkeys(succ[w.id])),
                          w.internal, tuple(dict.fromkeys(uturn.get(w.id, ())))) for w in waypoints]
    yields = []
    line_ids: dict[tuple[tuple[tuple[float, float], ...], float], int] = {}
    for lid, nodes in lane_nodes.items():
        for to, _vl, _chain in lane_graph.succ[lid]:
            foes = lane_graph.yield_foes(lid, to)
            if foes and to in lane_nodes and not waypoints[nodes[-1][1]].stop:  # a stop node stays one
                ids = tuple(line_ids.setdefault(f, len(line_ids)) for f in foes)
                yields.append(Yield(nodes[-1][1], lane_nodes[to][0][1], ids))
    lines = [FoeLine(pts, box) for pts, box in line_ids]
    return _MapBuild(waypoints, access, four_way, drop_id, yields, lines)


def _is_four_way(node: object) -> bool:
    inc = [e for e in node.getIncoming() if e.getFunction() == ""]  # type: ignore[attr-defined]
    out = [e for e in node.getOutgoing() if e.getFunction() == ""]  # type: ignore[attr-defined]
    return len(inc) == 4 and len(out) == 4


def _lane_stop_flag(lane: object, node: object) -> bool:
    override = node.getParam("avp.stop") if hasattr(node, "getParam") else None  # type: ignore[attr-defined]
    if override is not None:
        return str(override).lower() == "true"
    states = {c.getState() for c in lane.getOutgoing()}  # type: ignore[attr-defined]
    return bool(states & _STOP_STATES)


# ----------------------------------------------------------------------------- the message
def _nose_in_heading(b: BayInfo, access: Waypoint) -> float:
    """Bay heading for the message: pointing from the aisle into the bay (the V2I contract).

    SUMO's heading is the way its parked car faces; for a roadsideCapacity area
    with angle in (180°, 360°) the car faces the aisle (reversed in), so the bay
    orientation is flipped. Parallel bays (within 45° of the lane) keep SUMO's heading.
    """
    along = math.cos(b.heading - access.heading)
    outward = (b.x - access.x) * math.cos(b.heading) + (b.y - access.y) * math.sin(b.heading)
    if abs(along) < math.cos(math.radians(45.0)) and outward < 0.0:
        return (b.heading + 2.0 * math.pi) % (2.0 * math.pi) - math.pi
    return b.heading


def occupied_at(sc: Scenario, t: float) -> set[str]:
    """Bays occupied at time ``t`` according to the route files (static estimate).

    SUMO puts each arriving car into the lowest free space index of its
    parkingArea; cars that depart before ``t`` and stop (open-ended or until
    after ``t``) in an area are assumed parked there, in departure order. The
    co-simulation passes the exact occupancy instead.
    """
    count: dict[str, int] = {}
    for v in sorted(sc.vehicles.values(), key=lambda v: (v.depart, v.id)):
        if v.is_avp or v.stop_area is None or v.depart > t:
            continue
        if v.stop_until is not None and v.stop_until <= t:
            continue
        count[v.stop_area] = count.get(v.stop_area, 0) + 1
    out = set()
    for area, k in count.items():
        for b in sc.areas.get(area, ())[:k]:
            out.add(b.id)
    return out


def depart_lane_of(sc: Scenario, vehicle_id: str) -> str:
    """The lane SUMO inserts the vehicle on, by its departLane (SUMO's semantics, default ``first``).

    An index is that lane (it must allow the vehicle's class); ``first`` the first
    lane (lowest index) the class may use; ``best`` the first such lane with a
    connection to the route's next edge; ``random``/``free``/``allowed`` are SUMO's
    choice at insertion, estimated as ``first`` (the co-simulation starts the
    stack from where SUMO really put the car).
    """
    v = vehicle(sc, vehicle_id)
    try:
        edge = sc.net.getEdge(v.first_edge)  # type: ignore[attr-defined]
    except KeyError:
        raise UnknownIdError(f"vehicle {vehicle_id!r} departs on unknown edge {v.first_edge!r}") from None
    vclass = sc.vclass_of(vehicle_id)
    lanes = edge.getLanes()
    allowed = [ln for ln in lanes if ln.allows(vclass)]
    if not allowed:
        raise ScenarioError(f"vehicle {vehicle_id!r} departs on edge {edge.getID()!r} that no lane of which "
                            f"allows its vClass {vclass!r}")
    spec = v.depart_lane_spec
    if spec.isdigit():
        i = int(spec)
        if i >= len(lanes):
            raise ScenarioError(f"vehicle {vehicle_id!r}: departLane {i} but edge {edge.getID()!r} has "
                                f"{len(lanes)} lane(s)")
        if not lanes[i].allows(vclass):
            raise ScenarioError(f"vehicle {vehicle_id!r}: departLane {i} ({lanes[i].getID()}) does not allow "
                                f"its vClass {vclass!r}")
        return lanes[i].getID()
    if spec == "best" and len(v.route) > 1:
        for ln in allowed:
            if any(c.getToLane().getEdge().getID() == v.route[1] for c in ln.getOutgoing()):
                return ln.getID()
    return allowed[0].getID()


def depart_front_pos(sc: Scenario, vehicle_id: str, lane_length: float) -> float:
    """Lane position (m) of the front bumper at insertion, by departPos (SUMO's semantics, default ``base``).

    A number is the front bumper's position (negative: from the lane end; beyond
    the lane end: the lane end, where SUMO puts it); ``base`` puts the back at the
    lane start (front at the vehicle length). Positions SUMO chooses at insertion
    (``random``, ``free``, ``last``, …) are estimated as ``base``.
    """
    v = vehicle(sc, vehicle_id)
    if v.depart_pos is not None:
        front = v.depart_pos + lane_length if v.depart_pos < 0 else v.depart_pos
    else:
        front = sc.vehicle_size(vehicle_id)[0]
    return float(min(max(front, 0.0), lane_length))


def drop_off_of(sc: Scenario, vehicle_id: str, rear_to_front: float = 3.6) -> tuple[str, float]:
    """(lane id, lane position in m of the rear axle) where the vehicle is handed over."""
    lane_id = depart_lane_of(sc, vehicle_id)
    length = sc.net.getLane(lane_id).getLength()  # type: ignore[attr-defined]
    front = depart_front_pos(sc, vehicle_id, length)
    return lane_id, float(min(max(front - rear_to_front, 0.0), length))


def bay_rejection(b: BayInfo, length: float, width: float) -> str | None:
    """Why a space is no bay for a vehicle of ``length`` × ``width`` m (None: it is one)."""
    if b.length < length + BAY_MARGIN_LENGTH:
        return (f"space {b.id} is {b.length:.2f} m long, shorter than the vehicle ({length:.2f} m) "
                f"plus {BAY_MARGIN_LENGTH} m")
    if b.width < width + BAY_MARGIN_WIDTH:
        return (f"space {b.id} is {b.width:.2f} m wide, narrower than the vehicle ({width:.2f} m) "
                f"plus {BAY_MARGIN_WIDTH} m")
    return None


def vehicle(sc: Scenario, vehicle_id: str) -> VehicleInfo:
    """The vehicle ``vehicle_id``; :class:`UnknownIdError` if the scenario has none."""
    try:
        return sc.vehicles[vehicle_id]
    except KeyError:
        avps = ", ".join(sc.avp_ids) or "none"
        raise UnknownIdError(f"unknown vehicle id {vehicle_id!r} (AVP vehicles in the scenario: {avps})") from None


def parse_bay_list(sc: Scenario, text: str, vehicle_id: str) -> list[BayInfo]:
    """Parse ``"pa:idx pa:idx …"`` (the ``avp.bays`` param) into bays, with clear errors."""
    out = []
    for tok in text.replace(",", " ").split():
        area, sep, idx = tok.rpartition(":")
        if not sep or not area:
            raise ScenarioError(f"vehicle {vehicle_id!r}: avp.bays entry {tok!r} is not 'parkingAreaId:spaceIndex'")
        if area not in sc.areas:
            raise UnknownIdError(f"vehicle {vehicle_id!r}: avp.bays names unknown parkingArea {area!r}")
        try:
            i = int(idx)
        except ValueError:
            raise ScenarioError(f"vehicle {vehicle_id!r}: avp.bays entry {tok!r} has a non-integer space index") \
                from None
        n = len(sc.areas[area])
        if not 0 <= i < n:
            raise UnknownIdError(
                f"vehicle {vehicle_id!r}: space index {i} out of range for parkingArea {area!r} (0..{n - 1})")
        out.append(sc.bays[make_bay_id(area, i)])
    if not out:
        raise ScenarioError(f"vehicle {vehicle_id!r}: avp.bays is empty")
    return out


def rejected_bays(sc: Scenario, vehicle_id: str) -> dict[str, str]:
    """Spaces too small for the vehicle, with the reason (shown by ``avp-sumo v2i``).

    Keys are space ids, or area ids for areas none of whose spaces fits any car.
    """
    length, width = sc.vehicle_size(vehicle_id)
    out = dict(sc.rejected_areas)
    for b in sc.bays.values():
        why = bay_rejection(b, length, width)
        if why is not None:
            out[b.id] = why
    return out


def assign_bays(sc: Scenario, vehicle_id: str, occupied: set[str] | None = None,
                n: int = DEFAULT_BAYS, drop_off: tuple[str, float] | None = None) -> list[BayInfo]:
    """The bays the infrastructure assigns: ``avp.bays`` if given, else the n free bays nearest by driving.

    Spaces too small for the vehicle are never assigned; bays on the drop-off lane
    ahead of the drop-off are (they need no junction).
    """
    v = vehicle(sc, vehicle_id)
    if "avp.bays" in v.params:
        return parse_bay_list(sc, v.params["avp.bays"], vehicle_id)
    occ = occupied if occupied is not None else occupied_at(sc, v.depart)
    lane, pos = drop_off if drop_off is not None else drop_off_of(sc, vehicle_id)
    lg = sc.lane_graph(sc.vclass_of(vehicle_id))
    dist = lg.driving_distances(lane, pos)
    length, width = sc.vehicle_size(vehicle_id)
    cand = []
    for b in sc.bays.values():
        if b.id in occ or bay_rejection(b, length, width) is not None or b.lane not in lg.lanes:
            continue
        shape = np.asarray(lg.lanes[b.lane].getShape(), dtype=float)  # type: ignore[attr-defined]
        s, _ = _project(shape, b.x, b.y)
        if b.lane == lane and s > pos + 0.5:
            cand.append((s - pos, b.id))
        elif b.lane in lg.changes.get(lane, ()) and s > pos + LC_MIN + 0.5:
            cand.append((s - pos, b.id))
        elif b.lane in dist:
            cand.append((dist[b.lane] + s, b.id))
    if not cand:
        raise NoFreeBayError(f"no free bay reachable for AVP vehicle {vehicle_id!r}")
    cand.sort()
    return [sc.bays[bid] for _, bid in cand[:n]]


def _bay_rows(sc: Scenario, lg: _LaneGraph) -> list:
    """The paved rows of the parkingAreas beside usable lanes: every bay's rectangle and, between
    two consecutive bays of an area side by side (a roadside area's 1.5 m gaps), their convex hull.

    A parking manoeuvre sweeps over the neighbouring bays' mouths (perpendicular bays) or the
    kerb stretch before and after the bay (parallel ones); the parked cars there are obstacles of
    the Parking Planner, the pavement is not off the road.
    """
    import shapely

    rects = []
    for bays in sc.areas.values():
        prev = None
        for b in bays:
            if b.lane not in lg.lanes:
                prev = None
                continue
            c, s = math.cos(b.heading), math.sin(b.heading)
            hl, hw = 0.5 * b.length, 0.5 * b.width
            pts = [(b.x + u * c - v * s, b.y + u * s + v * c) for u, v in ((-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw))]
            rects.append(pts)
            if prev is not None and abs(math.sin(b.heading - prev[0].heading)) < 0.09 \
                    and math.cos(b.heading - prev[0].heading) > 0 \
                    and math.hypot(b.x - prev[0].x, b.y - prev[0].y) < max(b.length, b.width) + 2.0:
                rects.append(prev[1] + pts)  # hull of the two: the gap between them
            prev = (b, pts)
    if not rects:
        return []
    return [shapely.convex_hull(shapely.multipoints(r)) for r in rects]


def drivable_polygons(sc: Scenario, vclass: str = "passenger") -> tuple:
    """The drivable area for ``vclass`` as message polygons (shell, holes…), rounded to 1 cm.

    The union of the usable lanes (normal and the internal lanes of their
    connections) buffered by half their width with flat ends, the shapes of
    the junctions they meet, as convex hulls, and the parkingAreas' bay rows beside
    those lanes (:func:`_bay_rows`; shapely 2; cached per class).
    """
    cache = sc.__dict__.setdefault("_drivable", {})
    if vclass in cache:
        return cache[vclass]
    import shapely
    from shapely.geometry import Polygon

    lg = sc.lane_graph(vclass)
    geoms = []
    nodes: dict[str, object] = {}

    lines: list[object] = []
    widths: list[float] = []

    def add_lane(ln: object) -> None:
        shape = ln.getShape()  # type: ignore[attr-defined]
        if len(shape) >= 2:
            lines.append(shapely.linestrings(shape))
            widths.append(0.5 * ln.getWidth())  # type: ignore[attr-defined]

    for lid, ln in lg.lanes.items():
        add_lane(ln)
        e = ln.getEdge()  # type: ignore[attr-defined]
        for nd in (e.getFromNode(), e.getToNode()):
            nodes[nd.getID()] = nd
        for _to, _vl, chain in lg.succ[lid]:
            for vl in chain:
                add_lane(vl)
    if lines:  # one vectorised call
        geoms.extend(shapely.buffer(np.array(lines, dtype=object), np.array(widths), cap_style="flat",
                                    join_style="round", quad_segs=4).tolist())
    geoms.extend(_bay_rows(sc, lg))
    # the corners of each usable lane's flat ends, per junction: where netconvert cuts a stop line obliquely
    # (a 51° spider junction) the lane's perpendicular end and the junction's edge leave a triangle between them
    # that a car driving on crosses with a front corner (3.4 cm outside)
    corners: dict[str, list[np.ndarray]] = {}
    for ln in lg.lanes.values():
        shape = np.asarray(ln.getShape(), dtype=float)  # type: ignore[attr-defined]
        if len(shape) < 2:
            continue
        e = ln.getEdge()  # type: ignore[attr-defined]
        half = 0.5 * ln.getWidth()  # type: ignore[attr-defined]
        for nid, p, q in ((e.getFromNode().getID(), shape[0], shape[1]), (e.getToNode().getID(), shape[-1], shape[-2])):
            d = p - q
            norm = math.hypot(d[0], d[1])
            if norm > 1e-9:
                n = half * np.array([-d[1], d[0]]) / norm
                corners.setdefault(nid, []).extend((p + n, p - n))
    for nid, nd in nodes.items():
        sh = nd.getShape() if hasattr(nd, "getShape") else None
        if sh and len(sh) >= 3:
            # the junction's convex hull: netconvert rounds a junction's corners by its radius, while
            # a car at the stop line reaches into the junction with its front overhang
            pts = [p[:2] for p in sh] + [tuple(c) for c in corners.get(nid, [])]
            geoms.append(shapely.convex_hull(shapely.multipoints(pts)))
    area = shapely.union_all(geoms) if geoms else Polygon()
    polys = list(getattr(area, "geoms", [area]))
    # rounded to 1 cm, after growing by ROUND_GROW: rounding moves a vertex up to 7 mm, which put the rear of a car
    # standing at the start of a diagonal lane 2 mm outside; grown first, the message's area contains the lanes.
    # Rounding can make a ring touch itself: repaired, so the ego gets valid polygons
    grown = shapely.buffer(shapely.MultiPolygon([pg for pg in polys if pg.geom_type == "Polygon"]), ROUND_GROW,
                           join_style="mitre")
    rounded = shapely.set_precision(grown, 0.01)
    if not rounded.is_valid:
        rounded = shapely.make_valid(rounded)
    out = []
    for pg in getattr(rounded, "geoms", [rounded]):
        if pg.geom_type != "Polygon" or pg.is_empty or pg.area < 1e-6:
            continue
        rings = [pg.exterior, *pg.interiors]
        out.append(tuple(tuple((round(x, 2), round(y, 2)) for x, y in r.coords[:-1]) for r in rings))
    cache[vclass] = tuple(out)
    return cache[vclass]


def build_message(sc: Scenario, vehicle_id: str, occupied: set[str] | None = None,
                  bays: list[BayInfo] | None = None, rear_to_front: float = 3.6,
                  drop_off: tuple[str, float] | None = None, drivable: bool = True) -> V2IMessage:
    """The V2I drop-off message for ``vehicle_id``.

    ``occupied``: bay ids occupied now (the co-simulation passes SUMO's state;
    else a static estimate from the route files); ``bays``: override the
    assignment; ``rear_to_front``: distance (m) from the vehicle's rear axle to
    its front bumper, to place the drop-off node at the rear axle; ``drop_off``:
    (lane id, rear-axle lane position m) where SUMO really inserted the car
    (default: from departLane/departPos); ``drivable``: include the drivable area.
    """
    v = vehicle(sc, vehicle_id)
    if not v.is_avp:
        raise ScenarioError(f"vehicle {vehicle_id!r} is not AVP-tagged (param avp=true on it or its vType)")
    vclass = sc.vclass_of(vehicle_id)
    lane, pos = drop_off if drop_off is not None else drop_off_of(sc, vehicle_id, rear_to_front)
    lg = sc.lane_graph(vclass)
    if lane not in lg.lanes:
        raise ScenarioError(f"vehicle {vehicle_id!r} departs on lane {lane!r} that its vClass {vclass!r} may not use")
    assigned = bays if bays is not None else assign_bays(sc, vehicle_id, occupied, drop_off=(lane, pos))
    length, width = sc.vehicle_size(vehicle_id)
    for b in assigned:
        why = bay_rejection(b, length, width)
        if why is not None:
            raise ScenarioError(f"vehicle {vehicle_id!r}: {why}: not a bay")
    occ = occupied if occupied is not None else occupied_at(sc, v.depart)
    taken = [b.id for b in assigned if b.id in occ]
    if taken and len(taken) == len(assigned):
        raise NoFreeBayError(f"all bays assigned to AVP vehicle {vehicle_id!r} are occupied: {' '.join(taken)}")
    all_bays = [b for b in sc.bays.values() if bay_rejection(b, length, width) is None] or list(sc.bays.values())
    # only the assigned bays get access nodes: the message stays minimal (paper section II)
    mb = _build_waypoints(sc, lg, [b for b in assigned if b.id not in occ], lane, pos)
    out_bays = []
    for b in assigned:
        if b.id in occ:
            continue
        if b.id not in mb.access:
            raise ScenarioError(f"bay {b.id} lies on lane {b.lane!r} that vClass {vclass!r} may not use")
        out_bays.append(Bay(b.id, b.x, b.y, _nose_in_heading(b, mb.waypoints[mb.access[b.id]]), b.width,
                            b.length, mb.access[b.id]))
    lane_widths = [ln.getWidth() for ln in lg.lanes.values()]  # type: ignore[attr-defined]
    return V2IMessage(
        vehicle_id=vehicle_id,
        lane_width=float(np.median(lane_widths)),
        bay_width=float(np.median([b.width for b in all_bays])),
        bay_length=float(np.median([b.length for b in all_bays])),
        waypoints=tuple(mb.waypoints),
        four_way=tuple(mb.four_way),
        bays=tuple(out_bays),
        drop_off_node=mb.drop_off,
        lefthand=sc.lefthand,
        parking=v.parking,
        drivable=drivable_polygons(sc, vclass) if drivable else (),
        yields=tuple(mb.yields),
        foe_lines=tuple(mb.foe_lines),
    )
