"""The DDS wiring check both localizer nodes share: images in, pose and particles out,
/initialpose and global localization (the algorithms are tested in their own files)."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image
from std_srvs.srv import Empty

from tests.rostools import ros_msg, wait_for
from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros.messages import image_to_msg, msg_to_pose, pose_to_msg, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS

ROOT = Path(__file__).resolve().parents[1]
TRUTH = np.array([1.2, 1.0, 0.3])


def check_wiring(probe, process: subprocess.Popen, method: str, max_particles: int) -> np.ndarray:
    """Drive a running ``<method>_node`` through the contract; returns the covariance after /initialpose."""
    poses: list[PoseWithCovarianceStamped] = []
    clouds: list[PoseArray] = []
    probe.create_subscription(PoseWithCovarianceStamped, f"/{method}/pose", poses.append, POSE_QOS)
    probe.create_subscription(PoseArray, f"/{method}/particles", clouds.append, SENSOR_QOS)
    odom_pub = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
    image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    init_pub = probe.create_publisher(PoseWithCovarianceStamped, "/initialpose", SENSOR_QOS)
    ready = wait_for(
        lambda: image_pub.get_subscription_count() > 0 and odom_pub.get_subscription_count() > 0, 20.0
    )
    assert ready, f"{method}_node did not subscribe (exit code {process.poll()})"

    field, camera = load_map("robocup"), Camera()
    image = ideal_image(field, tuple(TRUTH), camera)
    for i in range(3):
        stamp = 1_000_000_000 * (i + 1)
        odom_pub.publish(ros_msg(pose_to_odometry(np.zeros(3), stamp)))
        image_pub.publish(ros_msg(image_to_msg(image, stamp)))
        assert wait_for(lambda n=i + 1: len(poses) >= n, 20.0), f"no /{method}/pose for image {i}"
    assert [stamp_to_ns(p.header.stamp) for p in poses] == [1_000_000_000, 2_000_000_000, 3_000_000_000]
    assert poses[-1].header.frame_id == "map"
    assert wait_for(lambda: len(clouds) >= 3)
    assert 0 < len(clouds[-1].poses) <= max_particles

    assert wait_for(lambda: init_pub.get_subscription_count() > 0)
    init_pub.publish(ros_msg(pose_to_msg(TRUTH, np.diag([0.02**2, 0.02**2, 0.01]), 0)))
    time.sleep(0.5)
    stamp = 4_000_000_000
    odom_pub.publish(ros_msg(pose_to_odometry(np.zeros(3), stamp)))
    image_pub.publish(ros_msg(image_to_msg(image, stamp)))
    assert wait_for(lambda: len(poses) >= 4, 20.0)
    pose, cov = msg_to_pose(poses[-1])
    assert np.hypot(*(pose[:2] - TRUTH[:2])) < 0.1, pose  # concentrated around the initial pose

    client = probe.create_client(Empty, f"/{method}/global_localization")
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(Empty.Request())
    assert wait_for(future.done)
    assert process.poll() is None
    return cov


def check_bad_parameter(package: str, executable: str, assignment: str, names: str | None = None) -> None:
    """The executable refuses a bad parameter with one line naming it (``names``: the parameter's name
    unless given), and no traceback."""
    path = Path(sys.prefix) / "lib" / package / executable
    result = subprocess.run(
        [str(path), "--ros-args", "-p", assignment],
        check=False,
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode != 0
    name = assignment.split(":=", maxsplit=1)[0] if names is None else names
    assert name in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
