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

import heapq
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from avp_sumo.configtools import parse_sumo_bool
from avp_sumo.errors import NoFreeBayError, ScenarioError, UnknownIdError
from avp_sumo.infrastructure.v2i import Bay, V2IMessage, Waypoint

DEFAULT_BAYS = 3  # bays assigned when the vehicle has no avp.bays param
_STOP_STATES = {"s", "w"}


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
    _graph: _LaneGraph | None = None

    @property
    def avp_ids(self) -> list[str]:
        """Ids of the AVP-tagged vehicles, in departure order."""
        return [v.id for v in sorted(self.vehicles.values(), key=lambda v: (v.depart, v.id)) if v.is_avp]

    def lane_graph(self) -> _LaneGraph:
        if self._graph is None:
            self._graph = _LaneGraph(self)
        return self._graph


# ----------------------------------------------------------------------------- loading
def _read_xml(path: Path, what: str) -> ET.Element:
    if not path.is_file():
        raise ScenarioError(f"{what} not found: {path}")
    try:
        return ET.parse(path).getroot()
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


def load_files(net_file: Path, additional_files: Iterable[Path], route_files: Iterable[Path],
               sumocfg: Path | None = None) -> Scenario:
    """Load a scenario from explicit net, additional and route files."""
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
    bays: dict[str, BayInfo] = {}
    areas: dict[str, tuple[BayInfo, ...]] = {}
    vtypes: dict[str, dict[str, str]] = {}
    for add in adds:
        root = _read_xml(add, "additional file")
        for vt in root.iter("vType"):  # SUMO also takes vTypes from additional files
            vtypes[vt.get("id", "")] = {p.get("key", ""): p.get("value", "") for p in vt.iter("param")}
        for pa in root.iter("parkingArea"):
            if pa.get("id", "") in areas:
                raise ScenarioError(f"{add}: parkingArea id {pa.get('id')!r} is defined twice")
            for b in _area_bays(net, pa, add):
                bays[b.id] = b
            aid = pa.get("id", "")
            areas[aid] = tuple(b for b in bays.values() if b.area == aid)
    if not areas or not bays:
        raise ScenarioError(f"scenario {sumocfg or net_file} has no parkingArea with bays")
    vehicles: dict[str, VehicleInfo] = {}
    named_routes: dict[str, list[str]] = {}
    for rf in routes:
        root = _read_xml(rf, "route file")
        for vt in root.iter("vType"):
            vtypes[vt.get("id", "")] = {p.get("key", ""): p.get("value", "") for p in vt.iter("param")}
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
    sc = Scenario(sumocfg or net_file, net_file, adds, routes, net, bays, areas, vehicles, vtypes)
    return sc


def _area_bays(net: object, pa: ET.Element, add: Path) -> list[BayInfo]:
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
    if capacity > 0:
        out.extend(_roadside_bays(aid, lane, start, end, capacity, width, default_len, angle, on_road))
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
    return BayInfo(f"{aid}:{idx}", aid, idx, lane, cx, cy, h, w, l, fx, fy)


def _roadside_bays(aid: str, lane: object, start: float, end: float, capacity: int, width: float,
                   length: float, angle: float, on_road: bool = False) -> list[BayInfo]:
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
    the lane direction (whatever ``angle``).
    """
    shape = np.asarray(lane.getShape(), dtype=float)  # type: ignore[attr-defined]
    # lane positions → shape positions (SUMO's interpolateLanePosToGeometryPos)
    geom = float(_cumlen(shape)[-1]) / (lane.getLength() or 1.0)  # type: ignore[attr-defined]
    shape = _subpart(shape, start * geom, end * geom)
    if not on_road:
        shape = _move_right(shape, 0.5 * lane.getWidth() + 0.5 * width)  # type: ignore[attr-defined]
    dim = (end - start) / capacity * geom
    a = math.radians(angle)
    push = 0.5 * length * abs(math.sin(a)) + 0.5 * width * abs(math.cos(a)) - 0.5 * width
    out = []
    for i in range(capacity):
        f = _position_at(shape, dim * i)
        s = _position_at(shape, dim * (i + 1))
        lane_h = math.atan2(s[1] - f[1], s[0] - f[0])
        mid = _position_at(shape, dim * (i + 0.5))
        right = np.array([math.sin(lane_h), -math.cos(lane_h)])
        h = lane_h - a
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
    dl = v.get("departLane", "0")
    dp = v.get("departPos")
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
                       float(dp) if dp is not None and _is_number(dp) else None, params, is_avp, area, until)


def _avp_tag(vid: str, vtype: str, params: dict[str, str], tparams: dict[str, str], rf: Path) -> bool:
    """The ``avp`` param of the vehicle (else of its vType) as SUMO reads a boolean; ScenarioError otherwise."""
    where, raw = (f"vehicle {vid!r}", params["avp"]) if "avp" in params else (f"vType {vtype!r}", tparams.get("avp"))
    if raw is None:
        return False
    val = parse_sumo_bool(raw)
    if val is None:
        raise ScenarioError(f"{rf}: {where}: param avp={raw!r} is not a boolean (true/false, 1/0, yes/no)")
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
    """Lane-level topology used to lay out waypoints and to measure driving distance."""

    def __init__(self, sc: Scenario) -> None:
        net = sc.net
        self.lanes: dict[str, object] = {}
        for e in net.getEdges(withInternal=False):  # type: ignore[attr-defined]
            if e.getFunction() != "":
                continue
            for ln in e.getLanes():
                if ln.allows("passenger"):
                    self.lanes[ln.getID()] = ln
        # lane-level successor map with connection lengths (via internal lanes)
        self.succ: dict[str, list[tuple[str, float]]] = {lid: [] for lid in self.lanes}
        for lid, ln in self.lanes.items():
            for c in ln.getOutgoing():  # type: ignore[attr-defined]
                to = c.getToLane().getID()
                if to not in self.lanes or c.getDirection() == "t":
                    continue
                via_len = 0.0
                via = c.getViaLaneID()
                while via:
                    vl = net.getLane(via)  # type: ignore[attr-defined]
                    via_len += vl.getLength()
                    outs = vl.getOutgoing()
                    # internal lanes can chain (":n_8_0 -> :n_13_0") before the target lane: sumolib
                    # lists the internal lane's connection to the target with the next internal lane as via
                    via = outs[0].getViaLaneID() if outs else ""
                self.succ[lid].append((to, via_len))
        self.perimeter_nodes, self._hull = self._perimeter_junctions(self.lanes.values())

    @staticmethod
    def _perimeter_junctions(lanes: Iterable[object]) -> tuple[set[str], list[tuple[np.ndarray, np.ndarray]]]:
        """Junctions on the outer ring: on the convex hull of the road graph's core.

        The core drops spurs: junctions with at most one neighbouring junction
        (the entry road's far end, whatever its SUMO type), repeatedly.
        """
        from scipy.spatial import ConvexHull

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
        except Exception:  # collinear core: everything is "outer"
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
        for to, vl in self.succ[lane]:
            heapq.heappush(heap, (start_len - pos + vl, to))
        while heap:
            d, lid = heapq.heappop(heap)
            if lid in dist:
                continue
            dist[lid] = d
            ll = self.lanes[lid].getLength()  # type: ignore[attr-defined]
            for to, vl in self.succ[lid]:
                if to not in dist:
                    heapq.heappush(heap, (d + ll + vl, to))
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
    """(arc length along the polyline, distance) of the nearest point to (x, y)."""
    best = (0.0, math.inf)
    cl = _cumlen(shape)
    for i in range(len(shape) - 1):
        a, b = shape[i], shape[i + 1]
        ab = b - a
        L2 = float(np.dot(ab, ab)) or 1e-12
        t = min(max(float(np.dot(np.array([x, y]) - a, ab)) / L2, 0.0), 1.0)
        q = a + t * ab
        d = math.hypot(x - q[0], y - q[1])
        if d < best[1]:
            best = (cl[i] + t * math.sqrt(L2), d)
    return best


@dataclass
class _MapBuild:
    waypoints: list[Waypoint]
    access: dict[str, int]  # bay id -> waypoint id
    four_way: list[int]
    drop_off: int


def _build_waypoints(sc: Scenario, lane_graph: _LaneGraph, bays: Iterable[BayInfo],
                     drop_lane: str, drop_pos: float) -> _MapBuild:
    per_lane: dict[str, list[tuple[float, float, float, float, str]]] = {}  # s, x, y, heading, tag
    for lid, ln in lane_graph.lanes.items():
        shape = np.asarray(ln.getShape(), dtype=float)  # type: ignore[attr-defined]
        cl = _cumlen(shape)
        pts = [(0.0, *_lane_pose_at(shape, 0.0), "start")]
        for i in range(1, len(shape) - 1):
            h0 = math.atan2(*(shape[i] - shape[i - 1])[::-1])
            h1 = math.atan2(*(shape[i + 1] - shape[i])[::-1])
            if abs((h1 - h0 + math.pi) % (2 * math.pi) - math.pi) > math.radians(2.0):
                pts.append((cl[i], *_lane_pose_at(shape, cl[i] + 1e-6)[:2], h1, "vertex"))
        end = _lane_pose_at(shape, cl[-1])
        h_end = math.atan2(*(shape[-1] - shape[-2])[::-1])
        pts.append((cl[-1], end[0], end[1], h_end, "end"))
        per_lane[lid] = pts
    for b in bays:
        if b.lane not in per_lane:
            continue
        shape = np.asarray(lane_graph.lanes[b.lane].getShape(), dtype=float)  # type: ignore[attr-defined]
        s, _ = _project(shape, b.x, b.y)
        x, y, h = _lane_pose_at(shape, s)
        per_lane[b.lane].append((s, x, y, h, "bay:" + b.id))
    if drop_lane in per_lane:
        shape = np.asarray(lane_graph.lanes[drop_lane].getShape(), dtype=float)  # type: ignore[attr-defined]
        x, y, h = _lane_pose_at(shape, drop_pos)
        per_lane[drop_lane].append((drop_pos, x, y, h, "drop"))
    waypoints: list[Waypoint] = []
    access: dict[str, int] = {}
    four_way: list[int] = []
    drop_id = -1
    for lid in sorted(per_lane):
        ln = lane_graph.lanes[lid]
        edge = ln.getEdge()  # type: ignore[attr-defined]
        fn, tn = edge.getFromNode(), edge.getToNode()
        perim = lane_graph.on_perimeter(edge)
        stop = _lane_stop_flag(ln, tn)
        # merge points closer than 5 cm (a bay exactly at a lane end shares the node)
        pts = sorted(per_lane[lid], key=lambda p: (p[0], p[4] != "start"))
        merged: list[tuple[float, float, float, float, list[str]]] = []
        for s, x, y, h, tag in pts:
            if merged and abs(s - merged[-1][0]) < 0.05:
                merged[-1][4].append(tag)
            else:
                merged.append((s, x, y, h, [tag]))
        for _s, x, y, h, tags in merged:
            wid = len(waypoints)
            is_end = "end" in tags
            is_start = "start" in tags
            waypoints.append(Waypoint(wid, float(x), float(y), float(h), stop=bool(is_end and stop),
                                      perimeter=bool(perim)))
            for t in tags:
                if t.startswith("bay:"):
                    access[t[4:]] = wid
                elif t == "drop":
                    drop_id = wid
            node = tn if is_end else (fn if is_start else None)
            if node is not None and _is_four_way(node):
                four_way.append(wid)
    return _MapBuild(waypoints, access, four_way, drop_id)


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


def drop_off_of(sc: Scenario, vehicle_id: str, rear_to_front: float = 3.6) -> tuple[str, float]:
    """(lane id, lane position in m of the rear axle) where the vehicle is handed over."""
    v = vehicle(sc, vehicle_id)
    edge_id = v.first_edge
    try:
        edge = sc.net.getEdge(edge_id)  # type: ignore[attr-defined]
    except KeyError:
        raise UnknownIdError(f"vehicle {vehicle_id!r} departs on unknown edge {edge_id!r}") from None
    lanes = edge.getLanes()
    lane = lanes[min(v.depart_lane, len(lanes) - 1)]
    length = lane.getLength()
    front = v.depart_pos if v.depart_pos is not None else min(4.5, length)
    if front < 0:
        front += length
    return lane.getID(), float(min(max(front - rear_to_front, 0.0), length))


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
        out.append(sc.bays[f"{area}:{i}"])
    if not out:
        raise ScenarioError(f"vehicle {vehicle_id!r}: avp.bays is empty")
    return out


def assign_bays(sc: Scenario, vehicle_id: str, occupied: set[str] | None = None,
                n: int = DEFAULT_BAYS) -> list[BayInfo]:
    """The bays the infrastructure assigns: ``avp.bays`` if given, else the n free bays nearest by driving."""
    v = vehicle(sc, vehicle_id)
    if "avp.bays" in v.params:
        return parse_bay_list(sc, v.params["avp.bays"], vehicle_id)
    occ = occupied if occupied is not None else occupied_at(sc, v.depart)
    lane, pos = drop_off_of(sc, vehicle_id)
    lg = sc.lane_graph()
    dist = lg.driving_distances(lane, pos)
    cand = []
    for b in sc.bays.values():
        if b.id in occ or b.lane not in dist:
            continue
        shape = np.asarray(lg.lanes[b.lane].getShape(), dtype=float)  # type: ignore[attr-defined]
        s, _ = _project(shape, b.x, b.y)
        cand.append((dist[b.lane] + s, b.id))
    if not cand:
        raise NoFreeBayError(f"no free bay reachable for AVP vehicle {vehicle_id!r}")
    cand.sort()
    return [sc.bays[bid] for _, bid in cand[:n]]


def build_message(sc: Scenario, vehicle_id: str, occupied: set[str] | None = None,
                  bays: list[BayInfo] | None = None, rear_to_front: float = 3.6) -> V2IMessage:
    """The V2I drop-off message for ``vehicle_id``.

    ``occupied``: bay ids occupied now (the co-simulation passes SUMO's state;
    else a static estimate from the route files); ``bays``: override the
    assignment; ``rear_to_front``: distance (m) from the vehicle's rear axle to
    its front bumper, to place the drop-off node at the rear axle.
    """
    v = vehicle(sc, vehicle_id)
    if not v.is_avp:
        raise ScenarioError(f"vehicle {vehicle_id!r} is not AVP-tagged (param avp=true on it or its vType)")
    assigned = bays if bays is not None else assign_bays(sc, vehicle_id, occupied)
    occ = occupied if occupied is not None else occupied_at(sc, v.depart)
    taken = [b.id for b in assigned if b.id in occ]
    if taken and len(taken) == len(assigned):
        raise NoFreeBayError(f"all bays assigned to AVP vehicle {vehicle_id!r} are occupied: {' '.join(taken)}")
    lane, pos = drop_off_of(sc, vehicle_id, rear_to_front)
    lg = sc.lane_graph()
    if lane not in lg.lanes:
        raise ScenarioError(f"vehicle {vehicle_id!r} departs on lane {lane!r} that passenger cars may not use")
    all_bays = list(sc.bays.values())
    # only the assigned bays get access nodes: the message stays minimal (paper section II)
    mb = _build_waypoints(sc, lg, [b for b in assigned if b.id not in occ], lane, pos)
    out_bays = []
    for b in assigned:
        if b.id in occ:
            continue
        if b.id not in mb.access:
            raise ScenarioError(f"bay {b.id} lies on lane {b.lane!r} that passenger cars may not use")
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
    )
