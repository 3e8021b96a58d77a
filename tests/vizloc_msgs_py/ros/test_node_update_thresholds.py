"""The node with ``update_min_d`` (over real DDS, a dead-reckoning core): a pose per image, the
core stepped and the particles sent on updates only."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image

from tests.rostools import ros_msg, wait_for
from tests.vizloc_msgs_py.ros.test_localizer_node import graph  # noqa: F401 (the fixture)
from vizloc_msgs_py.ros.messages import image_to_msg, msg_to_pose, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS

pytestmark = pytest.mark.ros


def test_images_below_the_thresholds_give_dead_reckoned_poses_and_no_particles(graph):  # noqa: F811
    node, probe = graph
    result = node.set_parameters(
        [Parameter("update_min_d", value=0.25), Parameter("update_min_a", value=1.0)]
    )
    assert all(r.successful for r in result)
    poses: list[PoseWithCovarianceStamped] = []
    particles: list[PoseArray] = []
    probe.create_subscription(PoseWithCovarianceStamped, "/dr/pose", poses.append, POSE_QOS)
    probe.create_subscription(PoseArray, "/dr/particles", particles.append, SENSOR_QOS)
    odom_pub = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
    image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    assert wait_for(lambda: image_pub.get_subscription_count() > 0 and odom_pub.get_subscription_count() > 0)
    xs = [0.0, 0.1, 0.2, 0.3, 0.4]
    for i, x in enumerate(xs):
        stamp = 1_000_000_000 * (i + 1)
        odom_pub.publish(ros_msg(pose_to_odometry(np.array([x, 0.0, 0.0]), stamp)))
        image_pub.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), stamp)))
        assert wait_for(lambda n=i + 1: len(poses) >= n), f"no pose for image {i}"
    assert [msg_to_pose(p)[0][0] for p in poses] == pytest.approx(xs)
    assert node.driver is not None and (node.driver.steps, node.driver.images) == (2, 5)
    assert wait_for(lambda: len(particles) >= 2)
    assert [stamp_to_ns(p.header.stamp) for p in particles] == [1_000_000_000, 4_000_000_000]
