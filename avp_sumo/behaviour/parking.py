"""Parking behaviour: tracking a parking manoeuvre and watching what the vehicle perceives meanwhile.

The Parking Planner (:mod:`avp_sumo.planning.parking`, pure geometry) returns a manoeuvre; this
module turns it into MPC references like the FSM does for driving
(:class:`~avp_sumo.behaviour.reference.ReferenceSource`): :class:`ManoeuvreTracker` feeds the
manoeuvre one direction segment at a time, :class:`ParkingReference` holds it at standstill
while a moving vehicle comes close or something stands on the next metres of the segment.

Everything here reads *objects*: any arrays of other vehicles with ``x``, ``y`` (footprint
centre, m), ``heading`` (rad), ``length``, ``width`` (m), ``speed`` (m/s) and ``parked`` — the
sensor model's :class:`~avp_sumo.behaviour.sensing.Perception` (default,
``ParkingConfig.perception = "sensors"``) or the ground-truth snapshot (``"ground_truth"``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from avp_sumo.basetypes import Obstacle, Pose, VehicleConfig, VehicleState
from avp_sumo.behaviour.sensing import Perception
from avp_sumo.control.interface import MpcReference
from avp_sumo.infrastructure.v2i import Bay, Waypoint
from avp_sumo.metrics import clearances, footprint
from avp_sumo.planning.drivable import DrivableArea
from avp_sumo.planning.parking import ParkingManoeuvre, ParkingScene, entrance_bay, footprints_hit
from avp_sumo.planning.parking_config import ParkingConfig
from avp_sumo.planning.path import Path
from avp_sumo.world import WorldSnapshot

__all__ = ["ManoeuvreTracker", "Objects", "ParkingReference", "ParkingTracker", "moving_too_close",
           "parking_scene", "standing_near", "with_standing"]

NEAR = 15.0  # m; box half size of "near the ego" for standing vehicles


#: Other vehicles as parallel arrays (x, y, heading, length, width, speed, parked): what the
#: vehicle perceives, or the ground truth.
Objects = Perception | WorldSnapshot


def parking_scene(bay: Bay, access: Waypoint, lane_width: float, objects: Objects, cfg: ParkingConfig,
                  area: DrivableArea | None = None) -> ParkingScene:
    """The bay's surroundings: cars in bays within ``scene_radius`` of the bay centre; the aisle
    from the bay line across both lanes (the access node ``access`` lies on the near lane's centre line);
    ``area``: the drivable area the manoeuvre must stay in. A parallel bay's bay line is its side
    facing the aisle (:func:`~avp_sumo.planning.parking.entrance_bay`)."""
    wb = entrance_bay(bay, access.x, access.y, access.heading)
    ex = wb.x - 0.5 * wb.length * math.cos(wb.heading)
    ey = wb.y - 0.5 * wb.length * math.sin(wb.heading)
    d_lane = abs((ex - access.x) * math.cos(wb.heading) + (ey - access.y) * math.sin(wb.heading))
    aisle = d_lane + 1.5 * lane_width
    obs = []
    c, s = math.cos(wb.heading), math.sin(wb.heading)
    for i in range(len(objects)):
        if math.hypot(objects.x[i] - bay.x, objects.y[i] - bay.y) > cfg.scene_radius:
            continue
        # cars in bays (SUMO's parked ones, and stopped ones standing in the bay row, e.g.
        # other AVPs); a car standing in the aisle is transient: the run-time check waits for it
        u = (objects.x[i] - ex) * c + (objects.y[i] - ey) * s
        if not objects.parked[i] and (abs(objects.speed[i]) > cfg.v_stopped or u < 0.0):
            continue
        obs.append(Obstacle(float(objects.x[i]), float(objects.y[i]), float(objects.heading[i]),
                            float(objects.length[i]), float(objects.width[i])))
    return ParkingScene(bay, aisle, tuple(obs), area=area,
                        aisle=Pose(access.x, access.y, access.heading))


def standing_near(state: VehicleState, objects: Objects, exclude: tuple[Obstacle, ...] = ()
                  ) -> tuple[Obstacle, ...]:
    """Every vehicle within 15 m of the ego as an obstacle (minus those at the positions of ``exclude``)."""
    ex = {(round(o.x, 2), round(o.y, 2)) for o in exclude}
    near = np.nonzero((np.abs(objects.x - state.x) < NEAR) & (np.abs(objects.y - state.y) < NEAR))[0]
    return tuple(Obstacle(float(objects.x[i]), float(objects.y[i]), float(objects.heading[i]),
                          float(objects.length[i]), float(objects.width[i])) for i in near
                 if (round(float(objects.x[i]), 2), round(float(objects.y[i]), 2)) not in ex)


def with_standing(state: VehicleState, base: ParkingScene, objects: Objects, cfg: ParkingConfig
                  ) -> tuple[ParkingScene, tuple[Obstacle, ...]]:
    """``base`` plus every vehicle standing (|speed| ≤ ``v_stopped``) within 15 m of the ego — e.g.
    one queued behind it on the aisle — and those vehicles."""
    extra = tuple(o for o in standing_near(state, objects, exclude=base.obstacles)
                  if abs(objects.speed[int(np.argmin(np.hypot(objects.x - o.x, objects.y - o.y)))]) <= cfg.v_stopped)
    return replace(base, obstacles=base.obstacles + extra), extra


def moving_too_close(state: VehicleState, objects: Objects, vehicle: VehicleConfig, cfg: ParkingConfig,
                     clearance: float | None = None) -> bool:
    """A moving vehicle within ``hold_clearance`` (or ``clearance``) m of the ego, now or in
    ``hold_horizon`` s at its present speed (a car driving up behind a reversing AVP is within the
    clearance only when it is too late)."""
    lim = cfg.hold_clearance if clearance is None else clearance
    s = state
    mv = np.nonzero((np.abs(objects.speed) > cfg.v_stopped) & ~objects.parked
                    & (np.abs(objects.x - s.x) < 12.0) & (np.abs(objects.y - s.y) < 12.0))[0]
    if len(mv) == 0:
        return False
    ego = footprint(s.x, s.y, s.theta, vehicle)
    x, y, h, ln, w, sp = (objects.x[mv], objects.y[mv], objects.heading[mv], objects.length[mv],
                          objects.width[mv], objects.speed[mv])
    if clearances(ego, x, y, h, ln, w).min() < lim:
        return True
    hz = cfg.hold_horizon
    return bool(clearances(ego, x + sp * hz * np.cos(h), y + sp * hz * np.sin(h), h, ln, w).min() < lim)


class ManoeuvreTracker:
    """Feeds a manoeuvre to the MPC one direction segment at a time (parking mode).

    :meth:`reference` gives the MPC reference for the current state: the current segment as the
    path, its end pose as the target (the mode's Q1..Q3 pull there), ``v_des`` signed with the
    segment's direction on a braking profile ``min(v_park, sqrt(2·a_stop·remaining))``. At the
    start of every segment the car first steers at standstill (``v_des`` 0, no target) until the
    wheels are within ``presteer_tol_deg`` of the segment's initial steering: the steering-rate
    limit would otherwise cost a metre of path at every cusp. When the car stands within
    ``switch_distance`` of a cusp the next segment starts (:attr:`switched` is True for that call:
    reset the MPC's warm start). :attr:`done` once it stands at the end of the last segment.

    Just over the limit: the segment bookkeeping and the references built from it share one state.
    """

    def __init__(self, manoeuvre: ParkingManoeuvre, vehicle: VehicleConfig, cfg: ParkingConfig | None = None
                 ) -> None:
        self.m = manoeuvre
        self.vehicle = vehicle
        self.cfg = cfg or ParkingConfig()
        self.segs = manoeuvre.segments()
        self.k = 0
        self.done = False
        self.switched = False
        self.presteering = True
        self._hint: int | None = None
        self._far = replace(self.cfg.weights, Q1=0.0, Q2=0.0, Q3=0.0)

    @property
    def segment(self) -> Path:
        return self.segs[self.k]

    @property
    def index(self) -> int:
        """The sample of :attr:`segment` the vehicle was last projected onto (0 before the first)."""
        return self._hint or 0

    def remaining(self, state: VehicleState) -> float:
        """Arc length (m) from the state's projection to the end of the current segment."""
        p = self.segment
        i = p.project(state.x, state.y, self._hint)
        self._hint = i
        hd = p.heading[i]
        d = float(p.direction[i])
        s = p.s[i] + d * (math.cos(hd) * (state.x - p.x[i]) + math.sin(hd) * (state.y - p.y[i]))
        return float(p.length - s)

    def _steer_ff(self, i: int) -> float:
        p = self.segment
        return math.atan(self.vehicle.wheelbase * float(p.direction[i] * p.curvature[i]))

    def reference(self, state: VehicleState) -> MpcReference:
        """The MPC reference for ``state`` (advances segments; sets :attr:`done`)."""
        cfg = self.cfg
        self.switched = False
        rem = self.remaining(state)
        end = self.segment.end
        stopped = abs(state.v) <= cfg.v_stopped
        if rem <= cfg.switch_distance and stopped and not self.presteering:
            if self.k + 1 < len(self.segs):
                self.k += 1
                self._hint = None
                self.switched = True
                self.presteering = True
                rem = self.remaining(state)
                end = self.segment.end
            else:
                self.done = True
        p = self.segment
        if self.presteering:
            i = self._hint or 0
            if abs(state.delta - self._steer_ff(min(i + 1, len(p) - 1))) <= math.radians(cfg.presteer_tol_deg):
                self.presteering = False
            else:
                return MpcReference(path=p, weights=cfg.weights, v_des=0.0, lane_width=cfg.lane_width,
                                    target=None, path_index=self._hint)
        d = float(p.direction[-1])
        v = min(cfg.v_park, math.sqrt(2.0 * cfg.a_stop * max(rem, 0.0)))
        # the target-pose terms only near the segment's end: far away, a heading error to the end
        # pose is reduced fastest by driving faster along the arc (target None holds the current
        # pose when Q1..Q3 are on: the far weights switch them off); within target_distance they
        # fade in linearly (docs/parking.md, tracking notes)
        if rem < cfg.target_distance:
            f = 1.0 - max(rem, 0.0) / cfg.target_distance
            w = cfg.weights
            wts = replace(w, Q1=f * w.Q1, Q2=f * w.Q2, Q3=f * w.Q3)
            return MpcReference(path=p, weights=wts, v_des=d * v, lane_width=cfg.lane_width,
                                target=(end.x, end.y, end.theta), path_index=self._hint)
        return MpcReference(path=p, weights=self._far, v_des=d * v, lane_width=cfg.lane_width,
                            target=None, path_index=self._hint)


ParkingTracker = ManoeuvreTracker  # the old name


OWN_WAY_TIME_S = 0.5  # s of the car's own way ahead checked at its speed (one MPC step) ...
OWN_WAY_DECEL = 1.0  # m/s² ... plus its braking distance at this deceleration ...
OWN_WAY_EXTRA_M = 0.2  # m ... plus this
OWN_WAY_V_MIN = 0.5  # m/s: the speed assumed at least (one MPC step from standstill at 1 m/s²)


class ParkingReference:
    """The parking behaviour (a :class:`~avp_sumo.behaviour.reference.ReferenceSource`): the
    tracker's reference, held at standstill (``v_des`` 0, no target) while what the vehicle
    perceives is in the way — a moving vehicle too close (:func:`moving_too_close`) or a vehicle
    standing on the next ``block_lookahead`` m of the segment. :attr:`held` says so for the
    last call; :attr:`done` / :attr:`switched` are the tracker's."""

    def __init__(self, manoeuvre: ParkingManoeuvre, vehicle: VehicleConfig, cfg: ParkingConfig) -> None:
        self.tracker = ManoeuvreTracker(manoeuvre, vehicle, cfg)
        self.vehicle = vehicle
        self.cfg = cfg
        self.held = False

    @property
    def done(self) -> bool:
        return self.tracker.done

    @property
    def switched(self) -> bool:
        return self.tracker.switched

    def reference(self, t: float, state: VehicleState, perception: Objects) -> MpcReference:
        ref = self.tracker.reference(state)
        self.held = False
        if self.tracker.done:
            return ref
        obs = standing_near(state, perception)  # once for both checks below
        self.held = (moving_too_close(state, perception, self.vehicle, self.cfg)
                     or self._path_blocked(obs) or self._own_way_blocked(state, obs))
        if self.held:
            ref = MpcReference(path=ref.path, weights=ref.weights, v_des=0.0, lane_width=ref.lane_width,
                               target=None, path_index=ref.path_index)
        return ref

    def _own_way_blocked(self, state: VehicleState, obs: tuple[Obstacle, ...]) -> bool:
        """The car's own way, not the plan's: its footprint driven on from the present pose on its present
        steering, in its direction of motion (standing: the current segment's), over ``OWN_WAY_TIME_S`` s
        at its speed (at least ``OWN_WAY_V_MIN``) plus its braking
        distance at ``OWN_WAY_DECEL`` m/s² plus ``OWN_WAY_EXTRA_M``, touches a standing object.

        Why: the plan's footprints are clear by the planner's margin, the car's need not be. In the
        throughput bench (240/h, bay seed 9) a reverse leg at full lock ran 0.52 m off its Reeds-Shepp curve
        (the steering rate cannot switch lock to lock at a cusp-free L-R change) into the parked car
        beside the bay, its clearance falling 0.12 → 0 m in 1.5 s while the path stayed clear. Held, the
        manoeuvre is planned again from where the car stands (``replan_after``)."""
        v = state.v
        if not obs:
            return False
        seg, i = self.tracker.segment, self.tracker.index
        # standing: the way it is about to drive (the segment's direction), else it would creep on step by step
        sign = math.copysign(1.0, v) if abs(v) > self.cfg.v_stopped else float(seg.direction[min(i, len(seg) - 1)])
        # from standstill one step may already reach OWN_WAY_V_MIN (the car crept 0.15 m into contact so)
        w = max(abs(v), OWN_WAY_V_MIN)
        d = w * OWN_WAY_TIME_S + w * w / (2.0 * OWN_WAY_DECEL) + OWN_WAY_EXTRA_M
        ds = np.linspace(0.0, d, max(2, int(math.ceil(d / 0.25)) + 1)) * sign
        k = math.tan(state.delta) / self.vehicle.wheelbase
        th = state.theta + k * ds
        if abs(k) > 1e-9:
            x = state.x + (np.sin(th) - math.sin(state.theta)) / k
            y = state.y - (np.cos(th) - math.cos(state.theta)) / k
        else:
            x, y = state.x + ds * math.cos(state.theta), state.y + ds * math.sin(state.theta)
        return bool(footprints_hit(x, y, th, obs, self.vehicle, 0.0).any())

    def _path_blocked(self, obs: tuple[Obstacle, ...]) -> bool:
        """A vehicle (one that arrived after planning, e.g. stopped in the aisle) stands on the next
        ``block_lookahead`` m of the current segment."""
        tr, pc = self.tracker, self.cfg
        seg = tr.segment
        i0 = tr.index
        i1 = min(len(seg), i0 + 1 + int(pc.block_lookahead / pc.spacing))
        if not obs:
            return False
        step = max(1, int(0.3 / pc.spacing))
        return bool(footprints_hit(seg.x[i0:i1:step], seg.y[i0:i1:step], seg.heading[i0:i1:step], obs,
                                   self.vehicle, pc.block_margin).any())
