"""U-turns at full steering lock: one sweep where the area allows, else a multi-point turn (3-point, K-turn).

SUMO's turnaround connections (direction ``t``: the end of a dead-end branch, or a junction's U-turn
onto the opposite lane of a two-way road) become U-turn arcs of the waypoint graph
(:mod:`avp_sumo.planning.graph`). Their geometry is made here, for the rear-axle reference point
(internal frame, m, rad), at the turning radius ``r`` (the graph's r_min from the ±24.5° steering
bound and the wheelbase), inside a footprint test ``ok(x, y, h) -> bool array`` (the drivable area,
shrunk by the graph's tracking margin: the same checks the graph's turns use).

:func:`multi_point_turn` from the start pose ``a`` (on the incoming lane line) to the return lane
line (a pose on it, heading = the return heading):

1. *One sweep*: a forward Dubins curve onto the return lane line (:func:`join_line`) whose footprint
   stays inside, if any (a wide junction or road); tried only when a forward run at lock from the
   start turns by ``ONE_SWEEP_FROM`` or more inside the area.
2. Else *greedy*: forward at full lock towards the far edge, as far as the footprint stays inside
   (less ``BACK_OFF`` for the car's stop at the cusp), reverse at the opposite lock as far as it
   stays inside, and so on — each run turns the heading further the same way — until a forward
   Dubins join onto the return lane line fits (tried after each run, once the heading has turned by
   ``JOIN_FROM`` or more; from the end of a reverse run or, where that went too far, from 3/4 or half of
   it). A run shorter than ``MIN_RUN``, more than ``max_cusps`` cusps, or no
   join: no manoeuvre (None; the graph lists the arc as infeasible).

Every piece is a :class:`~avp_sumo.planning.curves.Segment` of one
:class:`~avp_sumo.planning.curves.CurvePath` at radius ``r``: |curvature| is 1/r on the arcs and 0
on the straights, the samples carry their ``direction`` (+1 forward, −1 reverse), and the cusps are
the samples ``Path.cusps()`` returns.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from avp_sumo.geometry import Pose
from avp_sumo.planning.curves import CurvePath, Segment, build, local_goal
from avp_sumo.planning.dubins import dubins_words

Inside = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]

BACK_OFF = 0.2  # m of travel a run stops short of where its footprint would leave the area (the stop at a cusp)
MIN_RUN = 1.0  # m: a shorter run between cusps is no manoeuvre (the car would only nudge)
ONE_SWEEP_FROM = math.radians(120.0)  # rad the first run at lock must turn before a one-sweep U-turn is tried
JOIN_FROM = math.radians(100.0)  # the join onto the return lane is tried once the heading has turned this much
JOIN_FRACTIONS = (1.0, 0.75, 0.5)  # parts of a reverse run the join onto the lane is tried from (its end first)
JOIN_LEADS = (0.0, 1.0, 2.0, 4.0, 7.0, 11.0)  # m along the return lane (beyond the car's abreast point) tried
JOIN_DETOUR = 1.6  # a join longer than this multiple of its chord (+ 2πr/4) is a loop, not a join
STEP_ANGLE = math.radians(4.0)  # rad between checked poses of a run (a corner 8 m out strays < 5 mm)
COARSE_STEPS = 6  # a run is first checked every COARSE_STEPS poses
HEADING_TOL = math.radians(3.0)  # rad: the heading within this of the return heading counts as turned


def arc_poses(p: Pose, steer: float, direction: int, r: float, sig: np.ndarray) -> tuple[np.ndarray, ...]:
    """(x, y, heading) after travelling ``sig`` (m, array) from ``p`` at steering ``steer`` (±1; 0 straight)."""
    if steer == 0.0:
        d = direction * sig
        return p.x + d * math.cos(p.theta), p.y + d * math.sin(p.theta), np.full(len(sig), p.theta)
    th = p.theta + direction * steer * sig / r
    kr = steer * r
    return p.x + kr * (np.sin(th) - math.sin(p.theta)), p.y + kr * (math.cos(p.theta) - np.cos(th)), th


def _run(p: Pose, steer: float, direction: int, r: float, max_turn: float, ok: Inside) -> float:
    """Longest travel (m) from ``p`` at full lock (``steer``, ``direction``) with the footprint inside, up to
    turning the heading by ``max_turn`` (rad), less BACK_OFF when the area ends the run."""
    # one check of the first COARSE_STEPS poses and every COARSE_STEPS-th after them; only where a coarse pose
    # is outside, the stretch before it is checked pose by pose (the run ends there anyway)
    n = max(2, int(math.ceil(max_turn / STEP_ANGLE)) + 1)
    sig = np.linspace(0.0, max_turn * r, n)
    idx = np.unique(np.r_[0:min(n, COARSE_STEPS + 1), COARSE_STEPS:n:COARSE_STEPS, n - 1])
    x, y, h = arc_poses(p, steer, direction, r, sig[idx])
    bad = np.nonzero(~ok(x, y, h))[0]
    if len(bad) and idx[bad[0]] > COARSE_STEPS and idx[bad[0]] - idx[bad[0] - 1] > 1:
        lo, hi = int(idx[bad[0] - 1]), int(idx[bad[0]])
        x, y, h = arc_poses(p, steer, direction, r, sig[lo + 1:hi])
        inner = np.nonzero(~ok(x, y, h))[0]
        first = lo + 1 + int(inner[0]) if len(inner) else hi
    else:
        first = int(idx[bad[0]]) if len(bad) else n
    if first >= n:
        return float(sig[-1])
    if first == 0:
        return 0.0
    return max(0.0, float(sig[first - 1]) - BACK_OFF)


def join_line(p: Pose, line: Pose, r: float, ok: Inside, spacing: float) -> tuple[Segment, ...] | None:
    """The shortest forward Dubins curve at r from ``p`` onto the line (``line``'s point and heading), ending on it
    ``JOIN_LEADS`` beyond the point abreast of ``p``, that is no loop and keeps the footprint inside."""
    c, s = math.cos(line.theta), math.sin(line.theta)
    along = c * (p.x - line.x) + s * (p.y - line.y)
    for lead in JOIN_LEADS:
        t = along + lead
        goal = Pose(line.x + t * c, line.y + t * s, line.theta)
        chord = math.hypot(goal.x - p.x, goal.y - p.y)
        limit = (JOIN_DETOUR * chord + 0.5 * math.pi * r) / r
        # the words' lengths first: a curve is built (and sampled) only when it is no loop
        words = sorted((sum(prm), w, prm) for w, prm in dubins_words(*local_goal(p, goal, r)) if sum(prm) <= limit)
        for _, w, prm in words:
            curve = build(p, w, prm, (1, 1, 1), r, w)
            smp = curve.sample(spacing)
            if bool(np.all(ok(smp.x, smp.y, smp.heading))):
                return curve.segments
    return None


def multi_point_turn(a: Pose, line: Pose, r: float, ok: Inside, spacing: float, sense: int = 1,
                     max_cusps: int = 8, start_checked: bool = False) -> CurvePath | None:
    """A U-turn from ``a`` onto the return lane line ``line`` (a point and the return heading) at radius r.

    ``sense`` +1 turns left (heading increases by about π), −1 right. Returns the manoeuvre as one
    :class:`CurvePath` at radius r (one sweep, or forward / reverse runs at alternating full lock and a
    forward Dubins join; see the module docstring), or None when nothing fits inside ``ok`` with at
    most ``max_cusps`` cusps. The start pose itself must be inside (``start_checked``: the caller knows it is).
    """
    if not start_checked and not bool(ok(np.array([a.x]), np.array([a.y]), np.array([a.theta]))[0]):
        return None
    # one sweep only where the first run at lock turns by ONE_SWEEP_FROM or more: a narrower area leaves no room
    # for a forward U-turn (swinging wide first gains about a lane's offset), and trying it costs most of the time
    first = _run(a, float(sense), 1, r, math.pi, ok)  # also the greedy's first run
    if first >= ONE_SWEEP_FROM * r:
        one = join_line(a, line, r, ok, spacing)
        if one is not None:
            return CurvePath(start=a, segments=one, radius=r, word="U")
    segs: list[Segment] = []
    p = a
    turned = 0.0
    for i in range(max_cusps + 1):
        direction = 1 if i % 2 == 0 else -1
        steer = float(sense * direction)  # forward at lock towards the turn, reverse at the opposite lock
        kind = "L" if steer > 0 else "R"
        left = math.pi - turned
        length = first if i == 0 else _run(p, steer, direction, r, max(left, 0.0), ok)
        if length < MIN_RUN and left - length / r > HEADING_TOL:
            return None
        if (turned + length / r >= JOIN_FROM and direction < 0) or turned + length / r >= math.pi - HEADING_TOL:
            # after a reverse run (or turned fully) the next piece is forward: join the lane if it fits, from the
            # run's end or, where the run went too far (past the lane, against the far edge), from part of it
            for f in (JOIN_FRACTIONS if direction < 0 else (1.0,)):
                part = f * length
                if part < MIN_RUN or turned + part / r < JOIN_FROM:
                    break
                x, y, h = arc_poses(p, steer, direction, r, np.array([part]))
                q = Pose(float(x[0]), float(y[0]), float(h[0]))
                join = join_line(q, line, r, ok, spacing)
                if join is not None:
                    return CurvePath(start=a, segments=(*segs, Segment(kind, part, direction), *join),  # type: ignore[arg-type]
                                     radius=r, word="K")
            if turned + length / r >= math.pi - HEADING_TOL and direction > 0:
                return None  # turned but no way onto the lane from here
        segs.append(Segment(kind, length, direction))  # type: ignore[arg-type]
        x, y, h = arc_poses(p, steer, direction, r, np.array([length]))
        p = Pose(float(x[0]), float(y[0]), float(h[0]))
        turned += length / r
    return None


def cusp_count(curve: CurvePath) -> int:
    """Changes of direction along the curve (segments shorter than 1e-9 m ignored)."""
    dirs = [s.direction for s in curve.segments if s.length > 1e-9]
    return sum(1 for p, q in zip(dirs[:-1], dirs[1:], strict=True) if p != q)
