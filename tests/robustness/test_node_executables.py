"""The real bayes_node and mcl_node over DDS: a bad image, NaN odometry and a bad /initialpose
each give one warning, and the next valid image still gives a pose."""

from __future__ import annotations

import math
import subprocess
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

from tests.rostools import executable, probe_node, ros_msg, wait_for
from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros.messages import image_to_msg, pose_to_msg, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS

pytestmark = [pytest.mark.ros, pytest.mark.slow]
S = 1_000_000_000
#: small cores so the test is light: a coarse cube, few samples
LIGHT = {
    "bayes": ["-p", "resolution:=0.1", "-p", "angle_resolution_deg:=10.0"],
    "mcl": ["-p", "n_samples:=300"],
}


def _output(process: subprocess.Popen) -> str:
    process.terminate()
    try:
        out, _ = process.communicate(timeout=15)
    except subprocess.TimeoutExpired:
        process.kill()
        out, _ = process.communicate()
    return out


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_node_survives_bad_input_with_one_warning_each(method):
    field = load_map("robocup")
    pose = np.array([1.0, 1.2, 0.3])
    good = ideal_image(field, pose, Camera())
    with (
        executable(f"{method}_node", "--ros-args", *LIGHT[method], package=f"vizloc_{method}") as process,
        probe_node(f"{method}_robustness_probe") as probe,
    ):
        poses: list[PoseWithCovarianceStamped] = []
        probe.create_subscription(PoseWithCovarianceStamped, f"/{method}/pose", poses.append, POSE_QOS)
        odom = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
        image = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
        init = probe.create_publisher(PoseWithCovarianceStamped, "/initialpose", SENSOR_QOS)
        assert wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in (odom, image, init)), timeout=60
        ), "the node did not subscribe"

        def valid(stamp: int) -> None:
            before = len(poses)
            odom.publish(ros_msg(pose_to_odometry(np.zeros(3), stamp)))
            image.publish(ros_msg(image_to_msg(good, stamp)))
            assert wait_for(lambda: len(poses) > before, timeout=20), f"no pose for the image at {stamp}"
            assert stamp_to_ns(poses[-1].header.stamp) == stamp

        valid(1 * S)
        for repeat in range(2):  # twice: the second of a kind is not logged again
            bad_image = image_to_msg(good[:40], (2 + repeat) * S)
            image.publish(ros_msg(bad_image))
            nan_odom = pose_to_odometry(np.zeros(3), (2 + repeat) * S)
            nan_odom.pose.pose.position.x = math.nan
            odom.publish(ros_msg(nan_odom))
            bad_init = pose_to_msg(pose, np.eye(3) * 0.01, 0)
            bad_init.pose.pose.orientation.w = 3.0
            init.publish(ros_msg(bad_init))
            time.sleep(0.3)
        valid(4 * S)
        assert process.poll() is None, "the node must keep running"
        assert len(poses) == 2
        out = _output(process)
    warnings = [line for line in out.splitlines() if "WARN" in line]
    assert "Traceback" not in out
    for words in ("bad /camera/image", "bad /odom", "bad /initialpose"):
        assert sum(words in line for line in warnings) == 1, (words, out)
