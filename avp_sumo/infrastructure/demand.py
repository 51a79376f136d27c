"""Traffic demand for a density experiment on any SUMO lot (the scenario's own net and parkingAreas).

:func:`inspect_lot` reads a scenario (through :func:`netreader.load_scenario`; the net and the
additional files are only read) and finds its entries, exits and which parkingAreas can be
reached; :func:`build_point` writes, into a directory of its own, the route files and
``.sumocfg`` files of one (arrivals, occupancy, seed) point:

* initial occupancy: ``round(occupancy x bays)`` bays drawn with the seed; each parkingArea gets
  as many parked cars (``sw_p<area>_<j>``, ``departPos="stop"``, a 10^6 s parking stop) as bays
  were drawn in it, and SUMO's own parking places them (an arriving car takes the lowest free
  space index; cars inserted at the stop fill a roadsideCapacity area in SUMO's order);
* arrivals (``sw_a<n>``): Poisson at the given rate over ``[0, end)`` s from an entry edge drawn
  with the seed to a parkingArea reachable from it that has room (conservative bookkeeping as
  in :mod:`lotgen`; an arrival finding no room is dropped), a dwell drawn uniformly in
  ``dwell`` s, then the shortest route to the nearest exit (or the end of the area's edge);
* AVP share: each arrival draws one more uniform number u (its own stream, so the demand is
  the same for every share); at share s it is an AVP iff u < s: an AVP-tagged vehicle departing
  from the same entry at the same time, whose bays the infrastructure assigns on arrival, and
  which is summoned (``avp.pickup_at``) when the SUMO car would leave by the bookkeeping's
  estimate (departure + drive at 2.5 m/s + dwell);
* the egos ("measured" AVPs): the scenario's own AVP vehicles (departure shifted by ``warmup``;
  their ``avp.bays`` dropped: the infrastructure assigns bays on arrival, since a fixed bay may
  be occupied in this demand or taken by an AVP that arrived earlier) or K new ones
  (``sw_ego<i>``) at the drop-off edge, the first ``warmup`` + 5 s, then every 15 s. In the
  SUMO-driver baseline an ego drives to the parkingArea with a free bay nearest by route.

Files: ``demand.rou.xml`` (vTypes, parked cars; what every mode shares), per AVP share
``avp_s<share>.rou.xml`` / ``.sumocfg`` and for SUMO's driver ``sumo.rou.xml`` /
``sumo.sumocfg`` (every AVP a plain car on the shortest route to its parkingArea, with
``<stop parkingArea=… parking="true">``), plus filtered copies of the scenario's route files
without its AVP vehicles when ``keep_demand``. Every ``.sumocfg`` asks SUMO for
``tripinfo-output`` and ``stop-output`` (unfinished trips and stops included) in the directory
given to :func:`build_point`. Units: s, m, vehicles/h.
"""

from __future__ import annotations

import copy
import math
import os
import random
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from avp_sumo.errors import ConfigError, ScenarioError, UnknownIdError
from avp_sumo.infrastructure.netreader import Scenario, load_scenario

PARKED_STOP = 1_000_000.0  # s: the initially parked cars never leave in practice
CAR_TYPE = "sw_car"
AVP_TYPE = "sw_avp"
#: the SUMO cars of the experiment: sizes as make-lot's (m), 15 km/h, no driver imperfection
CAR_ATTRS = {"length": "4.5", "width": "1.8", "minGap": "1", "maxSpeed": "4.167", "accel": "1.0", "decel": "2.5",
             "sigma": "0", "speedDev": "0"}
EGO_FIRST = 5.0  # s after warmup: the first new ego departs
EGO_GAP = 15.0  # s between new egos
DROP_OFF_CLEAR = 8.0  # s: no arrival from the drop-off edge this close to an ego's departure
V_EST = 0.6 * 4.167  # m/s: conservative mean speed of an arriving car (capacity bookkeeping, as make-lot's)
REROUTER_FILE = "reroute.add.xml"
HORIZON_ID = "sw_horizon"  # a never-departing AVP that keeps the co-simulation running to end
PARKED_PREFIX, ARRIVAL_PREFIX = "sw_p", "sw_a"


@dataclass(frozen=True)
class LotInfo:
    """What the experiment needs to know about a scenario's lot (edge ids, m)."""

    scenario: Scenario
    entries: tuple[str, ...]  # edges arrivals start on
    exits: tuple[str, ...]  # edges they leave by
    reachable: dict[str, tuple[str, ...]]  # entry -> parkingAreas it reaches
    area_edge: dict[str, str]  # parkingArea -> its edge
    drop_off: str  # where new egos depart
    n_bays: int
    routes: dict[tuple[str, str], tuple[list[str], float]] = field(default_factory=dict)

    @property
    def areas_reached(self) -> set[str]:
        return {a for v in self.reachable.values() for a in v}

    def describe(self) -> str:
        reached = self.areas_reached
        return (f"{self.n_bays} bays in {len(self.scenario.areas)} parkingAreas "
                f"({sum(len(self.scenario.areas[a]) for a in reached)} bays in {len(reached)} areas reachable), "
                f"{len(self.entries)} entr{'y' if len(self.entries) == 1 else 'ies'} "
                f"({', '.join(self.entries)}), {len(self.exits)} exits, drop-off {self.drop_off}")

    def route(self, a: str, b: str) -> tuple[list[str], float] | None:
        """Shortest route (edge ids, length in m) from edge a to edge b for passenger cars, or None."""
        key = (a, b)
        if key not in self.routes:
            net = self.scenario.net
            path, cost = net.getShortestPath(net.getEdge(a), net.getEdge(b), vClass="passenger")  # type: ignore[attr-defined]
            self.routes[key] = ([e.getID() for e in path], float(cost)) if path else None  # type: ignore[assignment]
        return self.routes[key]


def _passenger_edges(net: object) -> dict[str, object]:
    return {e.getID(): e for e in net.getEdges(withInternal=False)  # type: ignore[attr-defined]
            if e.getFunction() == "" and any(ln.allows("passenger") for ln in e.getLanes())}


def _connected(cons: dict[object, list[object]], edges: dict[str, object]) -> bool:
    """True if some connection (turnarounds excepted) links to a passenger edge."""
    return any(c.getDirection() not in ("t", "T") and (e.getID() in edges)  # type: ignore[attr-defined]
               for e, cl in cons.items() for c in cl)


def inspect_lot(sumocfg: str | os.PathLike[str], entries: Sequence[str] | None = None,
                drop_off: str | None = None) -> LotInfo:
    """Entries, exits and reachability of a scenario's lot; one-line :class:`ScenarioError` if unusable.

    Entries default to the fringe edges cars can enter by (no incoming connection but a
    turnaround), exits to those they can leave by; the drop-off to where the scenario's first AVP
    departs (else the first entry).
    """
    sc = load_scenario(sumocfg)
    net = sc.net
    edges = _passenger_edges(net)
    if entries:
        for e in entries:
            if e not in edges:
                raise UnknownIdError(f"--entries: {e!r} is not an edge of {sc.net_file.name} that cars may use")
        ent = tuple(dict.fromkeys(entries))
    else:
        ent = tuple(sorted(e for e, ed in edges.items() if not _connected(ed.getIncoming(), edges)))  # type: ignore[attr-defined]
    exits = tuple(sorted(e for e, ed in edges.items() if not _connected(ed.getOutgoing(), edges)))  # type: ignore[attr-defined]
    area_edge = {}
    for aid, bays in sc.areas.items():
        if bays:
            area_edge[aid] = net.getLane(bays[0].lane).getEdge().getID()  # type: ignore[attr-defined]
    n_bays = len(sc.bays)
    if not ent:
        raise ScenarioError(f"{sumocfg}: found {n_bays} bays but no entry edge (no fringe edge cars can enter by); "
                            f"name them with --entries E1,E2")
    info = LotInfo(sc, ent, exits, {}, area_edge, "", n_bays)
    for e in ent:
        info.reachable[e] = tuple(a for a, ae in sorted(area_edge.items())
                                  if ae in edges and info.route(e, ae) is not None)
    if not info.areas_reached:
        raise ScenarioError(f"{sumocfg}: the lot cannot be reached from any entry: found {n_bays} bays in "
                            f"{len(sc.areas)} parkingAreas and {len(ent)} entr{'y' if len(ent) == 1 else 'ies'} "
                            f"({', '.join(ent)}), no route from an entry to a parkingArea")
    if drop_off is None:
        avps = sc.avp_ids
        drop_off = sc.vehicles[avps[0]].first_edge if avps else ent[0]
    elif drop_off not in edges:
        raise UnknownIdError(f"--drop-off: {drop_off!r} is not an edge of {sc.net_file.name} that cars may use")
    if not any(info.route(drop_off, ae) is not None for ae in area_edge.values()):
        raise ScenarioError(f"{sumocfg}: no parkingArea can be reached from the drop-off edge {drop_off!r}")
    return LotInfo(sc, ent, exits, info.reachable, area_edge, drop_off, n_bays, info.routes)


@dataclass(frozen=True)
class PointSpec:
    """One point of the experiment (vehicles/h, fraction, s)."""

    arrivals: float
    occupancy: float
    seed: int
    end_time: float
    warmup: float = 60.0
    shares: tuple[float, ...] = (0.0,)
    n_avp: int | None = None  # None: the scenario's own AVP vehicles (1 new one if it has none)
    dwell: tuple[float, float] = (60.0, 300.0)
    keep_demand: bool = False
    measure_tail: float = 60.0  # s: arriving AVPs departing later than end - this are not measured
    pickup: bool = True  # arriving AVPs are summoned after their dwell (avp.pickup_at) and leave

    def __post_init__(self) -> None:
        if not (0.0 <= self.dwell[0] <= self.dwell[1] and math.isfinite(self.dwell[1])):
            raise ConfigError(f"--dwell: need 0 <= MIN <= MAX s, got {self.dwell}")


@dataclass(frozen=True)
class Arrival:
    id: str
    depart: float
    entry: str
    area: str
    dwell: float
    u: float  # AVP at share s iff u < s
    leave_at: float  # an AVP is summoned then (s): departure + estimated drive to its area + dwell


@dataclass(frozen=True)
class Ego:
    id: str
    depart: float
    edge: str
    area: str  # SUMO's driver drives there in the baseline
    element: ET.Element  # the avp-mode vehicle element


@dataclass(frozen=True)
class PointFiles:
    """What :func:`build_point` wrote and drew."""

    sumo_cfg: Path
    avp_cfgs: dict[float, Path]
    egos: tuple[Ego, ...]
    arrivals: tuple[Arrival, ...]
    parked: int  # initially parked cars
    measured: dict[float, tuple[str, ...]]  # share -> AVP ids a run at that share reports on

    def avp_arrivals(self, share: float) -> list[Arrival]:
        return [a for a in self.arrivals if a.u < share]


def _fmt(v: float) -> str:
    s = f"{v:.2f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def _vehicle(vid: str, vtype: str, depart: float, edges: Sequence[str], **attrs: str) -> ET.Element:
    v = ET.Element("vehicle", id=vid, type=vtype, depart=_fmt(depart), **attrs)
    ET.SubElement(v, "route", edges=" ".join(edges))
    return v


def _write(root: ET.Element, path: Path) -> None:
    ET.indent(root, space="    ")
    path.write_text('<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n",
                    encoding="utf-8")


def _scenario_route_elements(sc: Scenario
                             ) -> tuple[list[ET.Element], dict[str, ET.Element], list[tuple[Path, ET.Element]]]:
    """(vType / vTypeDistribution / named route elements, AVP vehicle elements by id, parsed route files)."""
    shared: list[ET.Element] = []
    avp: dict[str, ET.Element] = {}
    files = []
    ids = set(sc.avp_ids)
    for rf in sc.route_files:
        root = ET.parse(rf).getroot()  # netreader has read (and checked) it already
        files.append((rf, root))
        for el in root:
            if el.tag in ("vType", "vTypeDistribution") or (el.tag == "route" and el.get("id")):
                shared.append(el)
            elif el.tag in ("vehicle", "trip") and el.get("id") in ids:
                avp[el.get("id", "")] = el
    return shared, avp, files


def _occupancy(info: LotInfo, occupancy: float, rng: random.Random) -> dict[str, int]:
    """Parked cars per parkingArea: ``round(occupancy x bays)`` bays drawn with the seed, counted per area."""
    bays = sorted(info.scenario.bays)
    count: dict[str, int] = {}
    for bid in rng.sample(bays, round(occupancy * len(bays))):
        a = info.scenario.bays[bid].area
        count[a] = count.get(a, 0) + 1
    return count


def build_point(info: LotInfo, spec: PointSpec, out_dir: str | os.PathLike[str],
                output_dir: str | os.PathLike[str]) -> PointFiles:
    """Write the files of one point into ``out_dir``; SUMO writes its outputs into ``output_dir/<mode>``.

    One script on purpose: its sections (egos, initial occupancy, arrivals, files) draw from the point's seeded
    random streams in a fixed order, which keeps a point reproducible.
    """
    sc = info.scenario
    d = Path(out_dir)
    d.mkdir(parents=True, exist_ok=True)
    outs = Path(output_dir)
    shared, avp_els, route_files = _scenario_route_elements(sc)
    seed = int(spec.seed)
    # -- egos
    egos: list[Ego] = []
    if spec.n_avp is None and sc.avp_ids:
        for vid in sc.avp_ids:
            el = copy.deepcopy(avp_els[vid])
            v = sc.vehicles[vid]
            el.set("depart", _fmt(v.depart + spec.warmup))
            # the infrastructure assigns the bays on arrival (as for every arriving AVP): bays fixed in
            # the scenario may be occupied in this demand, or taken by an AVP that arrived before
            for p in list(el):
                if p.tag == "param" and p.get("key") == "avp.bays":
                    el.remove(p)
            egos.append(Ego(vid, v.depart + spec.warmup, v.first_edge, "", el))
        avp_type = sc.vehicles[sc.avp_ids[0]].type
    else:
        avp_type = next((v.type for v in sc.vehicles.values() if v.is_avp and sc.vtypes.get(v.type, {})
                         .get("avp", "").lower() == "true"), AVP_TYPE)
        for i in range(1 if spec.n_avp is None else spec.n_avp):
            t = spec.warmup + EGO_FIRST + EGO_GAP * i
            el = _vehicle(f"sw_ego{i + 1}", avp_type, t, [info.drop_off], departSpeed="0")
            ET.SubElement(el, "param", key="avp", value="true")
            egos.append(Ego(f"sw_ego{i + 1}", t, info.drop_off, "", el))
    # -- initial occupancy
    parked = _occupancy(info, spec.occupancy, random.Random(seed * 7919 + 1))
    # SUMO's driver takes an ego to the parkingArea with a free bay nearest by driving (one bay per ego)
    taken = dict(parked)
    fixed = []
    for e in egos:
        area = _nearest_area(info, e.edge, taken)
        taken[area] = taken.get(area, 0) + 1
        fixed.append(Ego(e.id, e.depart, e.edge, area, e.element))
    egos = fixed
    # -- arrivals
    arrivals: list[Arrival] = []
    if spec.arrivals > 0.0:
        rng = random.Random(seed * 1_000_003 + 17)
        rng_u = random.Random(seed * 104_729 + 5)
        cap = {a: len(sc.areas[a]) - taken.get(a, 0) for a in info.area_edge}  # the egos' bays left out
        busy: dict[str, list[tuple[float, float]]] = {a: [] for a in info.area_edge}
        t, n = 0.0, 0
        while True:
            t += rng.expovariate(spec.arrivals / 3600.0)
            entry = info.entries[rng.randrange(len(info.entries))]
            if entry == info.drop_off:
                for e in egos:
                    if abs(t - e.depart) < DROP_OFF_CLEAR:
                        t = e.depart + DROP_OFF_CLEAR
            if t >= spec.end_time:
                break
            dwell = rng.uniform(*spec.dwell)
            u = rng_u.random()
            cands = []
            for a in info.reachable.get(entry, ()):
                if cap[a] <= 0:
                    continue
                r = info.route(entry, info.area_edge[a])
                t_in = t + (r[1] if r else 0.0) / V_EST
                if sum(1 for s, e_ in busy[a] if s < t_in + dwell + 30.0 and e_ > t) < cap[a]:
                    cands.append((a, t_in))
            if not cands:
                continue  # no room anywhere this car could reach: the arrival is dropped
            a, t_in = cands[rng.randrange(len(cands))]
            busy[a].append((t, t_in + dwell + 30.0))
            arrivals.append(Arrival(f"{ARRIVAL_PREFIX}{n}", round(t, 2), entry, a, round(dwell, 1), u,
                                    round(t_in + dwell, 1)))
            n += 1
    # -- files
    base = ET.Element("routes")
    if spec.keep_demand:
        kept = []
        for i, (rf, root) in enumerate(route_files):
            root = copy.deepcopy(root)
            for el in list(root):
                if el.tag in ("vehicle", "trip") and el.get("id") in avp_els:
                    root.remove(el)
            p = d / f"scenario{i}_{rf.stem}.xml"
            _write(root, p)
            kept.append(p.name)
    else:
        kept = []
        for el in shared:
            base.append(copy.deepcopy(el))
    ET.SubElement(base, "vType", id=CAR_TYPE, **CAR_ATTRS)
    if avp_type == AVP_TYPE:
        t_el = ET.SubElement(base, "vType", id=AVP_TYPE, color="0,0,255", **CAR_ATTRS)
        ET.SubElement(t_el, "param", key="avp", value="true")
    car_types = _car_types(sc, base, [e.element.get("type", "DEFAULT_VEHTYPE") for e in egos] + [avp_type])
    for a in sorted(parked):
        for j in range(parked[a]):
            v = _vehicle(f"{PARKED_PREFIX}_{a}_{j}", CAR_TYPE, 0.0, [info.area_edge[a]], departPos="stop")
            ET.SubElement(v, "stop", parkingArea=a, duration=_fmt(PARKED_STOP), parking="true")
            base.append(v)
    _write(base, d / "demand.rou.xml")
    _write_rerouter(info, d / REROUTER_FILE, spec.end_time)
    shares = tuple(dict.fromkeys(float(s) for s in spec.shares))
    measured: dict[float, tuple[str, ...]] = {}
    avp_cfgs: dict[float, Path] = {}
    last = spec.end_time - spec.measure_tail
    for s in shares:
        trips: list[tuple[float, int, ET.Element]] = []
        for k, e in enumerate(egos):
            trips.append((e.depart, k, copy.deepcopy(e.element)))
        for k, a in enumerate(arrivals):
            if a.u < s:
                v = _vehicle(a.id, avp_type, a.depart, [a.entry], departSpeed="0")
                ET.SubElement(v, "param", key="avp", value="true")
                if spec.pickup:
                    ET.SubElement(v, "param", key="avp.pickup_at", value=_fmt(a.leave_at))
            else:
                v = _arrival_car(info, a)
            trips.append((a.depart, len(egos) + k, v))
        horizon = _vehicle(HORIZON_ID, avp_type, spec.end_time + 10.0, [info.drop_off])
        ET.SubElement(horizon, "param", key="avp", value="true")
        trips.append((spec.end_time + 10.0, 1 << 30, horizon))
        name = f"avp_s{s:g}"
        _write_trips(trips, d / f"{name}.rou.xml")
        avp_cfgs[s] = _write_cfg(sc, d / f"{name}.sumocfg", ["demand.rou.xml", *kept, f"{name}.rou.xml"],
                                 outs / name, spec.end_time, d / REROUTER_FILE)
        measured[s] = tuple([e.id for e in egos] + [a.id for a in arrivals if a.u < s and a.depart <= last])
    # SUMO's driver: egos as plain cars to their area, every arrival a car
    trips = []
    for k, e in enumerate(egos):
        el = e.element
        attrs = {key: el.get(key, "") for key in ("departLane", "departPos", "departSpeed") if el.get(key)}
        vtype = car_types.get(el.get("type", "DEFAULT_VEHTYPE"), CAR_TYPE)
        r = info.route(e.edge, info.area_edge[e.area]) if e.area else None
        v = _vehicle(e.id, vtype, e.depart, r[0] if r else [e.edge], **attrs)
        if e.area and r:
            ET.SubElement(v, "stop", parkingArea=e.area, duration=_fmt(PARKED_STOP), parking="true")
        trips.append((e.depart, k, v))
    for k, a in enumerate(arrivals):
        trips.append((a.depart, len(egos) + k, _arrival_car(info, a)))
    _write_trips(trips, d / "sumo.rou.xml")
    sumo_cfg = _write_cfg(sc, d / "sumo.sumocfg", ["demand.rou.xml", *kept, "sumo.rou.xml"], outs / "sumo",
                          spec.end_time, d / REROUTER_FILE)
    return PointFiles(sumo_cfg, avp_cfgs, tuple(egos), tuple(arrivals), sum(parked.values()), measured)


def _nearest_area(info: LotInfo, edge: str, parked: dict[str, int]) -> str:
    """The parkingArea with a free bay nearest by route length from ``edge`` ("" if none)."""
    sc = info.scenario
    best = (math.inf, "")
    for a, ae in sorted(info.area_edge.items()):
        if parked.get(a, 0) >= len(sc.areas[a]):
            continue
        r = info.route(edge, ae)
        if r is not None and (r[1], a) < best:
            best = (r[1], a)
    return best[1]


def _car_types(sc: Scenario, base: ET.Element, types: Sequence[str]) -> dict[str, str]:
    """For each AVP vType, a copy without the avp tag (``<id>_sumo``) for SUMO's driver; id -> copy id."""
    out = {}
    src = {}
    for rf in sc.route_files:
        for vt in ET.parse(rf).getroot().iter("vType"):
            src[vt.get("id", "")] = vt
    for t in dict.fromkeys(types):
        if t in src:
            vt = copy.deepcopy(src[t])
            for p in list(vt):
                if p.tag == "param":
                    vt.remove(p)
            vt.set("id", f"{t}_sumo")
            base.append(vt)
            out[t] = f"{t}_sumo"
    return out


def _arrival_car(info: LotInfo, a: Arrival) -> ET.Element:
    """An arriving car for SUMO's driver: entry -> its parkingArea (dwell) -> the nearest exit."""
    ae = info.area_edge[a.area]
    r_in = info.route(a.entry, ae)
    edges = list(r_in[0]) if r_in else [a.entry]
    best: tuple[float, list[str]] | None = None
    for x in info.exits:
        r = info.route(ae, x)
        if r is not None and (best is None or r[1] < best[0]):
            best = (r[1], r[0])
    if best is not None:
        edges += best[1][1:]
    v = _vehicle(a.id, CAR_TYPE, a.depart, edges)
    ET.SubElement(v, "stop", parkingArea=a.area, duration=_fmt(a.dwell), parking="true")
    return v


def _write_trips(trips: list[tuple[float, int, ET.Element]], path: Path) -> None:
    root = ET.Element("routes")
    for _, _, el in sorted(trips, key=lambda x: (x[0], x[1])):
        root.append(el)
    _write(root, path)


def _write_rerouter(info: LotInfo, path: Path, end: float) -> None:
    """SUMO's own answer to a full parkingArea: a ``parkingAreaReroute`` over every area, on every edge.

    A car whose parkingArea is full (visible on entering any edge) is sent to the best other one
    instead of waiting on the road in front of it and blocking the lot; the AVPs (no parking
    stop of SUMO's) are not concerned.
    """
    root = ET.Element("additional")
    edges = sorted(_passenger_edges(info.scenario.net))
    rr = ET.SubElement(root, "rerouter", id="sw_parking_reroute", edges=" ".join(edges))
    iv = ET.SubElement(rr, "interval", begin="0", end=_fmt(end + 100.0))
    for a in sorted(info.area_edge):
        ET.SubElement(iv, "parkingAreaReroute", id=a, visible="true")
    _write(root, path)


def _write_cfg(sc: Scenario, path: Path, routes: Sequence[str], outputs: Path, end: float,
               rerouter: Path | None = None) -> Path:
    """A .sumocfg next to the route files: the scenario's net and additionals (absolute, unchanged)."""
    src = ET.parse(sc.sumocfg).getroot()
    root = ET.Element("configuration")
    inp = ET.SubElement(root, "input")
    ET.SubElement(inp, "net-file", value=str(Path(sc.net_file).resolve()))
    adds = [str(Path(p).resolve()) for p in sc.additional_files] + ([rerouter.name] if rerouter else [])
    if adds:
        ET.SubElement(inp, "additional-files", value=",".join(adds))
    ET.SubElement(inp, "route-files", value=",".join(routes))
    tm = ET.SubElement(root, "time")
    begin = src.find("time/begin")
    ET.SubElement(tm, "begin", value=begin.get("value", "0") if begin is not None else "0")
    ET.SubElement(tm, "end", value=_fmt(end))
    ET.SubElement(tm, "step-length", value="0.5")
    outputs.mkdir(parents=True, exist_ok=True)
    out = ET.SubElement(root, "output")
    ET.SubElement(out, "tripinfo-output", value=str((outputs / "tripinfo.xml").resolve()))
    ET.SubElement(out, "tripinfo-output.write-unfinished", value="true")
    ET.SubElement(out, "stop-output", value=str((outputs / "stops.xml").resolve()))
    ET.SubElement(out, "stop-output.write-unfinished", value="true")
    rep = ET.SubElement(root, "report")
    ET.SubElement(rep, "no-step-log", value="true")
    ET.SubElement(rep, "no-warnings", value="true")
    _write(root, path)
    return path
