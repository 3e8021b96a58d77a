"""Bad map files: each refused with one line naming the file, the key and the problem, by the loader and the CLIs."""

from __future__ import annotations

import pytest

from tests.robustness.helpers import REFERENCE_BAG, one_line_refusal
from tests.vizloc_msgs_py.test_map_model import refusal, write
from vizloc_sim.tools import make_bag


def test_missing_key(tmp_path):
    assert "beacons: missing key" in refusal(tmp_path, lambda d: d.pop("beacons"))


def test_wrong_type(tmp_path):
    assert (
        "size" in (m := refusal(tmp_path, lambda d: d.update(size=["wide", 1]))) and "expected a number" in m
    )


@pytest.mark.parametrize("size", [[0, 1], [2, -1]])
def test_non_positive_size(tmp_path, size):
    assert "must be positive" in refusal(tmp_path, lambda d: d.update(size=size))


def test_duplicate_beacon_ids(tmp_path):
    assert "duplicate beacon id 1" in refusal(tmp_path, lambda d: d["beacons"][1].update(id=1))


def test_unknown_colour(tmp_path):
    assert "unknown colour 'mauve'" in refusal(tmp_path, lambda d: d["beacons"][0].update(colour="mauve"))


def test_colour_id_zero(tmp_path):
    message = refusal(tmp_path, lambda d: d["colours"]["pink"].update(id=0))
    assert "colours.pink.id" in message and "reserved" in message


def test_beacon_outside_extent(tmp_path):
    message = refusal(tmp_path, lambda d: d["beacons"][1].update(position=[2.5, 0.5]))
    assert "beacons[1].position" in message and "outside the extent" in message


def test_empty_file(tmp_path):
    assert "empty map file" in refusal(tmp_path, text="")


def test_yaml_that_does_not_parse(tmp_path):
    assert "YAML does not parse" in refusal(tmp_path, text="size: [1, 2\nbeacons: {")


def test_make_bag_refuses_a_bad_map_in_one_line(tmp_path, capsys):
    bad = write(tmp_path, None, text="size: [1, 2\n")
    one_line_refusal(make_bag.main, [str(tmp_path / "out"), "--map", str(bad)], capsys, str(bad), "YAML")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_localize_bag_refuses_a_bad_map_in_one_line(tmp_path, capsys, method):
    import importlib

    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    bad = write(tmp_path, None, text="")
    argv = [str(REFERENCE_BAG), "--out", str(tmp_path / "out"), "--map", str(bad), "--quiet"]
    one_line_refusal(main, argv, capsys, str(bad), "empty map file")
    assert not (tmp_path / "out").exists()
