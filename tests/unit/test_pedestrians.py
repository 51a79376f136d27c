"""Pedestrians in the world snapshot, the sensor model and the safety bookkeeping (no SUMO)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avp_sumo.behaviour.config import SensorConfig
from avp_sumo.behaviour.sensing import SensorModel
from avp_sumo.config import VehicleConfig
from avp_sumo.control.interface import VehicleState
from avp_sumo.metrics import footprint
from avp_sumo.pedestrians import PedestrianMetrics, pedestrian_clearances
from avp_sumo.world import WorldSnapshot

VEH = VehicleConfig()
EGO = VehicleState(0.0, 0.0, 0.0, 2.0)  # rear axle at the origin, driving east along the aisle
P_LEN, P_WID = 0.215, 0.478  # SUMO's default pedestrian vType


def cars(rows: list[tuple[float, float, float]], t: float = 0.0) -> WorldSnapshot:
    n = len(rows)
    a = np.array(rows, dtype=float).reshape(n, 3)
    return WorldSnapshot(t, tuple(f"c{i}" for i in range(n)), a[:, 0], a[:, 1], a[:, 2], np.full(n, 4.5),
                         np.full(n, 1.8), np.zeros(n), np.ones(n, dtype=bool))


def persons(rows: list[tuple[float, float, float, float]], t: float = 0.0) -> WorldSnapshot:
    n = len(rows)
    a = np.array(rows, dtype=float).reshape(n, 4)
    return WorldSnapshot(t, tuple(f"ped{i}" for i in range(n)), a[:, 0], a[:, 1], a[:, 2], np.full(n, P_LEN),
                         np.full(n, P_WID), a[:, 3], np.zeros(n, dtype=bool), np.ones(n, dtype=bool))


# a row of cars parked nose-in north of the aisle (bays 2.5 m wide, fronts 1.85 m from the ego's line)
ROW = [(x, 1.6 + 0.25 + 2.25, math.pi / 2) for x in np.arange(8.0, 30.0, 2.5)]
GAP_X = 8.0 + 2.5 * 2 + 1.25  # between the third and the fourth parked car


def test_snapshot_person_flag_defaults_and_merge() -> None:
    c = cars(ROW[:2])
    assert c.person.dtype == bool and not c.person.any() and c.n_persons == 0
    m = c.merged(persons([(5.0, 0.0, 0.0, 1.2)]))
    assert m.ids == ("c0", "c1", "ped0") and m.person.tolist() == [False, False, True]
    assert m.persons().ids == ("ped0",) and m.vehicles().ids == ("c0", "c1")
    assert m.without("c1").person.tolist() == [False, True]
    with pytest.raises(ValueError, match="ids in both"):
        m.merged(persons([(1.0, 1.0, 0.0, 0.0)]))
    assert not m.person.flags.writeable


def test_person_crossing_in_front_is_seen_as_a_person() -> None:
    m = SensorModel(SensorConfig(), VEH)
    for y in (-4.0, -1.0, 0.0, 2.0, 4.0):  # crossing the aisle 12 m ahead, walking north
        p = m.perceive(EGO, persons([(12.0, y, math.pi / 2, 1.3)]))
        k = p.find("ped0")
        assert k is not None, y
        assert bool(p.person[k]) and p.seen_by("camera")[k]
        assert p.speed[k] == pytest.approx(1.3)


def test_person_stepping_out_between_parked_cars_is_hidden_until_late() -> None:
    m = SensorModel(SensorConfig(), VEH)
    first_seen = None
    for y in np.arange(6.0, 0.4, -0.1):  # walking south out of the gap between two parked cars
        world = cars(ROW).merged(persons([(GAP_X, float(y), -math.pi / 2, 1.3)]))
        if m.perceive(EGO, world).find("ped0") is not None:
            first_seen = float(y)
            break
    assert first_seen is not None
    # the parked cars' fronts are at y = 1.85: the person is seen only once (nearly) out of the row
    assert first_seen < 2.3, first_seen
    # the parked cars are what hides the person: without them it is seen deep in the gap
    assert m.perceive(EGO, persons([(GAP_X, 6.0, -math.pi / 2, 1.3)])).find("ped0") is not None


def test_person_walking_ahead_along_the_aisle_is_seen_and_occludes_little() -> None:
    m = SensorModel(SensorConfig(), VEH)
    walker = persons([(15.0, 0.3, 0.0, 1.2)])
    car_behind = cars([(40.0, 0.0, 0.0)])
    world = cars(ROW).merged(walker)
    p = m.perceive(EGO, world)
    k = p.find("ped0")
    assert k is not None and bool(p.person[k]) and p.speed[k] == pytest.approx(1.2)
    # a person is a small obstacle: a car 25 m behind it on the same line is still seen
    p2 = m.perceive(EGO, walker.merged(car_behind))
    assert p2.find("ped0") is not None and p2.find("c0") is not None


def test_person_hidden_behind_a_moving_car_in_the_aisle() -> None:
    m = SensorModel(SensorConfig(), VEH)
    world = cars([(10.0, 0.0, 0.0)]).merged(persons([(14.0, 0.0, 0.0, 1.0)]))
    p = m.perceive(EGO, world)
    assert p.find("c0") is not None and p.find("ped0") is None


def test_pedestrian_metrics_count_episodes_and_clearance() -> None:
    ego = footprint(0.0, 0.0, 0.0, VEH)  # rear axle at the origin
    front = VEH.rear_to_front_bumper
    pm = PedestrianMetrics()
    assert pm.summary() == {"pedestrian_collisions": 0, "min_pedestrian_clearance_m": None}
    ids, d = pedestrian_clearances(ego, cars(ROW))
    assert ids == () and d.size == 0
    far = persons([(front + 3.0 + 0.5 * P_LEN, 0.0, 0.0, 1.0)])
    assert pm.update(ego, far) == pytest.approx(3.0, abs=1e-6)
    touching = persons([(front + 0.05, 0.0, 0.0, 1.0)])
    assert pm.update(ego, touching) == 0.0
    assert pm.update(ego, touching) == 0.0  # same episode
    pm.update(ego, far)
    pm.update(ego, far, sumo_contacts=["ped0"])  # SUMO's report alone opens a new episode
    assert pm.summary() == {"pedestrian_collisions": 2, "min_pedestrian_clearance_m": 0.0}
