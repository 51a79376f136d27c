"""Hand-built V2I messages for tests (no SUMO): grids of two-way roads.

Junction centres at (j·dx, i·dy); each road between two adjacent junctions has
one lane per direction, offset w/2 to the right of the centreline; lanes start
and end ``cut`` metres from the junction centres, as netconvert lays them.
"""

from __future__ import annotations

import math

from avp_sumo.infrastructure.v2i import Bay, V2IMessage, Waypoint


def grid_message(rows: int, cols: int, dx: float = 40.0, dy: float = 30.0, w: float = 3.2, cut: float = 8.0,
                 bays: list[tuple[tuple[int, int], tuple[int, int], float, str]] | None = None,
                 drop: tuple[tuple[int, int], tuple[int, int], float] | None = None,
                 stop_junctions: set[tuple[int, int]] | None = None,
                 missing: set[frozenset[tuple[int, int]]] | None = None) -> tuple[V2IMessage, dict]:
    """A grid lot as a V2I message.

    ``bays``: (from junction, to junction, fraction along the lane, bay id) — a
    bay on the right of that directed lane; ``drop``: the drop-off on a lane
    (from, to, fraction); ``missing``: roads (pairs of junctions) left out.
    Returns the message and a dict of named node ids: ("start"|"end", a, b)
    for lane starts/ends, ("bay", id), ("drop",).
    """
    missing = missing or set()
    stop_junctions = stop_junctions or set()
    pts: list[tuple[float, float, float, bool, bool]] = []
    names: dict = {}

    def jpos(ij: tuple[int, int]) -> tuple[float, float]:
        return ij[1] * dx, ij[0] * dy

    def perim(a: tuple[int, int], b: tuple[int, int]) -> bool:
        def on(ij: tuple[int, int]) -> bool:
            return ij[0] in (0, rows - 1) or ij[1] in (0, cols - 1)
        same_side = (a[0] == b[0] and a[0] in (0, rows - 1)) or (a[1] == b[1] and a[1] in (0, cols - 1))
        return on(a) and on(b) and same_side

    roads = []
    for i in range(rows):
        for j in range(cols):
            for di, dj in ((0, 1), (1, 0)):
                a, b = (i, j), (i + di, j + dj)
                if b[0] < rows and b[1] < cols and frozenset((a, b)) not in missing:
                    roads.append((a, b))
                    roads.append((b, a))
    four_way: list[int] = []
    degree: dict[tuple[int, int], int] = {}
    for a, _ in roads:
        degree[a] = degree.get(a, 0) + 1

    def lane_point(a: tuple[int, int], b: tuple[int, int], s_from_a: float) -> tuple[float, float, float]:
        (ax, ay), (bx, by) = jpos(a), jpos(b)
        L = math.hypot(bx - ax, by - ay)
        ux, uy = (bx - ax) / L, (by - ay) / L
        rx, ry = uy, -ux  # right-hand normal
        return ax + ux * s_from_a + rx * w / 2, ay + uy * s_from_a + ry * w / 2, math.atan2(uy, ux)

    extra: dict[tuple[tuple[int, int], tuple[int, int]], list[tuple[float, tuple]]] = {}
    for a, b, frac, bid in bays or []:
        extra.setdefault((a, b), []).append((frac, ("bay", bid)))
    if drop is not None:
        extra.setdefault((drop[0], drop[1]), []).append((drop[2], ("drop",)))
    for a, b in roads:
        (ax, ay), (bx, by) = jpos(a), jpos(b)
        L = math.hypot(bx - ax, by - ay)
        items = [(cut, ("start", a, b))]
        for frac, key in extra.get((a, b), []):
            items.append((cut + frac * (L - 2 * cut), key))
        items.append((L - cut, ("end", a, b)))
        for s, key in sorted(items, key=lambda t: t[0]):
            x, y, h = lane_point(a, b, s)
            stop = key[0] == "end" and b in stop_junctions
            names[key] = len(pts)
            pts.append((x, y, h, stop, perim(a, b)))
            jn = a if key[0] == "start" else (b if key[0] == "end" else None)
            if jn is not None and degree.get(jn, 0) == 4:
                four_way.append(names[key])
    wps = tuple(Waypoint(i, x, y, h, stop, per) for i, (x, y, h, stop, per) in enumerate(pts))
    out_bays = []
    for _a, _b, _frac, bid in bays or []:
        w_ = wps[names[("bay", bid)]]
        # bay centre: to the right of the lane, nose pointing away from it
        hx, hy = math.cos(w_.heading), math.sin(w_.heading)
        rx, ry = hy, -hx
        cx, cy = w_.x + rx * (w / 2 + 2.5), w_.y + ry * (w / 2 + 2.5)
        out_bays.append(Bay(bid, cx, cy, math.atan2(ry, rx), 2.5, 5.0, names[("bay", bid)]))
    if not out_bays:
        out_bays.append(Bay("dummy:0", 0.0, 0.0, 0.0, 2.5, 5.0, 0))
    drop_node = names.get(("drop",), 0)
    msg = V2IMessage("ego", w, 2.5, 5.0, wps, tuple(four_way), tuple(out_bays), drop_node)
    return msg, names
