"""``avp-sumo plan``: JSON contract, --block (paper lot: first → second → third bay), --plot, errors.

The paper lot's ego1 has three assigned bays; with the default weights the
planner picks ``pa_n0_1_n0_0:6`` first. Blocking the route to the chosen bay
(a point on the last arc before its access node) must move the plan to the
next bay, through the API and through the CLI alike.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from avp_sumo.cli import main
from avp_sumo.config import VehicleConfig
from avp_sumo.infrastructure.netreader import build_message, load_scenario
from avp_sumo.planning.global_planner import GlobalPlanner
from avp_sumo.planning.plan import Plan, Unreachable

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "networks" / "paper_lot" / "paper_lot.sumocfg"
VEH = VehicleConfig()
FIRST, SECOND, THIRD = "pa_n0_1_n0_0:6", "pa_n2_1_n2_2:6", "pa_n3_1_n3_2:5"
KEYS = {"bay", "route_nodes", "cost", "length_m", "path"}


@pytest.fixture(scope="module")
def msg():
    return build_message(load_scenario(PAPER), "ego1", rear_to_front=VEH.rear_to_front_bumper)


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(["plan", str(PAPER), "--vehicle", "ego1", *argv])
    out = capsys.readouterr()
    return rc, out.out, out.err


def block_point(p: Plan) -> tuple[float, float]:
    """The path point halfway along the route's last arc (the lane into the bay's access node)."""
    s = 0.5 * (p.node_s[-2] + p.node_s[-1])
    k = int(np.searchsorted(p.path.s, s))
    return float(p.path.x[k]), float(p.path.y[k])


def check_contract(d: dict, msg) -> None:
    assert KEYS <= set(d)
    assert d["bay"] in {b.id for b in msg.bays}
    path = np.array(d["path"], dtype=float)
    assert path.ndim == 2 and path.shape[1] == 5 and len(path) >= 2
    x, y, h, k, direction = path.T
    steps = np.hypot(np.diff(x), np.diff(y))
    assert steps.max() <= 0.5 + 1e-9, "a path point at least every 0.5 m"
    assert set(np.unique(direction)) <= {-1.0, 1.0}
    assert np.all(np.abs(np.angle(np.exp(1j * np.diff(h)))) <= steps / VEH.r_min + 1e-6)
    assert np.max(np.abs(k)) <= 1.0 / VEH.r_min + 1e-9
    # samples are chords of the arcs: their sum is a hair shorter than the arc length
    assert 0.0 <= d["length_m"] - float(np.sum(steps)) < 0.01
    assert d["cost"] >= d["length_m"] - 1e-9  # eq. (1) with k1 = 1, k2 >= 0
    nodes = d["route_nodes"]
    drop, acc = msg.waypoints[msg.drop_off_node], msg.waypoints[msg.bay(d["bay"]).access_node]
    assert nodes[0] == msg.drop_off_node and nodes[-1] == acc.id
    assert math.hypot(x[0] - drop.x, y[0] - drop.y) < 1e-6 and math.hypot(x[-1] - acc.x, y[-1] - acc.y) < 1e-6


# ----------------------------------------------------------------------------- API
def test_api_blocking_moves_first_to_second_to_third_bay(msg) -> None:
    gp = GlobalPlanner(msg, VEH)
    order, points = [], []
    for expected in (FIRST, SECOND, THIRD):
        p = gp.plan()
        assert isinstance(p, Plan) and p.bay.id == expected, (p, order)
        order.append(p.bay.id)
        xy = block_point(p)
        points.append(xy)
        arc = gp.block_near(*xy)
        assert arc is not None and arc[1] == p.bay.access_node  # the lane into the bay
        assert not gp.excluded_bays  # routing, not exclusion, moved the plan
    res = gp.plan()
    assert isinstance(res, Unreachable) and "reachable" in res.reason
    assert set(res.blocked_arcs) == gp.blocked


def test_api_blocking_upstream_of_the_first_bay_picks_the_second(msg) -> None:
    # the vertical link south of n1_1 (both lanes): the detour to the first bay is longer than the second route
    gp = GlobalPlanner(msg, VEH)
    first = gp.plan()
    assert isinstance(first, Plan) and first.bay.id == FIRST
    assert gp.block_near(40.0, 10.75) is not None
    assert len(gp.blocked) == 2
    nxt = gp.plan()
    assert isinstance(nxt, Plan) and nxt.bay.id == SECOND
    detour = gp.plan(bays=(msg.bay(FIRST),))
    assert isinstance(detour, Plan) and detour.cost > nxt.cost > first.cost


# ----------------------------------------------------------------------------- CLI
def test_cli_json_contract(capsys, msg) -> None:
    rc, out, err = run_cli(capsys)
    assert rc == 0 and err == ""
    d = json.loads(out)
    check_contract(d, msg)
    assert d["bay"] == FIRST and d["blocked_arcs"] == []
    gp = GlobalPlanner(msg, VEH)
    p = gp.plan_or_raise()
    assert d["route_nodes"] == list(p.route_nodes)
    assert d["cost"] == pytest.approx(p.cost) and d["length_m"] == pytest.approx(p.length)


def test_cli_block_moves_to_second_then_third(capsys, msg) -> None:
    gp = GlobalPlanner(msg, VEH)
    p1 = gp.plan_or_raise()
    b1 = block_point(p1)
    gp.block_near(*b1)
    b2 = block_point(gp.plan_or_raise())
    arg = lambda xy: f"{xy[0]:.3f},{xy[1]:.3f}"  # noqa: E731
    rc, out, _ = run_cli(capsys, "--block", arg(b1))
    d = json.loads(out)
    assert rc == 0 and d["bay"] == SECOND
    check_contract(d, msg)
    assert len(d["blocked_arcs"]) == 1
    rc, out, _ = run_cli(capsys, "--block", arg(b1), "--block", arg(b2))
    d = json.loads(out)
    assert rc == 0 and d["bay"] == THIRD and len(d["blocked_arcs"]) == 2
    check_contract(d, msg)
    b3 = block_point(GlobalPlanner(msg, VEH).plan(bays=(msg.bay(THIRD),)))  # type: ignore[arg-type]
    rc, out, err = run_cli(capsys, "--block", arg(b1), "--block", arg(b2), "--block", arg(b3))
    assert rc == 2 and out == ""
    assert err.startswith("avp-sumo: error: vehicle 'ego1'") and err.count("\n") == 1


def test_cli_errors_are_one_line(capsys, tmp_path) -> None:
    rc, out, err = run_cli(capsys, "--block", "500,500")
    assert rc == 2 and "--block 500" in err and err.count("\n") == 1
    rc = main(["plan", str(PAPER), "--vehicle", "nobody"])
    err = capsys.readouterr().err
    assert rc == 2 and "nobody" in err and err.count("\n") == 1
    rc = main(["plan", str(tmp_path / "missing.sumocfg"), "--vehicle", "ego1"])
    err = capsys.readouterr().err
    assert rc == 2 and "missing.sumocfg" in err


def test_cli_plot_writes_a_figure(capsys, tmp_path, msg) -> None:
    import matplotlib.image as mpimg

    png = tmp_path / "plan.png"
    rc, out, _ = run_cli(capsys, "--block", "40,10.75", "--plot", str(png))
    assert rc == 0 and json.loads(out)["bay"] == SECOND
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = mpimg.imread(png)
    assert img.shape[0] > 400 and img.shape[1] > 800
    rgb = img[..., :3]
    assert rgb.std() > 0.05  # not blank
    # the route is drawn in its colour (tab:blue) and the jam marker in red
    blue = np.all(np.abs(rgb - np.array([0.12, 0.47, 0.71])) < 0.06, axis=-1)
    red = (rgb[..., 0] > 0.8) & (rgb[..., 1] < 0.2) & (rgb[..., 2] < 0.2)
    assert blue.sum() > 500 and red.sum() > 20


def test_console_script_entry_point(msg) -> None:
    exe = Path(sys.executable).with_name("avp-sumo")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "avp_sumo.cli"]
    r = subprocess.run([*cmd, "plan", str(PAPER), "--vehicle", "ego1"], capture_output=True, text=True,
                       timeout=120, check=False)
    assert r.returncode == 0, r.stderr
    check_contract(json.loads(r.stdout), msg)
