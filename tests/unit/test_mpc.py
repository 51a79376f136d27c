"""Closed-loop MPC tests without SUMO, for both solvers (OSQP production, IPOPT reference).

Tolerances: constraints (3) must hold with an absolute tolerance of 1e-6 (a in m/s², w_δ in
rad/s, jerk·Ts in m/s², v in m/s, δ in rad). Lane keeping: |lateral offset of the rear-axle
centre| < lane_width/2 − vehicle width/2 (the car's side stays inside its lane when parallel).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.control import scenarios as S
from avp_sumo.control.config import MpcConfig, WeightTable
from avp_sumo.control.interface import MpcReference, VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.control.mpc import build_controller
from avp_sumo.errors import ConfigError
from avp_sumo.geometry import Pose, wrap_angle

VEH = VehicleConfig()
CFG = MpcConfig()
TS = CFG.ts
TOL = 1e-6
SOLVERS = ("osqp", "ipopt")
SEEDS = (0, 1)


@pytest.fixture(scope="module")
def controllers() -> dict:
    return {name: build_controller(VEH, CFG, name) for name in SOLVERS}


@pytest.fixture(scope="module")
def traces(controllers: dict) -> dict:
    """Every standard scenario for every seed and solver, simulated once per module."""
    out = {}
    for seed in SEEDS:
        for sc in S.standard_scenarios(VEH, seed):
            for name, c in controllers.items():
                c.reset()
                out[(name, sc.name, seed)] = (sc, S.run(c, sc, VEH, TS))
    return out


def _cases(traces: dict, solver: str, case: str) -> list:
    return [traces[(solver, case, seed)] for seed in SEEDS]


HALF_FREE = 0.5 * 3.5 - 0.5 * VEH.width


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_constraint_holds_at_every_step(traces: dict, controllers: dict, solver: str) -> None:
    bad = []
    for (name, case, seed), (_sc, tr) in traces.items():
        if name == solver:
            bad += [f"{case}/{seed}: {m}" for m in S.constraint_violations(tr, VEH, TS, TOL)]
            assert not any(r.fallback for r in tr.results), f"{case}/{seed} used the fallback"
    assert not bad, bad[:5]


@pytest.mark.parametrize("solver", SOLVERS)
def test_tracks_a_straight_and_a_90_degree_turn_within_the_lane(traces: dict, solver: str) -> None:
    for case in ("straight", "turn90"):
        for sc, tr in _cases(traces, solver, case):
            lat = [abs(S.lateral_offset(sc.path, s.x, s.y)) for s in tr.states]
            assert max(lat) < HALF_FREE, (case, max(lat))
            assert lat[-1] < 0.05, (case, lat[-1])
            end = tr.states[-1]
            i = sc.path.project(end.x, end.y)
            assert abs(wrap_angle(end.theta - sc.path.heading[i])) < math.radians(2.0)
            assert S.arc_length(sc.path, end.x, end.y) > 0.6 * sc.path.length  # it did drive
    # the turn is driven through: the car ends heading north
    for _sc, tr in _cases(traces, solver, "turn90"):
        assert abs(wrap_angle(tr.states[-1].theta - math.pi / 2)) < math.radians(2.0)


@pytest.mark.parametrize("solver", SOLVERS)
def test_stop_mode_stops_at_the_target_pose(traces: dict, solver: str) -> None:
    for sc, tr in _cases(traces, solver, "stop_target"):
        end = tr.states[-1]
        xt, yt, tht = sc.target
        assert math.hypot(end.x - xt, end.y - yt) < 0.1
        assert abs(wrap_angle(end.theta - tht)) < math.radians(2.0)
        assert abs(end.v) < 0.05


@pytest.mark.parametrize("solver", SOLVERS)
def test_acc_keeps_at_least_the_safe_gap_behind_a_slower_leader(traces: dict, solver: str) -> None:
    for sc, tr in _cases(traces, solver, "acc"):
        v_lead = sc.leader[1]
        safe = [CFG.acc_d0 + CFG.acc_time_headway * s.v for s in tr.states[:-1]]
        margin = np.array(tr.gaps) - np.array(safe)
        assert margin.min() > -0.01, margin.min()
        # it does follow: the leader's speed and close to the safe gap at the end
        assert tr.states[-1].v == pytest.approx(v_lead, abs=0.05)
        assert margin[-1] < 0.3


@pytest.mark.parametrize("solver", SOLVERS)
def test_passes_a_parked_car_without_touching_it(traces: dict, solver: str) -> None:
    for sc, tr in _cases(traces, solver, "parked_car"):
        assert not S.touches(tr, VEH, sc.obstacles)
        obs = sc.obstacles[0]
        assert tr.states[-1].x > obs.x + obs.length  # it passed, did not stop in front
        lat = [abs(S.lateral_offset(sc.path, s.x, s.y)) for s in tr.states]
        assert max(lat) < HALF_FREE
        assert max(s.y for s in tr.states) > 0.3  # it swerved: centred, its side would clip the car


@pytest.mark.parametrize("solver", SOLVERS)
def test_tracks_a_straight_reverse_path(traces: dict, solver: str) -> None:
    for sc, tr in _cases(traces, solver, "reverse"):
        end = tr.states[-1]
        assert end.v == pytest.approx(-1.0, abs=0.05)
        assert S.arc_length(sc.path, end.x, end.y) > 10.0  # moved backwards along the path
        lat = [abs(S.lateral_offset(sc.path, s.x, s.y)) for s in tr.states]
        assert max(lat) < HALF_FREE
        assert lat[-1] < 0.15
        assert abs(wrap_angle(end.theta - sc.path.heading[-1])) < math.radians(3.0)  # faces the path heading


def test_production_and_reference_closed_loops_agree(traces: dict) -> None:
    worst = 0.0
    for (name, case, seed), (_sc, tr) in traces.items():
        if name == "osqp":
            ref = traces[("ipopt", case, seed)][1]
            worst = max(worst, float(np.max(np.hypot(*(tr.xy() - ref.xy()).T))))
    assert worst < 0.2


@pytest.mark.parametrize("solver", SOLVERS)
def test_jerk_bound_is_relative_to_the_applied_acceleration(controllers: dict, solver: str) -> None:
    c = controllers[solver]
    c.reset()
    path = S.straight_path(Pose(0.0, 0.0, 0.0), 50.0)
    W = WeightTable()
    # braking hard while the reference asks for speed: the next a may rise by jerk_max·Ts only
    st = VehicleState(0.0, 0.0, 0.0, v=2.0, a=VEH.a_min)
    res = c.step(st, MpcReference(path, W.nominal, 4.0, 3.5))
    assert not res.fallback
    assert VEH.a_min - TOL <= res.a <= VEH.a_min + VEH.jerk_max * TS + TOL
    assert res.a > VEH.a_min + 0.5 * VEH.jerk_max * TS  # and it does want to accelerate
    # and the other way round
    c.reset()
    st = VehicleState(0.0, 0.0, 0.0, v=2.0, a=VEH.a_max)
    res = c.step(st, MpcReference(path, W.stop, 0.0, 3.5, target=(3.0, 0.0, 0.0)))
    assert VEH.a_max + VEH.jerk_min * TS - TOL <= res.a <= VEH.a_max + TOL
    assert res.predicted.shape == (CFG.hp + 1, 5)


@pytest.mark.parametrize("solver", SOLVERS)
def test_injected_solver_failure_triggers_the_fallback(controllers: dict, solver: str,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    c = controllers[solver]
    c.reset()
    real = c._solve
    calls = {"n": 0}

    def flaky(l: np.ndarray, u: np.ndarray) -> tuple[bool, str]:
        calls["n"] += 1
        k = calls["n"]
        if 10 <= k < 13:
            raise RuntimeError("injected")
        if k == 13:
            c._U[:] = np.nan  # a "successful" solve with a non-finite solution
            return True, "ok"
        if k == 14:
            return False, "injected infeasible"
        return real(l, u)

    monkeypatch.setattr(c, "_solve", flaky)
    before = c.fallbacks
    sc = S.standard_scenarios(VEH, 0)[0]
    sc.steps = 25
    tr = S.run(c, sc, VEH, TS)
    fb = [k for k, r in enumerate(tr.results) if r.fallback]
    assert fb == [9, 10, 11, 12, 13]
    assert c.fallbacks - before == 5
    assert not S.constraint_violations(tr, VEH, TS, TOL)
    # the fallback brakes comfortably (speed drops) and the controller then resumes
    assert tr.states[14].v < tr.states[9].v
    assert all(r.a <= 0.0 for r in tr.results[10:14])
    assert not tr.results[-1].fallback and tr.states[-1].v > tr.states[14].v
    assert all(np.all(np.isfinite(r.predicted)) for r in tr.results)


@pytest.mark.parametrize("solver", SOLVERS)
def test_step_never_raises_on_bad_input(controllers: dict, solver: str) -> None:
    c = controllers[solver]
    c.reset()
    path = S.straight_path(Pose(0.0, 0.0, 0.0), 20.0)
    res = c.step(VehicleState(float("nan"), 0.0, 0.0, v=1.0), MpcReference(path, WeightTable().nominal, 2.0, 3.5))
    assert res.fallback and math.isfinite(res.a) and math.isfinite(res.w_delta)
    # a state beyond the speed and steering limits (e.g. after a disturbance): still a valid control
    st = VehicleState(0.0, 0.0, 0.0, v=VEH.v_max + 0.3, delta=VEH.max_steer, a=VEH.a_max)
    res = c.step(st, MpcReference(path, WeightTable().nominal, 2.0, 3.5))
    assert not res.fallback
    assert res.a <= VEH.a_max + VEH.jerk_min * TS + TOL  # brakes as hard as the jerk bound allows
    nxt = step_model(st, res.a, res.w_delta, TS, VEH)
    assert abs(nxt.delta) <= VEH.max_steer + TOL


def test_unknown_solver_is_a_config_error() -> None:
    with pytest.raises(ConfigError):
        build_controller(VEH, CFG, "qpoases")
    with pytest.raises(ConfigError):
        MpcConfig(obs_power=3)


@pytest.mark.parametrize("solver", SOLVERS)
def test_acc_stops_behind_a_standing_leader_without_speeding(controllers: dict, solver: str) -> None:
    c = controllers[solver]
    c.reset()
    v_des = 2.78
    sc = S.Scenario("acc_stand", S.straight_path(Pose(0.0, 0.0, 0.0), 80.0), VehicleState(0.0, 0.0, 0.0, v=2.5),
                    steps=60, leader=(25.0, 0.0), weights=WeightTable().acc, v_des=v_des)
    tr = S.run(c, sc, VEH, TS)
    assert max(s.v for s in tr.states) < v_des + 0.1  # a far leader does not pull it above v_des
    margin = np.array(tr.gaps) - np.array([CFG.acc_d0 + CFG.acc_time_headway * s.v for s in tr.states[:-1]])
    assert margin.min() > -0.01
    assert abs(tr.states[-1].v) < 0.05 and tr.gaps[-1] < CFG.acc_d0 + 0.2
    assert not S.constraint_violations(tr, VEH, TS, TOL)
