"""Unit tests of the sweep's checks before it starts and of the record checks on resume (no SUMO)."""

from __future__ import annotations

import json
import time

import pytest

from avp_sumo.cli import main as cli_main
from avp_sumo.errors import AvpError, ConfigError
from avp_sumo.experiments import sweep as sw
from avp_sumo.experiments.runone import error_rows
from avp_sumo.experiments.sweep import SweepSpec, _seeds, check_record, check_scheduler, make_tasks, prepare


def _cli(args: list[str]) -> int:
    """The exit status of ``avp-sumo ARGS`` (argparse's usage errors exit through SystemExit)."""
    try:
        return cli_main(args)
    except SystemExit as exc:
        return int(exc.code)


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("avp-sumo: error: "), err
    return err[0]


@pytest.mark.parametrize(("args", "what"), [
    (["--seeds", "1000000000"], "at most 10000 seeds"),
    (["--seeds", "1-1000000000"], "at most 10000 seeds"),
    (["--seeds", "5,3000000000"], "seeds must be in"),
    (["--seeds", "0"], "at least one seed"),
    (["--timeout", "-5"], "positive"),
    (["--timeout", "nan"], "positive"),
    (["--scheduler", "garbage"], "tcp://HOST:8786"),
    (["--scheduler", "tcp://host:99999"], "tcp://HOST:8786"),
    (["--arrivals", "inf"], "finite"),
    (["--avp-share", "1.5"], "--avp-share"),
    (["--dwell", "10"], "MIN,MAX"),
    (["--dwell", "30,10"], "--dwell"),
    (["--workers", "0"], "--workers"),
    (["--avp", "0"], "--avp"),
    (["--pedestrians", "-10"], "--pedestrians"),
    (["--pedestrians", "5000"], "--pedestrians"),
    (["--pedestrians", "x"], "comma-separated numbers"),
])
def test_bad_options_are_one_line_errors_before_anything_runs(args, what, tmp_path, capsys):
    t0 = time.perf_counter()
    rc = _cli(["sweep", str(tmp_path / "none.sumocfg"), "--out", str(tmp_path / "o"), *args])
    assert rc == 2 and what in _one_error_line(capsys)
    assert not (tmp_path / "o").exists()
    assert time.perf_counter() - t0 < 30.0  # (a hang would never get here; no timing is asserted otherwise)


def test_bad_config_is_refused_up_front(tmp_path, capsys):
    cfg = tmp_path / "p.toml"
    cfg.write_text("[mpc]\nnot_a_key = 1\n")
    assert _cli(["sweep", str(tmp_path / "none.sumocfg"), "--out", str(tmp_path / "o"), "--config", str(cfg)]) == 2
    assert "not_a_key" in _one_error_line(capsys)
    assert not (tmp_path / "o").exists()
    with pytest.raises(ConfigError):
        prepare(SweepSpec(str(tmp_path / "none.sumocfg"), config=str(tmp_path / "missing.toml")))


def test_seed_parsing_is_bounded_and_fast():
    assert _seeds("3") == (1, 2, 3) and _seeds("5-7") == (5, 6, 7) and _seeds("9,2,9") == (9, 2, 9)
    import argparse

    with pytest.raises(argparse.ArgumentTypeError):
        _seeds("1000000000")  # refused without building the range
    with pytest.raises(ConfigError, match="at most"):
        SweepSpec("x.sumocfg", seeds=tuple(range(sw.MAX_SEEDS + 1)))
    with pytest.raises(ConfigError, match="integers"):
        SweepSpec("x.sumocfg", seeds=(-1,))


def test_axis_values_are_deduplicated():
    spec = SweepSpec("x.sumocfg", arrivals=(60.0, 0.0, 60.0), occupancy=(0.5, 0.50, 0.8), seeds=(2, 1, 2),
                     shares=(0.0, 1.0, 0.0), modes=("avp", "avp", "sumo"))
    assert spec.arrivals == (60.0, 0.0) and spec.occupancy == (0.5, 0.8) and spec.seeds == (2, 1)
    assert spec.shares == (0.0, 1.0) and spec.modes == ("avp", "sumo")
    tasks = make_tasks(spec, __import__("pathlib").Path("/tmp/x"), "scenario")
    assert len(tasks) == 2 * 2 * 2 == len({t["key"] for t in tasks})
    assert all(t["shares"] == [0.0, 1.0] for t in tasks)
    spec = SweepSpec("x.sumocfg", arrivals=(60.0,), occupancy=(0.5,), seeds=(1,), pedestrians=(0.0, 300.0, 300.0))
    assert spec.pedestrians == (0.0, 300.0)
    tasks = make_tasks(spec, __import__("pathlib").Path("/tmp/x"))
    # without pedestrians the key is the one of sweeps before the axis (they resume); with, it says so
    assert [(t["key"], t["pedestrians"]) for t in tasks] == [("a60_o0.5_s1", 0.0), ("a60_o0.5_s1_p300", 300.0)]


def test_scheduler_addresses():
    for ok in ("tcp://10.0.0.1:8786", "localhost:8786", "tls://host.example:8786", "tcp://[::1]:8786"):
        assert check_scheduler(ok) == ok
    for bad in ("garbage", "tcp://host", "http://host:80/x", "tcp://host:0", "; rm -rf /:1"):
        with pytest.raises(ConfigError):
            check_scheduler(bad)


def _task(**kw):
    return {"key": "a60_o0.5_s1", "arrivals": 60.0, "occupancy": 0.5, "seed": 1, "modes": ["avp", "sumo"],
            "shares": [0.0, 0.5], "source": "scenario", "n_avp": None, **kw}


def _row(mode, share, vid, status="ok"):
    return {"key": "a60_o0.5_s1", "mode": mode, "share": share, "arrivals": 60.0, "occupancy": 0.5, "seed": 1,
            "status": status, "id": vid}


def _record():
    rows = [_row(m, sh, v) for m in ("avp", "sumo") for sh, ids in ((0.0, ["ego1"]), (0.5, ["ego1", "sw_a3"]))
            for v in ids]
    return {"key": "a60_o0.5_s1", "rows": rows, "traffic": [{"mode": "avp", "share": 0.0}],
            "vehicles": {"0": ["ego1"], "0.5": ["ego1", "sw_a3"]}}


def test_check_record_accepts_complete_records_and_names_what_is_wrong():
    task = _task()
    assert check_record(_record(), task) is None
    rec = _record()
    assert check_record({**rec, "rows": []}, task) == "no rows"
    assert "key" in check_record({**rec, "key": "a0_o0.5_s1"}, task)
    assert check_record([], task) == "not a JSON object"
    lost = {**rec, "rows": [r for r in rec["rows"] if not (r["mode"] == "sumo" and r["id"] == "sw_a3")]}
    assert "one per AVP" in check_record(lost, task)  # a row lost
    dup = {**rec, "rows": rec["rows"] + [rec["rows"][0]]}
    assert "one per AVP" in check_record(dup, task)
    no_share = {**rec, "rows": [r for r in rec["rows"] if r["share"] == 0.0]}
    assert "share 0.5" in check_record(no_share, task)
    assert "lacks fields" in check_record({**rec, "rows": [{"mode": "avp"}]}, task)
    bad = {**rec, "rows": [{**r, "seed": "x"} for r in rec["rows"]]}
    assert "malformed" in check_record(bad, task)
    other = {**rec, "rows": [{**r, "arrivals": 120.0} for r in rec["rows"]]}
    assert "another point" in check_record(other, task)
    walkers = {**rec, "rows": [{**r, "pedestrians": 300.0} for r in rec["rows"]]}
    assert "another point" in check_record(walkers, task)
    assert check_record(walkers, _task(pedestrians=300.0)) is None
    assert "traffic" in check_record({**rec, "traffic": "x"}, task)
    # a failed mode is a complete record (redone with --retry-errors), whatever the vehicle list
    failed = {**rec, "rows": [r for r in rec["rows"] if r["mode"] == "avp"]
              + error_rows(task, "sumo", "boom")}
    assert check_record(failed, task) is None
    # a generated lot's record (no vehicle list, no share): one row per AVP and mode
    lot = {"key": "a60_o0.5_s1", "rows": [_row("avp", 0.0, "ego1"), _row("sumo", 0.0, "ego1")]}
    assert check_record(lot, _task(source="lot", shares=[0.0], n_avp=1)) is None
    assert check_record(lot, _task(source="lot", shares=[0.0], n_avp=2)) is not None


def test_corrupt_records_are_redone_and_corrupt_settings_are_one_line(tmp_path):
    spec = SweepSpec("x.sumocfg", arrivals=(60.0,), occupancy=(0.5,), seeds=(1, 2))
    tasks = make_tasks(spec, tmp_path, "scenario")
    runs = tmp_path / "runs"
    runs.mkdir()
    good = _record()
    good["rows"] = [r for r in good["rows"] if r["share"] == 0.0]
    good["vehicles"] = {"0": ["ego1"]}
    (runs / "a60_o0.5_s1.json").write_text(json.dumps(good))
    (runs / "a60_o0.5_s2.json").write_bytes(b"\xff\xfe{not json")
    done, bad = sw._load_done(runs, tasks)
    assert list(done) == ["a60_o0.5_s1"] and len(bad) == 1 and bad[0].startswith("a60_o0.5_s2")
    (tmp_path / "sweep.json").write_text("[1, 2")
    with pytest.raises(AvpError, match="sweep.json is corrupt"):
        sw._check_settings(tmp_path, spec)
    (tmp_path / "sweep.json").write_text("[1, 2]")
    with pytest.raises(AvpError, match="not a JSON object"):
        sw._check_settings(tmp_path, spec)
