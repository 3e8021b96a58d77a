"""``make_bag --world mujoco``: the MuJoCo world chosen by name, its bag written; cone options refused."""

from __future__ import annotations

import pytest

from vizloc_msgs_py.ros.bagio import bag_metadata, bag_topics
from vizloc_sim.tools import make_bag
from vizloc_sim.tools.mujoco_bags import CAMERA_IMAGE_RAW, CAMERA_INFO

pytest.importorskip("mujoco")  # MUJOCO_GL=egl: conftest.py


def test_make_bag_world_mujoco_writes_a_mujoco_bag(tmp_path, capsys):
    out = tmp_path / "walk"
    assert make_bag.main([str(out), "--world", "mujoco", "--steps", "2", "--seed", "3"]) == 0
    assert "wrote" in capsys.readouterr().out
    assert {CAMERA_IMAGE_RAW, CAMERA_INFO} <= set(bag_topics(out))
    assert "/camera/image" not in bag_topics(out)  # the row is the detector's to make
    meta = bag_metadata(out)
    assert (meta["world"], meta["steps"], meta["seed"]) == ("mujoco", "2", "3")


def test_make_bag_world_cone_is_the_default(tmp_path):
    out = tmp_path / "cone"
    assert make_bag.main([str(out), "--steps", "2"]) == 0
    assert "/camera/image" in bag_topics(out) and CAMERA_IMAGE_RAW not in bag_topics(out)


def test_make_bag_world_mujoco_refuses_the_cone_worlds_noise(tmp_path, capsys):
    assert make_bag.main([str(tmp_path / "x"), "--world", "mujoco", "--motion-noise", "0.3"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--world mujoco: the cone world's simulator parameters" in err
