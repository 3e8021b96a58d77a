"""The shared offline driver (localize_bag) on a known-answer case: a dead-reckoning core."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py.bagio import BagWriter, bag_metadata, bag_topics, read_messages
from vizloc_msgs_py.conversions import image_to_msg, msg_to_pose, pose_to_odometry
from vizloc_msgs_py.motion import compose
from vizloc_msgs_py.offline import load_inputs, localize, localize_bag_main

from .dead_reckoning import DeadReckoning, DeadReckoningParams

INCREMENT = np.array([0.1, 0.0, 0.2])


def make_input(path, steps=6, images_first=False):
    pose = np.zeros(3)
    with BagWriter(path) as writer:
        writer.add_topic("/odom", "nav_msgs/msg/Odometry")
        writer.add_topic("/camera/image", "sensor_msgs/msg/Image")
        writer.set_metadata("map", "robocup")
        for i in range(steps):
            stamp = 1_000_000_000 + i * 100_000_000
            if i:
                pose = compose(pose, INCREMENT)
            image = image_to_msg(np.full(80, i, np.uint8), stamp)
            odom = pose_to_odometry(pose, stamp)
            for topic, msg in (
                [("/camera/image", image), ("/odom", odom)]
                if images_first
                else [("/odom", odom), ("/camera/image", image)]
            ):
                writer.write(topic, stamp, msg)
    return path


@pytest.mark.parametrize("images_first", [False, True])
def test_localize_applies_the_odometry_between_images(tmp_path, images_first):
    stamps, poses, images = load_inputs(make_input(tmp_path / "in", images_first=images_first))
    core = DeadReckoning(None, None, DeadReckoningParams())
    run = localize(core, stamps, poses, images)
    expected = np.zeros(3)
    for _ in range(1, 6):
        expected = compose(expected, INCREMENT)
    np.testing.assert_allclose(run.poses[-1], expected, atol=1e-9)
    np.testing.assert_allclose(run.poses, poses, atol=1e-9)
    assert [int(im[0]) for im in core.images] == list(range(6))


def test_localize_bag_writes_stamped_estimates(tmp_path, capsys):
    source = make_input(tmp_path / "in")
    out = tmp_path / "out"
    status = localize_bag_main(
        "dr", DeadReckoningParams, DeadReckoning, [str(source), "--out", str(out), "-p", "start_x=1.5"]
    )
    assert status == 0
    assert "dr: 6 images, step median" in capsys.readouterr().out
    assert set(bag_topics(out)) == {"/dr/pose", "/dr/particles", "/dr/metrics"}
    messages = list(read_messages(out))
    poses = [m for m in messages if m.topic == "/dr/pose"]
    assert [m.stamp_ns for m in poses] == [1_000_000_000 + i * 100_000_000 for i in range(6)]
    first, _ = msg_to_pose(poses[0].msg)
    assert first[0] == pytest.approx(1.5)
    metrics = [m.msg for m in messages if m.topic == "/dr/metrics"]
    keys = {kv.key for kv in metrics[0].values}
    assert keys == {"compute_ms", "images"} and float(metrics[0].values[0].value) >= 0.0
    assert bag_metadata(out)["method"] == "dr"


def test_localize_bag_refuses_missing_topic_with_one_line(tmp_path, capsys):
    path = tmp_path / "in"
    with BagWriter(path) as writer:
        writer.add_topic("/odom", "nav_msgs/msg/Odometry")
    status = localize_bag_main(
        "dr", DeadReckoningParams, DeadReckoning, [str(path), "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err
    assert status == 1 and "has no /camera/image topic" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_localize_bag_refuses_bad_parameter(tmp_path, capsys):
    source = make_input(tmp_path / "in")
    status = localize_bag_main(
        "dr",
        DeadReckoningParams,
        DeadReckoning,
        [str(source), "--out", str(tmp_path / "o"), "-p", "start_x=1000"],
    )
    assert status == 1 and "start_x: must be in" in capsys.readouterr().err
