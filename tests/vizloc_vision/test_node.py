"""``beacon_detector`` over real DDS: camera image + camera_info in, the row out stamped as the image;
the mount from /tf_static; a mono8 image refused with one line while the node goes on; the managed
lifecycle (deactivate silences it, activate resumes it). The algorithm is tested in test_detector."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage

from tests.localizer_wiring import change_state, check_bad_parameter, lifecycle_state
from tests.rostools import executable, probe_node, ros_msg, wait_for
from vizloc_msgs_py import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.node import LATCHED_QOS, SENSOR_QOS
from vizloc_vision.detector import Detector
from vizloc_vision.driver import DetectorDriver
from vizloc_vision.params import DetectorParams, Mount

from .render import Scene, render

pytestmark = [pytest.mark.ros, pytest.mark.slow]

FIELD = load_map("robocup")
#: The camera 35 cm up: the detector must take the mount from /tf_static (its default is 20 cm) to
#: range the beacons right.
SCENE = Scene(FIELD, mount=Mount(height=0.35))
POSES = [(1.45, 1.2, 0.0), (1.0, 0.8, math.radians(30.0)), (2.0, 1.5, math.radians(-120.0))]


def _messages(index: int) -> tuple[int, object, object]:
    stamp = 2_000_000_000 + index * 100_000_000
    image = messages.rgb_to_image_raw(render(SCENE, POSES[index % len(POSES)]), stamp, "camera")
    info = messages.camera_info_msg(SCENE.camera.K, 320, 240, stamp, "camera")
    return stamp, image, info


def test_the_node_publishes_the_row_of_each_image_and_follows_its_lifecycle():
    expected = DetectorDriver(Detector(FIELD, DetectorParams(mount=SCENE.mount)))
    with (
        executable("beacon_detector", package="vizloc_vision") as process,
        probe_node("detector_probe") as probe,
    ):
        rows: list[Image] = []
        drawn: list[Image] = []
        probe.create_subscription(Image, "/camera/image", rows.append, SENSOR_QOS)
        probe.create_subscription(Image, "/camera/detections_image", drawn.append, SENSOR_QOS)
        image_pub = probe.create_publisher(Image, "/camera/image_raw", qos_profile_sensor_data)
        info_pub = probe.create_publisher(CameraInfo, "/camera/camera_info", qos_profile_sensor_data)
        tf_pub = probe.create_publisher(TFMessage, "/tf_static", LATCHED_QOS)
        tf_pub.publish(ros_msg(messages.transforms_to_tf([(0, "base_link", "camera", np.zeros(3))], z=0.35)))
        assert wait_for(lambda: image_pub.get_subscription_count() > 0 and len(rows) == 0, 30.0)
        assert lifecycle_state(probe, "/beacon_detector") == "active"  # autostart

        def send(index: int) -> int:
            stamp, image, info = _messages(index)
            info_pub.publish(ros_msg(info))
            image_pub.publish(ros_msg(image))
            return stamp

        # best-effort delivery: send each image until its row comes back
        for index in range(3):
            stamp, image, info = _messages(index)
            want = expected.step(image, info)
            assert want is not None
            assert wait_for(
                lambda s=stamp, i=index: (
                    send(i) and any(messages.stamp_to_ns(r.header.stamp) == s for r in rows)
                ),
                20.0,
            ), f"no row for image {index}"
            row = next(r for r in rows if messages.stamp_to_ns(r.header.stamp) == stamp)
            assert (row.height, row.width, row.encoding) == (1, 80, "mono8")
            np.testing.assert_array_equal(np.frombuffer(bytes(row.data), np.uint8), want.row)
        assert np.count_nonzero(want.row) > 0 and drawn and drawn[-1].encoding == "rgb8"

        # a mono8 image carries no colour: refused in one line, and the node goes on
        mono = messages.image_to_msg(np.zeros(80, np.uint8), 9_000_000_000)
        image_pub.publish(ros_msg(mono))
        assert wait_for(lambda: send(1) and len(rows) > 3, 20.0)
        assert process.poll() is None

        assert change_state(probe, "/beacon_detector", "deactivate")
        count = len(rows)
        for index in range(5):
            send(index)
        assert not wait_for(lambda: len(rows) > count, 1.5), "an inactive detector publishes nothing"
        assert change_state(probe, "/beacon_detector", "activate")
        assert wait_for(lambda: send(2) and len(rows) > count, 20.0)
        assert change_state(probe, "/beacon_detector", "shutdown")
        process.wait(timeout=20)
        output = process.stdout.read()
    assert process.returncode == 0, output[-2000:]
    assert "carries no colour" in output and output.count("carries no colour") == 1
    assert "camera mount from /tf_static" in output


def test_an_image_before_any_camera_info_waits_for_it():
    """The first image of a stream may arrive before its camera_info (best-effort topics, published
    together): it is detected when the camera_info comes, not skipped. Without camera_info, no row."""
    with (
        executable("beacon_detector", package="vizloc_vision") as process,
        probe_node("detector_race_probe") as probe,
    ):
        rows: list[Image] = []
        probe.create_subscription(Image, "/camera/image", rows.append, SENSOR_QOS)
        image_pub = probe.create_publisher(Image, "/camera/image_raw", qos_profile_sensor_data)
        info_pub = probe.create_publisher(CameraInfo, "/camera/camera_info", qos_profile_sensor_data)
        assert wait_for(
            lambda: image_pub.get_subscription_count() > 0 and info_pub.get_subscription_count() > 0, 30.0
        )
        assert wait_for(lambda: lifecycle_state(probe, "/beacon_detector") == "active", 20.0)
        stamp, image, info = _messages(0)
        for _ in range(3):  # best effort: a few copies, the camera_info held back
            image_pub.publish(ros_msg(image))
            assert not wait_for(lambda: bool(rows), 0.2)
        assert wait_for(
            lambda: (
                info_pub.publish(ros_msg(info)) is None
                and any(messages.stamp_to_ns(r.header.stamp) == stamp for r in rows)
            ),
            20.0,
        ), "the image that came first never got its row"
        assert process.poll() is None


def test_a_bad_parameter_is_refused_in_one_line():
    check_bad_parameter("vizloc_vision", "beacon_detector", "mount.height:=-1.0")
