"""Property tests of nominal plans on generated lot geometries (hypothesis; no SUMO).

Lots are hand-built V2I messages (tests/unit/synthetic.py) with the generator's
geometry: lane width w ∈ {3.2, 3.5} m, junction cut ``LotParams(lane_width=w).cut``
(lanes end ``cut`` from the junction centre, as netconvert lays out the
generator's custom junction shapes), block length and row spacing at least the
generator's minima. Bays and the drop-off sit on random lanes.

For every nominal plan (drop-off → each assigned bay):

* on lanes and straight crossings every sample lies on the arc's lane
  centreline (within lane_width/2, in fact within 1e-6 m);
* a turn stays inside the quarter box of its entry and exit lane lines and
  inside the junction's crossing area;
* no sample comes nearer than (lane width + vehicle width)/2 to the centreline
  of a lane of the opposite direction: the car's body never invades the
  opposite lane, also not during turns;
* |curvature| ≤ 1/R_min, also measured from the samples (dθ/ds);
* samples are at most ``path_spacing`` apart, heading-continuous
  (|Δθ| ≤ Δs/R_min) and tangent to the direction of travel.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from matplotlib.path import Path as MplPath

from avp_sumo.config import VehicleConfig
from avp_sumo.geometry import Pose
from avp_sumo.infrastructure.lotgen import LotParams
from avp_sumo.planning.config import PlannerConfig
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.graph import turn_curve
from avp_sumo.planning.plan import Plan

from .synthetic import grid_message

VEH = VehicleConfig()
EPS = 1e-6


@st.composite
def lots(draw: st.DrawFn) -> tuple[GlobalPlanner, float]:
    w = draw(st.sampled_from([3.2, 3.5]))
    lp = LotParams(lane_width=w, bays_per_side=1)
    cut = lp.cut
    rows = draw(st.integers(3, 5))
    cols = draw(st.integers(2, 5))
    dx = draw(st.floats(2 * cut + 6.0, 60.0))
    dy = draw(st.floats(lp.min_row_spacing, 40.0))
    roads = [((i, j), (i, j + 1)) for i in range(rows) for j in range(cols - 1)] + \
            [((i, j), (i + 1, j)) for i in range(rows - 1) for j in range(cols)]
    directed = roads + [(b, a) for a, b in roads]
    picks = draw(st.lists(st.sampled_from(directed), min_size=1, max_size=3, unique=True))
    bays = [(a, b, draw(st.floats(0.05, 0.95)), f"B{n}:0") for n, (a, b) in enumerate(picks)]
    da, db = draw(st.sampled_from(directed))
    drop = (da, db, draw(st.floats(0.0, 0.95)))
    assume((da, db) not in picks)
    stops = set(draw(st.lists(st.tuples(st.integers(0, rows - 1), st.integers(0, cols - 1)), max_size=2)))
    msg, _ = grid_message(rows, cols, dx=dx, dy=dy, w=w, cut=cut, bays=bays, drop=drop, stop_junctions=stops)
    k2 = draw(st.sampled_from([0.0, 15.0]))
    return GlobalPlanner(msg, VEH, PlannerConfig(k2=k2)), w


def _seg_dist(px: np.ndarray, py: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) of points to the segment a-b."""
    ab = b - a
    t = np.clip(((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / max(float(ab @ ab), 1e-12), 0.0, 1.0)
    return np.hypot(px - (a[0] + t * ab[0]), py - (a[1] + t * ab[1]))


def check_plan(gp: GlobalPlanner, plan: Plan, w: float) -> None:
    g, msg, p = gp.graph, gp.msg, plan.path
    # -- continuity --------------------------------------------------------------------------
    ds = np.hypot(np.diff(p.x), np.diff(p.y))
    assert ds.max() <= gp.cfg.path_spacing + EPS
    assert np.all(np.diff(p.s) >= -EPS) and abs(p.s[0]) < EPS
    dth = np.angle(np.exp(1j * np.diff(p.heading)))
    dsa = np.diff(p.s)  # travelled arc length per step (a chord is a hair shorter on arcs)
    assert np.all(dsa >= ds - EPS)
    assert np.all(np.abs(dth) <= dsa / VEH.r_min + EPS), "heading jump"
    # tangent: the chord's direction is the mean heading of its ends (within the turning of one step)
    moving = ds > 1e-9
    chord = np.arctan2(np.diff(p.y), np.diff(p.x))[moving]
    mid = (p.heading[:-1] + 0.5 * dth)[moving]
    assert np.all(np.abs(np.angle(np.exp(1j * (chord - mid)))) <= 1e-6 + (ds[moving] / VEH.r_min) ** 2)
    # -- curvature -----------------------------------------------------------------------------
    assert np.max(np.abs(p.curvature)) <= 1.0 / VEH.r_min + EPS
    assert np.all(np.abs(dth[moving]) / dsa[moving] <= 1.0 / VEH.r_min + 1e-6)
    # -- ends ------------------------------------------------------------------------------------
    d0, acc = msg.waypoints[msg.drop_off_node], msg.waypoints[plan.bay.access_node]
    assert math.hypot(p.x[0] - d0.x, p.y[0] - d0.y) < EPS and math.hypot(p.x[-1] - acc.x, p.y[-1] - acc.y) < EPS
    # -- per arc: lane centreline / quarter box / crossing area --------------------------------
    for i, (j, k) in enumerate(zip(plan.route_nodes[:-1], plan.route_nodes[1:], strict=True)):
        arc = g.arc(j, k)
        sel = (p.s >= plan.node_s[i] - EPS) & (p.s <= plan.node_s[i + 1] + EPS)
        x, y = p.x[sel], p.y[sel]
        assert len(x) >= 2
        a, b = g.xy[j], g.xy[k]
        if arc.kind == "straight":
            assert np.max(_seg_dist(x, y, a, b)) <= min(EPS, w / 2)
            continue
        wa = msg.waypoints[j].pose
        uv = np.array([wa.to_local(float(px), float(py)) for px, py in zip(x, y, strict=True)])
        ub, vb = wa.to_local(float(b[0]), float(b[1]))
        assert uv[:, 0].min() >= -EPS and uv[:, 0].max() <= ub + EPS
        assert (np.sign(vb) * uv[:, 1]).min() >= -EPS and (np.sign(vb) * uv[:, 1]).max() <= abs(vb) + EPS
        area = g.junctions[g.node_junction[j]].area
        assert MplPath(area).contains_points(np.column_stack([x, y]), radius=1e-6).all() or \
            MplPath(area[::-1]).contains_points(np.column_stack([x, y]), radius=1e-6).all()
    # -- never in the opposite lane (body included) ----------------------------------------------
    lanes = [a for a in g.arcs if a.kind == "straight" and not a.crossing and a.length > 1e-6]
    clear = 0.5 * (w + VEH.width) - 1e-6
    for a in lanes:
        pa, pb = g.xy[a.j], g.xy[a.k]
        hl = g.heading[a.j]
        opposite = np.abs(np.angle(np.exp(1j * (p.heading - hl)))) > 0.75 * math.pi
        if opposite.any():
            d = _seg_dist(p.x[opposite], p.y[opposite], pa, pb)
            assert d.min() >= clear, f"path within {d.min():.2f} m of opposite lane {a.j}->{a.k}"


@settings(max_examples=40, deadline=None)
@given(lots())
def test_nominal_plans_stay_in_their_lanes(lot: tuple[GlobalPlanner, float]) -> None:
    gp, w = lot
    planned = 0
    for b in gp.msg.bays:
        plan = gp.plan(bays=(b,))
        if not isinstance(plan, Plan):  # e.g. a drop-off after the bay on the same lane of a dead end
            continue
        planned += 1
        check_plan(gp, plan, w)
    # on a grid of two-way roads every lane reaches every lane
    assert planned == len(gp.msg.bays)


@settings(max_examples=150, deadline=None)
@given(st.floats(VEH.r_min, 20.0), st.floats(VEH.r_min, 20.0), st.sampled_from([1.0, -1.0]),
       st.floats(-math.pi, math.pi), st.floats(-50, 50), st.floats(-50, 50))
def test_junction_turn_curve_properties(u: float, v_abs: float, sense: float, th: float, x0: float,
                                        y0: float) -> None:
    """Any 90° turn whose exit lies at least R_min ahead and aside: S-arc-S, in its box, exact ends."""
    a = Pose(x0, y0, th)
    bx, by = a.to_world(u, sense * v_abs)
    b = Pose(bx, by, th + sense * math.pi / 2)
    c = turn_curve(a, b, VEH.r_min)
    assert c.word == ("SLS" if sense > 0 else "SRS")
    assert math.isclose(c.radius, min(u, v_abs), rel_tol=1e-9) and c.radius >= VEH.r_min - 1e-9
    assert c.end_error(b) < 1e-6
    p = c.sample(0.25)
    assert np.max(np.abs(p.curvature)) <= 1 / VEH.r_min + EPS
    ds = np.hypot(np.diff(p.x), np.diff(p.y))
    assert ds.max() <= 0.25 + EPS
    assert np.all(np.abs(np.angle(np.exp(1j * np.diff(p.heading)))) <= np.diff(p.s) / c.radius + EPS)
    assert np.all(np.diff(p.s) >= ds - EPS)
    uv = np.array([a.to_local(float(px), float(py)) for px, py in zip(p.x, p.y, strict=True)])
    assert uv[:, 0].min() >= -EPS and uv[:, 0].max() <= u + EPS
    assert (sense * uv[:, 1]).min() >= -EPS and (sense * uv[:, 1]).max() <= v_abs + EPS
    # length: straight + quarter arc + straight
    assert math.isclose(c.length, u + v_abs - 2 * c.radius + c.radius * math.pi / 2, rel_tol=1e-9)
