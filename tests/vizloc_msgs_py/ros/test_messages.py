"""numpy <-> message round trips through rosbags, the bytes ROS 2 itself reads, and refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from vizloc_msgs_py import ImageError, MessageError, load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.messages import (
    belief_to_grid,
    clock_msg,
    decode_pose_array,
    deserialize,
    encode_belief_grid,
    encode_pose,
    encode_pose_array,
    encode_status,
    grid_to_belief,
    image_to_color_msg,
    image_to_msg,
    map_to_markers,
    metrics_to_status,
    msg_to_image,
    msg_to_pose,
    ns_to_stamp,
    odometry_to_pose,
    pose_array_to_poses,
    pose_to_msg,
    pose_to_odometry,
    poses_to_pose_array,
    serialize,
    stamp_to_ns,
    status_to_metrics,
    yaw_to_quaternion,
)
from vizloc_msgs_py.ros.node import message_class


def test_stamp_round_trip():
    for ns in (0, 1, 999_999_999, 1_000_000_000, 1_734_000_000_123_456_789):
        assert stamp_to_ns(ns_to_stamp(ns)) == ns


def test_image_round_trip_and_layout():
    image = (np.arange(80) % 7).astype(np.uint8)
    msg = image_to_msg(image, 5)
    assert (msg.height, msg.width, msg.encoding, msg.step) == (1, 80, "mono8", 80)
    np.testing.assert_array_equal(msg_to_image(msg), image)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"width": 79}, "1 x 80"),
        ({"height": 2}, "1 x 80"),
        ({"encoding": "rgb8"}, "mono8"),
        ({"data": b""}, "bytes"),
    ],
)
def test_image_refusals(change, words):
    msg = image_to_msg(np.zeros(80, np.uint8), 0)
    for key, value in change.items():
        setattr(msg, key, value)
    with pytest.raises(ImageError, match=words):
        msg_to_image(msg)


def test_colour_image_uses_beacon_rgb():
    field = load_map("robocup")
    image = np.zeros(80, np.uint8)
    image[3] = field.beacons[0].colour.id
    msg = image_to_color_msg(image, field, 0)
    rgb = np.frombuffer(bytes(msg.data), np.uint8).reshape(80, 3)
    assert tuple(rgb[3]) == field.beacons[0].colour.rgb and not rgb[4].any()


def test_pose_with_covariance_round_trip_rep103():
    pose = np.array([1.2, -0.4, 3.0])
    cov = np.array([[0.04, 0.01, 0.002], [0.01, 0.09, 0.003], [0.002, 0.003, 0.25]])
    msg = pose_to_msg(pose, cov, 42)
    full = np.array(msg.pose.covariance).reshape(6, 6)
    assert full[5, 5] == 0.25 and full[0, 1] == 0.01 and full[2, 2] == 0.0
    back, back_cov = msg_to_pose(msg)
    np.testing.assert_allclose(back, pose)
    np.testing.assert_allclose(back_cov, cov)
    assert msg.header.frame_id == "map"


def test_pose_array_round_trip_across_the_seam():
    poses = np.array([[0.0, 0.0, math.pi - 1e-3], [1.0, 2.0, -math.pi + 1e-3], [2.0, 1.0, 0.5]])
    np.testing.assert_allclose(pose_array_to_poses(poses_to_pose_array(poses, 0)), poses, atol=1e-9)


def test_odometry_round_trip():
    msg = pose_to_odometry(np.array([0.5, 0.25, -1.0]), 7)
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    np.testing.assert_allclose(odometry_to_pose(msg), [0.5, 0.25, -1.0])


def test_nan_and_non_unit_quaternions_refused():
    msg = pose_to_odometry(np.array([0.0, 0.0, 0.0]), 0)
    msg.pose.pose.position.x = float("nan")
    with pytest.raises(MessageError, match="NaN"):
        odometry_to_pose(msg)
    msg = pose_to_odometry(np.array([0.0, 0.0, 0.0]), 0)
    msg.pose.pose.orientation.w = 2.0
    with pytest.raises(MessageError, match="unit"):
        odometry_to_pose(msg)


def test_yaw_quaternion_is_unit():
    q = yaw_to_quaternion(1.0)
    assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0)


def test_markers_hold_lines_and_one_cylinder_per_beacon():
    field = load_map("robocup")
    markers = map_to_markers(field).markers
    assert markers[0].type == markers[0].LINE_LIST and len(markers[0].points) % 2 == 0
    beacons = markers[1:]
    assert len(beacons) == len(field.beacons)
    assert {m.id for m in beacons} == {b.id for b in field.beacons}


def test_belief_grid_is_row_major_x_fastest():
    prob = np.zeros((4, 3))
    prob[3, 1] = 0.8  # x = 3, y = 1
    prob[0, 0] = 0.4
    grid = belief_to_grid(prob, 0.05, 0)
    assert (grid.info.width, grid.info.height) == (4, 3)
    data = np.array(grid.data)
    assert data[1 * 4 + 3] == 100 and data[0] == 50 and data.sum() == 150


def test_belief_grid_round_trip():
    prob = np.random.default_rng(0).random((6, 5))
    back, resolution = grid_to_belief(belief_to_grid(prob, 0.05, 0))
    np.testing.assert_allclose(back, np.round(100 * prob / prob.max()) / 100)
    assert resolution == pytest.approx(0.05)


def test_status_round_trip_skips_text():
    status = metrics_to_status("mcl", 1.25, {"ess": 12.5, "likely": 3.0})
    assert status.name == "mcl"
    assert status_to_metrics(status) == {"compute_ms": 1.25, "ess": 12.5, "likely": 3.0}
    status.values[1].value = "n/a"
    assert "ess" not in status_to_metrics(status)


@pytest.mark.parametrize(
    "method, metrics",
    [
        ("mcl", {}),
        ("bayes", {"ess": 12.5}),
        ("ab", {"likely": 3.0, "n": 1e-300, "nan": float("nan")}),
        ("", {"x": -0.1}),
        ("abcd", {"a": 1.0, "ab": 2.5, "abc": -1e-5, "abcd": 12345.678, "é": 0.0}),  # every length mod 4
    ],
)
def test_status_bytes_straight_from_the_figures_are_the_type_stores(method, metrics):
    data = encode_status(method, 1.23456, metrics)
    assert data == serialize(metrics_to_status(method, 1.23456, metrics))
    back = status_to_metrics(deserialize(data, "diagnostic_msgs/msg/DiagnosticStatus"))
    assert back["compute_ms"] == 1.2346 and back.keys() == {"compute_ms", *metrics}


@pytest.mark.parametrize("count", [0, 1, 7, 500])
@pytest.mark.parametrize("frame", ["map", "ab", "abc", ""])
def test_pose_array_bytes_straight_from_the_array_are_the_type_stores(count, frame):
    poses = np.random.default_rng(count).uniform(-3.0, 3.0, (count, 3))
    data = encode_pose_array(poses, 1_500_000_007, frame)
    assert data == serialize(poses_to_pose_array(poses, 1_500_000_007, frame))
    stamp, back = decode_pose_array(data)
    assert stamp == 1_500_000_007
    np.testing.assert_allclose(back[:, :2], poses[:, :2])
    np.testing.assert_allclose(np.cos(back[:, 2] - poses[:, 2]), 1.0)


@pytest.mark.parametrize("frame", ["map", "ab", "abc", ""])
@pytest.mark.parametrize("stamp", [0, 1_500_000_007, 2**40 + 3])
def test_pose_and_belief_bytes_straight_from_the_arrays_are_the_type_stores(frame, stamp):
    rng = np.random.default_rng(stamp % 1000)
    pose = rng.uniform(-3.0, 3.0, 3)
    a = rng.normal(size=(3, 3))
    cov = a @ a.T
    assert encode_pose(pose, cov, stamp, frame) == serialize(pose_to_msg(pose, cov, stamp, frame))
    for shape in ((58, 48), (3, 5), (1, 1)):
        prob = rng.uniform(0.0, 1.0, shape)
        expect = serialize(belief_to_grid(prob, 0.05, stamp, frame, (0.25, -1.0)))
        assert encode_belief_grid(prob, 0.05, stamp, frame, (0.25, -1.0)) == expect
    zeros = np.zeros((4, 6))
    assert encode_belief_grid(zeros, 0.1, stamp, frame) == serialize(belief_to_grid(zeros, 0.1, stamp, frame))


def test_pose_array_decoding_refuses_cut_and_impossible_bytes():
    data = encode_pose_array(np.ones((3, 3)), 0)
    with pytest.raises(MessageError, match="cut short"):
        decode_pose_array(data[:-8])
    poses = np.ones((3, 3))
    poses[1, 0] = np.nan
    with pytest.raises(MessageError, match="NaN"):
        decode_pose_array(encode_pose_array(poses, 0))


def _samples() -> list:
    field = load_map("robocup")
    image = (np.arange(80) % 7).astype(np.uint8)
    return [
        image_to_msg(image, 5),
        image_to_color_msg(image, field, 5),
        pose_to_odometry(np.array([0.5, 0.25, -1.0]), 7),
        pose_to_msg(np.array([1.0, 2.0, 0.5]), np.diag([0.1, 0.2, 0.3]), 9),
        poses_to_pose_array(np.ones((4, 3)), 11),
        belief_to_grid(np.eye(3), 0.05, 13),
        map_to_markers(field, 15),
        metrics_to_status("bayes", 2.0, {"mode_cells": 4.0}),
        clock_msg(17),
    ]


@pytest.mark.parametrize("msg", _samples(), ids=lambda m: m.__msgtype__)
def test_our_bytes_are_what_ros_2_reads_and_writes(msg):
    """rclpy deserializes our bytes into the message we built, and its bytes decode back to it."""
    data = serialize(msg)
    cls = message_class(msg.__msgtype__)
    ros = deserialize_message(data, cls)
    assert serialize(deserialize(serialize_message(ros), msg.__msgtype__)) == data
    if hasattr(msg, "header"):
        assert stamp_to_ns(ros.header.stamp) == stamp_to_ns(msg.header.stamp)
        assert ros.header.frame_id == msg.header.frame_id


def test_undecodable_bytes_are_a_message_error():
    with pytest.raises(MessageError, match="sensor_msgs/msg/Image: bytes do not decode"):
        deserialize(b"\x00\x01\x00\x00\x01", "sensor_msgs/msg/Image")


def test_transforms_round_trip_and_refuse_nan():
    pose = np.array([1.25, -0.5, 2.0])
    msg = messages.transforms_to_tf([(1_500_000_000, "map", "odom", pose)], z=0.2)
    data = messages.serialize(msg)
    ((stamp, parent, child, back),) = messages.tf_to_transforms(
        messages.deserialize(data, "tf2_msgs/msg/TFMessage")
    )
    assert (stamp, parent, child) == (1_500_000_000, "map", "odom")
    np.testing.assert_allclose(back, pose, atol=1e-12)
    assert msg.transforms[0].transform.translation.z == 0.2
    q = msg.transforms[0].transform.rotation
    assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1.0) < 1e-12
    with pytest.raises(MessageError, match="NaN"):
        messages.transforms_to_tf([(0, "map", "odom", np.array([np.nan, 0.0, 0.0]))])
