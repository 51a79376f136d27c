"""V2IMessage (no SUMO): JSON round trip, plain-data content, validation of bad messages."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from avp_sumo.errors import ScenarioError
from avp_sumo.infrastructure.v2i import Bay, V2IMessage, Waypoint, heading_difference


def _msg(**over) -> V2IMessage:
    wps = (Waypoint(0, 0.0, -1.6, 0.0), Waypoint(1, 12.5, -1.6, 0.0, perimeter=True),
           Waypoint(2, 32.2, -1.6, 0.0, stop=True, perimeter=True), Waypoint(3, 47.8, 1.6, math.pi / 2))
    kw = dict(vehicle_id="ego", lane_width=3.2, bay_width=2.5, bay_length=5.0, waypoints=wps, four_way=(2, 3),
              bays=(Bay("pa_a:3", 12.5, -5.7, -math.pi / 2, 2.5, 5.0, 1),), drop_off_node=0)
    kw.update(over)
    return V2IMessage(**kw)


def _plain(obj) -> bool:
    if isinstance(obj, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in obj.items())
    if isinstance(obj, list):
        return all(_plain(v) for v in obj)
    return isinstance(obj, (str, int, float, bool)) or obj is None


def test_json_round_trip_is_exact():
    m = _msg()
    text = m.to_json()
    back = V2IMessage.from_json(text)
    assert back == m
    assert V2IMessage.from_dict(json.loads(json.dumps(m.to_dict()))) == m
    assert back.waypoints[2].stop and back.waypoints[1].perimeter and not back.waypoints[0].stop
    assert back.four_way == (2, 3) and isinstance(back.four_way, tuple)
    assert V2IMessage.from_json(m.to_json(indent=None)) == m


def test_dict_is_plain_json_data():
    d = _msg().to_dict()
    assert _plain(d)
    assert set(d) >= {"vehicle_id", "lane_width", "bay_width", "bay_length", "waypoints", "four_way", "bays",
                      "drop_off_node"}
    assert d["waypoints"][2] == {**d["waypoints"][2], "id": 2, "stop": True, "perimeter": True}
    json.dumps(d, allow_nan=False)  # strict JSON: no NaN / inf


def test_message_is_frozen_and_accessors_work():
    m = _msg()
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.lane_width = 3.5  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.waypoints[0].x = 1.0  # type: ignore[misc]
    assert m.drop_off == m.waypoints[0].pose
    assert m.bay("pa_a:3").access_node == 1
    with pytest.raises(KeyError):
        m.bay("pa_a:4")


@pytest.mark.parametrize(("over", "match"), [
    (dict(waypoints=(Waypoint(0, 0, 0, 0), Waypoint(2, 1, 0, 0))), "index 1 has id 2"),
    (dict(bays=(Bay("pa_a:3", 0, 0, 0, 2.5, 5, 9),)), "pa_a:3 names unknown access node 9"),
    (dict(drop_off_node=7), "drop-off node 7"),
    (dict(bays=()), "no assigned bay"),
    (dict(four_way=(1, 4)), "unknown waypoint 4"),
    (dict(lane_width=0.0), "lane_width"),
    (dict(bay_length=math.nan), "bay_length"),
    (dict(waypoints=(Waypoint(0, math.inf, 0, 0), Waypoint(1, 0, 0, 0))), "waypoint 0"),
    (dict(bays=(Bay("pa_a:3", 0, 0, 0, 2.5, 5, 1), Bay("pa_a:3", 0, 0, 0, 2.5, 5, 1))), "listed twice"),
    (dict(bays=(Bay("pa_a:3", 0, 0, 0, -2.5, 5, 1),)), "pa_a:3"),
])
def test_invalid_messages_are_rejected(over, match):
    if "waypoints" in over and "four_way" not in over:
        over = {**over, "four_way": (), "bays": over.get("bays", (Bay("b:0", 0, 0, 0, 2.5, 5, 0),))}
    with pytest.raises(ScenarioError, match=match):
        _msg(**over)


def _mutated(path: list, value) -> dict:
    d = _msg().to_dict()
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


@pytest.mark.parametrize(("path", "value", "match"), [
    (["waypoints"], KeyError, "waypoints"),
    (["vehicle_id"], KeyError, "vehicle_id"),
    (["lane_width"], "wide", "could not convert|lane_width"),
    (["waypoints", 0, "x"], "1.0", "waypoint x must be a number"),
    (["waypoints", 0, "stop"], "yes", "waypoint stop must be true or false"),
    (["waypoints", 0, "colour"], "red", "colour"),
    (["waypoints", 1, "id"], 1.5, "waypoint id must be an integer"),
    (["bays", 0, "access_node"], "1", "access_node must be an integer"),
    (["bays", 0, "id"], 3, "bay id must be a string"),
    (["bays", 0, "width"], None, "bay width must be a number"),
    (["four_way", 0], True, "four_way must be an integer"),
    (["bays"], [1, 2], "malformed V2I message"),
    (["four_way", 0], 99, "unknown waypoint 99"),
])
def test_malformed_dicts_raise_scenario_error(path, value, match):
    with pytest.raises(ScenarioError, match=match) as info:
        V2IMessage.from_dict(_mutated(path, value))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("text", ["", "{", "[1, 2]", "null", '{"vehicle_id": "x"}'])
def test_malformed_json_raises_scenario_error(text):
    with pytest.raises(ScenarioError, match="V2I message"):
        V2IMessage.from_json(text)


def test_heading_difference_wraps():
    assert heading_difference(0.0, math.pi / 2) == pytest.approx(math.pi / 2)
    assert heading_difference(math.pi - 0.1, -math.pi + 0.1) == pytest.approx(0.2)
    assert heading_difference(-math.pi + 0.1, math.pi - 0.1) == pytest.approx(-0.2)
    assert -math.pi <= heading_difference(0.0, math.pi) < math.pi
