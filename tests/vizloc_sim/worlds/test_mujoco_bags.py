"""MuJoCo bags: the topics and messages a detector needs, the metadata, byte-for-byte determinism."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.pinhole import intrinsics
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import bag_metadata, bag_topics, read_messages, read_raw
from vizloc_msgs_py.ros.messages import odometry_to_pose, tf_to_transforms
from vizloc_sim.tools.bags import Frames
from vizloc_sim.tools.mujoco_bags import (
    CAMERA_IMAGE_RAW,
    CAMERA_INFO,
    MUJOCO_TOPICS,
    REFERENCE_ARGUMENTS,
    main,
    make_mujoco_bag,
)
from vizloc_sim.worlds.mjcf import WorldModel
from vizloc_sim.worlds.mujoco_world import MujocoParams

pytest.importorskip("mujoco")  # MUJOCO_GL=egl: conftest.py

SMALL = MujocoParams(model=WorldModel(width=64, height=48, fov=math.radians(56.9)))


@pytest.fixture(scope="module")
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "kidnap"
    n = make_mujoco_bag(path, "robocup", "kidnap", 3, 4, params=SMALL, kidnap_step=2)
    assert n == 4
    return path


def test_topics_and_counts(bag):
    assert list(bag_topics(bag)) == list(MUJOCO_TOPICS)
    counts: dict[str, int] = {}
    for message in read_raw(bag):
        counts[message.topic] = counts.get(message.topic, 0) + 1
    assert counts == {
        topics.FIELD_MARKERS: 1,
        topics.TF_STATIC: 1,
        **{t: 4 for t in (topics.ODOM, topics.TF, CAMERA_IMAGE_RAW, CAMERA_INFO, topics.GROUND_TRUTH)},
    }


def test_images_and_camera_info(bag):
    images = [m for m in read_messages(bag, [CAMERA_IMAGE_RAW])]
    infos = [m for m in read_messages(bag, [CAMERA_INFO])]
    for image, info in zip(images, infos, strict=True):
        msg = image.msg
        assert (msg.encoding, msg.height, msg.width, msg.step) == ("rgb8", 48, 64, 192)
        assert msg.header.frame_id == "camera" and len(msg.data) == 48 * 64 * 3
        assert image.stamp_ns == info.stamp_ns
        cam = info.msg
        assert (cam.height, cam.width, cam.distortion_model) == (48, 64, "plumb_bob")
        np.testing.assert_array_equal(cam.d, np.zeros(5))
        K = intrinsics(64, 48, math.radians(56.9))
        np.testing.assert_allclose(cam.k.reshape(3, 3), K)
        np.testing.assert_allclose(cam.p.reshape(3, 4)[:, :3], K)
    assert np.asarray(images[0].msg.data).std() > 0  # a picture, not a blank


def test_odometry_truth_and_tf(bag):
    odom = [odometry_to_pose(m.msg) for m in read_messages(bag, [topics.ODOM])]
    truth = [odometry_to_pose(m.msg) for m in read_messages(bag, [topics.GROUND_TRUTH])]
    assert odom[0] == pytest.approx([0, 0, 0])
    np.testing.assert_allclose(odom[2], odom[1])  # the kidnap at step 2: the odometry does not see it
    assert math.hypot(*(truth[2][:2] - truth[1][:2])) > 0.3
    (static,) = [m.msg for m in read_messages(bag, [topics.TF_STATIC])]
    (mount,) = static.transforms
    assert (mount.header.frame_id, mount.child_frame_id) == ("base_link", "camera")
    assert mount.transform.translation.z == pytest.approx(0.2)
    tf = [tf_to_transforms(m.msg) for m in read_messages(bag, [topics.TF])]
    assert [(t[1], t[2]) for t in tf[0]] == [("odom", "base_link"), ("map", "base_link_truth")]
    np.testing.assert_allclose(tf[3][0][3], odom[3])


def test_metadata_records_the_world_and_camera(bag):
    meta = bag_metadata(bag)
    assert meta["world"] == "mujoco" and meta["map"] == "robocup" and meta["scenario"] == "kidnap"
    assert (meta["seed"], meta["steps"], meta["kidnapped_steps"]) == ("3", "4", "2")
    assert float(meta["camera.alpha"]) == math.radians(56.9)
    assert (meta["camera.image_width"], meta["camera.image_height"]) == ("64", "48")
    assert float(meta["camera.mount_height"]) == 0.2 and float(meta["camera.pitch"]) == 0.0
    camera = contract_of(bag).camera  # what localize_bag reads: the row's field of view is the camera's
    assert camera.alpha == math.radians(56.9) and camera.width == 80


def test_same_seed_same_bytes(bag, tmp_path):
    again = tmp_path / "again"
    make_mujoco_bag(again, "robocup", "kidnap", 3, 4, params=SMALL, kidnap_step=2)
    first = [(m.topic, m.stamp_ns, m.data) for m in read_raw(bag)]
    second = [(m.topic, m.stamp_ns, m.data) for m in read_raw(again)]
    assert first == second


def test_the_mount_in_the_frames_must_be_the_models(tmp_path):
    with pytest.raises(VizlocError, match="camera_height"):
        make_mujoco_bag(
            tmp_path / "b", "robocup", "random_walk", 0, 1, params=SMALL, frames=Frames(camera_height=0.3)
        )


def test_reference_arguments_name_the_world():
    assert REFERENCE_ARGUMENTS[:2] == ("--world", "mujoco")
    assert "--map=robocup" in REFERENCE_ARGUMENTS


def test_the_command_line_writes_a_bag_with_its_options(tmp_path, capsys):
    out = tmp_path / "cli"
    argv = [str(out), "--steps", "2", "--seed", "4", "--model.width", "32", "--model.height", "24"]
    assert main([*argv, "--ball", "1.0", "1.0", "--model.light", "1.5"]) == 0
    meta = bag_metadata(out)
    assert (meta["camera.image_width"], meta["camera.image_height"], meta["steps"]) == ("32", "24", "2")
    assert '"light": 1.5' in meta["params"]
    assert main(argv) == 1  # exists
    assert capsys.readouterr().err.strip().endswith("already exists (use --overwrite to replace it)")


def test_the_command_line_refuses_bad_values_in_one_line(tmp_path, capsys):
    assert main([str(tmp_path / "bad"), "--model.light", "-1"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "light: must be in [0, 5], got -1" in err
    assert not (tmp_path / "bad").exists()


def test_the_command_line_without_egl_fails_in_one_line(tmp_path):
    env = {**os.environ, "MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/50_mesa.json"}
    command = [sys.executable, "-m", "vizloc_sim.tools.mujoco_bags", str(tmp_path / "b"), "--steps", "1"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=120, env=env, check=False)
    assert done.returncode == 1
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("mujoco_bags: error: MuJoCo world: ")
    assert "install EGL" in done.stderr
