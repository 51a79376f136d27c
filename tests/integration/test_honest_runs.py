"""Honest runs (issue 15, item 5 and the --gui half of item 8), with real headless SUMO.

* bad input is refused before SUMO starts: one line, exit 2, no run output;
* SUMO's boolean spellings tag AVPs (``avp="YES"``), ``avp="0"`` does not;
* an AVP rejected at its departure is listed with its reason, exit 3;
* SIGINT / SIGTERM write summary.json (``complete: false``) and the telemetry;
* the seed decides sensor noise too; the last line names only files that exist;
* ``--gui`` without a (working) display fails in one line.
"""

from __future__ import annotations

import concurrent.futures
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from avp_sumo.cli import main
from avp_sumo.config import AvpConfig, SimConfig
from avp_sumo.sumo.runner import derive_seed, resolve_seeds

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot"
ROU, BG = "paper_lot.rou.xml", "paper_lot.bg.rou.xml"
EGO2 = '<vehicle id="ego2" type="avp" depart="20" departSpeed="0">'
EGO3 = '<vehicle id="ego3" type="avp" depart="40" departSpeed="0">'


def _variant(d: Path, name: str, file: str = ROU, old: str = "", new: str = "") -> str:
    """A copy of the paper lot in d/name with one text replacement in ``file``; returns its sumocfg."""
    dst = d / name
    shutil.copytree(PAPER, dst)
    if old:
        text = (dst / file).read_text(encoding="utf-8")
        assert old in text, old
        (dst / file).write_text(text.replace(old, new, 1), encoding="utf-8")
    return str(dst / "paper_lot.sumocfg")


def _cli(argv: list[str], env: dict[str, str] | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    e = {**os.environ, "MPLBACKEND": "Agg", **(env or {})}
    return subprocess.run([sys.executable, "-m", "avp_sumo.cli", *argv], capture_output=True, text=True,
                          timeout=300, env=e, cwd=cwd)


# ----------------------------------------------------------------------------- refused before SUMO starts
PREFLIGHT = [
    ("unknown avp.bays area", ROU, "pa_n2_1_n2_0:7", "pa_nope:7", ["ego2", "pa_nope"]),
    ("dead-end departure edge", ROU, EGO3 + '\n        <route edges="entry_n1_0" />',
     EGO3 + '\n        <route edges="n1_0_entry" />', ["ego3", "n1_0_entry", "cannot be reached"]),
    ("departPos random", ROU, EGO2, EGO2.replace('depart=', 'departPos="random" depart='), ["ego2", "departPos"]),
    ("departLane best", ROU, EGO2, EGO2.replace('depart=', 'departLane="best" depart='), ["ego2", "departLane"]),
    ("avp tag not a boolean", ROU, EGO2, EGO2 + '<param key="avp" value="maybe"/>', ["ego2", "maybe"]),
    ("SUMO load error at 300 s", BG, "</routes>",
     '<vehicle id="late1" type="nope" depart="300"><route edges="entry_n1_0"/></vehicle></routes>',
     ["late1", "nope"]),
]


@pytest.mark.parametrize("case", PREFLIGHT, ids=[c[0] for c in PREFLIGHT])
def test_bad_input_is_refused_before_sumo_starts(tmp_path: Path, capsys, case) -> None:
    _, file, old, new, needles = case
    cfg = _variant(tmp_path, "lot", file, old, new)
    out = tmp_path / "out"
    rc = main(["run", cfg, "--out", str(out), "--quiet", "--no-plots"])
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("avp-sumo: error: "), cap.err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert not (out / "summary.json").exists() and not (out / "events.jsonl").exists()


@pytest.mark.parametrize("ts", ["0.3", "1.0"])
def test_mpc_ts_must_equal_the_step_length(tmp_path: Path, capsys, ts: str) -> None:
    toml = tmp_path / "ts.toml"
    toml.write_text(f"[mpc]\nts = {ts}\n", encoding="utf-8")
    rc = main(["run", str(PAPER / "paper_lot.sumocfg"), "--config", str(toml), "--out", str(tmp_path / "o"),
               "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "mpc.ts" in err[0] and "step_length" in err[0], err
    assert not (tmp_path / "o" / "summary.json").exists()


# ----------------------------------------------------------------------------- runs (subprocesses, two at a time)
def _no_free_bay(d: Path) -> str:
    """One parkingArea with one space, taken by a parked car when the AVP departs."""
    dst = d / "full"
    shutil.copytree(PAPER, dst)
    root = ET.parse(dst / "paper_lot.add.xml").getroot()
    pa = root.find("parkingArea")
    assert pa is not None
    for sp in pa.findall("space")[1:]:
        pa.remove(sp)
    add = ET.Element("additional")
    add.append(pa)
    ET.ElementTree(add).write(dst / "paper_lot.add.xml")
    edge = pa.get("lane", "").rsplit("_", 1)[0]
    (dst / ROU).write_text(
        '<routes><vType id="avp"><param key="avp" value="true"/></vType>'
        f'<vehicle id="p0" depart="0" departPos="stop"><route edges="{edge}"/>'
        f'<stop parkingArea="{pa.get("id")}" duration="1000000" parking="true"/></vehicle>'
        '<vehicle id="ego" type="avp" depart="5"><route edges="entry_n1_0"/></vehicle></routes>')
    (dst / BG).write_text("<routes/>")
    return str(dst / "paper_lot.sumocfg")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[str, tuple[subprocess.CompletedProcess, Path]]:
    d = tmp_path_factory.mktemp("honest")
    tags = _variant(d, "tags", ROU, EGO2 + '\n        <route edges="entry_n1_0" />',
                    EGO2.replace('type="avp"', 'type="car"') + '\n        <route edges="entry_n1_0" />'
                    '<param key="avp" value=" YES "/>'
                    # a plain car has not the avp vType's proximity cycle (the paper lot's): said here
                    '<param key="avp.parking" value="proximity"/>')
    text = Path(tags).with_name(ROU).read_text()
    Path(tags).with_name(ROU).write_text(text.replace(EGO3, EGO3 + '<param key="avp" value="0"/>', 1))
    noise = d / "noise.toml"
    noise.write_text("[sensors]\nnoise_std = 0.05\nheading_noise_std_deg = 1.0\nspeed_noise_std = 0.05\n")
    paper = str(PAPER / "paper_lot.sumocfg")
    jobs = {
        "tags": ["run", tags, "--out", str(d / "tags_out"), "--quiet", "--no-plots", "--end", "90"],
        "rejected": ["run", _no_free_bay(d), "--out", str(d / "rej_out"), "--quiet", "--no-plots"],
        "seed1": ["run", paper, "--config", str(noise), "--seed", "1", "--end", "30", "--out", str(d / "s1"),
                  "--quiet", "--no-plots"],
        "seed1b": ["run", paper, "--config", str(noise), "--seed", "1", "--end", "30", "--out", str(d / "s1b"),
                   "--quiet", "--no-plots"],
        "seed2": ["run", paper, "--config", str(noise), "--seed", "2", "--end", "30", "--out", str(d / "s2"),
                  "--quiet", "--no-plots"],
    }
    outs = {"tags": d / "tags_out", "rejected": d / "rej_out", "seed1": d / "s1", "seed1b": d / "s1b",
            "seed2": d / "s2"}
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        futs = {k: ex.submit(_cli, v) for k, v in jobs.items()}
        return {k: (f.result(), outs[k]) for k, f in futs.items()}


def _summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def test_sumo_boolean_spellings_tag_avps(runs) -> None:
    r, out = runs["tags"]
    s = _summary(out)
    ids = {a["id"] for a in s["avp"]}
    assert "ego2" in ids and "ego3" not in ids, ids  # avp=" YES " on a plain car; avp="0" on an avp vType
    ego2 = next(a for a in s["avp"] if a["id"] == "ego2")
    assert ego2["parked"] is True and ego2["collisions"] == 0
    # ego1 and ego4 have not finished by 90 s: said so, exit 3
    assert r.returncode == 3 and s["complete"] is False, r.stderr
    assert {a["id"] for a in s["not_handled"]} == {"ego1", "ego4"}


def test_a_rejected_avp_is_listed_and_exits_3(runs) -> None:
    r, out = runs["rejected"]
    s = _summary(out)
    assert r.returncode == 3, r.stderr
    assert s["complete"] is False and [a["id"] for a in s["rejected"]] == ["ego"]
    assert "no free bay" in s["rejected"][0]["reason"]
    assert "ego: rejected:" in r.stdout and "not every AVP was handled" in r.stderr


def _motion(path: Path) -> list[list[str]]:
    """The telemetry without its wall-clock column (mpc_ms)."""
    import csv

    with path.open(newline="") as f:
        return [[v for k, v in row.items() if k != "mpc_ms"] for row in csv.DictReader(f)]


def test_the_seed_decides_sensor_noise(runs) -> None:
    tel = {k: _motion(runs[k][1] / "ego1" / "telemetry.csv") for k in ("seed1", "seed1b", "seed2")}
    assert tel["seed1"] == tel["seed1b"], "same seed, same run"
    assert tel["seed1"] != tel["seed2"], "another seed, another noise draw"
    s1, s2 = _summary(runs["seed1"][1]), _summary(runs["seed2"][1])
    assert s1["seeds"]["sensors"] != s2["seeds"]["sensors"]
    # the first 30 s have no background traffic (its flows begin at 105 s): the difference is the noise
    assert s1["seeds"]["sumo"] == 1 and s2["seeds"]["sumo"] == 2


def test_last_line_names_only_written_files(runs) -> None:
    r, out = runs["seed1"]
    last = r.stdout.strip().splitlines()[-1]
    assert "map.png" not in last and "speed_steering.png" not in last, last  # --no-plots
    named = last.split("-> ", 1)[1].split(", ")
    for n in named:
        path = n.split(" (")[0]
        if "<vehicle>" in path:
            assert list(Path(path.split("<vehicle>")[0]).glob("*/" + path.rsplit("/", 1)[1])), path
        else:
            assert Path(path).is_file(), path


def test_resolve_seeds() -> None:
    a = resolve_seeds(AvpConfig(sim=SimConfig(seed=1)))
    b = resolve_seeds(AvpConfig(sim=SimConfig(seed=1)))
    c = resolve_seeds(AvpConfig(sim=SimConfig(seed=2)))
    assert a == b and a.sensors.seed != c.sensors.seed and a.sim == AvpConfig(sim=SimConfig(seed=1)).sim
    assert derive_seed(1, "sensors", 0) != derive_seed(1, "sensors", 1) != derive_seed(1, "other", 0)
    assert 0 <= a.sensors.seed < 2**63


# ----------------------------------------------------------------------------- interrupts
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_interrupt_writes_summary_and_telemetry(tmp_path: Path, sig: int) -> None:
    out = tmp_path / "out"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    p = subprocess.Popen([sys.executable, "-m", "avp_sumo.cli", "run", str(PAPER / "paper_lot.sumocfg"), "--out",
                          str(out), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    ev = out / "events.jsonl"
    deadline = time.monotonic() + 240.0  # a bound for a broken run, not a timing assertion
    try:
        while time.monotonic() < deadline and p.poll() is None:
            if ev.is_file() and '"vehicle": "ego2"' in ev.read_text():  # mid-run: ego2 departed at 20 s
                break
            time.sleep(0.005)
        p.send_signal(signal.SIGSTOP)  # hold it while we check that it really is mid-run
        assert not (out / "summary.json").exists(), "the run ended before the signal"
        p.send_signal(sig)
        p.send_signal(signal.SIGCONT)
        stdout, stderr = p.communicate(timeout=240)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 128 + sig, stderr
    assert "Traceback" not in stderr
    s = _summary(out)
    assert s["complete"] is False and s["interrupted"] == signal.Signals(sig).name and 20.0 <= s["sim_time_s"] < 137.0
    ego1 = next(a for a in s["avp"] if a["id"] == "ego1")
    assert ego1["distance_m"] > 10.0
    rows = (out / "ego1" / "telemetry.csv").read_text().strip().splitlines()
    assert len(rows) > 10
    assert not (out / "map.png").exists() and "map.png" not in stdout.strip().splitlines()[-1]


# ----------------------------------------------------------------------------- --gui
@pytest.mark.parametrize("display", [None, ":97"], ids=["no DISPLAY", "no X server"])
def test_gui_without_display_fails_in_one_line(tmp_path: Path, display: str | None) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display is not None:
        env["DISPLAY"] = display
    env["MPLBACKEND"] = "Agg"
    r = subprocess.run([sys.executable, "-m", "avp_sumo.cli", "run", str(PAPER / "paper_lot.sumocfg"), "--gui",
                        "--out", str(tmp_path / "o"), "--quiet"], capture_output=True, text=True, timeout=120, env=env)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1 and lines[0].startswith("avp-sumo: error: "), r.stderr
    assert ("DISPLAY" in lines[0]) if display is None else ("sumo-gui" in lines[0] and display in lines[0])


# ----------------------------------------------------------------------------- telemetry clock
def test_telemetry_is_on_sumos_clock(tmp_path: Path) -> None:
    """Row t of telemetry.csv is where SUMO's FCD has the vehicle at t (front bumper, to 1 cm)."""
    import csv
    import math

    from avp_sumo.sumo.runner import run_isolated

    cfg = AvpConfig(sim=SimConfig(end_time=40.0))
    s = run_isolated(PAPER / "paper_lot.sumocfg", tmp_path, cfg, plots=False, fcd=True)
    fcd: dict[tuple[float, str], tuple[float, float]] = {}
    for ts in ET.parse(tmp_path / "fcd.xml").getroot().iter("timestep"):
        for v in ts.iter("vehicle"):
            fcd[(float(ts.get("time", "nan")), v.get("id", ""))] = (float(v.get("x", "nan")), float(v.get("y", "nan")))
    r2f = cfg.vehicle.rear_to_front_bumper
    n = 0
    for vid in ("ego1", "ego2"):
        with (tmp_path / vid / "telemetry.csv").open(newline="") as f:
            for row in csv.DictReader(f):
                t, th = float(row["t"]), float(row["heading"])
                key = (t, vid)
                if t == s["sim_time_s"]:  # the last tick: SUMO closes before it writes that time step
                    continue
                assert key in fcd, f"no FCD row of {vid} at t = {t}"
                fx, fy = float(row["x"]) + r2f * math.cos(th), float(row["y"]) + r2f * math.sin(th)
                assert math.hypot(fcd[key][0] - fx, fcd[key][1] - fy) < 0.01, (vid, t)
                n += 1
    assert n > 60
