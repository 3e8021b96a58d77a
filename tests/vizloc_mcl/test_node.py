"""mcl_node over real DDS (wiring only; the algorithm is tested in test_condensation.py)."""

from __future__ import annotations

import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

from tests.localizer_wiring import (
    ROOT,
    TRUTH,
    change_state,
    check_bad_parameter,
    check_wiring,
    lifecycle_state,
)
from tests.rostools import executable, probe_node, ros_msg, wait_for
from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros.messages import image_to_msg, pose_to_odometry
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("executor", ["events", "single"])
def test_images_in_poses_and_particles_out_and_initial_pose(executor, monkeypatch):
    """On either executor of ``VIZLOC_EXECUTOR`` (the events one is the default)."""
    monkeypatch.setenv("VIZLOC_EXECUTOR", executor)
    params = str(ROOT / "config" / "mcl.yaml")
    with (
        executable(
            "mcl_node", "--ros-args", "--params-file", params, "-p", "n_samples:=500", package="vizloc_mcl"
        ) as process,
        probe_node("mcl_probe") as probe,
    ):
        cov = check_wiring(probe, process, "mcl", max_particles=500)
    assert cov[0, 0] < 0.05**2


def test_bad_parameter_is_refused_in_one_line():
    check_bad_parameter("vizloc_mcl", "mcl_node", "resampling:=bogus")


def test_unknown_executor_is_refused_in_one_line(monkeypatch):
    monkeypatch.setenv("VIZLOC_EXECUTOR", "bogus")
    check_bad_parameter("vizloc_mcl", "mcl_node", "n_samples:=500", names="VIZLOC_EXECUTOR")


def test_a_lifecycle_manager_brings_it_up_deactivate_silences_it_shutdown_ends_it():
    """``autostart:=false``: unconfigured until configured and activated over ``/mcl_node/change_state``
    (as ``ros2 lifecycle set /mcl_node configure``); inactive, an image gives no pose; shutdown exits 0."""
    args = ["--ros-args", "-p", "autostart:=false", "-p", "n_samples:=500"]
    with executable("mcl_node", *args, package="vizloc_mcl") as process, probe_node("mcl_lc_probe") as probe:
        poses: list[PoseWithCovarianceStamped] = []
        probe.create_subscription(PoseWithCovarianceStamped, "/mcl/pose", poses.append, POSE_QOS)
        odom_pub = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
        image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
        image = ideal_image(load_map("robocup"), tuple(TRUTH), Camera())

        def send(stamp: int) -> None:
            odom_pub.publish(ros_msg(pose_to_odometry(np.zeros(3), stamp)))
            image_pub.publish(ros_msg(image_to_msg(image, stamp)))

        assert lifecycle_state(probe, "/mcl_node") == "unconfigured"
        assert change_state(probe, "/mcl_node", "configure")
        assert change_state(probe, "/mcl_node", "activate")
        assert wait_for(lambda: image_pub.get_subscription_count() > 0)
        send(1_000_000_000)
        assert wait_for(lambda: len(poses) == 1, 20.0), f"no pose when active (exit {process.poll()})"
        assert change_state(probe, "/mcl_node", "deactivate")
        assert lifecycle_state(probe, "/mcl_node") == "inactive"
        send(2_000_000_000)
        time.sleep(1.0)
        assert len(poses) == 1, "no pose while inactive"
        assert change_state(probe, "/mcl_node", "shutdown")
        assert process.wait(timeout=15) == 0
