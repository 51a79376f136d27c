"""Figures of a sweep against the arrival rate (one curve per occupancy, AVP share and mode).

``success_rate.png`` (with the 95 % Wilson interval), ``time_to_park.png`` (median, the
p95 as a thin line), ``replans.png`` (mean replans of the AVP and mean stops of both modes),
``time_loss.png`` (the SUMO cars' mean time loss, when the runs measured it), ``density.png``
(the panels side by side, the README figure).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

STYLE = {"avp": ("-", "o", "AVP (ours)"), "sumo": ("--", "s", "SUMO driver")}


def _series(summary: Sequence[dict[str, Any]], mode: str, occ: tuple[float, float, float], key: str, dx: float = 0.0
            ) -> tuple[list[float], list[float]]:
    pts = sorted((r["arrivals"], r[key]) for r in summary
                 if r["mode"] == mode and (r["occupancy"], r.get("share", 0.0), r.get("pedestrians", 0.0)) == occ)
    pts = [(a, math.nan if v is None else v) for a, v in pts]
    return [p[0] + dx for p in pts], [p[1] for p in pts]


def has_traffic(summary: Sequence[dict[str, Any]]) -> bool:
    v = [r.get("sumo_time_loss_s") for r in summary]
    return any(isinstance(x, float) and math.isfinite(x) for x in v)


def _panel(ax: Any, summary: Sequence[dict[str, Any]], what: str) -> None:
    import matplotlib.pyplot as plt

    occs = sorted({(r["occupancy"], r.get("share", 0.0), r.get("pedestrians", 0.0)) for r in summary})
    many = len({o[1] for o in occs}) > 1
    peds = len({o[2] for o in occs}) > 1
    modes = [m for m in STYLE if any(r["mode"] == m for r in summary)]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    xs = [r["arrivals"] for r in summary]
    span = (max(xs) - min(xs)) or 1.0
    n_curves = len(occs) * len(modes)
    for i, occ in enumerate(occs):
        c = colors[i % len(colors)]
        for j, m in enumerate(modes):
            ls, mk, name = STYLE[m]
            label = (f"{name}, occupancy {occ[0]:g}" + (f", AVP share {occ[1]:g}" if many else "")
                     + (f", {occ[2]:g} persons/h" if peds else ""))
            # dodge the curves sideways a little so that equal values stay visible
            dx = (i * len(modes) + j - 0.5 * (n_curves - 1)) * 0.006 * span
            if what == "success":
                x, y = _series(summary, m, occ, "success_rate", dx)
                _, lo = _series(summary, m, occ, "success_lo", dx)
                _, hi = _series(summary, m, occ, "success_hi", dx)
                err = [[max(0.0, a - b) if not math.isnan(a) else 0.0 for a, b in zip(y, lo, strict=True)],
                       [max(0.0, b - a) if not math.isnan(a) else 0.0 for a, b in zip(y, hi, strict=True)]]
                ax.errorbar(x, y, yerr=err, ls=ls, marker=mk, color=c, capsize=3, label=label)
            elif what == "time":
                x, y = _series(summary, m, occ, "time_to_park_median", dx)
                _, p95 = _series(summary, m, occ, "time_to_park_p95", dx)
                ax.plot(x, y, ls=ls, marker=mk, color=c, label=label)
                ax.plot(x, p95, ls=ls, color=c, lw=0.7, alpha=0.6)
            elif what == "loss":
                x, y = _series(summary, m, occ, "sumo_time_loss_s", dx)
                ax.plot(x, y, ls=ls, marker=mk, color=c, label=label)
            else:
                x, y = _series(summary, m, occ, "stops_mean", dx)
                ax.plot(x, y, ls=ls, marker=mk, color=c, alpha=0.5, label=f"stops, {label}")
                if m == "avp":
                    x, y = _series(summary, m, occ, "replans_mean", dx)
                    ax.plot(x, y, ls=":", marker="^", color=c, label=f"replans, {label}")
    ax.set_xlabel("arrivals (vehicles/h)")
    ax.grid(True, alpha=0.3)
    if what == "success":
        ax.set_ylabel("success rate (parked, no collision)")
        ax.set_ylim(-0.05, 1.05)
        ax.set_title("Success rate (95 % Wilson interval)")
    elif what == "time":
        ax.set_ylabel("time to park (s)")
        ax.set_title("Time to park: median (thin: p95)")
    elif what == "loss":
        ax.set_ylabel("time loss per SUMO car (s, mean)")
        ax.set_title("SUMO cars' delay (tripinfo timeLoss)")
    else:
        ax.set_ylabel("count per vehicle (mean)")
        ax.set_title("Replans (AVP) and stops")
    ax.legend(fontsize=7)


def plot_sweep(summary: Sequence[dict[str, Any]], out_dir: str | Path) -> list[Path]:
    """Write the sweep figures into ``out_dir``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    paths = []
    panels = [("success", "success_rate.png"), ("time", "time_to_park.png"), ("replans", "replans.png")]
    if has_traffic(summary):
        panels.append(("loss", "time_loss.png"))
    for what, name in panels:
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        _panel(ax, summary, what)
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        paths.append(out / name)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.7 * len(panels), 4.8))
    for ax, (what, _) in zip(axes, panels, strict=True):
        _panel(ax, summary, what)
    fig.tight_layout()
    fig.savefig(out / "density.png", dpi=100)
    plt.close(fig)
    paths.append(out / "density.png")
    return paths
