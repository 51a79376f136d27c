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
    opaque strings (SUMO ids), used only for bookkeeping, never for decisions.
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

    def __post_init__(self) -> None:
        n = len(self.ids)
        for name in ("x", "y", "heading", "length", "width", "speed", "parked"):
            dtype = bool if name == "parked" else float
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
                             self.width[keep], self.speed[keep], self.parked[keep])

    @staticmethod
    def empty(t: float = 0.0) -> WorldSnapshot:
        z = np.zeros(0)
        return WorldSnapshot(t, (), z, z, z, z, z, z, np.zeros(0, dtype=bool))
