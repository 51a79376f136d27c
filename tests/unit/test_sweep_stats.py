"""Unit tests of the sweep statistics, CSV writing, argument parsing and progress bar (no SUMO)."""

from __future__ import annotations

import csv
import io
import math

import pytest

from avp_sumo.errors import ConfigError
from avp_sumo.experiments import stats
from avp_sumo.experiments.runone import count_stops, error_rows
from avp_sumo.experiments.sweep import Progress, SweepSpec, _seeds, make_tasks, task_key


@pytest.mark.parametrize(("k", "n", "lo", "hi"), [
    (0, 10, 0.0, 0.27754), (5, 10, 0.23659, 0.76341), (10, 10, 0.72246, 1.0), (1, 1, 0.20654, 1.0),
    (81, 263, 0.25529, 0.36621),  # checked against the roots of (p - k/n)^2 = z^2 p (1 - p) / n
])
def test_wilson_known_values(k, n, lo, hi):
    got = stats.wilson_interval(k, n)
    assert got[0] == pytest.approx(lo, abs=1e-5) and got[1] == pytest.approx(hi, abs=1e-5)


def test_wilson_properties():
    assert all(math.isnan(x) for x in stats.wilson_interval(0, 0))
    for n in (1, 3, 17, 100):
        for k in range(n + 1):
            lo, hi = stats.wilson_interval(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0
            lo2, hi2 = stats.wilson_interval(n - k, n)  # symmetric in success <-> failure
            assert lo2 == pytest.approx(1 - hi, abs=1e-12) and hi2 == pytest.approx(1 - lo, abs=1e-12)
    # more data, narrower interval
    assert (lambda a, b: a[1] - a[0] > b[1] - b[0])(stats.wilson_interval(5, 10), stats.wilson_interval(50, 100))
    with pytest.raises(ValueError):
        stats.wilson_interval(3, 2)


def _row(mode, arr, occ, seed, parked=True, t=30.0, status="ok", **kw):
    return {"mode": mode, "arrivals": arr, "occupancy": occ, "seed": seed, "id": "ego1", "status": status,
            "parked": parked, "time_to_park_s": t if parked else None, "collisions": 0, "replans": 1, **kw}


def test_summarize_counts_successes_errors_and_time_stats():
    rows = [_row("avp", 60.0, 0.5, s, t=10.0 * s, min_clearance_m=1.0 + s, mpc_ms_p99=s) for s in range(1, 5)]
    rows.append(_row("avp", 60.0, 0.5, 5, parked=False))  # stuck
    rows.append(_row("avp", 60.0, 0.5, 6, collisions=1))  # parked, but collided: no success
    rows.append(_row("avp", 60.0, 0.5, 7, status="error", parked=False))  # excluded from the stats
    rows.append(_row("sumo", 60.0, 0.5, 1, t=5.0, replans=0))
    out = stats.summarize(rows)
    assert [(r["mode"], r["arrivals"], r["occupancy"]) for r in out] == [("avp", 60.0, 0.5), ("sumo", 60.0, 0.5)]
    a = out[0]
    assert (a["n"], a["n_error"], a["successes"], a["stuck"], a["collisions"]) == (6, 1, 4, 1, 1)
    assert a["success_rate"] == pytest.approx(4 / 6)
    assert (a["success_lo"], a["success_hi"]) == pytest.approx(stats.wilson_interval(4, 6))
    times = [10.0, 20.0, 30.0, 40.0, 30.0]  # the collided one parked too
    assert a["time_to_park_mean"] == pytest.approx(sum(times) / 5)
    assert a["time_to_park_median"] == pytest.approx(30.0)
    assert a["time_to_park_p95"] == pytest.approx(38.0)
    assert a["min_clearance_min"] == pytest.approx(2.0) and a["mpc_ms_p99_max"] == pytest.approx(4.0)
    assert set(a) == set(stats.SUMMARY_COLUMNS)
    assert out[1]["successes"] == 1 and out[1]["replans_mean"] == 0.0


def test_summarize_has_a_pedestrian_axis_and_counts_person_hits_as_failures():
    rows = [_row("avp", 60.0, 0.5, 1, pedestrians=0.0),
            _row("avp", 60.0, 0.5, 1, pedestrians=600.0, pedestrian_collisions=0, min_pedestrian_clearance_m=1.2),
            _row("avp", 60.0, 0.5, 2, pedestrians=600.0, pedestrian_collisions=1, min_pedestrian_clearance_m=0.0)]
    out = stats.summarize(rows)
    assert [(r["pedestrians"], r["n"], r["successes"]) for r in out] == [(0.0, 1, 1), (600.0, 2, 1)]
    assert out[1]["pedestrian_collisions"] == 1 and out[1]["min_pedestrian_clearance_min"] == 0.0
    assert math.isnan(out[0]["min_pedestrian_clearance_min"])  # no person in that lot
    assert {"pedestrians", "pedestrian_collisions", "min_pedestrian_clearance_m"} <= set(stats.RUN_COLUMNS)


def test_write_csv_columns_cells_and_atomicity(tmp_path):
    rows = [{"mode": "avp", "arrivals": 1.0, "zeta": [1, 2], "error": None, "x": math.nan},
            {"mode": "sumo", "arrivals": 2.5, "alpha": True}]
    p = tmp_path / "r.csv"
    cols = stats.write_csv(p, rows, ("mode", "arrivals", "error"))
    assert cols == ["mode", "arrivals", "error", "alpha", "x", "zeta"]
    got = list(csv.DictReader(io.StringIO(p.read_text())))
    assert got[0] == {"mode": "avp", "arrivals": "1.0", "error": "", "alpha": "", "x": "", "zeta": "[1,2]"}
    assert got[1]["alpha"] == "True"
    assert [f.name for f in tmp_path.iterdir()] == ["r.csv"]  # no temp file left behind


def test_count_stops():
    assert count_stops([0.0, 0.0, 1.0, 2.0, 0.0]) == 0  # the start and the final halt are not stops
    assert count_stops([0.0, 1.0, 0.05, 0.0, 1.0, -0.02, 0.5, 0.0]) == 2
    assert count_stops([-1.0, 0.0, -1.0]) == 1  # reversing counts as moving


def test_seed_parsing_and_keys():
    assert _seeds("4") == (1, 2, 3, 4)
    assert _seeds("3-5") == (3, 4, 5)
    assert _seeds("7,2") == (7, 2)
    assert task_key(60.0, 0.8, 3) == "a60_o0.8_s3"
    assert task_key(0.0, 0.95, 10) == "a0_o0.95_s10"


def test_spec_validation_and_tasks(tmp_path):
    with pytest.raises(ConfigError, match="occupancy"):
        SweepSpec("x.sumocfg", occupancy=(1.5,))
    with pytest.raises(ConfigError, match="modes"):
        SweepSpec("x.sumocfg", modes=("avp", "carla"))
    with pytest.raises(ConfigError, match="warmup"):
        SweepSpec("x.sumocfg", end_time=50.0, warmup=60.0)
    spec = SweepSpec("x.sumocfg", arrivals=(0.0, 60.0), occupancy=(0.5,), seeds=(1, 2, 3))
    tasks = make_tasks(spec, tmp_path)
    assert len(tasks) == 6 and len({t["key"] for t in tasks}) == 6
    assert all(t["run_dir"].endswith(t["key"]) for t in tasks)


def test_error_rows_are_complete_records():
    task = {"key": "a0_o0.5_s1", "arrivals": 0.0, "occupancy": 0.5, "seed": 1}
    rows = error_rows(task, "avp", "boom", ["ego1", "ego2"])
    assert [r["id"] for r in rows] == ["ego1", "ego2"]
    assert all(r["status"] == "error" and r["error"] == "boom" and r["parked"] is False for r in rows)
    assert stats.summarize(rows)[0]["n_error"] == 2


def test_progress_bar_shows_counts_and_eta():
    buf = io.StringIO()
    bar = Progress(4, 1, buf)
    bar.update(1)
    bar.update(2, errors=1)
    text = buf.getvalue()
    assert "4/4 runs" in text and "1 errors" in text and "ETA" in text
