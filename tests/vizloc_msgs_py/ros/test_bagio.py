"""rosbag2 MCAP bags: written bytes read back identically, by rosbags and by the mcap reader."""

from __future__ import annotations

import numpy as np
import pytest
from mcap.reader import make_reader

from vizloc_msgs_py import BagError
from vizloc_msgs_py.ros.bagio import BagWriter, bag_metadata, bag_topics, read_messages, read_raw
from vizloc_msgs_py.ros.messages import image_to_msg, msg_to_image, pose_to_odometry


def write_bag(path):
    with BagWriter(path) as writer:
        writer.add_topic("/odom", "nav_msgs/msg/Odometry")
        writer.add_topic("/camera/image", "sensor_msgs/msg/Image")
        for i in range(5):
            stamp = i * 100_000_000
            writer.write("/odom", stamp, pose_to_odometry(np.array([0.1 * i, 0.0, 0.0]), stamp))
            writer.write("/camera/image", stamp, image_to_msg(np.full(80, i, np.uint8), stamp))
        writer.set_metadata("map", "robocup")
    return path


def test_round_trip(tmp_path):
    path = write_bag(tmp_path / "bag")
    assert (path / "metadata.yaml").is_file() and len(list(path.glob("*.mcap"))) == 1
    assert bag_topics(path) == {"/odom": "nav_msgs/msg/Odometry", "/camera/image": "sensor_msgs/msg/Image"}
    assert bag_metadata(path) == {"map": "robocup"}
    images = [m for m in read_messages(path) if m.topic == "/camera/image"]
    assert [m.stamp_ns for m in images] == [i * 100_000_000 for i in range(5)]
    assert [int(msg_to_image(m.msg)[0]) for m in images] == list(range(5))


def test_mcap_reader_validates_crcs(tmp_path):
    path = write_bag(tmp_path / "bag")
    with open(next(path.glob("*.mcap")), "rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        schemas = {channel.topic: schema.name for schema, channel, _ in reader.iter_messages()}
    assert schemas == {"/odom": "nav_msgs/msg/Odometry", "/camera/image": "sensor_msgs/msg/Image"}


def test_same_messages_same_bytes(tmp_path):
    a = [m.data for m in read_raw(write_bag(tmp_path / "a"))]
    b = [m.data for m in read_raw(write_bag(tmp_path / "b"))]
    assert a == b and len(a) == 10


def test_refuses_to_overwrite(tmp_path):
    path = write_bag(tmp_path / "bag")
    with pytest.raises(BagError, match="already exists"):
        BagWriter(path)
    with BagWriter(path, overwrite=True) as writer:
        writer.add_topic("/odom", "nav_msgs/msg/Odometry")
    assert bag_topics(path) == {"/odom": "nav_msgs/msg/Odometry"}


def test_not_a_bag(tmp_path):
    with pytest.raises(BagError, match="not a rosbag2 directory"):
        bag_topics(tmp_path)
    with pytest.raises(BagError, match="no such bag"):
        bag_topics(tmp_path / "missing")


def test_truncated_bag_is_a_bag_error(tmp_path):
    path = write_bag(tmp_path / "bag")
    mcap = next(path.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    with pytest.raises(BagError) as info:
        list(read_messages(path))
    assert str(path) in str(info.value) and "\n" not in str(info.value)
