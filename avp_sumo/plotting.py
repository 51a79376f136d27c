"""Figures: the plan (Fig. 2 style), the lot map with driven paths (Fig. 4–6), speed/steering (Fig. 7).

Pure matplotlib (Agg backend), drawn from the V2I message and our own data;
nothing here reads SUMO.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402

from avp_sumo.geometry import rectangle_corners  # noqa: E402
from avp_sumo.infrastructure.v2i import Bay, V2IMessage  # noqa: E402

MODE_COLOURS = {
    "nominal": "tab:blue",
    "acc": "tab:green",
    "stop": "tab:red",
    "precedence": "tab:orange",
    "path_recomputation": "tab:purple",
    "parking": "tab:brown",
    "parked": "black",
}


def _draw_lanes(ax: plt.Axes, graph: object, lane_width: float,
                window: tuple[float, float, float, float] | None = None) -> None:
    arcs = list(graph.arcs)  # type: ignore[attr-defined]
    if window is not None:  # only the arcs with an end in (or near) the window: a town has thousands
        x0, x1, y0, y1 = window
        xy = graph.xy  # type: ignore[attr-defined]
        pad = 50.0
        arcs = [a for a in arcs if any(x0 - pad <= xy[i, 0] <= x1 + pad and y0 - pad <= xy[i, 1] <= y1 + pad
                                       for i in (a.j, a.k))]
    for a in arcs:
        p = graph.arc_path(a.j, a.k)  # type: ignore[attr-defined]
        ax.plot(p.x, p.y, color="0.85", lw=lane_width * 2.2, solid_capstyle="butt", zorder=0)
    for a in arcs:
        p = graph.arc_path(a.j, a.k)  # type: ignore[attr-defined]
        ax.plot(p.x, p.y, color="0.6", lw=0.4, ls=(0, (4, 4)), zorder=1)


def _draw_bay(ax: plt.Axes, b: Bay, colour: str, label: str | None = None) -> None:
    c = rectangle_corners(b.x, b.y, b.heading, b.length, b.width)
    ax.add_patch(Polygon(c, closed=True, fill=False, ec=colour, lw=1.5, zorder=3))
    if label:
        ax.annotate(label, (b.x, b.y), ha="center", va="center", fontsize=7, color=colour, zorder=4)


def draw_obstacles(ax: plt.Axes, boxes: Iterable[tuple[float, float, float, float, float]], colour: str,
                   alpha: float = 0.6) -> None:
    """Filled footprints (cx, cy, heading, length, width)."""
    for cx, cy, h, length, width in boxes:
        ax.add_patch(Polygon(rectangle_corners(cx, cy, h, length, width), closed=True, fc=colour, ec="none",
                             alpha=alpha, zorder=2))


def _draw_roads(ax: plt.Axes, graph: object, lane_width: float) -> None:
    """Road surface in data units (each arc's lane band, lane width wide), centrelines, crossing areas."""
    half = 0.5 * lane_width
    for n, jn in enumerate(graph.junctions):  # type: ignore[attr-defined]
        if len(jn.area) >= 3:
            ax.add_patch(Polygon(jn.area, closed=True, fill=False, ec="0.55", lw=0.6, ls=":", zorder=1,
                                 label="crossing area" if n == 0 else None))
    for a in graph.arcs:  # type: ignore[attr-defined]
        p = graph.arc_path(a.j, a.k)  # type: ignore[attr-defined]
        nx, ny = -np.sin(p.heading), np.cos(p.heading)
        band = np.vstack([np.column_stack([p.x + half * nx, p.y + half * ny]),
                          np.column_stack([p.x - half * nx, p.y - half * ny])[::-1]])
        ax.add_patch(Polygon(band, closed=True, fc="0.86", ec="none", zorder=0))
    for a in graph.arcs:  # type: ignore[attr-defined]
        p = graph.arc_path(a.j, a.k)  # type: ignore[attr-defined]
        ax.plot(p.x, p.y, color="0.6", lw=0.5, ls=(0, (3, 3)), zorder=1)


def plot_plan(msg: V2IMessage, plan: object, file: str | os.PathLike[str], graph: object,
              blocked: Iterable[tuple[int, int]] = (), jams: Sequence[tuple[float, float]] = ()) -> None:
    """Fig. 2 style: left the waypoint map and the Dijkstra route, right the geometric path.

    Both panels show the road surface the graph implies (lane bands of the
    lane width and junction boxes), the assigned bays (the chosen one in
    green, numbered in the message's order) and jams (red X). Left: waypoints
    with their heading, mandatory-stop and 4-way nodes, the node route and
    blocked arcs (red). Right: the path, forward blue / reverse purple, with
    the drop-off and the bay's access node.

    Long: one figure drawn layer by layer, both panels from the same arrays and limits.
    """
    wp = np.array([[w.x, w.y, w.heading] for w in msg.waypoints])
    stop = np.array([w.stop for w in msg.waypoints])
    four = np.zeros(len(wp), dtype=bool)
    four[list(msg.four_way)] = True
    pts = [wp[:, :2]] + [rectangle_corners(b.x, b.y, b.heading, b.length, b.width) for b in msg.bays]
    if len(jams):
        pts.append(np.asarray(jams, dtype=float).reshape(-1, 2))
    allp = np.vstack(pts)
    pad = 2.0 * msg.lane_width
    lo, hi = allp.min(axis=0) - pad, allp.max(axis=0) + pad
    aspect = (hi[1] - lo[1]) / max(hi[0] - lo[0], 1e-6)
    panel_w = 8.0
    fig, axes = plt.subplots(1, 2, figsize=(2 * panel_w, panel_w * aspect + 1.1), sharex=True, sharey=True)
    chosen = plan.bay.id  # type: ignore[attr-defined]
    for ax in axes:
        _draw_roads(ax, graph, msg.lane_width)
        for i, b in enumerate(msg.bays):
            colour = "tab:green" if b.id == chosen else "tab:olive"
            c = rectangle_corners(b.x, b.y, b.heading, b.length, b.width)
            ax.add_patch(Polygon(c, closed=True, fc=colour, alpha=0.35 if b.id == chosen else 0.15, ec=colour,
                                 lw=1.5, zorder=3))
            ax.annotate(str(i + 1), (b.x, b.y), ha="center", va="center", fontsize=8, color="black", zorder=4)
        for x, y in jams:
            ax.plot(x, y, "X", color="red", mec="darkred", ms=12, zorder=7)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_facecolor("white")
    ax = axes[0]
    arrow = 0.9 * msg.lane_width
    ax.quiver(wp[:, 0], wp[:, 1], arrow * np.cos(wp[:, 2]), arrow * np.sin(wp[:, 2]), angles="xy",
              scale_units="xy", scale=1.0, width=0.0022, color="0.25", zorder=4)
    ax.scatter(wp[:, 0], wp[:, 1], s=7, c="0.25", zorder=4, label="waypoint (heading)")
    ax.scatter(wp[four, 0], wp[four, 1], s=28, facecolors="none", edgecolors="tab:orange", lw=0.9, zorder=4,
               label="4-way node")
    ax.scatter(wp[stop, 0], wp[stop, 1], s=30, marker="s", c="red", zorder=5, label="mandatory stop")
    for n, (j, k) in enumerate(sorted(blocked)):
        bp = graph.arc_path(j, k)  # type: ignore[attr-defined]
        ax.plot(bp.x, bp.y, color="red", lw=3, zorder=5, label="blocked arc" if n == 0 else None)
    route = np.array([[msg.waypoints[i].x, msg.waypoints[i].y] for i in plan.route_nodes])  # type: ignore[attr-defined]
    ax.plot(route[:, 0], route[:, 1], "o-", color="tab:blue", ms=4, lw=1.6, zorder=6, label="Dijkstra route")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=5, fontsize=7, frameon=False)
    ax.set_title(f"waypoints ({len(wp)}) and optimal route ({len(plan.route_nodes)} nodes, "  # type: ignore[attr-defined]
                 f"cost {plan.cost:.1f})", fontsize=10)  # type: ignore[attr-defined]
    ax.set_ylabel("y [m]")
    ax = axes[1]
    p = plan.path  # type: ignore[attr-defined]
    fwd = p.direction > 0
    ax.plot(np.where(fwd, p.x, np.nan), np.where(fwd, p.y, np.nan), color="tab:blue", lw=2.0, zorder=6,
            label="path (forward)")
    if (~fwd).any():
        ax.plot(np.where(~fwd, p.x, np.nan), np.where(~fwd, p.y, np.nan), color="tab:purple", lw=2.0, zorder=6,
                label="path (reverse)")
    ax.plot(p.x[0], p.y[0], "o", color="black", ms=7, zorder=7, label="start (drop-off)")
    ax.plot(p.x[-1], p.y[-1], "D", color="tab:green", mec="black", ms=6, zorder=7, label="bay access node")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12), ncol=4, fontsize=7, frameon=False)
    ax.set_title(f"geometric path to bay {chosen} ({p.length:.1f} m)", fontsize=10)
    fig.tight_layout()
    fig.savefig(file, dpi=130)
    plt.close(fig)


def _shade_modes(ax: plt.Axes, t: np.ndarray, modes: np.ndarray) -> None:
    if len(t) == 0:
        return
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or modes[i] != modes[start]:
            t0 = t[start] - 0.25
            t1 = t[i - 1] + 0.25
            ax.axvspan(t0, t1, color=MODE_COLOURS.get(str(modes[start]), "0.8"), alpha=0.15, lw=0)
            start = i


def plot_speed_steering(t: np.ndarray, v: np.ndarray, steer: np.ndarray, modes: np.ndarray,
                        file: str | os.PathLike[str], title: str, v_lim_kmh: tuple[float, float],
                        steer_lim_deg: float) -> None:
    """Fig. 7 style: speed (km/h) and wheel steering angle (deg) over time, FSM mode shaded."""
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    a1.plot(t, v * 3.6, color="black", lw=1.3)
    for lim in v_lim_kmh:
        a1.axhline(lim, color="red", ls="--", lw=0.8)
    a1.set_ylabel("speed [km/h]")
    a2.plot(t, np.degrees(steer), color="black", lw=1.3)
    for lim in (-steer_lim_deg, steer_lim_deg):
        a2.axhline(lim, color="red", ls="--", lw=0.8)
    a2.set_ylabel("wheel steering angle [deg]")
    a2.set_xlabel("time [s]")
    for ax in (a1, a2):
        _shade_modes(ax, t, modes)
        ax.grid(alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.3) for c in MODE_COLOURS.values()]
    a1.legend(handles, list(MODE_COLOURS), loc="upper right", fontsize=7, ncol=4)
    a1.set_title(title)
    fig.tight_layout()
    fig.savefig(file, dpi=130)
    plt.close(fig)


MAP_MARGIN = 15.0  # m around what the AVPs drove
MAP_SMALL_LOT = 200.0  # m: a lot no wider or taller than this is drawn whole


def map_window(lot_xy: np.ndarray, points: np.ndarray, margin: float = MAP_MARGIN,
               small: float = MAP_SMALL_LOT) -> tuple[float, float, float, float] | None:
    """(xmin, xmax, ymin, ymax) of map.png: where the AVPs drove (``points``, m) plus ``margin``.

    None (draw everything) when the lot (``lot_xy``: its waypoints) is small or nothing was driven.
    """
    if len(lot_xy) == 0 or len(points) == 0:
        return None
    lo, hi = lot_xy.min(axis=0), lot_xy.max(axis=0)
    if float(np.max(hi - lo)) <= small:
        return None
    plo, phi = points.min(axis=0) - margin, points.max(axis=0) + margin
    return float(plo[0]), float(phi[0]), float(plo[1]), float(phi[1])


def plot_map(msg: V2IMessage, graph: object, file: str | os.PathLike[str],
             vehicles: Iterable[tuple[float, float, float, float, float, bool]],
             tracks: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
             assigned: dict[str, list[Bay]], jams: dict[str, list[tuple[float, float]]]) -> None:
    """Fig. 4 style: lanes, bays of each AVP, parked/standing cars, jams, driven paths coloured by mode.

    ``vehicles``: (cx, cy, heading, length, width, parked) of the other cars at the end;
    ``tracks``: AVP id → (x, y, mode) arrays.
    """
    pts = [np.column_stack([x, y]) for x, y, _m in tracks.values() if len(x)]
    pts += [np.array([[b.x, b.y]]) for bs in assigned.values() for b in bs]
    pts += [np.array(j, dtype=float).reshape(-1, 2) for j in jams.values() if j]
    window = map_window(graph.xy, np.vstack(pts) if pts else np.zeros((0, 2)))  # type: ignore[attr-defined]
    fig, ax = plt.subplots(figsize=(14, 8))
    _draw_lanes(ax, graph, msg.lane_width, window)
    veh = list(vehicles)
    draw_obstacles(ax, [v[:5] for v in veh if v[5]], "0.55")
    draw_obstacles(ax, [v[:5] for v in veh if not v[5]], "tab:red", alpha=0.5)
    markers = "os^Dv<>p"
    for n, (vid, (x, y, modes)) in enumerate(sorted(tracks.items())):
        for i in range(1, len(x)):
            ax.plot(x[i - 1:i + 1], y[i - 1:i + 1], color=MODE_COLOURS.get(str(modes[i]), "k"), lw=2.0, zorder=5)
        if len(x):
            ax.plot(x[0], y[0], markers[n % len(markers)], color="black", ms=7, zorder=6)
            ax.annotate(vid, (x[-1], y[-1]), fontsize=8, zorder=7, xytext=(3, 3), textcoords="offset points")
        for k, b in enumerate(assigned.get(vid, [])):
            _draw_bay(ax, b, "tab:green", f"{vid}:{k + 1}")
        for k, (jx, jy) in enumerate(jams.get(vid, [])):
            ax.plot(jx, jy, "X", color="red", ms=13, zorder=8)
            # which AVP detected it, in order (the paper's "jam 1", "jam 2" of Fig. 5-6)
            ax.annotate(f"{vid} jam {k + 1}", (jx, jy), fontsize=8, color="darkred", zorder=8,
                        xytext=(6, -10), textcoords="offset points")
    handles = [plt.Line2D([0], [0], color=c, lw=3) for c in MODE_COLOURS.values()]
    labels = list(MODE_COLOURS)
    handles += [plt.Line2D([0], [0], marker="X", color="red", lw=0, ms=9),
                plt.Line2D([0], [0], marker="s", mfc="none", mec="tab:green", lw=0, ms=9)]
    labels += ["jam (detected position)", "assigned bay (vehicle:k)"]
    ax.legend(handles, labels, loc="upper right", fontsize=8)
    ax.set_aspect("equal")
    if window is not None:  # a large lot: zoom to where the AVPs drove
        ax.set_xlim(window[0], window[1])
        ax.set_ylim(window[2], window[3])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("AVP paths by FSM mode (grey: parked cars, red: standing / moving cars, X: jams)")
    fig.tight_layout()
    fig.savefig(file, dpi=120)
    plt.close(fig)
