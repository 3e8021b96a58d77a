"""The optional physical beacon shape of a map file: ``beacon_radius`` / ``beacon_height`` per map,
``radius`` / ``height`` per beacon, positive numbers, refused in one line otherwise."""

from __future__ import annotations

import copy

import pytest
import yaml

from vizloc_msgs_py import MapError, load_map, maps_dir
from vizloc_msgs_py.map_model import BEACON_HEIGHT, BEACON_RADIUS

GOOD = {
    "name": "tiny",
    "size": [2.0, 1.0],
    "colours": {"pink": {"id": 1, "rgb": [255, 0, 128]}},
    "beacons": [
        {"id": 1, "position": [0, 0], "colour": "pink"},
        {"id": 2, "position": [2, 1], "colour": "pink"},
    ],
}


def load(tmp_path, mutate=None):
    data = copy.deepcopy(GOOD)
    if mutate:
        mutate(data)
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_map(path)


def test_defaults_are_5_cm_by_30_cm(tmp_path):
    field = load(tmp_path)
    assert (BEACON_RADIUS, BEACON_HEIGHT) == (0.05, 0.30)
    assert [(b.radius, b.height) for b in field.beacons] == [(0.05, 0.30), (0.05, 0.30)]


def test_every_shipped_map_has_the_default_shape():
    for path in sorted(maps_dir().glob("*.yaml")):
        field = load_map(path)
        assert {(b.radius, b.height) for b in field.beacons} == {(BEACON_RADIUS, BEACON_HEIGHT)}, path


def test_per_map_shape(tmp_path):
    field = load(tmp_path, lambda d: d.update(beacon_radius=0.04, beacon_height=0.5))
    assert [(b.radius, b.height) for b in field.beacons] == [(0.04, 0.5), (0.04, 0.5)]


def test_per_beacon_shape_overrides_the_map(tmp_path):
    def mutate(d):
        d["beacon_height"] = 0.5
        d["beacons"][1].update(radius=0.1, height=0.2)

    field = load(tmp_path, mutate)
    assert [(b.radius, b.height) for b in field.beacons] == [(0.05, 0.5), (0.1, 0.2)]


@pytest.mark.parametrize(
    ("where", "value", "expected"),
    [
        ("beacon_radius", 0, "beacon_radius: must be positive, got 0"),
        ("beacon_height", -0.3, "beacon_height: must be positive, got -0.3"),
        ("beacon_radius", "wide", "beacon_radius: expected a number, got 'wide'"),
        ("radius", 0.0, "beacons[1].radius: must be positive, got 0"),
        ("height", float("inf"), "beacons[1].height: expected a finite number, got inf"),
        ("height", True, "beacons[1].height: expected a number, got True"),
    ],
)
def test_bad_shape_refused_in_one_line(tmp_path, where, value, expected):
    def mutate(d):
        if where.startswith("beacon_"):
            d[where] = value
        else:
            d["beacons"][1][where] = value

    with pytest.raises(MapError) as info:
        load(tmp_path, mutate)
    message = str(info.value)
    assert "\n" not in message and message.endswith(expected), message
    assert str(tmp_path / "map.yaml") in message
