"""The map loader refuses each kind of bad map with one line naming the file, the key and the problem."""

from __future__ import annotations

import copy

import pytest
import yaml

from vizloc_msgs_py import MapError, load_map, maps_dir

GOOD = {
    "name": "tiny",
    "size": [2.0, 1.0],
    "colours": {"pink": {"id": 1, "rgb": [255, 0, 128]}, "blue": {"id": 2, "rgb": [0, 0, 255]}},
    "lines": [
        {"type": "segment", "from": [0, 0], "to": [2, 0]},
        {"type": "circle", "centre": [1, 0.5], "radius": 0.2},
    ],
    "beacons": [
        {"id": 1, "position": [0, 0], "colour": "pink"},
        {"id": 2, "position": [2, 1], "colour": "blue"},
    ],
}


def write(tmp_path, data, text=None):
    path = tmp_path / "map.yaml"
    path.write_text(text if text is not None else yaml.safe_dump(data))
    return path


def refusal(tmp_path, mutate=None, text=None) -> str:
    data = copy.deepcopy(GOOD)
    if mutate:
        mutate(data)
    with pytest.raises(MapError) as info:
        load_map(write(tmp_path, data, text))
    message = str(info.value)
    assert "\n" not in message
    assert str(tmp_path / "map.yaml") in message
    return message


def test_good_map_loads(tmp_path):
    field = load_map(write(tmp_path, GOOD))
    assert field.width == 2.0 and len(field.beacons) == 2 and len(field.lines) == 2
    assert list(field.beacon_colour_ids) == [1, 2]


def test_missing_key(tmp_path):
    assert "beacons: missing key" in refusal(tmp_path, lambda d: d.pop("beacons"))


def test_missing_nested_key(tmp_path):
    assert "beacons[1].position: missing key" in refusal(tmp_path, lambda d: d["beacons"][1].pop("position"))


@pytest.mark.parametrize("size", [[0, 1], [2, -1]])
def test_non_positive_size(tmp_path, size):
    assert "must be positive" in refusal(tmp_path, lambda d: d.update(size=size))


def test_wrong_type(tmp_path):
    assert "expected a number" in refusal(tmp_path, lambda d: d.update(size=["wide", 1]))


def test_duplicate_beacon_ids(tmp_path):
    message = refusal(tmp_path, lambda d: d["beacons"][1].update(id=1))
    assert "beacons[1].id" in message and "duplicate beacon id 1" in message


def test_unknown_colour(tmp_path):
    message = refusal(tmp_path, lambda d: d["beacons"][0].update(colour="mauve"))
    assert "beacons[0].colour" in message and "unknown colour 'mauve'" in message


def test_colour_id_zero(tmp_path):
    message = refusal(tmp_path, lambda d: d["colours"]["pink"].update(id=0))
    assert "colours.pink.id" in message and "reserved" in message


def test_colour_id_above_255(tmp_path):
    assert "1-255" in refusal(tmp_path, lambda d: d["colours"]["pink"].update(id=256))


def test_duplicate_colour_id(tmp_path):
    assert "duplicate colour id" in refusal(tmp_path, lambda d: d["colours"]["blue"].update(id=1))


def test_beacon_outside_extent(tmp_path):
    message = refusal(tmp_path, lambda d: d["beacons"][1].update(position=[2.5, 0.5]))
    assert "beacons[1].position" in message and "outside the extent" in message


def test_empty_file(tmp_path):
    assert "empty map file" in refusal(tmp_path, text="")


def test_yaml_that_does_not_parse(tmp_path):
    assert "YAML does not parse" in refusal(tmp_path, text="size: [1, 2\nbeacons: {")


def test_unknown_line_type(tmp_path):
    assert "unknown line type" in refusal(tmp_path, lambda d: d["lines"].append({"type": "spline"}))


def test_missing_file(tmp_path):
    with pytest.raises(MapError, match="cannot read map file"):
        load_map(tmp_path / "absent.yaml")


def test_shipped_maps_by_name():
    assert {p.stem for p in maps_dir().glob("*.yaml")} >= {
        "robocup",
        "robocup_symmetric",
        "robocup_few",
        "large",
        "spl",
    }
    assert load_map("robocup").name == "robocup"
