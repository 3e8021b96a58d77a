"""Wheel-encoder odometry of a differential drive: the pose from the two wheels' turned angles.

Each control period the encoders give the angle each wheel turned, ``d_left`` and ``d_right``
(radians, positive driving forward); the wheels' rims travelled ``s_l = R d_left`` and
``s_r = R d_right``. With the nominal wheel radius ``R`` and separation ``b`` the robot moved
``ds = (s_l + s_r) / 2`` along an arc while turning ``dtheta = (s_r - s_l) / b``; the exact arc
integration (chord of length ``2 ds / dtheta sin(dtheta / 2)`` along the mean heading) is used, so
a long period on a constant arc integrates without error. Odometry so integrated is exact when the
wheels roll without slipping; the robot's motion differs from it by the wheels' slip alone.
"""

from __future__ import annotations

import math

import numpy as np

from vizloc_msgs_py.geometry import wrap_angle

__all__ = ["integrate_wheels"]


def integrate_wheels(
    pose: np.ndarray, d_left: float, d_right: float, radius: float, separation: float
) -> np.ndarray:
    """The odometry pose ``(3,)`` after the wheels turned ``d_left`` / ``d_right`` radians from ``pose``."""
    s_l = radius * d_left
    s_r = radius * d_right
    ds = 0.5 * (s_l + s_r)
    dtheta = (s_r - s_l) / separation
    # chord of the arc: ds * sin(dtheta / 2) / (dtheta / 2), its limit ds on a straight line
    half = 0.5 * dtheta
    chord = ds if abs(half) < 1e-9 else ds * math.sin(half) / half
    heading = pose[2] + half
    return np.array(
        [
            pose[0] + chord * math.cos(heading),
            pose[1] + chord * math.sin(heading),
            wrap_angle(pose[2] + dtheta),
        ]
    )
