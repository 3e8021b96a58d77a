"""sim_node over real DDS: odometry, 80-pixel images, ground truth, latched markers, /clock."""

from __future__ import annotations

import itertools
import threading

import pytest
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from visualization_msgs.msg import MarkerArray

from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.node import LATCHED_QOS, SENSOR_QOS

pytestmark = pytest.mark.ros


def _collect(node, msg_type, topic, qos):
    received: list = []
    lock = threading.Lock()

    def callback(msg):
        with lock:
            received.append(msg)

    node.create_subscription(msg_type, topic, callback, qos)
    return received


def test_sim_node_publishes_odometry_and_80_pixel_images_on_simulated_time():
    args = [
        "--ros-args",
        "-p",
        "rate:=20.0",
        "-p",
        "loop:=true",
        "-p",
        "steps:=10",
        "-p",
        "use_sim_time:=true",
    ]
    with probe_node("sim_probe") as probe, executable("sim_node", *args) as process:
        odom = _collect(probe, Odometry, topics.ODOM, SENSOR_QOS)
        images = _collect(probe, Image, topics.CAMERA_IMAGE, SENSOR_QOS)
        truth = _collect(probe, Odometry, topics.GROUND_TRUTH, SENSOR_QOS)
        clock = _collect(probe, Clock, topics.CLOCK, 10)
        assert wait_for(lambda: len(odom) >= 5 and len(images) >= 5 and len(truth) >= 5, 20.0), (
            process.poll(),
            len(odom),
            len(images),
        )
        # a late subscriber still gets the transient-local field markers
        markers = _collect(probe, MarkerArray, topics.FIELD_MARKERS, LATCHED_QOS)
        assert wait_for(lambda: len(markers) >= 1, 10.0)
        assert process.poll() is None
    image = images[0]
    assert (image.height, image.width, image.encoding) == (1, 80, "mono8")
    assert messages.msg_to_image(image).shape == (80,)
    assert odom[0].header.frame_id == "odom" and truth[0].header.frame_id == "map"
    stamps = [messages.stamp_to_ns(m.header.stamp) for m in images]
    assert all(b - a == 1_000_000_000 for a, b in itertools.pairwise(stamps))  # period 1 s
    assert clock and max(messages.stamp_to_ns(c.clock) for c in clock) >= stamps[0]
    assert len(markers[0].markers) == 13  # field lines + 12 beacons


def test_sim_node_refuses_a_bad_parameter_in_one_line():
    with executable("sim_node", "--ros-args", "-p", "scenario:=no_such_scenario") as process:
        output, _ = process.communicate(timeout=30)
    assert process.returncode == 1
    errors = [line for line in output.splitlines() if "error" in line.lower()]
    assert len(errors) == 1 and "no_such_scenario" in errors[0]
    assert "Traceback" not in output
