"""sim_node world:=mujoco camera_rate:=30 over DDS: the MuJoCo world streamed in real time, frames at
the camera rate with monotone stamps (simulated time, exact: the wall-clock stamps slip where the
machine cannot keep up), odometry at every control tick, TF and ground truth consistent with them. Skipped, saying why, where the MuJoCo world cannot render offscreen (no EGL)."""

from __future__ import annotations

import itertools
import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image
from tf2_msgs.msg import TFMessage

from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.node import SENSOR_PUB_QOS, TF_QOS
from vizloc_sim.tools.bags import FRAME_TRUTH

from .test_sim_node import _collect

pytestmark = pytest.mark.ros

FRAMES = 45  # 1.5 s of camera at 30 Hz


def test_sim_node_streams_the_mujoco_world_at_the_camera_rate():
    args = ["--ros-args", "-p", "world:=mujoco", "-p", "camera_rate:=30.0", "-p", "steps:=4"]
    args += ["-p", "seed:=3", "-p", "start_delay:=1.0", "-p", "log_every:=0", "-p", "use_sim_time:=true"]
    # the first frame waits for the probe's subscriptions (a camera_info published before its match was lost)
    args += ["-p", "wait_for:=/camera/image_raw:1,/camera/camera_info:1,/odom:1,/ground_truth:1"]
    with probe_node("sim_stream_probe") as probe, executable("sim_node", *args) as process:
        # subscribed as deep as sim_node publishes: odometry comes at 100 Hz, and a probe 10 deep on a busy
        # machine lost ticks
        images = _collect(probe, Image, topics.CAMERA_IMAGE_RAW, SENSOR_PUB_QOS)
        infos = _collect(probe, CameraInfo, topics.CAMERA_INFO, SENSOR_PUB_QOS)
        odom = _collect(probe, Odometry, topics.ODOM, SENSOR_PUB_QOS)
        truth = _collect(probe, Odometry, topics.GROUND_TRUTH, SENSOR_PUB_QOS)
        tf = _collect(probe, TFMessage, topics.TF, TF_QOS)
        wait_for(lambda: process.poll() is not None or bool(images), 30.0)
        started = time.monotonic()
        done = wait_for(lambda: process.poll() is not None or len(images) >= FRAMES, 20.0)
        took = time.monotonic() - started
        if process.poll() is not None:
            output = process.stdout.read()
            if "MuJoCo world:" in output:  # NoRendererError: no EGL here
                pytest.skip(f"the MuJoCo world cannot render here: {output.strip()}")
            pytest.fail(f"sim_node exited {process.returncode}: {output.strip()}")
        assert done, (len(images), len(odom))
    image_stamps = [messages.stamp_to_ns(m.header.stamp) for m in images[:FRAMES]]
    gaps = np.diff(image_stamps)
    assert set(gaps.tolist()) <= {30_000_000, 40_000_000}  # the control tick nearest each 1/30 s
    assert (image_stamps[-1] - image_stamps[0]) / (len(image_stamps) - 1) == pytest.approx(1e9 / 30, rel=0.03)
    # real time: the frames arrive at about the pace of their stamps (wall-clock paced; slack for load)
    assert took >= 0.8 * (FRAMES - 1) / 30.0
    assert {messages.stamp_to_ns(m.header.stamp) for m in infos} >= set(image_stamps[:-1])
    odom_stamps = [messages.stamp_to_ns(m.header.stamp) for m in odom]
    assert all(b - a == 10_000_000 for a, b in itertools.pairwise(odom_stamps))  # every control tick
    assert set(image_stamps[:-1]) <= set(odom_stamps)  # each frame has the odometry of its instant
    truth_stamps = [messages.stamp_to_ns(m.header.stamp) for m in truth]
    assert truth_stamps[: FRAMES - 1] == image_stamps[:-1]  # ground truth per frame
    # /tf carries each tick's odometry as odom -> base_link, and the truth as map -> base_link_truth
    by_stamp = {messages.stamp_to_ns(m.header.stamp): messages.odometry_to_pose(m) for m in odom}
    checked = 0
    for message in tf:
        (stamp, parent, child, pose), (_, parent2, child2, _) = messages.tf_to_transforms(message)
        assert (parent, child, parent2, child2) == ("odom", "base_link", "map", FRAME_TRUTH)
        if stamp in by_stamp:
            np.testing.assert_allclose(pose, by_stamp[stamp], atol=1e-9)
            checked += 1
    assert checked >= 100
    # the robot drives while the camera streams: the odometry moves between frames
    assert np.linalg.norm(by_stamp[odom_stamps[-1]][:2] - by_stamp[odom_stamps[0]][:2]) > 0.02
