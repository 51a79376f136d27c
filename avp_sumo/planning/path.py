"""The geometric path handed from the Global Planner to the Local Planner."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from avp_sumo.geometry import Pose, wrap_angles


@dataclass(frozen=True, eq=False)
class Path:
    """A path of the rear-axle reference point, sampled at (about) fixed spacing.

    Arrays have equal length N ≥ 2. ``x``, ``y`` in m (internal frame);
    ``heading`` in rad, the direction the vehicle *faces* (for reverse
    segments it points opposite to the direction of travel); ``curvature`` in
    1/m, signed positive for a left (CCW) turn of the heading; ``direction``
    +1 forward, −1 reverse; ``s`` cumulative travelled arc length in m
    starting at 0. Arrays are read-only.

    Just over the limit: the sampled arrays and the projection queries on them.
    """

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    direction: np.ndarray
    s: np.ndarray

    def __post_init__(self) -> None:
        n = len(self.x)
        for name in ("x", "y", "heading", "curvature", "direction", "s"):
            arr = np.ascontiguousarray(getattr(self, name), dtype=float)
            if arr.shape != (n,):
                raise ValueError(f"Path.{name} has shape {arr.shape}, expected ({n},)")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if n < 2:
            raise ValueError("a Path needs at least 2 samples")

    @property
    def length(self) -> float:
        """Total travelled length (m)."""
        return float(self.s[-1])

    def __len__(self) -> int:
        return len(self.x)

    @property
    def start(self) -> Pose:
        return Pose(float(self.x[0]), float(self.y[0]), float(self.heading[0]))

    @property
    def end(self) -> Pose:
        return Pose(float(self.x[-1]), float(self.y[-1]), float(self.heading[-1]))

    def as_rows(self) -> list[list[float]]:
        """``[[x, y, heading, curvature, direction], ...]`` for JSON output."""
        return np.column_stack([self.x, self.y, self.heading, self.curvature, self.direction]).tolist()

    def cusps(self) -> np.ndarray:
        """Indices i where the direction changes between sample i and i+1."""
        return np.nonzero(np.diff(self.direction) != 0)[0]

    @staticmethod
    def concatenate(parts: list[Path]) -> Path:
        """Join paths end to start; a duplicated joint sample is dropped."""
        if not parts:
            raise ValueError("nothing to concatenate")
        xs, ys, hs, ks, ds, ss = [], [], [], [], [], []
        offset = 0.0
        for i, p in enumerate(parts):
            sl = slice(0, None)
            if i > 0 and xs and np.hypot(p.x[0] - xs[-1][-1], p.y[0] - ys[-1][-1]) < 1e-9:
                sl = slice(1, None)
            xs.append(p.x[sl]); ys.append(p.y[sl]); hs.append(p.heading[sl])  # noqa: E702
            ks.append(p.curvature[sl]); ds.append(p.direction[sl]); ss.append(p.s[sl] + offset)  # noqa: E702
            offset += p.length
        return Path(np.concatenate(xs), np.concatenate(ys), np.concatenate(hs),
                    np.concatenate(ks), np.concatenate(ds), np.concatenate(ss))

    def project(self, x: float, y: float, hint: int | None = None, window: int = 80) -> int:
        """Index of the sample nearest (x, y); searched around ``hint`` when given."""
        if hint is None:
            lo, hi = 0, len(self.x)
        else:
            lo, hi = max(0, hint - 4), min(len(self.x), hint + window)
        d2 = (self.x[lo:hi] - x) ** 2 + (self.y[lo:hi] - y) ** 2
        return lo + int(np.argmin(d2))

    def headings_wrapped(self) -> np.ndarray:
        return wrap_angles(self.heading)
