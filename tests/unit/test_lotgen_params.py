"""LotParams validation: clear one-line ConfigError messages; derived geometry numbers."""

from __future__ import annotations

import math
import re

import pytest

from avp_sumo.errors import ConfigError
from avp_sumo.infrastructure.lotgen import PAPER_PARAMS, AvpSpec, LotParams, lot_layout, make_lot


@pytest.mark.parametrize(("kwargs", "message"), [
    (dict(aisle_length=30.0), "8 bays of 2.5 m do not fit in a 30 m aisle block (needs >= 37.6 m)"),
    (dict(bays_per_side=12), "12 bays of 2.5 m do not fit in a 40 m aisle block (needs >= 47.6 m)"),
    (dict(lane_width=3.0), "LotParams.lane_width = 3.0 is out of range (must be >= 3.2)"),
    (dict(lane_width=3.6), "LotParams.lane_width = 3.6 is out of range (must be <= 3.5)"),
    (dict(aisles=2), "LotParams.aisles = 2 is out of range (must be >= 3)"),
    (dict(cross_aisles=1), "LotParams.cross_aisles = 1 is out of range (must be >= 2)"),
    (dict(aisles=3.0), "LotParams.aisles must be an integer, got 3.0"),
    (dict(occupancy=1.5), "LotParams.occupancy = 1.5 is out of range (must be <= 1.0)"),
    (dict(junction_type="zipper"), "LotParams.junction_type = 'zipper' is not one of"),
    (dict(stop_junctions=("n9_9",)), "LotParams.stop_junctions: unknown node id 'n9_9'"),
    (dict(stop_junctions=["n1_1"]), "LotParams.stop_junctions must be a tuple"),
    (dict(entry_row=0), "LotParams.entry_row = 0 must be an interior row (1..2) or -1"),
    (dict(row_spacing=15.0), "LotParams.row_spacing = 15 m is too small (needs >= 21.5 m"),
    (dict(park_time_min=100.0, park_time_max=50.0), "LotParams.park_time_max = 50.0 is below park_time_min"),
    (dict(arrivals_per_hour=-1.0), "LotParams.arrivals_per_hour = -1.0 is out of range"),
])
def test_invalid_params(kwargs, message):
    with pytest.raises(ConfigError) as exc:
        LotParams(**kwargs)
    text = str(exc.value)
    assert message in text
    assert "\n" not in text


def test_default_geometry_numbers():
    p = LotParams()
    r_min = 2.7 / math.tan(math.radians(24.5))
    assert p.r_min == pytest.approx(r_min)
    assert p.cut == pytest.approx(7.8)
    assert p.cut - p.lane_width / 2 >= r_min  # the right-turn condition
    assert p.min_row_spacing == pytest.approx(21.5)
    assert p.spacing >= 2 * p.lane_width + 2 * p.bay_length + p.row_gap
    assert p.block_min_length == pytest.approx(37.6)
    assert LotParams(lane_width=3.5).cut == pytest.approx(8.0)
    assert p.entry_in_edge == "entry_n1_0" and p.entry_out_edge == "n1_0_entry"


def test_layout_bays_and_occupancy():
    p = LotParams(occupancy=0.75, seed=5)
    lay = lot_layout(p)
    # 4 rows x 3 blocks: perimeter rows one side, interior rows two sides
    assert lay.total_bays == 3 * (1 + 2 + 2 + 1) * 8
    assert lay.occupied_bays == round(0.75 * lay.total_bays)
    for a in lay.areas:
        assert sorted(s.slot for s in a.spaces) == list(range(8))
        assert [s.index for s in a.spaces] == list(range(8))
        y_road = a.row * p.spacing
        for s in a.spaces:
            # bays start at the road edge and extend bay_length outward, on the lane's right side
            assert abs(s.y - y_road) == pytest.approx(p.lane_width + p.bay_length / 2)
            assert (s.y < y_road) == a.south
            assert s.sangle == (0.0 if a.south else 180.0)
        assert a.edge.startswith(f"n{a.row}_{a.block}_") if a.south else a.edge.endswith(f"n{a.row}_{a.block}")
    assert not any(a.south for a in lay.areas if a.row == 0)
    assert all(a.south for a in lay.areas if a.row == p.aisles - 1)
    assert lot_layout(p) == lay


def test_paper_params():
    assert PAPER_PARAMS.aisles == 4 and PAPER_PARAMS.cross_aisles == 4
    assert PAPER_PARAMS.stop_junctions == ("n1_1",)
    assert 0.7 <= PAPER_PARAMS.occupancy <= 0.8


@pytest.mark.parametrize(("avp", "message"), [
    ([AvpSpec("", 1.0)], "invalid AVP vehicle id ''"),
    ([AvpSpec("bg1", 1.0)], "invalid AVP vehicle id 'bg1'"),
    ([AvpSpec("ego1", -1.0)], "AVP 'ego1': depart = -1.0 must be a finite time >= 0 s"),
    ([AvpSpec("ego1", 1.0), AvpSpec("ego1", 2.0)], "duplicate AVP vehicle ids"),
])
def test_invalid_avp_specs(avp, message, tmp_path):
    with pytest.raises(ConfigError, match=re.escape(message)):
        make_lot(LotParams(), tmp_path, "x", avp=avp)
    assert not list(tmp_path.iterdir())  # rejected before anything is written
