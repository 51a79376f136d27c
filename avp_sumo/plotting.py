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


def _draw_lanes(ax: plt.Axes, graph: object, lane_width: float) -> None:
    for a in graph.arcs:  # type: ignore[attr-defined]
        p = graph.arc_path(a.j, a.k)  # type: ignore[attr-defined]
        ax.plot(p.x, p.y, color="0.85", lw=lane_width * 2.2, solid_capstyle="butt", zorder=0)
    for a in graph.arcs:  # type: ignore[attr-defined]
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


def plot_plan(msg: V2IMessage, plan: object, file: str | os.PathLike[str], graph: object,
              blocked: Iterable[tuple[int, int]] = (), jams: Sequence[tuple[float, float]] = ()) -> None:
    """Fig. 2 style: waypoints, the node route (left) and the geometric path (right)."""
    fig, axes = plt.subplots(1, 2, figsize=(14, 6), sharex=True, sharey=True)
    wp = np.array([[w.x, w.y] for w in msg.waypoints])
    stop = np.array([w.stop for w in msg.waypoints])
    for ax in axes:
        _draw_lanes(ax, graph, msg.lane_width)
        for i, b in enumerate(msg.bays):
            _draw_bay(ax, b, "tab:green" if b.id == plan.bay.id else "tab:olive", str(i + 1))  # type: ignore[attr-defined]
        for x, y in jams:
            ax.plot(x, y, "X", color="red", ms=12, zorder=6)
        ax.set_aspect("equal")
    ax = axes[0]
    ax.scatter(wp[:, 0], wp[:, 1], s=6, c="0.3", zorder=4, label="waypoints")
    ax.scatter(wp[stop, 0], wp[stop, 1], s=30, marker="s", c="red", zorder=5, label="mandatory stop")
    route = np.array([[msg.waypoints[i].x, msg.waypoints[i].y] for i in plan.route_nodes])  # type: ignore[attr-defined]
    ax.plot(route[:, 0], route[:, 1], "o-", color="tab:blue", ms=3, lw=1.2, zorder=5, label="Dijkstra route")
    for j, k in blocked:
        a, b = msg.waypoints[j], msg.waypoints[k]
        ax.plot([a.x, b.x], [a.y, b.y], color="red", lw=3, zorder=5)
    ax.legend(loc="upper right", fontsize=7)
    ax.set_title("waypoints and optimal route")
    ax = axes[1]
    p = plan.path  # type: ignore[attr-defined]
    fwd = p.direction > 0
    ax.plot(np.where(fwd, p.x, np.nan), np.where(fwd, p.y, np.nan), color="tab:blue", lw=1.5, zorder=5)
    ax.plot(np.where(~fwd, p.x, np.nan), np.where(~fwd, p.y, np.nan), color="tab:purple", lw=1.5, zorder=5)
    ax.plot(p.x[0], p.y[0], "o", color="black", zorder=6)
    ax.set_title(f"geometric path to bay {plan.bay.id} ({p.length:.1f} m)")  # type: ignore[attr-defined]
    for a in axes:
        a.set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    fig.tight_layout()
    fig.savefig(file, dpi=130)
    plt.close(fig)
