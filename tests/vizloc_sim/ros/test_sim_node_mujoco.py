"""sim_node world:=mujoco over DDS: rendered rgb8 camera images with their camera_info, the odometry,
TF and ground truth of the MuJoCo world, one step per period on simulated time. Skipped, saying why,
where the MuJoCo world cannot render offscreen (no EGL)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage

from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.node import SENSOR_QOS, TF_QOS
from vizloc_sim.tools.bags import FRAME_TRUTH

from .test_sim_node import _collect

pytestmark = pytest.mark.ros


def test_sim_node_in_the_mujoco_world_publishes_rgb_images_with_their_camera_info():
    args = ["--ros-args", "-p", "world:=mujoco", "-p", "rate:=10.0", "-p", "steps:=6", "-p", "loop:=true"]
    args += ["-p", "use_sim_time:=true", "-p", "seed:=3", "-p", "start_delay:=1.0"]
    with probe_node("sim_mujoco_probe") as probe, executable("sim_node", *args) as process:
        images = _collect(probe, Image, topics.CAMERA_IMAGE_RAW, SENSOR_QOS)
        infos = _collect(probe, CameraInfo, topics.CAMERA_INFO, SENSOR_QOS)
        rows = _collect(probe, Image, topics.CAMERA_IMAGE, SENSOR_QOS)
        odom = _collect(probe, Odometry, topics.ODOM, SENSOR_QOS)
        truth = _collect(probe, Odometry, topics.GROUND_TRUTH, SENSOR_QOS)
        tf = _collect(probe, TFMessage, topics.TF, TF_QOS)
        done = wait_for(
            lambda: process.poll() is not None or min(len(images), len(infos), len(odom), len(tf)) >= 3, 40.0
        )
        if process.poll() is not None:
            output = process.stdout.read()
            if "MuJoCo world:" in output:  # NoRendererError: no EGL here
                pytest.skip(f"the MuJoCo world cannot render here: {output.strip()}")
            pytest.fail(f"sim_node exited {process.returncode}: {output.strip()}")
        assert done, (len(images), len(infos), len(odom), len(tf))
    image, info = images[0], infos[0]
    assert (image.height, image.width, image.encoding, image.step) == (240, 320, "rgb8", 960)
    assert image.header.frame_id == info.header.frame_id == "camera"
    assert np.asarray(image.data, dtype=np.uint8).std() > 10  # a rendered scene, not a blank frame
    assert (info.height, info.width, info.distortion_model) == (240, 320, "plumb_bob")
    assert info.k[0] == info.k[4] > 0 and (info.k[2], info.k[5]) == pytest.approx((159.5, 119.5))
    assert not rows  # the 80-pixel rows are the detector's, not the MuJoCo world's
    image_stamps = [messages.stamp_to_ns(m.header.stamp) for m in images]
    info_stamps = {messages.stamp_to_ns(m.header.stamp) for m in infos}
    # each image has the camera_info of its stamp (from the first camera_info the probe heard: the two
    # subscriptions are matched one after the other, so the first image may come before it)
    heard = [s for s in image_stamps if s >= min(info_stamps)]
    assert heard and set(heard[:2]) <= info_stamps
    assert all(b - a == 2_000_000_000 for a, b in itertools.pairwise(image_stamps))  # period 2 s
    assert odom[0].header.frame_id == "odom" and truth and truth[0].header.frame_id == "map"
    (_, parent1, child1, _), (_, parent2, child2, _) = messages.tf_to_transforms(tf[0])
    assert (parent1, child1, parent2, child2) == ("odom", "base_link", "map", FRAME_TRUTH)
