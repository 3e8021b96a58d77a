"""``localize_bag`` (no rclpy): inputs from a bag, what the node would publish into a new bag."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from tests.robustness.helpers import REFERENCE_BAG, one_line_refusal
from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py.geometry import PoseEstimate, compose, wrap_angle
from vizloc_msgs_py.ros.bagio import BagWriter, bag_metadata, bag_topics, read_messages
from vizloc_msgs_py.ros.localize_bag import load_inputs, localize_bag_main
from vizloc_msgs_py.ros.messages import (
    image_to_msg,
    msg_to_pose,
    odometry_to_pose,
    pose_to_odometry,
    stamp_to_ns,
    tf_to_transforms,
)

INCREMENT = np.array([0.1, 0.0, 0.2])


def make_input(path, steps=6, images_first=False, bad_images=0):
    pose = np.zeros(3)
    with BagWriter(path) as writer:
        writer.add_topic("/odom", "nav_msgs/msg/Odometry")
        writer.add_topic("/camera/image", "sensor_msgs/msg/Image")
        writer.set_metadata("map", "robocup")
        for i in range(steps):
            stamp = 1_000_000_000 + i * 100_000_000
            if i:
                pose = compose(pose, INCREMENT)
            image = image_to_msg(np.full(80, i % 7, np.uint8), stamp)
            if i < bad_images:
                image.encoding = "rgb8"
            odom = pose_to_odometry(pose, stamp)
            pairs = [("/camera/image", image), ("/odom", odom)]
            for topic, msg in pairs if images_first else pairs[::-1]:
                writer.write(topic, stamp, msg)
    return path


@pytest.mark.parametrize("images_first", [False, True])
def test_inputs_come_out_in_stamp_order(tmp_path, images_first):
    inputs = load_inputs(make_input(tmp_path / "in", images_first=images_first))
    assert list(inputs.odom_stamps) == [s for s, _ in inputs.images]
    assert [int(image[0]) for _, image in inputs.images] == list(range(6))
    np.testing.assert_allclose(inputs.odom_poses[1], INCREMENT)


def test_localize_bag_writes_stamped_estimates(tmp_path, capsys):
    source = make_input(tmp_path / "in")
    out = tmp_path / "out"
    status = localize_bag_main(
        "dr", DeadReckoningParams, DeadReckoning, [str(source), "--out", str(out), "-p", "start_x=1.5"]
    )
    assert status == 0
    assert "dr: 6 images, step median" in capsys.readouterr().out
    assert set(bag_topics(out)) == {"/dr/pose", "/tf", "/dr/particles", "/dr/metrics"}
    messages = list(read_messages(out))
    poses = [m for m in messages if m.topic == "/dr/pose"]
    assert [m.stamp_ns for m in poses] == [1_000_000_000 + i * 100_000_000 for i in range(6)]
    first, _ = msg_to_pose(poses[0].msg)
    assert first[0] == pytest.approx(1.5)
    last, _ = msg_to_pose(poses[-1].msg)
    assert last[0] > 1.5  # the odometry moved it
    metrics = [m.msg for m in messages if m.topic == "/dr/metrics"]
    keys = {kv.key for kv in metrics[0].values}
    assert keys == {"compute_ms", "images"} and float(metrics[0].values[0].value) >= 0.0
    assert bag_metadata(out)["method"] == "dr"


def test_localize_bag_namespace_prefixes_every_topic(tmp_path):
    source = make_input(tmp_path / "in")
    out = tmp_path / "out"
    argv = [str(source), "--out", str(out), "--namespace", "paper", "--quiet"]
    assert localize_bag_main("dr", DeadReckoningParams, DeadReckoning, argv) == 0
    # /tf stays absolute, as tf2's broadcasters publish it
    assert set(bag_topics(out)) == {"/paper/dr/pose", "/tf", "/paper/dr/particles", "/paper/dr/metrics"}


def test_many_bad_images_give_one_summary_line(tmp_path, capsys):
    source = make_input(tmp_path / "in", steps=20, bad_images=15)
    status = localize_bag_main(
        "dr", DeadReckoningParams, DeadReckoning, [str(source), "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err
    assert status == 0
    (line,) = [line for line in err.splitlines() if line.startswith("warning:")]
    assert "15 x bad /camera/image" in line and "mono8" in line and "first at stamp 1000000000 ns" in line


def test_a_bag_of_only_bad_images_is_one_line_error(tmp_path, capsys):
    source = make_input(tmp_path / "in", steps=20, bad_images=20)
    status = localize_bag_main(
        "dr", DeadReckoningParams, DeadReckoning, [str(source), "--out", str(tmp_path / "o")]
    )
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1
    assert "no valid /camera/image messages (20 skipped" in err and "mono8" in err
    assert not (tmp_path / "o").exists()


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


@pytest.mark.parametrize("option", [["-p", "map:=large"], ["-p", "map=large"], ["--map", "large"]])
def test_the_map_is_chosen_by_map_or_by_a_map_parameter(tmp_path, option):
    source = make_input(tmp_path / "in")  # recorded on robocup
    argv = [str(source), "--out", str(tmp_path / "o"), "--quiet", *option]
    assert localize_bag_main("dr", DeadReckoningParams, DeadReckoning, argv) == 0
    assert bag_metadata(tmp_path / "o")["map"] == "large"


@pytest.mark.parametrize(
    ("option", "words"),
    [
        (["-p", "camera.L=3.0"], ("-p camera.L", "the camera is the input bag's")),
        (["-p", "map=large", "--map", "robocup_few"], ("two maps given", "large", "robocup_few")),
    ],
)
def test_a_camera_parameter_or_two_maps_are_refused_in_one_line(tmp_path, capsys, option, words):
    source = make_input(tmp_path / "in")
    argv = [str(source), "--out", str(tmp_path / "o"), *option]
    one_line_refusal(
        lambda a: localize_bag_main("dr", DeadReckoningParams, DeadReckoning, a), argv, capsys, *words
    )
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_localize_bag_refuses_a_negative_max_odom_jump(tmp_path, capsys, method):
    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    argv = [str(REFERENCE_BAG), "--out", str(tmp_path / "o"), "-p", "max_odom_jump=-1", "--quiet"]
    one_line_refusal(main, argv, capsys, "max_odom_jump")


def _transforms_and_poses(out, pose_topic):
    """The ``/tf`` transforms (log stamp, header stamp, parent, child, (x, y, theta), quaternion norm)
    and the poses ``{stamp: (3,)}`` of an output bag."""
    transforms, poses = [], {}
    for m in read_messages(out, ["/tf", pose_topic]):
        if m.topic == "/tf":
            (transform,) = m.msg.transforms
            q = transform.transform.rotation
            norm = float(np.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2))
            ((stamp, parent, child, planar),) = tf_to_transforms(m.msg)
            transforms.append((m.stamp_ns, stamp, parent, child, planar, norm))
        else:
            poses[stamp_to_ns(m.msg.header.stamp)] = msg_to_pose(m.msg)[0]
    return transforms, poses


def test_map_to_odom_of_each_image_composed_with_its_odometry_gives_the_pose(tmp_path):
    """The best MCL over the reference bag: ``map -> odom`` (future-dated by transform_tolerance, 1 s)
    times the input's odometry at each image is the published pose to 1 mm, 1 mrad."""
    main = importlib.import_module("vizloc_mcl.localize_bag").main
    out = tmp_path / "out"
    assert main([str(REFERENCE_BAG), "--out", str(out), "--quiet", "-p", "n_samples=500"]) == 0
    odometry = {
        stamp_to_ns(m.msg.header.stamp): odometry_to_pose(m.msg)
        for m in read_messages(REFERENCE_BAG, ["/odom"])
    }
    transforms, poses = _transforms_and_poses(out, "/mcl/pose")
    assert len(transforms) == len(poses) > 10
    offsets = set()
    for log_stamp, stamp, parent, child, planar, norm in transforms:
        assert (parent, child) == ("map", "odom") and abs(norm - 1.0) < 1e-9
        offsets.add(stamp - log_stamp)
        expected = poses[log_stamp]
        got = compose(planar, odometry[log_stamp])
        assert np.hypot(*(got[:2] - expected[:2])) < 1e-3
        assert abs(wrap_angle(got[2] - expected[2])) < 1e-3
    assert offsets == {1_000_000_000}
    distinct = {tuple(np.round(t[4], 3)) for t in transforms}
    assert len(distinct) > len(transforms) // 2, "the transform follows the estimate, it is not constant"


def test_the_transform_uses_the_odometry_interpolated_at_the_image(tmp_path):
    """Odometry at 50 Hz, images at 30 Hz 7 ms after it: each transform is made with the odometry
    interpolated at the image's stamp (the pose the driver stepped with), stamped as the image with
    ``transform_tolerance:=0``, frames as set."""
    source = tmp_path / "in"
    velocity = np.array([0.4, 0.1, 0.9])  # m/s, m/s, rad/s in the odometry frame: a straight-line motion
    with BagWriter(source) as writer:
        writer.add_topic("/odom", "nav_msgs/msg/Odometry")
        writer.add_topic("/camera/image", "sensor_msgs/msg/Image")
        writer.set_metadata("map", "robocup")
        for i in range(50):
            stamp = 1_000_000_000 + i * 20_000_000
            pose = velocity * 1e-9 * (stamp - 1_000_000_000)
            pose[2] = wrap_angle(pose[2])
            writer.write("/odom", stamp, pose_to_odometry(pose, stamp))
        for i in range(25):
            stamp = 1_007_000_000 + i * 33_333_333
            writer.write("/camera/image", stamp, image_to_msg(np.zeros(80, np.uint8), stamp))
    out = tmp_path / "out"
    argv = [
        str(source),
        "--out",
        str(out),
        "--quiet",
        "-p",
        "transform_tolerance=0",
        "-p",
        "odom_frame_id=wheels",
    ]
    assert localize_bag_main("dr", DeadReckoningParams, DeadReckoning, argv) == 0
    transforms, poses = _transforms_and_poses(out, "/dr/pose")
    assert len(transforms) == 25
    for log_stamp, stamp, parent, child, planar, _ in transforms:
        assert stamp == log_stamp and (parent, child) == ("map", "wheels")
        truth = velocity * 1e-9 * (stamp - 1_000_000_000)
        got = compose(planar, truth)
        assert np.hypot(*(got[:2] - poses[stamp][:2])) < 1e-9
        assert abs(wrap_angle(got[2] - poses[stamp][2])) < 1e-9


class NotFinite(DeadReckoning):
    """Dead reckoning whose estimate is NaN from the fourth image on."""

    def estimate(self) -> PoseEstimate:
        estimate = super().estimate()
        if len(self.images) >= 4:
            return PoseEstimate(np.full(3, np.nan), estimate.cov)
        return estimate


def test_a_non_finite_estimate_gives_no_transform_and_one_summary_line(tmp_path, capsys):
    source = make_input(tmp_path / "in", steps=8)
    out = tmp_path / "out"
    assert localize_bag_main("dr", DeadReckoningParams, NotFinite, [str(source), "--out", str(out)]) == 0
    transforms, _ = _transforms_and_poses(out, "/no/pose")  # the NaN poses do not decode
    assert len(transforms) == 3
    assert all(np.all(np.isfinite(t[4])) for t in transforms)
    (line,) = [line for line in capsys.readouterr().err.splitlines() if "tf_not_finite" in line]
    assert "5 x tf_not_finite" in line and "first at stamp 1300000000 ns" in line


def test_tf_broadcast_false_writes_no_transform(tmp_path):
    source = make_input(tmp_path / "in")
    out = tmp_path / "out"
    argv = [str(source), "--out", str(out), "--quiet", "-p", "tf_broadcast=false"]
    assert localize_bag_main("dr", DeadReckoningParams, DeadReckoning, argv) == 0
    assert "/tf" not in bag_topics(out)
