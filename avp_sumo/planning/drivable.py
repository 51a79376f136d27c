"""The drivable area of a V2I message and footprint checks against it (shapely 2).

The infrastructure sends the drivable area as polygons (the lanes the vehicle
may use, buffered by half their width, and the junction shapes; see
:mod:`avp_sumo.infrastructure.v2i`). Here it becomes one prepared shapely
geometry; a bay being entered adds its rectangle and the access strip that
joins it to the aisle. All queries take rear-axle poses (m, rad, internal
frame) and the vehicle's full footprint (rear overhang to front bumper, full
width).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import shapely
import shapely.errors
from shapely.geometry import Polygon

from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.v2i import Bay, V2IMessage

CONTAIN_TOL = 1e-3  # m: footprints shrunk by this are checked (the polygons are rounded to 1 cm)


def footprint_corners(x: np.ndarray, y: np.ndarray, h: np.ndarray, vehicle: VehicleConfig,
                      margin: float = 0.0) -> np.ndarray:
    """(N, 4, 2) corners of the footprints at rear-axle poses (x, y, h), grown by ``margin`` m."""
    x, y, h = np.atleast_1d(x), np.atleast_1d(y), np.atleast_1d(h)
    c, s = np.cos(h), np.sin(h)
    back, front = -vehicle.rear_overhang - margin, vehicle.rear_to_front_bumper + margin
    half = 0.5 * vehicle.width + margin
    out = np.empty((len(x), 4, 2))
    for i, (du, dv) in enumerate(((back, -half), (front, -half), (front, half), (back, half))):
        out[:, i, 0] = x + du * c - dv * s
        out[:, i, 1] = y + du * s + dv * c
    return out


class DrivableArea:
    """A prepared drivable-area geometry with vectorised footprint queries.

    Just over the limit: the vectorised footprint queries share the prepared geometry.
    """

    def __init__(self, geom: shapely.Geometry) -> None:
        self.geom = geom
        shapely.prepare(self.geom)

    @staticmethod
    def from_polygons(polys: Sequence[Sequence[Sequence[tuple[float, float]]]]) -> DrivableArea | None:
        """From the message's polygons (shell, holes…); None when there are none."""
        if not polys:
            return None
        # the infrastructure sends the valid, disjoint polygons of a shapely union: no repair needed.
        # Every ring from one coordinate array (a Polygon per nested tuple list cost 3x as much)
        rings = [r for p in polys for r in p]
        coords = np.array([xy for r in rings for xy in r], dtype=float).reshape(-1, 2)
        lr = shapely.linearrings(coords, indices=np.repeat(np.arange(len(rings)), [len(r) for r in rings]))
        parts, i = [], 0
        for p in polys:
            parts.append(shapely.polygons(lr[i], holes=lr[i + 1:i + len(p)] if len(p) > 1 else None))
            i += len(p)
        return DrivableArea(parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts))

    @staticmethod
    def from_message(msg: V2IMessage) -> DrivableArea | None:
        return DrivableArea.from_polygons(msg.drivable)

    def with_bay(self, bay: Bay, access_xy: tuple[float, float], lane_width: float) -> DrivableArea:
        """This area plus the bay's rectangle and its access strip to the aisle.

        The strip runs from the bay's mouth (the side facing the aisle) towards the
        access point, as wide as the bay, up to half a lane width past the access
        point's lane centre: it covers the kerb or marking between bay and lane.
        """
        c, s = math.cos(bay.heading), math.sin(bay.heading)
        # how far the access point lies behind the bay centre, along the bay axis
        back = -((access_xy[0] - bay.x) * c + (access_xy[1] - bay.y) * s)
        reach = max(0.5 * bay.length, back + 0.5 * lane_width)
        hw, front = 0.5 * bay.width, 0.5 * bay.length
        pts = [(u, v) for u, v in ((-reach, -hw), (front, -hw), (front, hw), (-reach, hw))]
        rect = Polygon([(bay.x + u * c - v * s, bay.y + u * s + v * c) for u, v in pts])
        try:
            return DrivableArea(shapely.union(self.geom, rect))
        except shapely.errors.GEOSException:  # a message polygon GEOS finds invalid: repair, then add
            return DrivableArea(shapely.union(shapely.make_valid(self.geom), rect))

    def eroded(self, margin: float) -> DrivableArea:
        """The area shrunk by ``margin`` m (a footprint inside it keeps that distance from the edge)."""
        return DrivableArea(shapely.buffer(self.geom, -margin))

    def footprints(self, x: np.ndarray, y: np.ndarray, h: np.ndarray, vehicle: VehicleConfig,
                   margin: float = 0.0) -> np.ndarray:
        return shapely.polygons(footprint_corners(x, y, h, vehicle, margin))

    def contains(self, x: np.ndarray, y: np.ndarray, h: np.ndarray, vehicle: VehicleConfig) -> bool:
        """Whether every footprint at the poses lies inside the area."""
        if len(np.atleast_1d(x)) == 0:
            return True
        return bool(np.all(shapely.contains(self.geom, self.footprints(x, y, h, vehicle, -CONTAIN_TOL))))

    def contains_each(self, x: np.ndarray, y: np.ndarray, h: np.ndarray, vehicle: VehicleConfig) -> np.ndarray:
        """Per pose, whether its footprint lies inside the area (bool array)."""
        return np.asarray(shapely.contains(self.geom, self.footprints(x, y, h, vehicle, -CONTAIN_TOL)), dtype=bool)

    def contains_each_fast(self, x: np.ndarray, y: np.ndarray, h: np.ndarray, vehicle: VehicleConfig) -> np.ndarray:
        """Per pose, whether the footprint's corners and edge midpoints lie inside (vectorised points test).

        Cheaper than :meth:`contains_each` and the same for any area whose boundary does
        not reach into a footprint between those eight points (no spike narrower than a
        quarter of the car).
        """
        cor = footprint_corners(x, y, h, vehicle, -CONTAIN_TOL)
        mids = 0.5 * (cor + np.roll(cor, -1, axis=1))
        pts = np.concatenate([cor, mids], axis=1).reshape(-1, 2)
        inside = shapely.contains_xy(self.geom, pts[:, 0], pts[:, 1])
        return np.asarray(inside, dtype=bool).reshape(len(cor), -1).all(axis=1)

    def contains_path(self, path: object, vehicle: VehicleConfig) -> bool:
        """Whether the footprint stays inside at every sample of a path (:meth:`contains_each_fast`)."""
        x, y, h = path.x, path.y, path.heading  # type: ignore[attr-defined]
        return bool(np.all(self.contains_each_fast(x, y, h, vehicle)))

    def off_road(self, x: np.ndarray, y: np.ndarray, h: np.ndarray, vehicle: VehicleConfig) -> np.ndarray:
        """Per pose, the footprint's largest distance (m) outside the area (0 inside).

        The largest distance of a convex footprint from the area is attained on its
        boundary; corners and edge midpoints sample it (exact for straight area edges
        parallel or perpendicular to the car, within a few cm otherwise).
        """
        return _off_road(self.geom, footprint_corners(x, y, h, vehicle))


def off_road_each(areas: Sequence[DrivableArea], x: np.ndarray, y: np.ndarray, h: np.ndarray,
                  vehicle: VehicleConfig) -> np.ndarray:
    """``areas[k].off_road`` of pose k for every k (m), in one pass: one shapely call for all poses,
    each point against its own pose's area (the same GEOS distance per point, so the same values)."""
    if not len(areas):
        return np.zeros(0)
    geoms = np.empty(len(areas), dtype=object)
    geoms[:] = [a.geom for a in areas]
    return _off_road(np.repeat(geoms, 8), footprint_corners(x, y, h, vehicle))


def _off_road(geom: shapely.Geometry | np.ndarray, cor: np.ndarray) -> np.ndarray:
    """:meth:`DrivableArea.off_road` of the footprints with corners ``cor`` (N, 4, 2) against ``geom``
    (one geometry, or one per sample point: 8 per footprint)."""
    mids = 0.5 * (cor + np.roll(cor, -1, axis=1))
    pts = np.concatenate([cor, mids], axis=1).reshape(-1, 2)
    d = shapely.distance(geom, shapely.points(pts)).reshape(len(cor), -1)
    return np.where(d <= CONTAIN_TOL, 0.0, d).max(axis=1)
