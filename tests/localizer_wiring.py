"""The DDS wiring check both localizer nodes share: images in, pose, map -> odom and particles out,
/initialpose and global localization (the algorithms are tested in their own files); lifecycle
transitions over the ``lifecycle_msgs`` services, as ``ros2 lifecycle set/get`` calls them."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Image
from std_srvs.srv import Empty
from tf2_msgs.msg import TFMessage

from tests.rostools import ros_msg, wait_for
from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.geometry import compose, wrap_angle
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.messages import image_to_msg, msg_to_pose, pose_to_msg, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS, TF_QOS

ROOT = Path(__file__).resolve().parents[1]
TRUTH = np.array([1.2, 1.0, 0.3])


def check_wiring(probe, process: subprocess.Popen, method: str, max_particles: int) -> np.ndarray:
    """Drive a running ``<method>_node`` through the contract; returns the covariance after /initialpose."""
    poses: list[PoseWithCovarianceStamped] = []
    clouds: list[PoseArray] = []
    tfs: list[TFMessage] = []
    probe.create_subscription(PoseWithCovarianceStamped, f"/{method}/pose", poses.append, POSE_QOS)
    probe.create_subscription(PoseArray, f"/{method}/particles", clouds.append, SENSOR_QOS)
    probe.create_subscription(TFMessage, "/tf", map_to_odom_into(tfs), TF_QOS)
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
    assert wait_for(lambda: len(tfs) >= 3)
    check_map_to_odom(tfs[:3], poses[:3], [np.zeros(3)] * 3)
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


def map_to_odom_into(sink: list[TFMessage], odom_frame: str = "odom"):
    """A ``/tf`` callback keeping the ``map -> odom_frame`` messages in ``sink`` (``/tf`` is every node's:
    a simulator's ``odom -> base_link`` is left out)."""

    def keep(msg: TFMessage) -> None:
        if msg.transforms and (msg.transforms[0].header.frame_id, msg.transforms[0].child_frame_id) == (
            "map",
            odom_frame,
        ):
            sink.append(msg)

    return keep


def check_map_to_odom(
    tfs: list[TFMessage],
    poses: list[PoseWithCovarianceStamped],
    odometry: list[np.ndarray],
    odom_frame: str = "odom",
) -> None:
    """Each ``map -> odom_frame`` (future-dated by the default transform_tolerance, 1 s) composed with
    the odometry of its image is that image's pose, to 1 mm and 1 mrad; the quaternion is a unit one."""
    for tf, pose, odom in zip(tfs, poses, odometry, strict=True):
        decoded = messages.deserialize(serialize_message(tf), "tf2_msgs/msg/TFMessage")
        ((stamp, parent, child, planar),) = messages.tf_to_transforms(decoded)
        q = tf.transforms[0].transform.rotation
        assert abs(q.x**2 + q.y**2 + q.z**2 + q.w**2 - 1.0) < 1e-9
        assert (parent, child) == ("map", odom_frame)
        assert stamp == stamp_to_ns(pose.header.stamp) + 1_000_000_000
        expected, _ = msg_to_pose(pose)
        got = compose(planar, odom)
        assert np.hypot(*(got[:2] - expected[:2])) < 1e-3 and abs(wrap_angle(got[2] - expected[2])) < 1e-3


def change_state(probe, node: str, transition: str | int) -> bool:
    """``ros2 lifecycle set <node> <label>`` (a label), or the transition of that id as Nav2's lifecycle
    manager asks for it: the transition's ``success``."""
    client = probe.create_client(ChangeState, f"{node}/change_state")
    assert client.wait_for_service(timeout_sec=20.0), f"no {node}/change_state"
    asked = Transition(label=transition) if isinstance(transition, str) else Transition(id=transition)
    future = client.call_async(ChangeState.Request(transition=asked))
    assert wait_for(future.done, 30.0), f"no answer to {transition}"
    probe.destroy_client(client)
    return bool(future.result().success)


def lifecycle_state(probe, node: str) -> str:
    """``ros2 lifecycle get <node>``: the state's label."""
    client = probe.create_client(GetState, f"{node}/get_state")
    assert client.wait_for_service(timeout_sec=20.0), f"no {node}/get_state"
    future = client.call_async(GetState.Request())
    assert wait_for(future.done, 15.0)
    probe.destroy_client(client)
    return str(future.result().current_state.label)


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
