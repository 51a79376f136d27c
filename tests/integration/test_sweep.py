"""Integration tests of ``avp-sumo sweep``: real SUMO runs, each in a fresh process.

One sweep of 3 arrival rates x 2 occupancies x 2 seeds (both modes, 1 AVP, 120 s) on a small
generated lot (regenerated from its NAME.params.json, as make-lot made it) checks every output,
the Wilson intervals, resumption and determinism; a Dask LocalCluster (real engine) reruns a
subset; crashing runs are recorded, not dropped. (Any other lot: test_sweep_scenario.py.)
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from avp_sumo.cli import main as cli_main
from avp_sumo.errors import ConfigError
from avp_sumo.experiments import stats
from avp_sumo.experiments.runone import CRASH_ENV
from avp_sumo.experiments.sweep import SweepSpec, run_sweep
from avp_sumo.infrastructure.lotgen import LotParams, make_lot

SMALL = LotParams(aisles=3, cross_aisles=3, park_time_min=20.0, park_time_max=60.0)
ARRIVALS = (0.0, 120.0, 480.0)
OCCUPANCY = (0.5, 0.9)
SEEDS = (1, 2)


def _spec(cfg: Path, **kw) -> SweepSpec:
    base = dict(scenario=str(cfg), arrivals=ARRIVALS, occupancy=OCCUPANCY, seeds=SEEDS, n_avp=1,
                end_time=120.0, warmup=30.0)
    return SweepSpec(**{**base, **kw})


def _csv(path: Path) -> tuple[list[str], list[dict[str, str]]]:
    with path.open(newline="") as f:
        r = csv.DictReader(f)
        return list(r.fieldnames or []), list(r)


@pytest.fixture(scope="module")
def lot(tmp_path_factory) -> Path:
    return make_lot(SMALL, tmp_path_factory.mktemp("lot"), "small").sumocfg


@pytest.fixture(scope="module")
def sweep(lot, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    res = run_sweep(_spec(lot), out, workers=2, progress=False)
    return out, res


def test_sweep_writes_every_output(sweep):
    out, res = sweep
    n_tasks = len(ARRIVALS) * len(OCCUPANCY) * len(SEEDS)
    assert (res.total, res.ran) == (n_tasks, n_tasks)
    for name in ("runs.csv", "summary.csv", "success_rate.png", "time_to_park.png", "replans.png", "density.png",
                 "sweep.json"):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    assert len(list((out / "runs").glob("*.json"))) == n_tasks
    cols, rows = _csv(out / "runs.csv")
    assert cols[:len(stats.RUN_COLUMNS)] == list(stats.RUN_COLUMNS)
    for c in ("time_to_park_s", "replans", "min_clearance_m", "collisions", "constraint_violations", "fallbacks",
              "mpc_ms_p99", "distance_m", "modes_visited"):
        assert c in cols
    assert len(rows) == 2 * n_tasks  # avp + sumo, one AVP each
    assert {(r["mode"], r["arrivals"], r["occupancy"], r["seed"]) for r in rows} == {
        (m, str(a), str(o), str(s)) for m in ("avp", "sumo") for a in ARRIVALS for o in OCCUPANCY for s in SEEDS}
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows if r["status"] != "ok"]
    # both modes aim at the same bay; a parked vehicle has a time to park within the run
    by = {(r["arrivals"], r["occupancy"], r["seed"], r["mode"]): r for r in rows}
    for (a, o, s, m), r in by.items():
        assert r["first_bay"] == by[(a, o, s, "avp" if m == "sumo" else "sumo")]["first_bay"]
        if r["parked"] == "True":
            assert 0.0 < float(r["time_to_park_s"]) < 120.0
            assert r["bay"].startswith(r["first_bay"].rpartition(":")[0])
        else:
            assert r["time_to_park_s"] == "" and r["stuck"] == "True"
    assert sum(r["parked"] == "True" for r in rows if r["mode"] == "avp") >= n_tasks // 2
    assert sum(r["parked"] == "True" for r in rows if r["mode"] == "sumo") >= n_tasks // 2


def test_summary_rates_and_wilson_intervals(sweep):
    out, _ = sweep
    cols, summ = _csv(out / "summary.csv")
    assert cols == list(stats.SUMMARY_COLUMNS)
    assert len(summ) == 2 * len(ARRIVALS) * len(OCCUPANCY)
    _, rows = _csv(out / "runs.csv")
    for s in summ:
        group = [r for r in rows if (r["mode"], r["arrivals"], r["occupancy"]) ==
                 (s["mode"], s["arrivals"], s["occupancy"])]
        k = sum(r["parked"] == "True" and r["collisions"] in ("0", "") for r in group)
        assert int(s["n"]) == len(group) == len(SEEDS) and int(s["successes"]) == k
        assert float(s["success_rate"]) == pytest.approx(k / len(group))
        lo, hi = stats.wilson_interval(k, len(group))
        assert float(s["success_lo"]) == pytest.approx(lo, abs=1e-6)
        assert float(s["success_hi"]) == pytest.approx(hi, abs=1e-6)
        assert float(s["success_lo"]) <= float(s["success_rate"]) <= float(s["success_hi"])
        times = sorted(float(r["time_to_park_s"]) for r in group if r["parked"] == "True")
        if times:
            assert float(s["time_to_park_median"]) == pytest.approx(
                (times[(len(times) - 1) // 2] + times[len(times) // 2]) / 2, abs=1e-6)


def test_sweep_resumes_and_is_deterministic(sweep, lot):
    out, _ = sweep
    before = (out / "runs.csv").read_text()
    res = run_sweep(_spec(lot), out, workers=2, progress=False, plots=False)
    assert res.ran == 0 and (out / "runs.csv").read_text() == before
    # a run lost (e.g. interrupted before its JSON was written) is redone, and gives the same result
    key = "a480_o0.9_s2"
    old = json.loads((out / "runs" / f"{key}.json").read_text())
    (out / "runs" / f"{key}.json").unlink()
    shutil.rmtree(out / "runs" / key)
    res = run_sweep(_spec(lot), out, workers=2, progress=False, plots=False)
    assert res.ran == 1
    new = json.loads((out / "runs" / f"{key}.json").read_text())
    skip = {"wall_time_s", "real_time_factor", "mpc_ms_median", "mpc_ms_p99"}  # wall-clock figures
    assert [{k: v for k, v in r.items() if k not in skip} for r in new["rows"]] == \
           [{k: v for k, v in r.items() if k not in skip} for r in old["rows"]]
    assert (out / "runs.csv").read_text().count("\n") == before.count("\n")
    with pytest.raises(Exception, match="other settings"):
        run_sweep(_spec(lot, end_time=100.0), out, workers=1, progress=False)
    # the pedestrian axis extends the same sweep: its points without persons are the ones above (resumed),
    # only the new point runs, on the lot regenerated with walking drivers (make-lot --pedestrians)
    res = run_sweep(_spec(lot, arrivals=(120.0,), occupancy=(0.5,), seeds=(1,), pedestrians=(0.0, 900.0)), out,
                    workers=2, progress=False, plots=False)
    assert (res.total, res.ran, res.errors) == (2, 1, 0)
    assert (out / "runs" / "a120_o0.5_s1_p900" / "lot" / "small.rou.xml").read_text().count("<person ") >= 10
    cols, rows = _csv(out / "runs.csv")
    assert {"pedestrians", "pedestrian_collisions", "min_pedestrian_clearance_m"} <= set(cols)
    walk = [r for r in rows if r["pedestrians"] == "900.0"]
    assert sorted(r["mode"] for r in walk) == ["avp", "sumo"] and all(r["status"] == "ok" for r in walk)
    assert all(r["pedestrian_collisions"] == "0" for r in walk)  # ours (footprint check) and SUMO's
    assert all(r["pedestrians"] == "0.0" for r in rows if r not in walk)
    _, summ = _csv(out / "summary.csv")
    assert {s["pedestrians"] for s in summ} == {"0.0", "900.0"}


def test_crashing_runs_are_recorded_and_the_sweep_goes_on(lot, tmp_path, monkeypatch):
    # a0_o0.5_s2's process aborts (like a SUMO segfault); occupancy 1.0 leaves no bay for the AVP
    monkeypatch.setenv(CRASH_ENV, "a0_o0.5_s2")
    spec = _spec(lot, arrivals=(0.0,), occupancy=(0.5, 1.0), seeds=(1, 2), modes=("sumo",))
    res = run_sweep(spec, tmp_path, workers=2, progress=False)
    assert res.total == 4 and res.errors == 3
    _, rows = _csv(tmp_path / "runs.csv")
    status = {(r["occupancy"], r["seed"]): (r["status"], r["error"]) for r in rows}
    assert status[("0.5", "1")] == ("ok", "")
    assert status[("0.5", "2")][0] == "error" and "signal" in status[("0.5", "2")][1]
    for seed in ("1", "2"):
        st, err = status[("1.0", seed)]
        assert st == "error" and "free bays" in err
    _, summ = _csv(tmp_path / "summary.csv")
    by = {s["occupancy"]: s for s in summ}
    assert (by["0.5"]["n"], by["0.5"]["n_error"]) == ("1", "1") and (by["1.0"]["n"], by["1.0"]["n_error"]) == ("0", "2")
    # --retry-errors reruns exactly the failed ones (the crash is gone now)
    monkeypatch.delenv(CRASH_ENV)
    res = run_sweep(spec, tmp_path, workers=2, progress=False, retry_errors=True, plots=False)
    assert res.ran == 3 and res.errors == 2


@pytest.mark.slow
def test_dask_cluster_runs_give_the_same_results(sweep, lot, tmp_path):
    distributed = pytest.importorskip("distributed")
    out_local, _ = sweep
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cl:
        res = run_sweep(_spec(lot, arrivals=(120.0,), occupancy=(0.9,), seeds=(1, 2)), tmp_path,
                        scheduler=cl.scheduler_address, progress=False, plots=False)
    assert (res.total, res.ran, res.errors) == (2, 2, 0)
    skip = {"wall_time_s", "real_time_factor", "mpc_ms_median", "mpc_ms_p99", "key"}
    for seed in (1, 2):
        key = f"a120_o0.9_s{seed}"
        a = json.loads((tmp_path / "runs" / f"{key}.json").read_text())["rows"]
        b = json.loads((out_local / "runs" / f"{key}.json").read_text())["rows"]
        assert [{k: v for k, v in r.items() if k not in skip} for r in a] == \
               [{k: v for k, v in r.items() if k not in skip} for r in b]


def test_without_lot_parameters_the_demand_comes_from_the_scenario(lot, tmp_path, capsys):
    from avp_sumo.experiments.sweep import prepare

    assert prepare(_spec(lot))[0] == "lot"
    assert prepare(_spec(lot, scenario_demand=True))[0] == "scenario"
    d = tmp_path / "plain"
    shutil.copytree(lot.parent, d)
    (d / "small.params.json").unlink()
    source, line = prepare(_spec(d / "small.sumocfg"))
    assert source == "scenario" and "1 entry (entry_n1_0)" in line
    # the share axis needs the scenario's demand: one line before anything runs
    with pytest.raises(ConfigError, match="--scenario-demand"):
        run_sweep(_spec(lot, shares=(0.0, 0.5)), tmp_path / "o", progress=False)
    assert cli_main(["sweep", str(lot), "--out", str(tmp_path / "o2"), "--seeds", "1", "--avp-share", "0.5"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--scenario-demand" in err[0] and not (tmp_path / "o2").exists()
    # walking drivers come from the lot generator: refused up front for a plain scenario
    with pytest.raises(ConfigError, match="--pedestrians needs a lot generated by make-lot"):
        prepare(_spec(d / "small.sumocfg", pedestrians=(0.0, 60.0)))
    assert cli_main(["sweep", str(lot), "--out", str(tmp_path / "o3"), "--seeds", "1", "--scenario-demand",
                     "--pedestrians", "60"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--pedestrians" in err[0] and not (tmp_path / "o3").exists()


def test_a_forked_run_gives_the_record_of_a_fresh_process(lot, tmp_path):
    # local sweeps fork their runs from a server that imported the stack once; a Dask worker (or a
    # platform without fork) starts a fresh interpreter per run: the same record either way
    from avp_sumo.experiments.sweep import _ForkServers, execute_task, make_tasks

    spec = _spec(lot, arrivals=(120.0,), occupancy=(0.5,), seeds=(1,), n_avp=2)
    recs = []
    for name, servers in (("fresh", None), ("forked", _ForkServers())):
        (task,) = make_tasks(spec, tmp_path / name)
        try:
            recs.append(execute_task(task, servers))
        finally:
            if servers is not None:
                servers.close()
    timing = ("wall_time_s", "real_time_factor", "mpc_ms_median", "mpc_ms_p99")
    fresh, forked = ([{k: v for k, v in r.items() if k not in timing} for r in rec["rows"]] for rec in recs)
    assert [r["status"] for r in fresh] == ["ok"] * len(fresh) and len(fresh) == 4  # 2 AVPs x 2 modes
    assert forked == fresh
