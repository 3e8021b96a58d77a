"""Intrinsics from camera_info and the camera mount from a transform (and from /tf_static's chain)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_msgs_py.pinhole import intrinsics
from vizloc_msgs_py.ros import messages
from vizloc_vision.camera_info import intrinsics_of, mount_of
from vizloc_vision.errors import CameraInfoError
from vizloc_vision.ros.camera_bag import _quaternion, mount_from_tf_static

K = intrinsics(320, 240, math.radians(60.0))


def _info(**changes):
    msg = messages.camera_info_msg(K, 320, 240, 0)
    for key, value in changes.items():
        setattr(msg, key, value)
    return msg


def test_intrinsics_of_a_camera_info():
    got = intrinsics_of(_info())
    assert (got.width, got.height) == (320, 240)
    np.testing.assert_allclose(got.K, K)
    assert got.D is None  # five zeros: no distortion
    d = np.array([-0.2, 0.05, 0.0, 0.0, 0.01])
    assert intrinsics_of(_info(d=d)).D is not None


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"k": np.zeros(9)}, "focal length fx 0, fy 0: must be positive"),
        ({"width": 0}, "is empty"),
        (
            {"d": np.array([0.1, 0, 0, 0]), "distortion_model": "equidistant"},
            "'equidistant' is not supported",
        ),
        ({"d": np.array([0.1, 0, 0, 0])}, "plumb_bob takes 5 coefficients, got 4"),
        ({"d": np.array([np.nan, 0, 0, 0, 0])}, "NaN"),
    ],
)
def test_unusable_camera_info_is_refused(changes, match):
    with pytest.raises(CameraInfoError, match=match):
        intrinsics_of(_info(**changes))


def _q(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def test_mount_of_a_body_like_camera_frame():
    m = mount_of(
        np.array([0.05, -0.01, 0.22]), _q(0.0, math.radians(10.0), math.radians(-3.0)), optical=False
    )
    assert (m.forward, m.left, m.height) == pytest.approx((0.05, -0.01, 0.22))
    assert m.pitch == pytest.approx(math.radians(10.0))  # REP 103: positive pitch about y looks down
    assert m.yaw == pytest.approx(math.radians(-3.0))


def test_mount_of_an_optical_frame():
    # the optical frame of a level camera: z forward (body x), x right (-y), y down (-z)
    R = np.column_stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]]).astype(float)
    m = mount_of(np.array([0.0, 0.0, 0.2]), _quaternion(R), optical=True)
    assert (m.height, m.pitch, m.yaw) == pytest.approx((0.2, 0.0, 0.0), abs=1e-12)


def test_a_rolled_camera_is_refused():
    with pytest.raises(CameraInfoError, match=r"roll 10\.0 degrees"):
        mount_of(np.zeros(3), _q(math.radians(10.0), 0.0, 0.0), optical=False)


def test_mount_from_a_tf_static_chain():
    Transform = messages.TYPESTORE.types["geometry_msgs/msg/Transform"]
    Stamped = messages.TYPESTORE.types["geometry_msgs/msg/TransformStamped"]
    TFMessage = messages.TYPESTORE.types["tf2_msgs/msg/TFMessage"]
    Vector3 = messages.TYPESTORE.types["geometry_msgs/msg/Vector3"]
    Quaternion = messages.TYPESTORE.types["geometry_msgs/msg/Quaternion"]

    def stamped(parent, child, xyz, q):
        t = Transform(
            translation=Vector3(x=xyz[0], y=xyz[1], z=xyz[2]),
            rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]),
        )
        return Stamped(header=messages._header(0, parent), child_frame_id=child, transform=t)

    R = np.column_stack([[0, -1, 0], [0, 0, -1], [1, 0, 0]]).astype(float)
    msg = TFMessage(
        transforms=[
            stamped("base_link", "camera_link", (0.03, 0.0, 0.25), _q(0.0, math.radians(5.0), 0.0)),
            stamped("camera_link", "camera_optical_frame", (0.0, 0.0, 0.0), _quaternion(R)),
        ]
    )
    m = mount_from_tf_static([msg], "camera_optical_frame")
    assert (m.forward, m.height, m.pitch) == pytest.approx((0.03, 0.25, math.radians(5.0)))
    assert mount_from_tf_static([msg], "camera_link").pitch == pytest.approx(math.radians(5.0))
    assert mount_from_tf_static([msg], "elsewhere") is None
