"""The camera study (python -m vizloc_vision.ros.camera_study) and the detector study
(python -m vizloc_vision.ros.mujoco_study) at a tiny size: 2 seeds of 6-image MuJoCo walks, the
detector's rows and the ideal rows of the true poses through both best localizers, by make paper's
runner and claims. Skipped, saying why, where the MuJoCo world cannot render offscreen (no EGL)."""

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
from vizloc_sim.experiments.claims import CAMERA_METHODS
from vizloc_sim.experiments.conditions import CameraWorld
from vizloc_vision.ros import camera_study, mujoco_study

SEEDS, STEPS = (0, 1), 6


def _renders() -> None:
    from vizloc_sim.experiments.camera import renderer_unavailable

    reason = renderer_unavailable()
    if reason is not None:
        pytest.skip(f"the MuJoCo world cannot render here: {reason}")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    _renders()
    base = tmp_path_factory.mktemp("camera_study")
    argv = ["--seeds", "0-1", "--steps", str(STEPS), "--out", str(base / "out"), "--keep", str(base / "bags")]
    assert camera_study.main([*argv, "--workers", "2", "--quiet"]) == 0
    return base


def test_the_ideal_bag_is_the_detector_bag_with_the_true_poses_ideal_rows(study):
    seed0 = study / "bags" / CameraWorld().bag_name("robocup", 0, STEPS)
    rows, ideal = seed0 / "detector", seed0 / "ideal"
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


def test_the_study_gives_make_papers_camera_claims_on_its_runs(study):
    data = json.loads((study / "out" / "camera_study.json").read_text())
    assert data["command"] == "python -m vizloc_vision.ros.camera_study --seeds 0-1 --steps 6"
    assert data["seeds"] == list(SEEDS)
    keys = [c["key"] for c in data["claims"]]
    assert keys == [
        "detector_default",
        "camera_bayes_best",
        "camera_mcl_best",
        "camera_bayes_camera",
        "camera_mcl_camera",
    ]
    for claim in data["claims"]:
        assert claim["verdict"] in ("holds", "partly", "does not hold")
    runs = data["runs"]
    expected = [f"{c}/{m}" for c in camera_study.CONDITIONS for m in CAMERA_METHODS]
    assert sorted(runs) == sorted([*expected, "camera_detector/detector"])
    for key in ("camera_detector/mcl_best", "camera_ideal/bayes_best"):
        assert sorted(runs[key]) == [str(s) for s in SEEDS]
    mcl = next(c for c in data["claims"] if c["key"] == "camera_mcl_best")
    inside = [runs["camera_detector/mcl_best"][str(s)]["inside_after"] for s in SEEDS]
    inside = [v for v in inside if not math.isnan(v)]
    if inside:
        assert f"inside after {float(np.median(inside)):.3f}" in mcl["measured"]
    assert all(runs["camera_detector/detector"][str(s)]["images"] == STEPS for s in SEEDS)
    text = (study / "out" / "camera_study.md").read_text()
    assert "| detector | MCL (best) | 0-1 |" in text and "| ideal | Bayes (best) | 0-1 |" in text
    assert "| default light | 6 | 0-1 | 12 |" in text


@pytest.mark.slow
def test_the_detector_study_scores_each_lighting(capsys):
    _renders()
    argv = [
        "--seeds",
        "0-1",
        "--steps",
        "3",
        "--conditions",
        "default,orange balls",
        "--workers",
        "1",
        "--quiet",
    ]
    assert mujoco_study.main(argv) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split(" (")[0] for line in lines] == ["default", "orange balls"]
    assert all("6 images:" in line and "; goals " in line for line in lines)


def test_the_detector_study_refuses_an_unknown_lighting_in_one_line(capsys):
    assert mujoco_study.main(["--conditions", "moonlight"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: unknown condition 'moonlight'") and "\n" not in err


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
