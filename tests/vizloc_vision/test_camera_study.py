"""The camera study (python -m vizloc_vision.ros.camera_study) at a tiny size: 2 seeds of 6-image
MuJoCo walks, the detector's rows and the ideal rows of the true poses through both best localizers and
evaluate. Skipped, saying why, where the MuJoCo world cannot render offscreen (no EGL)."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco's first import, which reads it
pytest.importorskip("mujoco")

from vizloc_msgs_py import topics
from vizloc_msgs_py.camera import ideal_image
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import read_messages, read_raw
from vizloc_vision.ros import camera_study

SEEDS, STEPS = (0, 1), 6


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from vizloc_sim.worlds.errors import NoRendererError
    from vizloc_sim.worlds.mujoco_world import MujocoWorld

    try:
        MujocoWorld(load_map("robocup")).close()
    except NoRendererError as error:
        pytest.skip(f"the MuJoCo world cannot render here: {error}")
    base = tmp_path_factory.mktemp("camera_study")
    argv = ["--seeds", "0-1", "--steps", str(STEPS), "--out", str(base / "out"), "--keep", str(base / "bags")]
    assert camera_study.main(argv) == 0
    return base


def test_the_ideal_bag_is_the_detector_bag_with_the_true_poses_ideal_rows(study):
    rows, ideal = study / "bags" / "seed0" / "detector", study / "bags" / "seed0" / "ideal"
    camera = contract_of(rows).camera
    assert contract_of(ideal).camera == camera and camera.width == 80
    field = load_map("robocup")
    truth = {
        messages.stamp_to_ns(m.msg.header.stamp): messages.odometry_to_pose(m.msg)
        for m in read_messages(ideal, [topics.GROUND_TRUTH])
    }
    images = list(read_messages(ideal, [topics.CAMERA_IMAGE]))
    assert len(images) == STEPS
    for m in images:
        pose = truth[messages.stamp_to_ns(m.msg.header.stamp)]
        expected = ideal_image(field, (float(pose[0]), float(pose[1]), float(pose[2])), camera)
        np.testing.assert_array_equal(messages.msg_to_image(m.msg), expected)
    assert sum(np.count_nonzero(messages.msg_to_image(m.msg)) > 0 for m in images) >= 1
    odom = [(m.stamp_ns, m.data) for m in read_raw(rows, [topics.ODOM])]
    assert odom and [(m.stamp_ns, m.data) for m in read_raw(ideal, [topics.ODOM])] == odom
    topics_of_ideal = {m.topic for m in read_raw(ideal)}
    assert "/camera/detections_image" not in topics_of_ideal and "/camera/image_raw" in topics_of_ideal


def test_the_table_has_every_input_and_method_with_medians_over_the_seeds(study):
    data = json.loads((study / "out" / "camera_study.json").read_text())
    assert data["command"] == "python -m vizloc_vision.ros.camera_study --seeds 0-1 --steps 6"
    assert sorted(data["runs"]) == [str(s) for s in SEEDS]
    table = data["table"]
    assert [(row["input"], row["method"]) for row in table] == [
        (name, method) for name in camera_study.INPUTS for method in camera_study.METHODS
    ]
    for row in table:
        assert row["seeds"] == len(SEEDS) and 0 <= row["runs within"] <= len(SEEDS)
        per_seed = [data["runs"][str(s)][row["input"]][row["method"]] for s in SEEDS]
        inside = [s["inside_after"] for s in per_seed if s["inside_after"] is not None]
        if inside and all(not math.isnan(v) for v in inside):
            assert row["inside after"] == pytest.approx(float(np.median(inside)))
        assert row["met"]["every run within"] == (row["runs within"] == len(SEEDS))
        assert row["met"]["inside after"] == (row["inside after"] >= 0.90)
        assert all(s["steps"] == STEPS for s in per_seed)
    text = (study / "out" / "camera_study.md").read_text()
    assert "| detector | mcl |" in text and "| ideal | bayes |" in text and "| goal | | <= 5 |" in text


def test_the_ideal_bag_refuses_a_bag_without_ground_truth(tmp_path):
    from vizloc_msgs_py.errors import BagError
    from vizloc_msgs_py.ros.bagio import BagWriter

    bag = tmp_path / "rows"
    with BagWriter(bag) as writer:
        writer.add_topic(topics.CAMERA_IMAGE, "sensor_msgs/msg/Image")
        writer.write(topics.CAMERA_IMAGE, 1, messages.image_to_msg(np.zeros(80, np.uint8), 1))
    with pytest.raises(BagError, match="has no /ground_truth"):
        camera_study.ideal_bag(bag, tmp_path / "ideal")


def test_bad_seeds_are_refused_in_one_line(capsys):
    assert camera_study.main(["--seeds", "a-b"]) == 1
    assert capsys.readouterr().err.strip().count("\n") == 0
