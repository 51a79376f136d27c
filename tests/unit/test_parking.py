"""Parking Planner (avp_sumo.planning.parking): perpendicular bays, forward-in and reverse-in.

The scene: a bay between two parked cars (cars 4.5 x 1.8 m centred in 2.5 x 5.0 m bays), the aisle
in front of the bay row ``aisle`` m wide up to its far side, the ego at the proximity pose (rear
axle on the right-hand lane's centre line opposite the bay centre). Scenes are also rotated and
mirrored (bay on the left of the aisle) so that no frame convention is baked in.

Oracles are independent of the planner's own vectorised checker: every footprint sample is tested
with geometry.rectangles_overlap (inflated by the margin) and with its corners against the walls.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from avp_sumo.behaviour.parking import parking_scene
from avp_sumo.config import AvpConfig, VehicleConfig
from avp_sumo.configtools import from_mapping
from avp_sumo.control.config import MpcConfig
from avp_sumo.control.interface import Obstacle, VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.control.mpc import build_controller
from avp_sumo.errors import ConfigError
from avp_sumo.geometry import Pose, rectangle_corners, rectangles_overlap, wrap_angle
from avp_sumo.infrastructure.v2i import Bay, Waypoint
from avp_sumo.planning.parking import (
    ParkingFailure,
    ParkingManoeuvre,
    ParkingScene,
    ParkingTracker,
    bay_goal,
    bay_pose_error,
    plan_parking,
    plan_unpark,
    proximity_pose,
)
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.world import WorldSnapshot

VEH = VehicleConfig()
CFG = ParkingConfig()
BAY_W, BAY_L = 2.5, 5.0


def make_scene(aisle: float, rot: float = 0.0, left: bool = False, bay_w: float = BAY_W,
               neighbour_shift: float = 0.0, neighbour_yaw: float = 0.0) -> tuple[ParkingScene, Pose]:
    """A bay between two parked cars, in a frame rotated by ``rot``; returns (scene, proximity pose).

    Local frame: aisle along +x, bay line at y = 0, bays at y < 0 (on the right of a car driving
    +x) or, with ``left``, the car drives −x (bays on its left). ``neighbour_shift`` moves the
    right-hand neighbour (+x) towards the bay by that much (a badly parked car).
    """
    c, s = math.cos(rot), math.sin(rot)

    def w(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y, s * x + c * y

    bx, by = w(0.0, -0.5 * BAY_L)
    bay = Bay("pa:1", bx, by, wrap_angle(rot - 0.5 * math.pi), bay_w, BAY_L, 0)
    obs = []
    for dx in (-bay_w, bay_w):
        dx2 = dx - neighbour_shift if dx > 0 else dx
        ox, oy = w(dx2, -0.5 * BAY_L)
        obs.append(Obstacle(ox, oy, wrap_angle(rot - 0.5 * math.pi + (neighbour_yaw if dx > 0 else 0.0)),
                            VEH.length, VEH.width))
    scene = ParkingScene(bay, aisle, tuple(obs))
    heading = wrap_angle(rot + (math.pi if left else 0.0))
    return scene, proximity_pose(bay, 0.25 * aisle, heading)


def assert_collision_free(m: ParkingManoeuvre, scene: ParkingScene, cfg: ParkingConfig = CFG) -> None:
    """Every sample of the manoeuvre, inflated by the margins, is clear of the cars and walls."""
    p = m.path
    b = scene.bay
    hc, hs = math.cos(b.heading), math.sin(b.heading)
    ex, ey = b.x - 0.5 * b.length * hc, b.y - 0.5 * b.length * hs
    rc = VEH.rear_to_centre
    others = [rectangle_corners(o.x, o.y, o.heading, o.length, o.width) for o in scene.obstacles]
    for i in range(len(p)):
        x, y, th = p.x[i], p.y[i], p.heading[i]
        cx, cy = x + rc * math.cos(th), y + rc * math.sin(th)
        ego = rectangle_corners(cx, cy, th, VEH.length + 2 * cfg.margin, VEH.width + 2 * cfg.margin)
        for k, o in enumerate(others):
            assert not rectangles_overlap(ego, o), f"sample {i} at ({x:.2f}, {y:.2f}) hits car {k}"
        wall = rectangle_corners(cx, cy, th, VEH.length + 2 * cfg.wall_margin, VEH.width + 2 * cfg.wall_margin)
        u = (wall[:, 0] - ex) * hc + (wall[:, 1] - ey) * hs
        assert u.min() >= -scene.aisle_width - 1e-9, f"sample {i} crosses the aisle's far side"
        assert u.max() <= b.length + 1e-9, f"sample {i} crosses the bay row's back line"


def assert_feasible(m: ParkingManoeuvre, start: Pose, cfg: ParkingConfig = CFG) -> None:
    """Starts at ``start``, curvature within the turning radius, heading agrees with the motion."""
    p = m.path
    assert math.hypot(p.x[0] - start.x, p.y[0] - start.y) < 1e-9
    assert abs(wrap_angle(p.heading[0] - start.theta)) < 1e-9
    assert np.all(np.abs(p.curvature) <= 1.0 / VEH.r_min + 1e-9)
    ds = np.hypot(np.diff(p.x), np.diff(p.y))
    assert ds.max() <= cfg.spacing + 1e-6
    # the displacement between samples points along (forward) or against (reverse) the heading
    mid = p.heading[:-1] + 0.5 * np.diff(p.heading)
    along = (np.diff(p.x) * np.cos(mid) + np.diff(p.y) * np.sin(mid)) * p.direction[1:]
    assert np.all(along[ds > 1e-9] > 0.0)
    assert len(p.cusps()) == m.cusps <= cfg.max_cusps


def assert_in_bay(x: float, y: float, th: float, bay: Bay, tol_lat: float = 1e-6, tol_lon: float = 1e-6,
                  tol_h: float = 1e-6) -> None:
    lat, lon, dh = bay_pose_error(x, y, th, bay, VEH)
    assert abs(lat) <= tol_lat and abs(lon) <= tol_lon and abs(dh) <= tol_h, (lat, lon, math.degrees(dh))


SCENES = [(aisle, rot, left) for aisle in (6.0, 7.0) for rot, left in ((0.0, False), (2.1, False), (-0.4, True))]


@pytest.mark.parametrize("direction", ["forward", "reverse"])
@pytest.mark.parametrize(("aisle", "rot", "left"), SCENES)
def test_into_bay_between_two_parked_cars(aisle: float, rot: float, left: bool, direction: str) -> None:
    scene, start = make_scene(aisle, rot, left)
    m = plan_parking(start, scene, VEH, CFG, direction)
    assert isinstance(m, ParkingManoeuvre), m
    assert m.direction == direction
    end = m.path.end
    g = bay_goal(scene.bay, direction, VEH)  # type: ignore[arg-type]
    assert math.hypot(end.x - g.x, end.y - g.y) < 1e-6
    assert abs(wrap_angle(end.theta - g.theta)) < 1e-6
    want = scene.bay.heading if direction == "forward" else scene.bay.heading + math.pi
    assert abs(wrap_angle(end.theta - want)) < 1e-6
    assert_in_bay(end.x, end.y, end.theta, scene.bay)
    assert_feasible(m, start)
    assert_collision_free(m, scene)


@pytest.mark.parametrize("aisle", [6.0, 7.0])
def test_auto_prefers_forward_in_by_the_bonus(aisle: float) -> None:
    scene, start = make_scene(aisle)
    ms = {d: plan_parking(start, scene, VEH, CFG, d) for d in ("forward", "reverse", "auto")}
    f, r, auto = ms["forward"], ms["reverse"], ms["auto"]
    assert isinstance(f, ParkingManoeuvre) and isinstance(r, ParkingManoeuvre) and isinstance(auto, ParkingManoeuvre)
    want = "forward" if f.cost - CFG.forward_bonus <= r.cost else "reverse"
    assert auto.direction == want
    assert_collision_free(auto, scene)
    # without the bonus the cheaper one is taken
    plain = plan_parking(start, scene, VEH, ParkingConfig(forward_bonus=0.0), "auto")
    assert isinstance(plain, ParkingManoeuvre)
    assert plain.cost <= min(f.cost, r.cost) + 1e-9


def test_search_is_used_when_no_direct_curve_is_free() -> None:
    scene, start = make_scene(6.0)
    m = plan_parking(start, scene, VEH, CFG, "forward")
    assert isinstance(m, ParkingManoeuvre)
    assert m.method == "search" and m.expansions > 0
    # and with the search switched off the same request fails, saying so
    f = plan_parking(start, scene, VEH, ParkingConfig(search_max_expansions=0), "forward")
    assert isinstance(f, ParkingFailure)
    assert "forward-in" in f.reason and "direction changes" in f.reason


def test_bay_too_narrow_is_rejected_with_a_reason() -> None:
    scene, start = make_scene(7.0, bay_w=2.0)
    f = plan_parking(start, scene, VEH, CFG, "auto")
    assert isinstance(f, ParkingFailure)
    assert f.bay_id == "pa:1"
    assert "too narrow" in f.reason and "pa:1" in f.reason and "2.00 m" in f.reason
    assert "\n" not in f.reason


def test_badly_parked_neighbour_blocks_the_goal() -> None:
    scene, start = make_scene(7.0, neighbour_shift=0.6, neighbour_yaw=0.15)
    f = plan_parking(start, scene, VEH, CFG, "auto")
    assert isinstance(f, ParkingFailure)
    assert "goal pose touches a parked car" in f.reason
    assert "forward-in" in f.reason and "reverse-in" in f.reason


def test_cusp_limit_is_respected() -> None:
    scene, start = make_scene(6.0)
    for k in (0, 1, 2):
        m = plan_parking(start, scene, VEH, ParkingConfig(max_cusps=k), "reverse")
        if isinstance(m, ParkingManoeuvre):
            assert m.cusps <= k
            assert_collision_free(m, scene)
        else:
            assert "direction changes" in m.reason
    # forward-in from the proximity pose cannot be done without reversing first
    f = plan_parking(start, scene, VEH, ParkingConfig(max_cusps=0), "forward")
    assert isinstance(f, ParkingFailure)


@pytest.mark.parametrize("direction", ["forward", "reverse"])
def test_unpark_leaves_the_bay_to_the_aisle(direction: str) -> None:
    scene, start = make_scene(6.0, rot=0.9)
    parked = bay_goal(scene.bay, direction, VEH)  # type: ignore[arg-type]
    m = plan_unpark(parked, start, scene, VEH, CFG)
    assert isinstance(m, ParkingManoeuvre), m
    p = m.path
    assert math.hypot(p.x[0] - parked.x, p.y[0] - parked.y) < 1e-6
    assert abs(wrap_angle(p.heading[0] - parked.theta)) < 1e-6
    assert math.hypot(p.x[-1] - start.x, p.y[-1] - start.y) < 1e-6
    assert abs(wrap_angle(p.heading[-1] - start.theta)) < 1e-6
    assert_feasible(m, parked)
    assert_collision_free(m, scene)


@pytest.mark.parametrize(("aisle", "rot", "left"), SCENES)
def test_replan_from_half_inside_the_bay_keeps_the_bay_perpendicular(aisle: float, rot: float, left: bool) -> None:
    """A re-plan from a pose half inside a perpendicular bay (the car reversing in stands almost along
    the bay's axis) plans into the same bay. Throughput bench 60/h seed 3: the start heading made the
    planner see a parallel bay (walls turned by 90°), "goal pose touches the bay row's back line"
    for both directions, and the AVP stood in the aisle until the 180 s manoeuvre timeout."""
    scene, start = make_scene(aisle, rot, left)
    m = plan_parking(start, scene, VEH, CFG, "reverse")
    assert isinstance(m, ParkingManoeuvre), m
    last = m.segments()[-1]
    i = int(0.5 * len(last))  # halfway along the reverse run into the bay
    here = Pose(float(last.x[i]), float(last.y[i]), float(last.heading[i]))
    assert abs(math.cos(here.theta - scene.bay.heading)) > math.cos(math.radians(45.0))  # along the bay axis
    on_aisle = replace(scene, aisle=start)  # the access node: the aisle's pose at the bay
    for direction in ("reverse", "auto"):
        m2 = plan_parking(here, on_aisle, VEH, CFG, direction)
        assert isinstance(m2, ParkingManoeuvre), m2
        assert_feasible(m2, here)
        assert_collision_free(m2, scene)
        g = m2.path.end
        assert_in_bay(g.x, g.y, g.theta, scene.bay)


def test_parking_scene_carries_the_aisle_pose() -> None:
    """The behaviour's scene gives the planner the access node's pose (not the ego's) as the aisle."""
    scene, start = make_scene(6.0, rot=0.7)
    acc = Waypoint(0, start.x, start.y, start.theta)
    sc = parking_scene(scene.bay, acc, 3.2, WorldSnapshot.empty(), CFG)
    assert sc.aisle == Pose(start.x, start.y, start.theta)


def test_config_validation_and_toml_section() -> None:
    with pytest.raises(ConfigError):
        ParkingConfig(mode="sideways")
    with pytest.raises(ConfigError):
        ParkingConfig(margin=-0.1)
    cfg = from_mapping(AvpConfig, {"parking": {"mode": "reverse", "max_cusps": 2}})
    assert cfg.parking.mode == "reverse" and cfg.parking.max_cusps == 2


# ------------------------------------------------------------------------------ closed loop (MPC)
@pytest.fixture(scope="module")
def controller():  # type: ignore[no-untyped-def]
    return build_controller(VEH, MpcConfig(), "osqp")


def _track(m: ParkingManoeuvre, scene: ParkingScene, controller, cfg: ParkingConfig = CFG  # type: ignore[no-untyped-def]
           ) -> tuple[VehicleState, ParkingTracker, int]:
    """Track the manoeuvre with the MPC on the kinematic model; asserts safety at every step."""
    ts = MpcConfig().ts
    controller.reset()
    tr = ParkingTracker(m, VEH, cfg)
    st = VehicleState(m.path.x[0], m.path.y[0], m.path.heading[0])
    rc = VEH.rear_to_centre
    others = [rectangle_corners(o.x, o.y, o.heading, o.length, o.width) for o in scene.obstacles]
    steps = 0
    for steps in range(600):  # noqa: B007
        ref = tr.reference(st)
        if tr.done:
            break
        if tr.switched:
            controller.reset()
        res = controller.step(st, ref)
        assert not res.fallback, res.status
        new = step_model(st, res.a, res.w_delta, ts, VEH)
        st = VehicleState(new.x, new.y, wrap_angle(new.theta), new.v, new.delta, new.a)
        # the real footprint never touches a parked car; the speed has the segment's sign
        ego = rectangle_corners(st.x + rc * math.cos(st.theta), st.y + rc * math.sin(st.theta), st.theta,
                                VEH.length, VEH.width)
        assert not any(rectangles_overlap(ego, o) for o in others), f"step {steps}: collision"
        assert st.v * tr.segment.direction[-1] >= -1e-6
        assert abs(st.delta) <= VEH.max_steer + 1e-6
        assert VEH.v_min - 1e-6 <= st.v <= VEH.v_max + 1e-6
        assert abs(st.v) <= cfg.v_park + 0.3, f"step {steps}: {st.v:.2f} m/s, parking speed {cfg.v_park}"
    return st, tr, steps


@pytest.mark.parametrize("direction", ["forward", "reverse"])
@pytest.mark.parametrize("aisle", [6.0, 7.0])
def test_mpc_tracks_the_manoeuvre_into_the_bay(controller, aisle: float, direction: str) -> None:  # type: ignore[no-untyped-def]
    scene, start = make_scene(aisle, rot=0.3)
    m = plan_parking(start, scene, VEH, CFG, direction)
    assert isinstance(m, ParkingManoeuvre)
    st, tr, steps = _track(m, scene, controller)
    assert tr.done, f"not done after {steps} steps (segment {tr.k + 1}/{len(tr.segs)})"
    assert tr.k == len(tr.segs) - 1
    assert abs(st.v) <= CFG.v_stopped
    assert_in_bay(st.x, st.y, st.theta, scene.bay, CFG.tol_lateral, CFG.tol_longitudinal,
                  math.radians(CFG.tol_heading_deg))
    want = scene.bay.heading if direction == "forward" else scene.bay.heading + math.pi
    assert abs(wrap_angle(st.theta - want)) <= math.radians(CFG.tol_heading_deg)
