"""Planar pose algebra shared by the simulator and both localizers (numpy only).

Poses are ``(x, y, theta)``: metres and radians, theta counter-clockwise from +x.
An *increment* is a motion expressed in the robot's own frame at its start:
``(forward, lateral, rotation)``. Odometry gives the localizers two poses in the
``odom`` frame; :func:`relative_motion` turns them into the increment that each
filter then applies in its own hypothesis' frame (:func:`compose`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PoseEstimate", "compose", "map_to_odom", "relative_motion", "wrap_angle", "wrap_near"]


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles into ``(-pi, pi]``; a float for a scalar, else an array of the same shape."""
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def wrap_near(theta: np.ndarray) -> np.ndarray:
    """:func:`wrap_angle` in place for angles within one turn of ``(-pi, pi]`` (``(N,)``, the
    heading plus a step's rotation), by adding or subtracting 2 pi; any other input the general way."""
    if theta.size and not (-3.0 * math.pi < float(theta.min()) and float(theta.max()) <= 3.0 * math.pi):
        return np.asarray(wrap_angle(theta))
    theta[theta > math.pi] -= 2.0 * math.pi
    theta[theta <= -math.pi] += 2.0 * math.pi
    return theta


def relative_motion(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """The increment ``(forward, lateral, rotation)`` that takes pose ``start`` to ``end``.

    start, end : (..., 3) float
    returns : (..., 3) float64, rotation wrapped into (-pi, pi]
    """
    start = np.asarray(start, dtype=np.float64)
    end = np.asarray(end, dtype=np.float64)
    if start.ndim == 1 and end.ndim == 1:  # one pair (a driver's odometry, per image): on numpy
        # scalars, the same ufuncs and arithmetic, bit for bit, at a quarter of the arrays' cost
        dx1, dy1 = end[0] - start[0], end[1] - start[1]
        c1, s1 = np.cos(start[2]), np.sin(start[2])
        rotation = np.pi - np.mod(np.pi - (end[2] - start[2]), 2.0 * np.pi)  # wrap_angle
        return np.array([c1 * dx1 + s1 * dy1, -s1 * dx1 + c1 * dy1, rotation])
    dx = end[..., 0] - start[..., 0]
    dy = end[..., 1] - start[..., 1]
    c, s = np.cos(start[..., 2]), np.sin(start[..., 2])
    return np.stack([c * dx + s * dy, -s * dx + c * dy, wrap_angle(end[..., 2] - start[..., 2])], axis=-1)


def compose(poses: np.ndarray, increment: np.ndarray) -> np.ndarray:
    """Apply increments ``(forward, lateral, rotation)`` in each pose's own frame.

    poses : (..., 3) float; increment : (3,) or broadcastable (..., 3)
    returns : (..., 3) float64, theta wrapped into (-pi, pi]
    """
    poses = np.asarray(poses, dtype=np.float64)
    increment = np.asarray(increment, dtype=np.float64)
    c, s = np.cos(poses[..., 2]), np.sin(poses[..., 2])
    x = poses[..., 0] + c * increment[..., 0] - s * increment[..., 1]
    y = poses[..., 1] + s * increment[..., 0] + c * increment[..., 1]
    theta = wrap_angle(poses[..., 2] + increment[..., 2])
    return np.stack([x, y, theta], axis=-1)


def map_to_odom(map_pose: np.ndarray, odom_pose: np.ndarray) -> np.ndarray:
    """The ``map -> odom`` transform ``(x, y, theta)`` that puts the robot's odometry pose at its map pose.

    With ``T = map_to_odom(map_pose, odom_pose)``, ``compose(T, odom_pose) == map_pose`` (to rounding):
    the transform a localizer publishes on ``/tf`` (as nav2_amcl does) so that ``map -> odom -> base_link``
    gives its estimate. map_pose, odom_pose : (3,) float
    """
    map_pose = np.asarray(map_pose, dtype=np.float64)
    odom_pose = np.asarray(odom_pose, dtype=np.float64)
    theta = float(wrap_angle(map_pose[2] - odom_pose[2]))
    c, s = math.cos(theta), math.sin(theta)
    x = map_pose[0] - (c * odom_pose[0] - s * odom_pose[1])
    y = map_pose[1] - (s * odom_pose[0] + c * odom_pose[1])
    return np.array([x, y, theta])


@dataclass(frozen=True)
class PoseEstimate:
    """A localizer's estimate: pose ``(3,)`` and its ``(3, 3)`` covariance over ``(x, y, theta)``."""

    pose: np.ndarray
    cov: np.ndarray
