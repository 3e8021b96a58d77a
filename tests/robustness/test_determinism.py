"""Determinism: make_bag with one seed gives the same messages; localize_bag gives the same estimates."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from tests.robustness.helpers import REFERENCE_BAG
from vizloc_msgs_py.ros.bagio import read_messages, read_raw
from vizloc_msgs_py.ros.messages import msg_to_pose, pose_array_to_poses
from vizloc_sim.tools import make_bag

ARGS = ["--scenario", "kidnap", "--steps", "30", "--motion-noise", "0.3", "--image-noise.p-offset", "0.2",
        "--image-noise.p-mutation", "0.01"]  # fmt: skip


def test_make_bag_same_seed_same_messages_other_seed_other_messages(tmp_path):
    for name, seed in (("a", "5"), ("b", "5"), ("c", "6")):
        assert make_bag.main([str(tmp_path / name), *ARGS, "--seed", seed]) == 0
    a, b, c = ([(m.topic, m.stamp_ns, m.data) for m in read_raw(tmp_path / n)] for n in "abc")
    assert len(a) > 100 and a == b
    assert a != c
    # the TF topics too: /tf once per image, /tf_static once
    assert [t for t, _, _ in a].count("/tf") == 30 and [t for t, _, _ in a].count("/tf_static") == 1
    assert [m for m in a if m[0] == "/tf"] != [m for m in c if m[0] == "/tf"]


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_localize_bag_twice_gives_identical_estimates(tmp_path, capsys, method):
    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    runs = []
    for name in ("one", "two"):
        assert main([str(REFERENCE_BAG), "--out", str(tmp_path / name), "--quiet"]) == 0
        pose_msgs = list(read_messages(tmp_path / name, [f"/{method}/pose"]))
        particle_msgs = list(read_messages(tmp_path / name, [f"/{method}/particles"]))
        poses = np.array([np.concatenate([p, c.ravel()]) for p, c in (msg_to_pose(m.msg) for m in pose_msgs)])
        particles = [pose_array_to_poses(m.msg) for m in particle_msgs]
        runs.append((poses, particles, [m.stamp_ns for m in pose_msgs]))
    (poses_a, particles_a, stamps_a), (poses_b, particles_b, stamps_b) = runs
    assert len(stamps_a) == 50 and stamps_a == stamps_b
    assert np.array_equal(poses_a, poses_b), "pose and covariance identical, bit for bit"
    assert len(particles_a) == len(particles_b)
    assert all(np.array_equal(x, y) for x, y in zip(particles_a, particles_b, strict=True))
