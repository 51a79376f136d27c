"""The batched MPC (avp_sumo/control/batch.py) against the per-vehicle controller.

``solver="loop"`` runs the same compiled code on the same numbers in the same order, so the test
asks for bit-identical moves and predictions (tolerance 0), not just close ones.

``solver="block"`` solves all vehicles' QPs as one OSQP problem (global termination test and ρ):
closed loops driven by it must stay within 1 cm and 0.01 m/s of the per-vehicle ones, with
moves within 0.02 m/s² and 0.005 rad/s per step (measured: 2.2 mm, 1.1e-3 m/s, 2.3e-3 m/s²,
9e-5 rad/s; OSQP's eps is 1e-5, the closed loop contracts the differences), and the same
fallbacks.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.config import VehicleConfig
from avp_sumo.control import scenarios as S
from avp_sumo.control.batch import BatchMpc, bounds_batch
from avp_sumo.control.config import MpcConfig, WeightTable
from avp_sumo.control.interface import MpcReference, VehicleState
from avp_sumo.control.model import step_model
from avp_sumo.control.mpc import build_controller, get_problem
from avp_sumo.planning.path import Path

VEH = VehicleConfig()
CFG = MpcConfig()
TS = CFG.ts


def _refs(sc: S.Scenario, st: VehicleState, t: float, hint: int | None, s_lead: float | None) -> MpcReference:
    if sc.policy is not None:
        w, v_des, target = sc.policy(st, t)
    else:
        w, v_des, target = sc.weights or WeightTable().nominal, sc.v_des, sc.target
    leader = None
    if s_lead is not None and sc.leader is not None:
        gap = s_lead + sc.leader[1] * t - (S.arc_length(sc.path, st.x, st.y, hint) + VEH.rear_to_front_bumper)
        leader = (gap, sc.leader[1])
    return MpcReference(path=sc.path, weights=w, v_des=v_des, lane_width=sc.lane_width, target=target,
                        leader=leader, obstacles=sc.obstacles, path_index=hint)


def _lockstep(scs: list[S.Scenario], seed: int, bad_at: int | None = None) -> tuple[int, list[str]]:
    """All scenarios side by side: per-vehicle steps vs one batched step per tick; mismatches."""
    rng = np.random.default_rng(seed)
    single = [build_controller(VEH, CFG, "osqp") for _ in scs]
    batched = [build_controller(VEH, CFG, "osqp") for _ in scs]
    batch = BatchMpc()
    states = [sc.start for sc in scs]
    hints: list[int | None] = [None] * len(scs)
    s_lead = [S.arc_length(sc.path, sc.start.x, sc.start.y) + VEH.rear_to_front_bumper + sc.leader[0]
              if sc.leader is not None else None for sc in scs]
    bad: list[str] = []
    steps = 0
    for k in range(max(sc.steps for sc in scs)):
        if k == 12:  # a replan: vehicle 0 gets a new path object (the path bank is rebuilt)
            p = scs[0].path
            scs[0].path = Path(p.x + 0.2, p.y - 0.1, p.heading, p.curvature, p.direction, p.s)
            hints[0] = None
        act = [i for i, sc in enumerate(scs) if k < sc.steps]
        refs = [_refs(scs[i], states[i], k * TS, hints[i], s_lead[i]) for i in act]
        sts = [states[i] for i in act]
        if bad_at is not None and k == bad_at:
            sts[0] = VehicleState(math.nan, 0.0, 0.0)
        ra = [single[i].step(s, r) for i, s, r in zip(act, sts, refs, strict=True)]
        rb = batch.step([batched[i] for i in act], sts, refs)
        for i, a, b in zip(act, ra, rb, strict=True):
            steps += 1
            if (a.a, a.w_delta, a.fallback, a.status) != (b.a, b.w_delta, b.fallback, b.status):
                bad.append(f"{scs[i].name} step {k}: {a.a, a.w_delta, a.status} vs {b.a, b.w_delta, b.status}")
            elif not np.array_equal(a.predicted, b.predicted, equal_nan=True):
                bad.append(f"{scs[i].name} step {k}: predictions differ")
        for i, s, a in zip(act, sts, ra, strict=True):
            hints[i] = scs[i].path.project(states[i].x, states[i].y, hints[i])
            nxt = step_model(s if math.isfinite(s.x) else states[i], a.a, a.w_delta, TS, VEH)
            # random disturbances: many different states and references, not one smooth trajectory
            states[i] = VehicleState(nxt.x + rng.normal(0, 0.05), nxt.y + rng.normal(0, 0.05),
                                     nxt.theta + rng.normal(0, 0.02), nxt.v, nxt.delta, nxt.a)
    assert [c.fallbacks for c in single] == [c.fallbacks for c in batched]
    assert batch.params_fallbacks == 0  # the vectorised reference pass did the work
    return steps, bad


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_moves_are_bit_identical_to_per_vehicle_steps(seed: int) -> None:
    scs = S.standard_scenarios(VEH, seed) + S.standard_scenarios(VEH, seed + 10)
    steps, bad = _lockstep(scs, seed)
    assert steps > 500
    assert bad == []


def test_a_bad_state_falls_back_for_that_vehicle_only() -> None:
    scs = S.standard_scenarios(VEH, 3)
    steps, bad = _lockstep(scs, 3, bad_at=5)
    assert bad == []


def test_one_vehicle_batch_equals_its_own_step() -> None:
    sc = S.standard_scenarios(VEH, 4)[1]
    steps, bad = _lockstep([sc], 4)
    assert steps == sc.steps and bad == []


def test_block_diagonal_solver_stays_within_tolerance_of_per_vehicle_closed_loops() -> None:
    scs = S.standard_scenarios(VEH, 5) + S.standard_scenarios(VEH, 6)
    single = [build_controller(VEH, CFG, "osqp") for _ in scs]
    twin = [build_controller(VEH, CFG, "osqp") for _ in scs]
    batch = BatchMpc("block")
    sa = [sc.start for sc in scs]
    sb = [sc.start for sc in scs]
    lead = [S.arc_length(sc.path, sc.start.x, sc.start.y) + VEH.rear_to_front_bumper + sc.leader[0]
            if sc.leader is not None else None for sc in scs]
    worst = np.zeros(4)
    for k in range(max(sc.steps for sc in scs)):
        act = [i for i, sc in enumerate(scs) if k < sc.steps]
        ra = [single[i].step(sa[i], _refs(scs[i], sa[i], k * TS, None, lead[i])) for i in act]
        rb = batch.step([twin[i] for i in act], [sb[i] for i in act],
                        [_refs(scs[i], sb[i], k * TS, None, lead[i]) for i in act])
        for i, a, b in zip(act, ra, rb, strict=True):
            assert a.fallback == b.fallback
            sa[i] = step_model(sa[i], a.a, a.w_delta, TS, VEH)
            sb[i] = step_model(sb[i], b.a, b.w_delta, TS, VEH)
            worst = np.maximum(worst, [abs(a.a - b.a), abs(a.w_delta - b.w_delta),
                                       math.hypot(sa[i].x - sb[i].x, sa[i].y - sb[i].y), abs(sa[i].v - sb[i].v)])
    assert batch.block_solves == CFG.sqp_iterations * max(sc.steps for sc in scs) and batch.block_failures == 0
    assert worst[0] <= 0.02 and worst[1] <= 0.005 and worst[2] <= 0.01 and worst[3] <= 0.01, worst


def test_unknown_batched_solver_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown batched QP solver"):
        BatchMpc("simplex")


def test_bounds_batch_equals_scalar_bounds_on_random_states() -> None:
    prob = get_problem(VEH, CFG)
    rng = np.random.default_rng(7)
    k = 400
    z0 = np.column_stack([rng.normal(0, 10, k), rng.normal(0, 10, k), rng.normal(0, 2, k),
                          rng.uniform(-3.0, 6.0, k), rng.uniform(-0.8, 0.8, k)])
    a_prev = rng.uniform(-4.0, 4.0, k)
    direction = rng.choice([-1.0, 0.0, 1.0], k)
    L = np.zeros((k, prob.n_con))
    U = np.zeros((k, prob.n_con))
    bounds_batch(prob, z0, a_prev, direction, L, U)
    for i in range(k):
        l1, u1 = prob.bounds(z0[i], float(a_prev[i]), float(direction[i]))
        assert np.array_equal(l1, L[i]) and np.array_equal(u1, U[i]), i
    # with reverse-speed floors (NaN: none), as the per-vehicle bounds(v_floor=...)
    floor = np.where(rng.random(k) < 0.5, np.nan, rng.uniform(-2.0, 0.5, k))
    bounds_batch(prob, z0, a_prev, direction, L, U, floor)
    for i in range(k):
        f = None if np.isnan(floor[i]) else float(floor[i])
        l1, u1 = prob.bounds(z0[i], float(a_prev[i]), float(direction[i]), f)
        assert np.array_equal(l1, L[i]) and np.array_equal(u1, U[i]), i


def test_block_solver_with_a_bad_vehicle_solves_the_others() -> None:
    scs = S.standard_scenarios(VEH, 8)
    ctrls = [build_controller(VEH, CFG, "osqp") for _ in scs]
    batch = BatchMpc("block")
    states = [sc.start for sc in scs]
    states[2] = VehicleState(0.0, math.inf, 0.0)
    refs = [_refs(sc, st, 0.0, None, None) if i != 2 else _refs(sc, sc.start, 0.0, None, None)
            for i, (sc, st) in enumerate(zip(scs, states, strict=True))]
    res = batch.step(ctrls, states, refs)
    assert res[2].fallback and res[2].status == "fallback: non-finite state"
    assert not any(r.fallback for i, r in enumerate(res) if i != 2)
    assert batch.block_solves == CFG.sqp_iterations and batch.block_failures == 0
    single = build_controller(VEH, CFG, "osqp").step(states[0], refs[0])
    assert abs(single.a - res[0].a) < 0.02 and abs(single.w_delta - res[0].w_delta) < 0.005
