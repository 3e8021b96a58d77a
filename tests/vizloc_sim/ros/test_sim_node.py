"""sim_node over real DDS: odometry, TF, 80-pixel images, ground truth, latched markers and camera mount, /clock."""

from __future__ import annotations

import itertools
import threading

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import MarkerArray

from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.node import LATCHED_QOS, SENSOR_QOS, TF_QOS
from vizloc_sim.tools.bags import FRAME_TRUTH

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
        "-p",
        "camera_height:=0.35",
    ]
    with probe_node("sim_probe") as probe, executable("sim_node", *args) as process:
        odom = _collect(probe, Odometry, topics.ODOM, SENSOR_QOS)
        images = _collect(probe, Image, topics.CAMERA_IMAGE, SENSOR_QOS)
        truth = _collect(probe, Odometry, topics.GROUND_TRUTH, SENSOR_QOS)
        tf = _collect(probe, TFMessage, topics.TF, TF_QOS)
        clock = _collect(probe, Clock, topics.CLOCK, 10)
        assert wait_for(lambda: min(len(odom), len(images), len(truth), len(tf)) >= 5, 20.0), (
            process.poll(),
            len(odom),
            len(images),
            len(tf),
        )
        # a late subscriber still gets the transient-local field markers and camera mount
        markers = _collect(probe, MarkerArray, topics.FIELD_MARKERS, LATCHED_QOS)
        static = _collect(probe, TFMessage, topics.TF_STATIC, LATCHED_QOS)
        assert wait_for(lambda: len(markers) >= 1 and len(static) >= 1, 10.0)
        assert process.poll() is None
    image = images[0]
    assert (image.height, image.width, image.encoding) == (1, 80, "mono8")
    assert messages.msg_to_image(image).shape == (80,)
    assert odom[0].header.frame_id == "odom" and truth[0].header.frame_id == "map"
    stamps = [messages.stamp_to_ns(m.header.stamp) for m in images]
    assert all(b - a == 1_000_000_000 for a, b in itertools.pairwise(stamps))  # period 1 s
    assert clock and max(messages.stamp_to_ns(c.clock) for c in clock) >= stamps[0]
    assert len(markers[0].markers) == 13  # field lines + 12 beacons
    # /tf: the odometry as odom -> base_link and the truth as map -> base_link_truth, each step's
    # stamp on simulated time, the same poses as /odom and /ground_truth
    odom_at = {messages.stamp_to_ns(m.header.stamp): messages.odometry_to_pose(m) for m in odom}
    truth_at = {messages.stamp_to_ns(m.header.stamp): messages.odometry_to_pose(m) for m in truth}
    checked = 0
    for msg in tf:
        (s1, parent1, child1, t1), (s2, parent2, child2, t2) = messages.tf_to_transforms(msg)
        assert (parent1, child1, parent2, child2) == ("odom", "base_link", "map", FRAME_TRUTH)
        assert s1 == s2 and (s1 - stamps[0]) % 1_000_000_000 == 0
        if s1 in odom_at and s1 in truth_at:
            np.testing.assert_allclose(t1, odom_at[s1], rtol=0, atol=1e-12)
            np.testing.assert_allclose(t2, truth_at[s1], rtol=0, atol=1e-12)
            checked += 1
    assert checked >= 3
    (mount,) = static[0].transforms
    assert (mount.header.frame_id, mount.child_frame_id) == ("base_link", "camera")
    assert (mount.transform.translation.z, mount.transform.rotation.w) == (0.35, 1.0)
    assert messages.stamp_to_ns(mount.header.stamp) == 1_000_000_000  # the run's first simulated stamp


def test_sim_node_refuses_a_bad_parameter_in_one_line():
    with executable("sim_node", "--ros-args", "-p", "scenario:=no_such_scenario") as process:
        output, _ = process.communicate(timeout=30)
    assert process.returncode == 1
    errors = [line for line in output.splitlines() if "error" in line.lower()]
    assert len(errors) == 1 and "no_such_scenario" in errors[0]
    assert "Traceback" not in output


@pytest.mark.parametrize(
    ("value", "named"),
    [
        ("/ground_truth", "'/ground_truth' is not TOPIC:N"),
        ("/ground_truth:0", "is not TOPIC:N"),
        ("/no_such_topic:1", "/no_such_topic is not an output"),
    ],
)
def test_sim_node_refuses_a_bad_wait_for_in_one_line(value, named):
    with executable("sim_node", "--ros-args", "-p", f"wait_for:={value}") as process:
        output, _ = process.communicate(timeout=30)
    assert process.returncode == 1
    errors = [line for line in output.splitlines() if "error" in line.lower()]
    assert len(errors) == 1 and named in errors[0], output
    assert "Traceback" not in output


def test_sim_node_waits_for_the_subscriptions_wait_for_names():
    """wait_for /ground_truth:2: nothing goes out while one subscription is matched; the first step once a
    second one is, so both hear the run from its first step (no start_delay guessed for discovery)."""
    args = ["--ros-args", "-p", "rate:=20.0", "-p", "steps:=20", "-p", "wait_for:=/ground_truth:2"]
    with probe_node("sim_wait_probe") as probe, executable("sim_node", *args) as process:
        first = _collect(probe, Odometry, topics.GROUND_TRUTH, SENSOR_QOS)
        assert wait_for(lambda: probe.count_publishers(topics.GROUND_TRUTH) >= 1, 20.0)
        assert not wait_for(lambda: bool(first), 2.0)  # 2 s at 20 Hz would have been 20 steps
        second = _collect(probe, Odometry, topics.GROUND_TRUTH, SENSOR_QOS)
        assert wait_for(lambda: len(first) >= 20 and len(second) >= 20, 30.0), (len(first), len(second))
        process.send_signal(2)
    stamps = [[messages.stamp_to_ns(m.header.stamp) for m in got] for got in (first, second)]
    assert stamps[0] == stamps[1] and len(stamps[0]) == 20
    assert stamps[0] == sorted(stamps[0]) and len(set(stamps[0])) == 20  # from the first step, none lost
