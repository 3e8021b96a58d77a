"""Bad bags into every CLI that reads one: non-zero exit, one line naming the bag and the problem."""

from __future__ import annotations

import importlib

import pytest

from tests.robustness.helpers import one_line_refusal
from vizloc_msgs_py.errors import BagError
from vizloc_msgs_py.ros.bagio import read_messages
from vizloc_sim.evaluation import cli as evaluate
from vizloc_sim.ros import bag_player_node as bag_player
from vizloc_sim.ros import record_node as record

#: bag -> words the refusal must hold
CASES = {
    "empty": "topic",
    "declared": "no",
    "unrelated": "topic",
    "truncated": "cannot open bag",
    "corrupted": "corrupted",
    "notabag": "not a rosbag2 directory",
}


def _localize_bag(method: str):
    return importlib.import_module(f"vizloc_{method}.localize_bag").main


@pytest.mark.parametrize("bag", sorted(CASES))
@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_localize_bag_refuses(bad_bags, tmp_path, capsys, method, bag):
    out = tmp_path / "out"
    argv = [str(bad_bags[bag]), "--out", str(out), "--quiet"]
    one_line_refusal(_localize_bag(method), argv, capsys, str(bad_bags[bag]), CASES[bag])
    assert not out.exists(), "no output bag for a refused input"


@pytest.mark.parametrize("bag", sorted(CASES))
def test_evaluate_refuses(bad_bags, tmp_path, capsys, bag):
    argv = [str(bad_bags[bag]), "--out", str(tmp_path / "report"), "--no-figures"]
    one_line_refusal(evaluate.main, argv, capsys, str(bad_bags[bag]))


@pytest.mark.parametrize("bag", sorted(set(CASES) - {"unrelated"}))  # it plays any topic it is given
def test_bag_player_refuses(bad_bags, capsys, bag):
    one_line_refusal(bag_player.main, [str(bad_bags[bag])], capsys, str(bad_bags[bag]))


def test_bag_player_refuses_a_topic_the_bag_lacks(bad_bags, capsys):
    one_line_refusal(
        bag_player.main, [str(bad_bags["unrelated"]), "--topics", "/odom"], capsys, "/odom", "no topic"
    )


def test_record_refuses_an_existing_directory_that_is_not_a_bag(bad_bags, capsys):
    one_line_refusal(
        record.main,
        [str(bad_bags["notabag"]), "/odom", "--overwrite"],
        capsys,
        str(bad_bags["notabag"]),
        "not a bag",
    )
    assert (bad_bags["notabag"] / "notes.txt").exists(), "record must not delete what is not a bag"


def test_record_refuses_a_missing_parent_directory(tmp_path, capsys):
    out = tmp_path / "no" / "such" / "bag"
    one_line_refusal(record.main, [str(out), "/odom"], capsys, str(out), "parent directory")


@pytest.mark.parametrize("bag", ["truncated", "corrupted"])
def test_reader_names_the_bag_and_points_at_recover(bad_bags, bag):
    with pytest.raises(BagError, match="recover") as info:
        list(read_messages(bad_bags[bag]))
    assert str(bad_bags[bag]) in str(info.value) and "\n" not in str(info.value)
