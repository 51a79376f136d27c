"""Shared types for Dubins / Reeds–Shepp curves: segments, curve paths, sampling.

Frames and units: the internal frame (x east, y north, m; heading rad CCW from
east). A curve is a sequence of :class:`Segment` s driven by the rear-axle
reference point at the constant turning radius ``radius`` (m).

Conventions (used by :mod:`avp_sumo.planning.dubins` and
:mod:`avp_sumo.planning.reeds_shepp`):

* ``Segment.kind`` names the *steering*: ``"L"`` = wheels steered left (the
  turning circle's centre is on the vehicle's left), ``"R"`` = steered right,
  ``"S"`` = straight. ``direction`` is +1 forward, −1 reverse. So ``L-``
  (left steer, reversing) turns the heading clockwise, as in Reeds & Shepp.
* The heading always is the way the car *faces*, also when reversing.
* ``curvature`` in a sampled :class:`~avp_sumo.planning.path.Path` is
  dθ/ds with s the travelled (always increasing) arc length, i.e.
  ``direction * steer / radius`` with steer = +1 (L), 0 (S), −1 (R): L+ and
  R− have +1/R, R+ and L− have −1/R. This is the Path convention "positive
  for a CCW turn of the heading". The bicycle-model steering curvature
  tan(δ)/wheelbase (positive = wheels left) is ``direction * curvature``
  (see :func:`steering_curvature`).
* Headings along a curve are continuous (not wrapped): they start at
  ``start.theta`` and :meth:`CurvePath.end` returns the same unwrapped value as
  the last sample; compare with a goal heading modulo 2π.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from avp_sumo.geometry import Pose, wrap_angle
from avp_sumo.planning.path import Path

SegmentKind = Literal["L", "S", "R"]

_STEER: dict[str, float] = {"L": 1.0, "S": 0.0, "R": -1.0}
# Segments shorter than this (m) produce no samples of their own.
_MIN_SAMPLE_LENGTH = 1e-9


@dataclass(frozen=True, slots=True)
class Segment:
    """One piece of a curve: ``kind`` L/S/R (steering), ``length`` travelled (m, ≥ 0), ``direction`` ±1."""

    kind: SegmentKind
    length: float
    direction: int

    def __post_init__(self) -> None:
        if self.kind not in _STEER:
            raise ValueError(f"Segment.kind must be 'L', 'S' or 'R', got {self.kind!r}")
        if not (math.isfinite(self.length) and self.length >= 0.0):
            raise ValueError(f"Segment.length must be finite and >= 0, got {self.length!r}")
        if self.direction not in (1, -1):
            raise ValueError(f"Segment.direction must be +1 or -1, got {self.direction!r}")

    @property
    def steer(self) -> float:
        """+1 for L, 0 for S, −1 for R."""
        return _STEER[self.kind]

    @property
    def symbol(self) -> str:
        """Reeds–Shepp notation, e.g. ``"L+"`` or ``"S-"``."""
        return self.kind + ("+" if self.direction > 0 else "-")

    def curvature(self, radius: float) -> float:
        """dθ/ds_travel on this segment (1/m): ``direction * steer / radius``."""
        return self.direction * self.steer / radius

    def heading_change(self, radius: float) -> float:
        """Change of the heading over the whole segment (rad)."""
        return self.direction * self.steer * self.length / radius


def advance(x: float, y: float, theta: float, seg: Segment, radius: float) -> tuple[float, float, float]:
    """The pose (m, m, rad; heading unwrapped) reached by driving ``seg`` from (x, y, theta)."""
    k = _STEER[seg.kind]
    if k == 0.0:
        d = seg.direction * seg.length
        return x + d * math.cos(theta), y + d * math.sin(theta), theta
    th1 = theta + seg.direction * k * seg.length / radius
    # Circle centre at distance radius on the steering side; the pose rotates about it.
    kr = k * radius
    return (x + kr * (math.sin(th1) - math.sin(theta)),
            y + kr * (math.cos(theta) - math.cos(th1)),
            th1)


def steering_curvature(path: Path) -> np.ndarray:
    """Bicycle-model curvature tan(δ)/wheelbase (1/m, positive = wheels left) of a sampled path."""
    return path.direction * path.curvature


@dataclass(frozen=True, slots=True)
class CurvePath:
    """A Dubins or Reeds–Shepp curve from ``start`` at turning radius ``radius`` (m).

    ``word`` names the family: Dubins words are ``"LSR"`` etc. (all forward),
    Reeds–Shepp words carry the directions, e.g. ``"L+R-L+"``.

    Long class: sampling, length and direction queries share the curve's segment representation.
    """

    start: Pose
    segments: tuple[Segment, ...]
    radius: float
    word: str

    @property
    def length(self) -> float:
        """Total travelled length (m), the sum of the segment lengths."""
        return math.fsum(s.length for s in self.segments)

    @property
    def cusps(self) -> int:
        """Number of direction changes between consecutive segments of non-zero length."""
        n = 0
        prev = 0
        for s in self.segments:
            if s.length > _MIN_SAMPLE_LENGTH:
                if prev and s.direction != prev:
                    n += 1
                prev = s.direction
        return n

    def poses(self) -> list[Pose]:
        """The start pose and the analytic pose at the end of every segment (headings unwrapped)."""
        x, y, th = self.start.x, self.start.y, self.start.theta
        out = [self.start]
        for seg in self.segments:
            x, y, th = advance(x, y, th, seg, self.radius)
            out.append(Pose(x, y, th))
        return out

    def end(self) -> Pose:
        """The analytic end pose (heading continuous from ``start.theta``, not wrapped)."""
        x, y, th = self.start.x, self.start.y, self.start.theta
        for seg in self.segments:
            x, y, th = advance(x, y, th, seg, self.radius)
        return Pose(x, y, th)

    def end_error(self, goal: Pose) -> float:
        """max(position error in m, heading error in rad modulo 2π) of :meth:`end` against ``goal``."""
        e = self.end()
        return max(math.hypot(e.x - goal.x, e.y - goal.y), abs(wrap_angle(e.theta - goal.theta)))

    def sample(self, spacing: float) -> Path:
        """Sample at most ``spacing`` (m) apart along the travelled arc length.

        Every segment boundary and the exact end pose are samples. Sample i > 0
        carries the curvature and direction of the segment that ends at (or
        contains) it, sample 0 those of the first segment, so that between
        samples i−1 and i the heading changes by exactly curvature[i]·Δs. A
        cusp therefore is the sample index returned by ``Path.cusps()``.
        Segments shorter than 1e-9 m are not sampled; a zero-length curve gives
        two identical samples.
        """
        if not (math.isfinite(spacing) and spacing > 0.0):
            raise ValueError(f"sample spacing must be finite and > 0, got {spacing!r}")
        bounds = self.poses()
        live = [i for i, s in enumerate(self.segments) if s.length > _MIN_SAMPLE_LENGTH]
        end = bounds[-1]
        total = self.length
        if not live:
            d = float(self.segments[0].direction) if self.segments else 1.0
            return Path(np.array([self.start.x, end.x]), np.array([self.start.y, end.y]),
                        np.array([self.start.theta, end.theta]), np.zeros(2), np.array([d, d]),
                        np.array([0.0, total]))
        segs = [self.segments[i] for i in live]
        m = len(segs)
        lengths = np.array([s.length for s in segs])
        counts = np.maximum(1, np.ceil(lengths / spacing)).astype(np.int64)
        steer = np.array([s.steer for s in segs])
        direc = np.array([float(s.direction) for s in segs])
        x0 = np.array([bounds[i].x for i in live])
        y0 = np.array([bounds[i].y for i in live])
        th0 = np.array([bounds[i].theta for i in live])
        s0 = np.concatenate(([0.0], np.cumsum(lengths)[:-1]))

        idx = np.repeat(np.arange(m), counts)
        ends = np.cumsum(counts)  # sample index (1-based past the start) of each segment's end
        j = np.arange(1, int(ends[-1]) + 1) - np.repeat(ends - counts, counts)
        sig = lengths[idx] * j / counts[idx]  # travelled distance into the segment
        k, d, t0 = steer[idx], direc[idx], th0[idx]
        dth = d * k * sig / self.radius
        th = t0 + dth
        kr = k * self.radius
        straight = (1.0 - np.abs(k)) * d * sig  # zero on arcs
        xs = x0[idx] + kr * (np.sin(th) - np.sin(t0)) + straight * np.cos(t0)
        ys = y0[idx] + kr * (np.cos(t0) - np.cos(th)) + straight * np.sin(t0)

        n = len(sig) + 1
        x, y, heading, curv, dirs, s = (np.empty(n) for _ in range(6))
        x[0], y[0], heading[0] = self.start.x, self.start.y, self.start.theta
        x[1:], y[1:], heading[1:] = xs, ys, th
        curv[1:] = d * k / self.radius
        curv[0] = curv[1]
        dirs[1:] = d
        dirs[0] = d[0]
        s[0] = 0.0
        s[1:] = s0[idx] + sig
        # Segment boundaries exactly at the analytic poses (same arithmetic as end()).
        for e, i in zip(ends, live, strict=True):
            b = bounds[i + 1]
            x[e], y[e], heading[e] = b.x, b.y, b.theta
        x[-1], y[-1], heading[-1], s[-1] = end.x, end.y, end.theta, total
        return Path(x, y, heading, curv, dirs, s)


# Normalised goal coordinates below this are set to exactly 0 (picometres at R = 1 m): float
# noise must not turn "start == goal" or "straight ahead" into a loop.
_NOISE = 1e-12


def _denoise(v: float) -> float:
    return 0.0 if abs(v) < _NOISE else v  # also turns -0.0 into +0.0 (atan2(0, -0.0) is π)


def local_goal(start: Pose, goal: Pose, radius: float) -> tuple[float, float, float]:
    """``goal`` in the frame of ``start``, scaled by 1/radius: (x, y, Δθ wrapped to [-π, π)).

    Components smaller than 1e-12 are returned as exactly 0.
    """
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"turning radius must be finite and > 0, got {radius!r}")
    for p in (start, goal):
        if not (math.isfinite(p.x) and math.isfinite(p.y) and math.isfinite(p.theta)):
            raise ValueError(f"pose must be finite, got {p!r}")
    dx, dy = goal.x - start.x, goal.y - start.y
    c, s = math.cos(start.theta), math.sin(start.theta)
    return (_denoise((c * dx + s * dy) / radius), _denoise((-s * dx + c * dy) / radius),
            _denoise(wrap_angle(goal.theta - start.theta)))


def one_minus_cos(a: float) -> float:
    """1 − cos a without cancellation for small a."""
    h = math.sin(0.5 * a)
    return 2.0 * h * h


def one_plus_cos(a: float) -> float:
    """1 + cos a without cancellation near a = ±π."""
    h = math.cos(0.5 * a)
    return 2.0 * h * h


def build(start: Pose, kinds: Sequence[str], lengths: Sequence[float], directions: Sequence[int],
          radius: float, word: str) -> CurvePath:
    """A :class:`CurvePath` from normalised segment lengths (multiples of ``radius``)."""
    segs = tuple(Segment(k, abs(t) * radius, d)  # type: ignore[arg-type]
                 for k, t, d in zip(kinds, lengths, directions, strict=True))
    return CurvePath(start, segs, radius, word)
