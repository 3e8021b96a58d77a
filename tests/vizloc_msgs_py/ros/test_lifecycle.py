"""The localizer node's managed lifecycle over real DDS, through the ``lifecycle_msgs`` services
(what ``ros2 lifecycle set/get`` and Nav2's lifecycle manager call), with a dead-reckoning core,
spun as ``run_node`` spins it (the events executor)."""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import GetAvailableTransitions
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image
from tf2_msgs.msg import TFMessage

from tests.localizer_wiring import change_state, check_map_to_odom, lifecycle_state, map_to_odom_into
from tests.rostools import probe_node, ros_msg, wait_for
from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py.ros.localizer_node import LocalizerNode
from vizloc_msgs_py.ros.messages import image_to_msg, msg_to_pose, pose_to_odometry
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS, TF_QOS, make_executor, spin

pytestmark = pytest.mark.ros

NODE = "/dr_node"
#: The node's odometry frame, this process's own: /tf is every node's on the domain, the test counts
#: only the transforms it broadcasts.
ODOM_FRAME = f"odom_{os.getpid()}"


def available_transitions(probe, node: str) -> set[str]:
    client = probe.create_client(GetAvailableTransitions, f"{node}/get_available_transitions")
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(GetAvailableTransitions.Request())
    assert wait_for(future.done)
    return {t.transition.label for t in future.result().available_transitions}


def test_configure_activate_deactivate_keeps_the_belief_cleanup_and_shutdown_exits():
    rclpy.init()
    node = LocalizerNode(
        "dr",
        DeadReckoningParams,
        DeadReckoning,
        parameter_overrides=[
            Parameter("autostart", value=False),
            Parameter("odom_frame_id", value=ODOM_FRAME),
        ],
    )
    errors: list[BaseException] = []

    def run() -> None:
        try:
            spin(node, make_executor("events"))
        except ExternalShutdownException:  # the context shut down: how run_node's spin ends too
            pass
        except BaseException as error:
            errors.append(error)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        with probe_node("lifecycle_probe") as probe:
            poses: list[PoseWithCovarianceStamped] = []
            tfs: list[TFMessage] = []
            probe.create_subscription(PoseWithCovarianceStamped, "/dr/pose", poses.append, POSE_QOS)

            probe.create_subscription(TFMessage, "/tf", map_to_odom_into(tfs, ODOM_FRAME), TF_QOS)
            odom_pub = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
            image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
            assert wait_for(lambda: image_pub.get_subscription_count() > 0)
            odometry: list[np.ndarray] = []

            def step(second: int, x: float) -> None:
                stamp = second * 1_000_000_000
                odometry.append(np.array([x, 0.0, 0.0]))
                odom_pub.publish(ros_msg(pose_to_odometry(odometry[-1], stamp, frame_id=ODOM_FRAME)))
                assert wait_for(lambda: node.odometry.newest() == stamp)
                image_pub.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), stamp)))

            assert lifecycle_state(probe, NODE) == "unconfigured" and node.core is None
            # the state machine refuses what the state has no transition for; the node goes on
            assert not change_state(probe, NODE, "activate")
            assert not change_state(probe, NODE, Transition.TRANSITION_ACTIVATE)  # by id: rclpy's own raises
            assert lifecycle_state(probe, NODE) == "unconfigured"
            assert change_state(probe, NODE, "configure")
            assert lifecycle_state(probe, NODE) == "inactive" and node.core is not None
            # what ``ros2 lifecycle set`` looks the label up in
            assert available_transitions(probe, NODE) == {"activate", "cleanup", "shutdown"}

            assert change_state(probe, NODE, "activate")
            assert lifecycle_state(probe, NODE) == "active"
            for second, x in ((1, 0.0), (2, 0.2)):
                step(second, x)
                assert wait_for(lambda n=second: len(poses) == n and len(tfs) == n), (
                    f"no output at {second} s"
                )
            assert msg_to_pose(poses[-1])[0][0] == pytest.approx(0.2)

            assert change_state(probe, NODE, "deactivate")
            assert lifecycle_state(probe, NODE) == "inactive"
            step(3, 0.5)  # the robot moves on while inactive: the image is dropped, nothing goes out
            time.sleep(0.5)
            assert (len(poses), len(tfs)) == (2, 2)

            assert change_state(probe, NODE, "activate")
            step(4, 0.7)
            assert wait_for(lambda: len(poses) == 3 and len(tfs) == 3)
            # the belief was kept: the estimate continues with the motion since the last image
            # (a restarted core would be at its start, 0.0)
            assert msg_to_pose(poses[-1])[0][0] == pytest.approx(0.7)
            check_map_to_odom(tfs, poses, [odometry[0], odometry[1], odometry[3]], ODOM_FRAME)

            assert not change_state(probe, NODE, "cleanup"), "active has no cleanup"
            assert change_state(probe, NODE, "deactivate") and change_state(probe, NODE, "cleanup")
            assert lifecycle_state(probe, NODE) == "unconfigured" and node.core is None
            assert change_state(probe, NODE, "shutdown")
            thread.join(timeout=10.0)
            assert not thread.is_alive(), "shutdown ends the node's spin"
            assert errors == []
    finally:
        rclpy.try_shutdown()
        thread.join(timeout=10.0)
        node.destroy_node()
