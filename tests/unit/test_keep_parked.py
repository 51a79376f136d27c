"""SumoBridge._keep_parked (the parked cars whose way out a corridor covers) against the per-car loop it replaced.

The pre-filter on arrays (way-out boxes of all parked cars against each corridor's box, and the
cars whose exit lane is covered) must give the same kept cars and the same SUMO calls, in the same
order, as testing every parked car in turn.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from avp_sumo.sumo.bridge import HOLD_GAP_M, HOLD_OCCUPANT_HALF_WIDTH_M, HOLD_PARKED_S, SumoBridge, _segment_near


class _Err(Exception):
    pass


class _Vehicle:
    """getStops / setStopParameter of a fake connection; every call recorded."""

    def __init__(self, durations: dict[str, float]) -> None:
        self.durations = durations
        self.calls: list[tuple[str, ...]] = []

    def getStops(self, v: str, n: int) -> list[SimpleNamespace]:  # noqa: N802 (TraCI's name)
        self.calls.append(("getStops", v))
        return [SimpleNamespace(duration=self.durations[v])]

    def setStopParameter(self, v: str, i: int, key: str, value: str) -> None:  # noqa: N802
        self.calls.append(("setStopParameter", v, key, value))


def _reference(br: SumoBridge, covered: dict[str, tuple[float, float]],
               corridors: dict[str, tuple[np.ndarray, float]]) -> set[str]:
    """The per-car loop as it was before the array pre-filter."""
    kept: set[str] = set()
    if not corridors:
        return kept
    veh = br.conn.vehicle
    near = [(pts, r, pts[:, 0].min() - r, pts[:, 0].max() + r, pts[:, 1].min() - r, pts[:, 1].max() + r)
            for pts, hw in corridors.values() if len(pts) for r in (hw + HOLD_OCCUPANT_HALF_WIDTH_M,)]
    for v, (lane, end, length, seg) in br._park_exit.items():
        iv = covered.get(lane)
        if not (iv is not None and iv[0] < end + HOLD_GAP_M and iv[1] > end - length - 0.5):
            x0, y0, x1, y1 = seg
            if not any(min(x0, x1) <= bx1 and max(x0, x1) >= bx0 and min(y0, y1) <= by1
                       and max(y0, y1) >= by0 and _segment_near(seg, pts, r)
                       for pts, r, bx0, bx1, by0, by1 in near):
                continue
        stops = veh.getStops(v, 1)
        if stops and float(stops[0].duration) < HOLD_PARKED_S:
            veh.setStopParameter(v, 0, "duration", f"{HOLD_PARKED_S:g}")
        elif v not in br._kept:
            continue
        kept.add(v)
    return kept


def _bridge(rng: np.random.Generator, n: int) -> SumoBridge:
    durations = {f"bg{i}": float(rng.choice([1.0, 500.0])) for i in range(n)}
    br = SumoBridge(SimpleNamespace(vehicle=_Vehicle(durations), TraCIException=_Err, FatalTraCIError=_Err), 4.0)
    for i in range(n):
        x, y = float(rng.uniform(0, 100)), float(rng.uniform(0, 100))
        br._park_exit[f"bg{i}"] = (f"e{rng.integers(0, 6)}_0", float(rng.uniform(5, 60)), 4.5,
                                   (x, y, x + float(rng.normal(0, 3)), y + float(rng.normal(0, 3))))
    return br


def test_the_exit_arrays_follow_every_change_of_the_parked_cars() -> None:
    br = _bridge(np.random.default_rng(1), 5)
    pe = br._park_exit
    for change in (lambda: pe.pop("bg1"), lambda: pe.__setitem__("bg9", ("e0_0", 1.0, 4.5, (0.0, 0.0, 1.0, 1.0))),
                   lambda: pe.__delitem__("bg2"), lambda: pe.update({"bg8": ("e1_0", 2.0, 4.5, (1.0, 1.0, 2.0, 2.0))}),
                   lambda: pe.setdefault("bg7", ("e2_0", 3.0, 4.5, (2.0, 2.0, 3.0, 3.0))), pe.popitem, pe.clear):
        pe.arrays()
        change()
        cars, by_lane, sx0, *_ = pe.arrays()
        assert cars == list(pe) and len(sx0) == len(pe)
        assert sorted(k for ks in by_lane.values() for k in ks) == list(range(len(pe)))


def test_the_array_prefilter_keeps_the_same_cars_with_the_same_calls() -> None:
    rng = np.random.default_rng(3)
    n_kept = 0
    for trial in range(40):
        seed = int(rng.integers(0, 2 ** 31))
        a, b = _bridge(np.random.default_rng(seed), 200), _bridge(np.random.default_rng(seed), 200)
        if trial % 3 == 0:  # some removed and added again: the arrays follow the dict
            for br in (a, b):
                for v in ("bg3", "bg50", "bg77"):
                    br._park_exit.pop(v, None)
                br._park_exit["bg3"] = ("e1_0", 20.0, 4.5, (50.0, 50.0, 52.0, 47.0))
        # straight corridors of 12 points, 0-1.4 m apart, anywhere in the lot
        corridors = {f"avp{j}": (rng.uniform(0, 100, 2) + np.arange(12)[:, None] * rng.normal(0, 1, 2), 1.2)
                     for j in range(int(rng.integers(0, 4)))}
        covered = {f"e{k}_0": (float(rng.uniform(0, 40)), float(rng.uniform(40, 70)))
                   for k in rng.choice(6, size=int(rng.integers(0, 3)), replace=False).tolist()}
        for _ in range(2):  # twice: the second time some are kept already
            want = _reference(a, covered, corridors)
            a._kept = want
            got = b._keep_parked(covered, corridors)
            assert got == want
            assert b.conn.vehicle.calls == a.conn.vehicle.calls
            n_kept += len(got)
    assert n_kept > 20
