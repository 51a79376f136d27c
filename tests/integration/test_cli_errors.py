"""Bad input: every user error gives one line ``avp-sumo: error: …`` naming the file or id, exit 2.

Each case runs ``python -m avp_sumo.cli …`` in a subprocess (two at a time,
started once per module) and asserts: exit status 2, exactly one line on
stderr, the prefix, the offending file / id / key in it, no traceback. The
same scenarios are loaded through the API, which must raise the specific
exception type.
"""

from __future__ import annotations

import concurrent.futures
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from avp_sumo.cli import main
from avp_sumo.config import load_config
from avp_sumo.errors import ConfigError, NoFreeBayError, ScenarioError, UnknownIdError
from avp_sumo.infrastructure.netreader import build_message, load_scenario

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot"
NET, ADD, ROU = "paper_lot.net.xml", "paper_lot.add.xml", "paper_lot.rou.xml"


def _cfg(d: Path, name: str, net: str = NET, add: str | None = ADD, rou: str = ROU) -> str:
    inp = f'<net-file value="{net}"/><route-files value="{rou}"/>'
    if add is not None:
        inp += f'<additional-files value="{add}"/>'
    (d / f"{name}.sumocfg").write_text(f"<configuration><input>{inp}</input></configuration>")
    return f"{name}.sumocfg"


def _edit(src: Path, dst: Path, old: str, new: str) -> str:
    text = src.read_text(encoding="utf-8")
    assert old in text, old
    dst.write_text(text.replace(old, new, 1), encoding="utf-8")
    return dst.name


def _no_free_bay_files(d: Path) -> tuple[str, str]:
    """One parkingArea with one space, taken by a parked car when the AVP arrives."""
    root = ET.parse(PAPER / ADD).getroot()
    pa = root.find("parkingArea")
    assert pa is not None
    for sp in pa.findall("space")[1:]:
        pa.remove(sp)
    add = ET.Element("additional")
    add.append(pa)
    ET.ElementTree(add).write(d / "one.add.xml")
    aid = pa.get("id")
    lane = pa.get("lane", "")
    edge = lane.rsplit("_", 1)[0]
    (d / "full.rou.xml").write_text(
        '<routes><vType id="avp"><param key="avp" value="true"/></vType>'
        f'<vehicle id="p0" depart="0" departPos="stop"><route edges="{edge}"/>'
        f'<stop parkingArea="{aid}" duration="1000000" parking="true"/></vehicle>'
        '<vehicle id="ego" type="avp" depart="5"><route edges="entry_n1_0"/></vehicle></routes>')
    return "one.add.xml", "full.rou.xml"


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("bad")
    for f in (NET, ADD, ROU):
        shutil.copy(PAPER / f, d / f)
    _cfg(d, "good")
    (d / "mal.sumocfg").write_text("<configuration><input>")
    (d / "notcfg.sumocfg").write_text("<routes/>")
    _cfg(d, "nonet", net="missing.net.xml")
    (d / "trunc.net.xml").write_text((PAPER / NET).read_text()[:5000])
    _cfg(d, "truncnet", net="trunc.net.xml")
    (d / "foo.net.xml").write_text("<foo/>")
    _cfg(d, "foonet", net="foo.net.xml")
    (d / "bad.add.xml").write_text("<additional><parkingArea id='x'")
    _cfg(d, "badadd", add="bad.add.xml")
    _cfg(d, "noaddfile", add="missing.add.xml")
    (d / "bad.rou.xml").write_text("<routes><vehicle id='a'></routes>")
    _cfg(d, "badrou", rou="bad.rou.xml")
    _cfg(d, "unklane", add=_edit(d / ADD, d / "unklane.add.xml", 'lane="n0_1_n0_0_0"', 'lane="nolane_0"'))
    _cfg(d, "nonnum", add=_edit(d / ADD, d / "nonnum.add.xml", 'id="pa_n0_1_n0_0"', 'id="pa_n0_1_n0_0" width="wide"'))
    _cfg(d, "idx", rou=_edit(d / ROU, d / "idx.rou.xml", "pa_n0_1_n0_0:6", "pa_n0_1_n0_0:60"))
    _cfg(d, "unkarea", rou=_edit(d / ROU, d / "unkarea.rou.xml", "pa_n0_1_n0_0:6", "pa_zzz:6"))
    _cfg(d, "badentry", rou=_edit(d / ROU, d / "badentry.rou.xml", "pa_n0_1_n0_0:6", "pa_n0_1_n0_0"))
    _cfg(d, "nonint", rou=_edit(d / ROU, d / "nonint.rou.xml", "pa_n0_1_n0_0:6", "pa_n0_1_n0_0:six"))
    _cfg(d, "taken", rou=_edit(d / ROU, d / "taken.rou.xml", 'value="pa_n0_1_n0_0:6 pa_n2_1_n2_2:6 pa_n3_1_n3_2:5"',
                               'value="pa_n0_1_n0_0:0"'))
    (d / "empty.add.xml").write_text("<additional/>")
    _cfg(d, "nopa", add="empty.add.xml")
    _cfg(d, "noadd", add=None)
    _cfg(d, "full", *(lambda a, r: ("paper_lot.net.xml", a, r))(*_no_free_bay_files(d)))
    _cfg(d, "unkedge", rou=_edit(d / ROU, d / "unkedge.rou.xml", '<route edges="entry_n1_0" />',
                                 '<route edges="entry_n1_0 bogus" />'))
    _cfg(d, "unkstop", rou=_edit(d / ROU, d / "unkstop.rou.xml", '<stop parkingArea="pa_n0_1_n0_0"',
                                 '<stop parkingArea="pa_nowhere"'))
    _cfg(d, "badpos", add=_edit(d / ADD, d / "badpos.add.xml", 'startPos="2.2" endPos="22.2"',
                                'startPos="22.2" endPos="2.2"'))
    _cfg(d, "beyond", add=_edit(d / ADD, d / "beyond.add.xml", 'endPos="22.2"', 'endPos="500"'))
    text = (d / ADD).read_text()
    first = text[text.index("<parkingArea"):text.index("</parkingArea>") + len("</parkingArea>")]
    (d / "dup.add.xml").write_text(text.replace("</additional>", first + "</additional>"))
    _cfg(d, "dupadd", add="dup.add.xml")
    _cfg(d, "dupveh", rou=_edit(d / ROU, d / "dupveh.rou.xml", '<vehicle id="ego2"', '<vehicle id="ego1"'))
    (d / "mal.toml").write_text("[vehicle]\nwheelbase = \n")
    (d / "unk.toml").write_text("[vehicle]\nwheelbas = 2.7\n")
    (d / "range.toml").write_text("[vehicle]\nwheelbase = 200.0\n")
    (d / "type.toml").write_text('[vehicle]\nwheelbase = "long"\n')
    (d / "section.toml").write_text("[vehicl]\nwheelbase = 2.7\n")
    (d / "binary.toml").write_bytes(b"\xff\xfe\x00")
    return d


# (case id, argv, substrings the error line must contain)
CASES: list[tuple[str, list[str], list[str]]] = [
    ("missing scenario", ["v2i", "missing.sumocfg", "--vehicle", "ego1"], ["not found", "missing.sumocfg"]),
    ("malformed scenario", ["v2i", "mal.sumocfg", "--vehicle", "ego1"], ["malformed XML", "mal.sumocfg"]),
    ("not a sumocfg", ["v2i", "notcfg.sumocfg", "--vehicle", "ego1"], ["notcfg.sumocfg", "not a SUMO configuration"]),
    ("missing net", ["v2i", "nonet.sumocfg", "--vehicle", "ego1"], ["net file not found", "missing.net.xml"]),
    ("malformed net", ["v2i", "truncnet.sumocfg", "--vehicle", "ego1"], ["malformed XML", "trunc.net.xml"]),
    ("not a net", ["v2i", "foonet.sumocfg", "--vehicle", "ego1"], ["foo.net.xml", "not a SUMO network"]),
    ("malformed additional", ["v2i", "badadd.sumocfg", "--vehicle", "ego1"], ["malformed XML", "bad.add.xml"]),
    ("missing additional", ["v2i", "noaddfile.sumocfg", "--vehicle", "ego1"], ["not found", "missing.add.xml"]),
    ("malformed routes", ["v2i", "badrou.sumocfg", "--vehicle", "ego1"], ["malformed XML", "bad.rou.xml"]),
    ("parkingArea on unknown lane", ["v2i", "unklane.sumocfg", "--vehicle", "ego1"],
     ["unklane.add.xml", "pa_n0_1_n0_0", "nolane_0"]),
    ("non-numeric parkingArea attribute", ["v2i", "nonnum.sumocfg", "--vehicle", "ego1"],
     ["nonnum.add.xml", "pa_n0_1_n0_0", "non-numeric"]),
    ("parkingArea startPos > endPos", ["v2i", "badpos.sumocfg", "--vehicle", "ego1"],
     ["badpos.add.xml", "invalid startPos/endPos", "22.2/2.2"]),
    ("parkingArea beyond its lane", ["v2i", "beyond.sumocfg", "--vehicle", "ego1"],
     ["beyond.add.xml", "invalid startPos/endPos", "500"]),
    ("duplicate parkingArea", ["v2i", "dupadd.sumocfg", "--vehicle", "ego1"], ["dup.add.xml", "defined twice"]),
    ("duplicate vehicle", ["v2i", "dupveh.sumocfg", "--vehicle", "ego1"], ["dupveh.rou.xml", "'ego1'", "twice"]),
    ("space index out of range", ["v2i", "idx.sumocfg", "--vehicle", "ego1"], ["ego1", "60", "pa_n0_1_n0_0", "0..7"]),
    ("avp.bays unknown area", ["v2i", "unkarea.sumocfg", "--vehicle", "ego1"], ["ego1", "pa_zzz"]),
    ("avp.bays entry without index", ["v2i", "badentry.sumocfg", "--vehicle", "ego1"],
     ["ego1", "'pa_n0_1_n0_0'", "parkingAreaId:spaceIndex"]),
    ("avp.bays non-integer index", ["v2i", "nonint.sumocfg", "--vehicle", "ego1"], ["ego1", "pa_n0_1_n0_0:six"]),
    ("assigned bays all occupied", ["v2i", "taken.sumocfg", "--vehicle", "ego1"],
     ["ego1", "occupied", "pa_n0_1_n0_0:0"]),
    ("no parkingAreas", ["v2i", "nopa.sumocfg", "--vehicle", "ego1"], ["nopa.sumocfg", "no parkingArea"]),
    ("no additional files", ["v2i", "noadd.sumocfg", "--vehicle", "ego1"], ["noadd.sumocfg", "no parkingArea"]),
    ("AVP with no free bay", ["v2i", "full.sumocfg", "--vehicle", "ego"], ["'ego'", "no free bay"]),
    ("unknown vehicle", ["v2i", "good.sumocfg", "--vehicle", "nobody"], ["'nobody'", "ego1"]),
    ("non-AVP vehicle", ["v2i", "good.sumocfg", "--vehicle", "p_pa_n0_1_n0_0_0"], ["'p_pa_n0_1_n0_0_0'", "not AVP"]),
    ("route with unknown edge", ["v2i", "unkedge.sumocfg", "--vehicle", "ego1"], ["unkedge.rou.xml", "'bogus'"]),
    ("stop at unknown parkingArea", ["v2i", "unkstop.sumocfg", "--vehicle", "ego1"],
     ["unkstop.rou.xml", "pa_nowhere"]),
    ("plan: missing config", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "nope.toml"], ["nope.toml"]),
    ("plan: malformed config", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "mal.toml"],
     ["mal.toml", "malformed TOML"]),
    ("plan: unknown config key", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "unk.toml"],
     ["unk.toml", "vehicle.wheelbas"]),
    ("plan: unknown config section", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "section.toml"],
     ["section.toml", "'vehicl'"]),
    ("plan: out-of-range config", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "range.toml"],
     ["range.toml", "wheelbase", "out of range"]),
    ("plan: wrongly typed config", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "type.toml"],
     ["type.toml", "vehicle.wheelbase", "number"]),
    ("plan: binary config", ["plan", "good.sumocfg", "--vehicle", "ego1", "--config", "binary.toml"],
     ["binary.toml"]),
    ("plan: --block abc", ["plan", "good.sumocfg", "--vehicle", "ego1", "--block", "abc"], ["--block", "'abc'"]),
    ("plan: --block nan", ["plan", "good.sumocfg", "--vehicle", "ego1", "--block", "nan,3"], ["--block", "finite"]),
    ("plan: bad scenario", ["plan", "unklane.sumocfg", "--vehicle", "ego1"], ["unklane.add.xml", "nolane_0"]),
    ("run: bad scenario", ["run", "unklane.sumocfg", "--out", "out_run", "--quiet", "--no-plots"],
     ["unklane.add.xml", "nolane_0"]),
    ("run: unknown edge", ["run", "unkedge.sumocfg", "--out", "out_run", "--quiet", "--no-plots"],
     ["unkedge.rou.xml", "bogus"]),
    ("run: missing scenario", ["run", "missing.sumocfg", "--out", "out_run"], ["missing.sumocfg"]),
    ("run: malformed config", ["run", "good.sumocfg", "--out", "out_run", "--config", "mal.toml"], ["mal.toml"]),
    ("run: --end abc", ["run", "good.sumocfg", "--end", "abc"], ["--end", "'abc'"]),
    ("run: --end -5", ["run", "good.sumocfg", "--end", "-5", "--out", "out_run"], ["--end", "-5"]),
    ("run: --seed x", ["run", "good.sumocfg", "--seed", "x"], ["--seed", "'x'"]),
    ("make-lot: --aisles 1", ["make-lot", "lot_out", "--aisles", "1"], ["aisles", "1"]),
    ("make-lot: --occupancy x", ["make-lot", "lot_out", "--occupancy", "x"], ["--occupancy", "'x'"]),
    ("make-lot: unknown stop junction", ["make-lot", "lot_out2", "--stop-junctions", "n9_9"], ["n9_9"]),
    ("v2i: no --vehicle", ["v2i", "good.sumocfg"], ["--vehicle"]),
    ("unknown command", ["fly", "x"], ["'fly'"]),
]


# the cases also run as real subprocesses (one per kind of error; all of them run in-process below)
SUBPROCESS = ("missing scenario", "malformed scenario", "parkingArea on unknown lane", "space index out of range",
              "avp.bays unknown area", "no parkingAreas", "AVP with no free bay", "unknown vehicle",
              "non-AVP vehicle", "plan: malformed config", "plan: unknown config key", "plan: out-of-range config",
              "plan: --block abc", "run: bad scenario", "make-lot: --aisles 1", "unknown command")
BY_ID = {c[0]: c for c in CASES}


def _run(d: Path, argv: list[str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "avp_sumo.cli", *argv], cwd=d, capture_output=True, text=True,
                          timeout=120)


@pytest.fixture(scope="module")
def results(files):
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        futs = {cid: ex.submit(_run, files, BY_ID[cid][1]) for cid in SUBPROCESS}
        return {cid: f.result() for cid, f in futs.items()}


def _assert_one_line(rc: int | None, out: str, err: str, needles: list[str]) -> None:
    assert "Traceback" not in err, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert rc == 2, (rc, err)
    assert len(lines) == 1, err
    assert lines[0].startswith("avp-sumo: error: "), lines[0]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert out.strip() == "", out


@pytest.mark.parametrize("cid", SUBPROCESS)
def test_cli_subprocess_error_is_one_clear_line(results, cid):
    res = results[cid]
    _assert_one_line(res.returncode, res.stdout, res.stderr, BY_ID[cid][2])


@pytest.mark.parametrize(("cid", "argv", "needles"), CASES, ids=[c[0] for c in CASES])
def test_cli_error_is_one_clear_line(files, monkeypatch, capsys, cid, argv, needles):
    """The same through avp_sumo.cli.main (argparse errors exit via SystemExit)."""
    monkeypatch.chdir(files)
    try:
        rc: int | None = main(argv)
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else None
    cap = capsys.readouterr()
    _assert_one_line(rc, cap.out, cap.err, needles)


def test_good_scenario_runs(results, files):
    """Sanity check of the fixture: the unmodified copy works."""
    res = _run(files, ["v2i", "good.sumocfg", "--vehicle", "ego1"])
    assert res.returncode == 0, res.stderr
    assert '"pa_n0_1_n0_0:6"' in res.stdout


# ----------------------------------------------------------------------------- the API's exception types
API_CASES: list[tuple[str, str, type[Exception]]] = [
    ("missing.sumocfg", "ego1", ScenarioError),
    ("mal.sumocfg", "ego1", ScenarioError),
    ("nonet.sumocfg", "ego1", ScenarioError),
    ("truncnet.sumocfg", "ego1", ScenarioError),
    ("badadd.sumocfg", "ego1", ScenarioError),
    ("unklane.sumocfg", "ego1", UnknownIdError),
    ("idx.sumocfg", "ego1", UnknownIdError),
    ("badpos.sumocfg", "ego1", ScenarioError),
    ("dupadd.sumocfg", "ego1", ScenarioError),
    ("dupveh.sumocfg", "ego1", ScenarioError),
    ("unkarea.sumocfg", "ego1", UnknownIdError),
    ("nopa.sumocfg", "ego1", ScenarioError),
    ("full.sumocfg", "ego", NoFreeBayError),
    ("taken.sumocfg", "ego1", NoFreeBayError),
    ("good.sumocfg", "nobody", UnknownIdError),
    ("unkedge.sumocfg", "ego1", UnknownIdError),
    ("unkstop.sumocfg", "ego1", UnknownIdError),
]


@pytest.mark.parametrize(("cfg", "vid", "exc"), API_CASES, ids=[c[0] for c in API_CASES])
def test_api_raises_specific_type(files, cfg, vid, exc):
    with pytest.raises(exc) as info:
        build_message(load_scenario(files / cfg), vid)
    assert "\n" not in str(info.value)


def test_api_non_avp_vehicle(files):
    sc = load_scenario(files / "good.sumocfg")
    with pytest.raises(ScenarioError, match="'p_pa_n0_1_n0_0_0' is not AVP-tagged"):
        build_message(sc, "p_pa_n0_1_n0_0_0")


@pytest.mark.parametrize(("name", "match"), [("mal.toml", "malformed TOML"), ("unk.toml", "vehicle.wheelbas"),
                                             ("range.toml", "out of range"), ("type.toml", "must be a number"),
                                             ("section.toml", "vehicl"), ("binary.toml", "UTF-8"),
                                             ("nope.toml", "not found")])
def test_api_config_errors(files, name, match):
    with pytest.raises(ConfigError, match=match) as info:
        load_config(files / name)
    assert name in str(info.value)
