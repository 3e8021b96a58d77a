"""bayes_node over real DDS (wiring only; the algorithm is tested in test_grid.py)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid, Odometry
from rclpy.executors import SingleThreadedExecutor
from sensor_msgs.msg import Image
from std_srvs.srv import Empty

from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.conversions import image_to_msg, msg_to_pose, pose_to_msg, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.qos import LATCHED_QOS, POSE_QOS, SENSOR_QOS

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[2]
EXE = Path(sys.prefix) / "lib" / "vizloc_bayes" / "bayes_node"


def wait_for(predicate, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


@pytest.fixture
def bayes_node():
    process = subprocess.Popen(
        [str(EXE), "--ros-args", "--params-file", str(ROOT / "config" / "bayes.yaml"), "-p", "top_k:=200"],
        env=dict(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    rclpy.init()
    probe = rclpy.create_node("bayes_probe")
    executor = SingleThreadedExecutor()
    executor.add_node(probe)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield probe, process
    finally:
        executor.shutdown()
        probe.destroy_node()
        rclpy.try_shutdown()
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()


def test_images_in_pose_particles_belief_out_initial_pose_and_reset(bayes_node):
    probe, process = bayes_node
    poses: list[PoseWithCovarianceStamped] = []
    clouds: list[PoseArray] = []
    beliefs: list[OccupancyGrid] = []
    probe.create_subscription(PoseWithCovarianceStamped, "/bayes/pose", poses.append, POSE_QOS)
    probe.create_subscription(PoseArray, "/bayes/particles", clouds.append, SENSOR_QOS)
    probe.create_subscription(OccupancyGrid, "/bayes/belief", beliefs.append, LATCHED_QOS)
    odom_pub = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
    image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    init_pub = probe.create_publisher(PoseWithCovarianceStamped, "/initialpose", SENSOR_QOS)
    ready = wait_for(lambda: image_pub.get_subscription_count() > 0 and odom_pub.get_subscription_count() > 0)
    assert ready, f"bayes_node did not subscribe (exit code {process.poll()})"

    field, camera = load_map("robocup"), Camera()
    truth = np.array([1.2, 1.0, 0.3])
    for i in range(3):
        stamp = 1_000_000_000 * (i + 1)
        odom_pub.publish(pose_to_odometry(np.zeros(3), stamp))
        image_pub.publish(image_to_msg(ideal_image(field, tuple(truth), camera), stamp))
        assert wait_for(lambda n=i + 1: len(poses) >= n), f"no /bayes/pose for image {i}"
    assert [stamp_to_ns(p.header.stamp) for p in poses] == [1_000_000_000, 2_000_000_000, 3_000_000_000]
    assert poses[-1].header.frame_id == "map"
    assert wait_for(lambda: len(clouds) >= 3 and len(beliefs) >= 3)
    assert 0 < len(clouds[-1].poses) <= 200
    grid = beliefs[-1]
    assert (grid.info.width, grid.info.height) == (58, 48)
    assert grid.info.resolution == pytest.approx(0.05)
    assert max(grid.data) == 100 and stamp_to_ns(grid.header.stamp) == 3_000_000_000

    assert wait_for(lambda: init_pub.get_subscription_count() > 0)
    init_pub.publish(pose_to_msg(truth, np.diag([0.02**2, 0.02**2, 0.01]), 0))
    time.sleep(0.5)
    stamp = 4_000_000_000
    odom_pub.publish(pose_to_odometry(np.zeros(3), stamp))
    image_pub.publish(image_to_msg(ideal_image(field, tuple(truth), camera), stamp))
    assert wait_for(lambda: len(poses) >= 4)
    pose, _cov = msg_to_pose(poses[-1])
    assert np.hypot(*(pose[:2] - truth[:2])) < 0.1, pose  # concentrated around the initial pose

    client = probe.create_client(Empty, "/bayes/global_localization")
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(Empty.Request())
    assert wait_for(future.done)
    assert process.poll() is None


def test_bad_parameter_is_refused_in_one_line():
    result = subprocess.run(
        [str(EXE), "--ros-args", "-p", "angle_resolution_deg:=7.0"],
        check=False,
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode != 0
    assert "angle_resolution_deg" in result.stderr and "Traceback" not in result.stderr
