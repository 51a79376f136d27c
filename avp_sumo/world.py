"""The world snapshot: what the SUMO bridge (or a test world) tells the sensor model.

It is ground truth; the sensor model decides what the ego actually perceives.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class WorldSnapshot:
    """Every other vehicle at one instant, as parallel read-only numpy arrays of length N.

    ``x``, ``y``: footprint centre (m, internal frame); ``heading`` (rad, CCW
    from east); ``length``, ``width`` (m); ``speed`` (m/s, signed along
    heading); ``parked``: True for cars standing in a parking bay. ``ids`` are
    opaque strings (SUMO ids), used only for bookkeeping, never for decisions,
    with one exception: ``held``, the ids of the cars the infrastructure holds
    before a manoeuvring AVP's corridor (``SumoBridge.waiting``): a V2I notice
    that they stand only for a while, so they are no jam (docs/traffic.md).

    Long class: the accessors of its parallel arrays, one frozen type that every layer reads.
    """

    t: float
    ids: tuple[str, ...]
    x: FloatArray
    y: FloatArray
    heading: FloatArray
    length: FloatArray
    width: FloatArray
    speed: FloatArray
    parked: BoolArray
    person: BoolArray | None = None
    held: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        n = len(self.ids)
        if self.person is None:
            object.__setattr__(self, "person", np.zeros(n, dtype=bool))
        for name in ("x", "y", "heading", "length", "width", "speed", "parked", "person"):
            dtype = bool if name in ("parked", "person") else float
            arr = np.ascontiguousarray(getattr(self, name), dtype=dtype)
            if arr.shape != (n,):
                raise ValueError(f"WorldSnapshot.{name} has shape {arr.shape}, expected ({n},)")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    def __len__(self) -> int:
        return len(self.ids)

    def index(self, vehicle_id: str) -> int | None:
        """Position of ``vehicle_id`` in the arrays, or None (dict built once per snapshot)."""
        idx = self.__dict__.get("_index")
        if idx is None:
            idx = {vid: i for i, vid in enumerate(self.ids)}
            object.__setattr__(self, "_index", idx)
        return idx.get(vehicle_id)

    def without(self, vehicle_id: str) -> WorldSnapshot:
        """The snapshot minus one vehicle (the ego itself); called per AVP every tick."""
        i = self.index(vehicle_id)
        if i is None:
            return self
        keep = np.ones(len(self.ids), dtype=bool)
        keep[i] = False
        return WorldSnapshot(self.t, self.ids[:i] + self.ids[i + 1:],
                             self.x[keep], self.y[keep], self.heading[keep], self.length[keep],
                             self.width[keep], self.speed[keep], self.parked[keep], self.person[keep], self.held)

    def select(self, mask: np.ndarray) -> WorldSnapshot:
        """The rows where boolean ``mask`` (N,) is True, in order."""
        keep = np.asarray(mask, dtype=bool)
        idx = keep.nonzero()[0].tolist()
        return WorldSnapshot(self.t, tuple(self.ids[i] for i in idx), self.x[keep], self.y[keep],
                             self.heading[keep], self.length[keep], self.width[keep], self.speed[keep],
                             self.parked[keep], self.person[keep], self.held)

    @property
    def n_persons(self) -> int:
        """How many rows are pedestrians."""
        return int(np.count_nonzero(self.person))

    def vehicles(self) -> WorldSnapshot:
        """The snapshot without its pedestrians (itself when it has none)."""
        return self if not self.n_persons else self.select(~self.person)

    def persons(self) -> WorldSnapshot:
        """Only the pedestrians."""
        return self.select(self.person)

    def merged(self, other: WorldSnapshot) -> WorldSnapshot:
        """This snapshot's rows followed by ``other``'s (e.g. vehicles + persons of the same instant).

        Ids must be distinct across both (SUMO vehicle and person ids share no namespace, so the
        bridge prefixes nothing; a clash is an error here rather than a silent mix-up).
        """
        if not len(other):
            return self
        if not len(self):
            return WorldSnapshot(self.t, other.ids, other.x, other.y, other.heading, other.length, other.width,
                                 other.speed, other.parked, other.person, self.held | other.held)
        if set(self.ids) & set(other.ids):
            raise ValueError(f"WorldSnapshot.merged: ids in both snapshots: {sorted(set(self.ids) & set(other.ids))}")
        cat = np.concatenate
        return WorldSnapshot(self.t, self.ids + other.ids, cat([self.x, other.x]), cat([self.y, other.y]),
                             cat([self.heading, other.heading]), cat([self.length, other.length]),
                             cat([self.width, other.width]), cat([self.speed, other.speed]),
                             cat([self.parked, other.parked]), cat([self.person, other.person]),
                             self.held | other.held)

    def held_positions(self) -> FloatArray:
        """Centres (k, 2) (m) of the rows named in ``held`` (what the V2I notice tells an AVP)."""
        rows = [i for i in (self.index(v) for v in sorted(self.held)) if i is not None]
        return np.column_stack([self.x[rows], self.y[rows]]) if rows else np.zeros((0, 2))

    def with_held(self, held: frozenset[str]) -> WorldSnapshot:
        """The same rows with the infrastructure's ``held`` notice (ids of cars it holds)."""
        if held == self.held:
            return self
        return WorldSnapshot(self.t, self.ids, self.x, self.y, self.heading, self.length, self.width, self.speed,
                             self.parked, self.person, frozenset(held))

    @staticmethod
    def empty(t: float = 0.0) -> WorldSnapshot:
        z = np.zeros(0)
        return WorldSnapshot(t, (), z, z, z, z, z, z, np.zeros(0, dtype=bool), np.zeros(0, dtype=bool))
