"""Bad images, odometry, /initialpose and time, into the shared localizer node (in-process, real DDS).

The node runs a dead-reckoning core (tests/msgs/dead_reckoning.py), so what reached the
core is visible: ``core.images`` (every image stepped) and ``core.pose`` (the integrated
increments; ``reset`` puts it back at the start). Each bad message is dropped (one
warning) and the next valid image still gives a pose.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

from tests.rostools import ros_msg, wait_for
from tests.vizloc_msgs_py.ros.test_localizer_node import graph  # noqa: F401  (fixture: node + probe over DDS)
from vizloc_msgs_py.driver import guard_image
from vizloc_msgs_py.errors import ImageError
from vizloc_msgs_py.ros.messages import (
    MessageError,
    image_to_msg,
    msg_to_image,
    odometry_to_pose,
    pose_to_msg,
    pose_to_odometry,
    stamp_to_ns,
)
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS

pytestmark = pytest.mark.ros
S = 1_000_000_000


class Wiring:
    """Publishers to the node and the poses it sends back."""

    def __init__(self, probe) -> None:
        self.poses: list[PoseWithCovarianceStamped] = []
        probe.create_subscription(PoseWithCovarianceStamped, "/dr/pose", self.poses.append, POSE_QOS)
        self.odom = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
        self.image = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
        self.init = probe.create_publisher(PoseWithCovarianceStamped, "/initialpose", SENSOR_QOS)
        assert wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in (self.odom, self.image, self.init))
        )

    def step(
        self, stamp: int, x: float = 0.0, image: np.ndarray | None = None, expect_pose: bool = True
    ) -> None:
        before = len(self.poses)
        self.odom.publish(ros_msg(pose_to_odometry(np.array([x, 0.0, 0.0]), stamp)))
        self.image.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8) if image is None else image, stamp)))
        if expect_pose:
            assert wait_for(lambda: len(self.poses) > before), f"no pose for the image at {stamp}"
        else:
            time.sleep(0.3)
            assert len(self.poses) == before, "the image must not give a pose"


@pytest.fixture
def wiring(graph):  # noqa: F811
    node, probe = graph
    return node, Wiring(probe)


# -- images ---------------------------------------------------------------------------------


def _bad_image(kind: str) -> Image:
    msg = image_to_msg(np.zeros(80, np.uint8), 2 * S)
    if kind == "width":
        msg = image_to_msg(np.zeros(79, np.uint8), 2 * S)
    elif kind == "height":
        msg.height, msg.data = 2, np.zeros(160, np.uint8)
    elif kind == "encoding":
        msg.encoding = "rgb8"
    elif kind == "empty":
        msg.data = np.zeros(0, np.uint8)
    return msg


@pytest.mark.parametrize(
    ("kind", "words"),
    [("width", "1 x 80"), ("height", "1 x 80"), ("encoding", "mono8"), ("empty", "0 bytes")],
)
def test_bad_image_is_refused_by_the_conversion(kind, words):
    with pytest.raises(ImageError, match=words):
        msg_to_image(_bad_image(kind))


@pytest.mark.parametrize("kind", ["width", "height", "encoding", "empty"])
def test_bad_image_is_dropped_and_the_next_valid_one_gives_a_pose(wiring, kind):
    node, wire = wiring
    wire.step(1 * S)
    wire.image.publish(ros_msg(_bad_image(kind)))
    time.sleep(0.3)
    assert len(node.core.images) == 1 and len(wire.poses) == 1
    wire.step(3 * S)
    assert len(node.core.images) == 2
    assert stamp_to_ns(wire.poses[-1].header.stamp) == 3 * S


def test_unknown_colour_id_is_treated_as_no_beacon():
    palette = np.array([1, 2, 3], np.uint8)
    image = np.zeros(80, np.uint8)
    image[[5, 20, 40]] = [2, 77, 3]
    cleaned, unknown = guard_image(image, palette)
    assert unknown == [77]
    assert cleaned[20] == 0 and cleaned[5] == 2 and cleaned[40] == 3
    assert image[20] == 77, "the caller's image is not modified"


def test_unknown_colour_id_reaches_the_core_as_no_beacon_and_gives_a_pose(wiring):
    node, wire = wiring
    known = int(node.field.colour_ids[0])
    image = np.zeros(80, np.uint8)
    image[[10, 30]] = [known, 200]
    wire.step(1 * S, image=image)
    stepped = node.core.images[-1]
    assert stepped[10] == known and stepped[30] == 0 and np.count_nonzero(stepped) == 1


# -- odometry ---------------------------------------------------------------------------------


def _odometry(kind: str) -> Odometry:
    msg = pose_to_odometry(np.array([0.3, 0.0, 0.0]), 2 * S)
    if kind == "nan":
        msg.pose.pose.position.x = math.nan
    elif kind == "inf":
        msg.pose.pose.position.y = math.inf
    elif kind == "nan_quaternion":
        msg.pose.pose.orientation.z = math.nan
    elif kind == "non_unit_quaternion":
        msg.pose.pose.orientation.w = 2.0
    return msg


@pytest.mark.parametrize(
    ("kind", "words"),
    [
        ("nan", "NaN or inf"),
        ("inf", "NaN or inf"),
        ("nan_quaternion", "NaN or inf"),
        ("non_unit_quaternion", "not unit length"),
    ],
)
def test_bad_odometry_is_refused_by_the_conversion(kind, words):
    with pytest.raises(MessageError, match=words):
        odometry_to_pose(_odometry(kind))


@pytest.mark.parametrize("kind", ["nan", "inf", "nan_quaternion", "non_unit_quaternion", "frame"])
def test_bad_odometry_is_dropped_and_the_next_image_uses_the_last_good_one(wiring, kind):
    node, wire = wiring
    wire.step(1 * S, x=0.0)
    bad = _odometry("nan" if kind == "frame" else kind)
    if kind == "frame":
        bad = pose_to_odometry(np.array([0.3, 0.0, 0.0]), 2 * S, frame_id="wheel_odom")
    wire.odom.publish(ros_msg(bad))
    time.sleep(0.2)
    wire.image.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), 2 * S)))
    assert wait_for(lambda: len(wire.poses) == 2)
    assert node.core.pose[0] == pytest.approx(0.0), "the bad odometry must not move the robot"
    wire.step(3 * S, x=0.2)
    assert node.core.pose[0] == pytest.approx(0.2)


# -- /initialpose --------------------------------------------------------------------------------


def _initial(kind: str) -> PoseWithCovarianceStamped:
    msg = pose_to_msg(np.array([1.0, 1.2, 0.3]), np.eye(3) * 0.01, 0)
    if kind == "nan":
        msg.pose.pose.position.x = math.nan
    elif kind == "inf":
        msg.pose.pose.orientation.w = math.inf
    elif kind == "nan_covariance":
        msg.pose.covariance = msg.pose.covariance.copy()
        msg.pose.covariance[0] = math.nan
    elif kind == "non_unit_quaternion":
        msg.pose.pose.orientation.z = 0.9
        msg.pose.pose.orientation.w = 0.9
    elif kind == "outside":
        msg.pose.pose.position.x = 50.0
    elif kind == "frame":
        msg.header.frame_id = "odom"
    return msg


@pytest.mark.parametrize("kind", ["nan", "inf", "nan_covariance", "non_unit_quaternion", "outside", "frame"])
def test_bad_initial_pose_is_refused_and_a_good_one_still_works(wiring, kind):
    node, wire = wiring
    wire.init.publish(ros_msg(_initial(kind)))
    time.sleep(0.3)
    assert node.core.pose[0] == pytest.approx(0.0), f"{kind}: must be refused"
    wire.init.publish(ros_msg(_initial("good")))
    assert wait_for(lambda: node.core.pose[0] == pytest.approx(1.0))
    wire.step(1 * S)


# -- time ----------------------------------------------------------------------------------------


def test_stamps_going_backwards_reset_the_filter(wiring):
    node, wire = wiring
    wire.step(5 * S, x=0.0)
    wire.step(6 * S, x=0.4)
    assert node.core.pose[0] == pytest.approx(0.4)
    wire.step(1 * S, x=0.0)  # simulator restart: time and odometry start again
    assert node.core.pose[0] == pytest.approx(0.0)
    assert len(node.core.images) == 1, "reset: the core starts again from this image"
    wire.step(2 * S, x=0.3)
    assert node.core.pose[0] == pytest.approx(0.3)


def test_a_duplicate_image_stamp_is_dropped(wiring):
    node, wire = wiring
    wire.step(1 * S)
    wire.step(1 * S, expect_pose=False)
    assert len(node.core.images) == 1
    wire.step(2 * S)
    assert [stamp_to_ns(p.header.stamp) for p in wire.poses] == [1 * S, 2 * S]


def test_a_duplicate_odometry_stamp_uses_the_latest(wiring):
    node, wire = wiring
    wire.step(1 * S, x=0.0)
    for x in (0.1, 0.2):  # each waited for, so "received last" is well defined whatever DDS does
        received = len(node.odometry.poses)
        wire.odom.publish(ros_msg(pose_to_odometry(np.array([x, 0.0, 0.0]), 2 * S)))
        assert wait_for(lambda n=received: len(node.odometry.poses) > n), f"odometry {x} not received"
    wire.image.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), 2 * S)))
    assert wait_for(lambda: len(wire.poses) == 2)
    assert node.core.pose[0] == pytest.approx(0.2), "the odometry received last for the stamp"


def test_a_huge_odometry_jump_is_a_kidnap(wiring):
    node, wire = wiring
    jump = node.driver.max_odom_jump
    wire.step(1 * S, x=0.0)
    wire.step(2 * S, x=0.5)
    assert node.core.pose[0] == pytest.approx(0.5)
    wire.step(3 * S, x=0.5 + 1.5 * jump)
    assert node.core.pose[0] == pytest.approx(0.0), "reset, not moved by the jump"
    assert len(node.core.images) == 1
    wire.step(4 * S, x=0.7 + 1.5 * jump)
    assert node.core.pose[0] == pytest.approx(0.2)
