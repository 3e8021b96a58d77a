"""A camera's intrinsics and mounting, from ``sensor_msgs/CameraInfo`` and a ``/tf_static`` transform.

The readers take any object with the message's fields (a ``rosbags`` message or an rclpy one),
so they need no ROS. Refusals are one line (:class:`~vizloc_vision.errors.CameraInfoError`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from vizloc_msgs_py.pinhole import DISTORTION_MODELS, PLUMB_BOB
from vizloc_vision.errors import CameraInfoError
from vizloc_vision.params import Mount

__all__ = ["Intrinsics", "intrinsics_of", "mount_of"]

# A camera's roll beyond this (radians) cannot be expressed by the mount (height, pitch, yaw).
_MAX_ROLL = math.radians(2.0)


@dataclass(frozen=True)
class Intrinsics:
    """An image size, its camera matrix ``k`` (row-major 3 x 3) and distortion (ROS's model name and
    coefficients; no coefficients or all zero: none)."""

    width: int
    height: int
    k: tuple[float, ...]
    d: tuple[float, ...] = ()
    model: str = PLUMB_BOB

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the camera matrix is K everywhere
        """``(3, 3) float64``."""
        return np.asarray(self.k, dtype=np.float64).reshape(3, 3)

    @property
    def D(self) -> np.ndarray | None:  # noqa: N802 - as K
        """The coefficients, or None when there is no distortion."""
        return np.asarray(self.d, dtype=np.float64) if any(self.d) else None

    @classmethod
    def ideal(cls, K: np.ndarray, width: int, height: int) -> Intrinsics:
        """A distortion-free camera of matrix ``K``."""
        return cls(width, height, tuple(float(v) for v in np.asarray(K, dtype=np.float64).ravel()))


def intrinsics_of(msg: Any) -> Intrinsics:
    """The :class:`Intrinsics` of a ``CameraInfo``; refuses a zero or non-finite focal length, a
    principal point or size that is not a number, and an unsupported distortion model."""
    k = tuple(float(v) for v in np.asarray(msg.k, dtype=np.float64).ravel())
    width, height = int(msg.width), int(msg.height)
    if len(k) != 9 or not all(math.isfinite(v) for v in k):
        raise CameraInfoError("camera_info: K must hold 9 finite numbers")
    if k[0] <= 0.0 or k[4] <= 0.0:
        raise CameraInfoError(
            f"camera_info: focal length fx {k[0]:g}, fy {k[4]:g}: must be positive (an uncalibrated camera?)"
        )
    if width < 1 or height < 1:
        raise CameraInfoError(
            f"camera_info: image size {width} x {height} is empty (an uncalibrated camera?)"
        )
    d = tuple(float(v) for v in np.asarray(msg.d, dtype=np.float64).ravel())
    model = str(msg.distortion_model) or PLUMB_BOB
    if not all(math.isfinite(v) for v in d):
        raise CameraInfoError("camera_info: distortion coefficients hold NaN or inf")
    if any(d):
        if model not in DISTORTION_MODELS:
            raise CameraInfoError(
                f"camera_info: distortion model {model!r} is not supported ({', '.join(DISTORTION_MODELS)})"
            )
        if len(d) != DISTORTION_MODELS[model]:
            raise CameraInfoError(
                f"camera_info: {model} takes {DISTORTION_MODELS[model]} coefficients, got {len(d)}"
            )
    return Intrinsics(width, height, k, d if any(d) else (), model)


def mount_of(translation: np.ndarray, quaternion: np.ndarray, optical: bool) -> Mount:
    """The :class:`~vizloc_vision.params.Mount` of a camera frame at ``translation (3,)`` and rotation
    ``quaternion (x, y, z, w)`` in the robot's base frame. ``optical``: the frame is REP 103's optical
    frame (z forward, x right, y down); else a body-like camera frame (x forward, y left, z up).
    Refuses a roll (about the optical axis) of more than 2 degrees, and NaN."""
    t = np.asarray(translation, dtype=np.float64).reshape(3)
    qx, qy, qz, qw = (float(v) for v in np.asarray(quaternion, dtype=np.float64).reshape(4))
    norm = math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
    if not (np.all(np.isfinite(t)) and math.isfinite(norm)) or abs(norm - 1.0) > 1e-3:
        raise CameraInfoError("camera mount: transform holds NaN or a non-unit quaternion")
    qx, qy, qz, qw = qx / norm, qy / norm, qz / norm, qw / norm
    R = np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
            [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
            [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)],
        ]
    )
    if optical:  # columns: the camera's forward, left and up axes in the base frame
        R = np.column_stack([R[:, 2], -R[:, 0], -R[:, 1]])
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    yaw = math.atan2(R[1, 0], R[0, 0])
    roll = math.atan2(R[2, 1], R[2, 2])
    if abs(roll) > _MAX_ROLL:
        raise CameraInfoError(
            f"camera mount: roll {math.degrees(roll):.1f} degrees; only height, pitch and yaw are modelled"
        )
    return Mount(height=float(t[2]), pitch=pitch, forward=float(t[0]), left=float(t[1]), yaw=yaw)
