"""Statistics of a sweep: Wilson intervals, per-(mode, arrivals, occupancy) aggregates, CSV files.

Pure Python + NumPy (no SUMO). A run row is one AVP vehicle of one run (see
:mod:`avp_sumo.experiments.runone`); times in s, distances in m, MPC times in ms.

Success of a row: the run did not fail (``status == "ok"``), the vehicle parked, and it had no
collision. Rows with ``status == "error"`` are counted in ``n_error`` and left out of every
other statistic (a crashed run measures nothing about the driving).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

Z95 = 1.959963984540054  # two-sided 95 % normal quantile

#: runs.csv: these columns first (in this order), then any other field of the rows, sorted
RUN_COLUMNS = (
    "mode", "share", "role", "arrivals", "occupancy", "pedestrians", "seed", "status", "error", "id", "parked",
    "stuck", "time_to_park_s",
    "first_bay", "bay", "parked_in", "assigned_bays", "distance_m", "replans", "stops", "collisions",
    "min_clearance_m", "pedestrian_collisions", "min_pedestrian_clearance_m", "max_speed_kmh",
    "constraint_violations", "fallbacks", "mpc_ms_median", "mpc_ms_p99",
    "modes_visited", "transitions", "sim_time_s", "wall_time_s", "real_time_factor", "complete", "key",
)

SUMMARY_COLUMNS = (
    "mode", "share", "arrivals", "occupancy", "pedestrians", "n", "n_error", "successes", "success_rate",
    "success_lo", "success_hi",
    "time_to_park_mean", "time_to_park_median", "time_to_park_p95", "stuck", "replans_mean", "stops_mean",
    "min_clearance_min", "min_clearance_mean", "collisions", "pedestrian_collisions", "min_pedestrian_clearance_min",
    "constraint_violations", "fallbacks",
    "mpc_ms_p99_max", "distance_mean",
    "runs", "n_arrivals_mean", "n_avp_arrivals_mean", "throughput_per_h", "sumo_cars_mean", "sumo_time_loss_s",
    "sumo_time_loss_p95_s", "sumo_waiting_s",
)

#: traffic.csv: one row per run x mode x AVP share (runone.traffic_row); these columns first
TRAFFIC_COLUMNS = (
    "mode", "share", "arrivals", "occupancy", "pedestrians", "seed", "n_arrivals", "n_avp_arrivals", "arrivals_parked",
    "throughput_per_h", "sumo_cars", "sumo_time_loss_mean", "sumo_time_loss_p95", "sumo_waiting_mean",
    "sumo_duration_mean", "key",
)


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (default 95 %); (nan, nan) for n = 0."""
    if n < 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n, got k={k}, n={n}")
    if n == 0:
        return math.nan, math.nan
    p = k / n
    z2 = z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    # the bounds are exactly 0 / 1 at k = 0 / n (rounding would leave 1e-17)
    return (0.0 if k == 0 else max(0.0, centre - half)), (1.0 if k == n else min(1.0, centre + half))


def is_success(row: dict[str, Any]) -> bool:
    """Parked in a run that did not fail, without touching a vehicle or a person."""
    return (row.get("status") == "ok" and bool(row.get("parked")) and not (row.get("collisions") or 0)
            and not (row.get("pedestrian_collisions") or 0))


def _nums(rows: Iterable[dict[str, Any]], key: str) -> np.ndarray:
    vals = [row.get(key) for row in rows]
    return np.array([float(v) for v in vals if isinstance(v, int | float) and not isinstance(v, bool)
                     and math.isfinite(float(v))], dtype=float)


def _agg(a: np.ndarray, how: str) -> float:
    if a.size == 0:
        return math.nan
    if how == "p95":
        return float(np.percentile(a, 95))
    return float(getattr(np, how)(a))


def _group_key(row: dict[str, Any]) -> tuple[str, float, float, float, float]:
    return (str(row["mode"]), float(row.get("share", 0.0)), float(row["arrivals"]), float(row["occupancy"]),
            float(row.get("pedestrians") or 0.0))


def summarize(rows: Sequence[dict[str, Any]], traffic: Sequence[dict[str, Any]] = ()) -> list[dict[str, Any]]:
    """One dict per (mode, AVP share, arrivals, occupancy, pedestrians/h), sorted, with the :data:`SUMMARY_COLUMNS`.

    The AVP statistics come from ``rows`` (one per AVP and run), the traffic figures from
    ``traffic`` (one per run: throughput and the SUMO cars' delays), as means over the runs.
    """
    groups: dict[tuple[str, float, float, float, float], list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(_group_key(row), []).append(row)
    tgroups: dict[tuple[str, float, float, float, float], list[dict[str, Any]]] = {}
    for t in traffic:
        tgroups.setdefault(_group_key(t), []).append(t)
    out = []
    for (mode, share, arr, occ, ped), g in sorted(groups.items()):
        ok = [r for r in g if r.get("status") == "ok"]
        n = len(ok)
        k = sum(is_success(r) for r in ok)
        lo, hi = wilson_interval(k, n)
        parked = [r for r in ok if r.get("parked")]
        t = _nums(parked, "time_to_park_s")
        tr = tgroups.get((mode, share, arr, occ, ped), [])
        out.append({
            "mode": mode, "share": share, "arrivals": arr, "occupancy": occ, "pedestrians": ped, "n": n,
            "n_error": len(g) - n,
            "successes": k,
            "success_rate": k / n if n else math.nan, "success_lo": lo, "success_hi": hi,
            "time_to_park_mean": _agg(t, "mean"), "time_to_park_median": _agg(t, "median"),
            "time_to_park_p95": _agg(t, "p95"), "stuck": sum(1 for r in ok if not r.get("parked")),
            "replans_mean": _agg(_nums(ok, "replans"), "mean"), "stops_mean": _agg(_nums(ok, "stops"), "mean"),
            "min_clearance_min": _agg(_nums(ok, "min_clearance_m"), "min"),
            "min_clearance_mean": _agg(_nums(ok, "min_clearance_m"), "mean"),
            "collisions": int(_nums(ok, "collisions").sum()),
            "pedestrian_collisions": int(_nums(ok, "pedestrian_collisions").sum()),
            "min_pedestrian_clearance_min": _agg(_nums(ok, "min_pedestrian_clearance_m"), "min"),
            "constraint_violations": int(_nums(ok, "constraint_violations").sum()),
            "fallbacks": int(_nums(ok, "fallbacks").sum()),
            "mpc_ms_p99_max": _agg(_nums(ok, "mpc_ms_p99"), "max"),
            "distance_mean": _agg(_nums(ok, "distance_m"), "mean"),
            "runs": len(tr), "n_arrivals_mean": _agg(_nums(tr, "n_arrivals"), "mean"),
            "n_avp_arrivals_mean": _agg(_nums(tr, "n_avp_arrivals"), "mean"),
            "throughput_per_h": _agg(_nums(tr, "throughput_per_h"), "mean"),
            "sumo_cars_mean": _agg(_nums(tr, "sumo_cars"), "mean"),
            "sumo_time_loss_s": _agg(_nums(tr, "sumo_time_loss_mean"), "mean"),
            "sumo_time_loss_p95_s": _agg(_nums(tr, "sumo_time_loss_p95"), "mean"),
            "sumo_waiting_s": _agg(_nums(tr, "sumo_waiting_mean"), "mean"),
        })
    return out


def _cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(round(v, 6))
    if isinstance(v, list | dict | tuple):
        return json.dumps(v, separators=(",", ":"))
    return str(v)


def write_csv(path: str | os.PathLike[str], rows: Sequence[dict[str, Any]], columns: Sequence[str],
              extra: bool = True) -> list[str]:
    """Write ``rows`` as CSV atomically (temp file + ``os.replace``); returns the header.

    ``columns`` come first; with ``extra`` every other key of the rows follows, sorted. Lists
    and dicts are JSON; None and NaN are empty cells.
    """
    cols = list(columns)
    if extra:
        seen = set(cols)
        cols += sorted({k for r in rows for k in r if k not in seen})
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_cell(r.get(c)) for c in cols])
    p = Path(path)
    tmp = p.with_name(f".{p.name}.{os.getpid()}.tmp")
    tmp.write_text(buf.getvalue(), encoding="utf-8")
    os.replace(tmp, p)
    return cols


def sort_rows(rows: Iterable[dict[str, Any]]) -> list[dict[str, Any]]:
    return sorted(rows, key=lambda r: (str(r.get("mode")), float(r.get("share", 0.0)), float(r.get("arrivals", 0)),
                                       float(r.get("occupancy", 0)), float(r.get("pedestrians") or 0.0),
                                       int(r.get("seed", 0)), str(r.get("id"))))
