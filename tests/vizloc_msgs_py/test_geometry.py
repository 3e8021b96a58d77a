"""map -> odom: the transform that puts the odometry pose at the map pose."""

from __future__ import annotations

import numpy as np

from vizloc_msgs_py.geometry import compose, map_to_odom


def test_map_to_odom_composed_with_odometry_gives_the_map_pose():
    rng = np.random.default_rng(4)
    for _ in range(50):
        map_pose = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi)])
        odom_pose = np.array([*rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi)])
        transform = map_to_odom(map_pose, odom_pose)
        np.testing.assert_allclose(compose(transform, odom_pose), map_pose, atol=1e-12)


def test_map_to_odom_of_equal_poses_is_the_identity_and_of_a_shift_the_shift():
    pose = np.array([0.4, -1.1, 0.7])
    np.testing.assert_allclose(map_to_odom(pose, pose), [0.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(map_to_odom(np.array([1.0, 2.0, 0.0]), np.zeros(3)), [1.0, 2.0, 0.0])
