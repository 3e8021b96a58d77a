"""Bag-driven system test: the core over the committed reference bags, no node running."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vizloc_bayes.grid import BayesGrid, BayesParams
from vizloc_bayes.localize_bag import main as localize_bag_main
from vizloc_msgs_py import topics
from vizloc_msgs_py.bagio import bag_metadata, read_messages
from vizloc_msgs_py.conversions import odometry_to_pose, stamp_to_ns
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.offline import load_inputs, localize
from vizloc_sim.evaluation import pose_errors

BAGS = Path(__file__).resolve().parents[2] / "bags"


def truth_of(bag: Path) -> dict[int, np.ndarray]:
    return {
        stamp_to_ns(m.msg.header.stamp): odometry_to_pose(m.msg)
        for m in read_messages(bag, [topics.GROUND_TRUTH])
    }


@pytest.mark.parametrize(("bag", "final_cm", "final_deg"), [("fig2", 10.0, 5.0)])
def test_core_over_reference_bag(bag: str, final_cm: float, final_deg: float) -> None:
    path = BAGS / bag
    if not path.exists():
        pytest.skip(f"{path} not generated")
    field = load_map(bag_metadata(path).get("map", "robocup"))
    odom_stamps, odom_poses, images = load_inputs(path)
    run = localize(BayesGrid(field), odom_stamps, odom_poses, images)
    truth = truth_of(path)
    position, heading = pose_errors(run.poses, np.array([truth[s] for s in run.stamps]))
    assert position[-1] * 100 < final_cm and math.degrees(heading[-1]) < final_deg
    assert np.median(position[-10:]) < 0.10


def test_localize_bag_writes_poses_and_times(tmp_path: Path, capsys) -> None:
    path = BAGS / "fig2"
    if not path.exists():
        pytest.skip(f"{path} not generated")
    out = tmp_path / "out"
    assert localize_bag_main([str(path), "--out", str(out), "-p", "top_k=50", "--quiet"]) == 0
    assert "step median" in capsys.readouterr().out
    topics_seen = {m.topic for m in read_messages(out)}
    assert topics_seen == {"/bayes/pose", "/bayes/particles", "/bayes/metrics"}
    assert float(bag_metadata(out)["median_compute_ms"]) > 0.0
    assert localize_bag_main([str(tmp_path / "missing"), "--out", str(tmp_path / "o2")]) == 1
    assert BayesParams().s == 1.0
