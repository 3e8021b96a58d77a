"""detect_bag: a synthetic camera bag in, the rows and detections images out, everything else copied,
the row's camera in the metadata, bad input summarised; localize_bag reads the result."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_msgs_py import Camera, ideal_image, load_map, topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import bag_topics, read_messages, read_raw
from vizloc_vision.ros.detect_bag import main

from .bags import CAMERA_INFO, IMAGE_RAW, write_camera_bag
from .render import Scene

FIELD = load_map("robocup")
POSES = [
    (1.45, 1.2, 0.0),
    (1.45, 1.2, math.radians(12.0)),
    (1.0, 0.8, -1.0),
    (2.0, 1.8, 2.5),
    (0.8, 1.2, math.pi),
]


@pytest.fixture(scope="module")
def camera_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "camera"
    write_camera_bag(
        path, Scene(FIELD), POSES, metadata={"seed": "1000", "camera.alpha": "1.0471975511965976"}
    )
    return path


def test_rows_stamped_as_the_images_and_the_rest_copied(camera_bag, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(camera_bag), "--out", str(out)]) == 0
    assert "detect_bag: 5 rows of 5 images" in capsys.readouterr().out
    got = bag_topics(out)
    assert got[topics.CAMERA_IMAGE] == "sensor_msgs/msg/Image"
    assert got["/camera/detections_image"] == "sensor_msgs/msg/Image"
    for topic, msgtype in bag_topics(camera_bag).items():
        assert got[topic] == msgtype
        assert [m.data for m in read_raw(out, [topic])] == [m.data for m in read_raw(camera_bag, [topic])]
    rows = list(read_messages(out, [topics.CAMERA_IMAGE]))
    images = list(read_messages(camera_bag, [IMAGE_RAW]))
    assert [m.stamp_ns for m in rows] == [m.stamp_ns for m in images]
    camera = contract_of(out).camera
    assert camera == Camera(alpha=math.radians(60.0), L=2.5, width=80)
    for pose, row, image in zip(POSES, rows, images, strict=True):
        assert row.msg.header.stamp == image.msg.header.stamp and row.msg.header.frame_id == "camera"
        assert (row.msg.encoding, row.msg.height, row.msg.width) == ("mono8", 1, 80)
        np.testing.assert_array_equal(messages.msg_to_image(row.msg), ideal_image(FIELD, pose, camera))
    drawn = list(read_messages(out, ["/camera/detections_image"]))
    assert len(drawn) == 5 and drawn[0].msg.encoding == "rgb8" and drawn[0].msg.width == 320
    metadata = contract_of(out).metadata
    assert metadata["seed"] == "1000" and metadata["map"] == "robocup"
    assert metadata["detector.colours"] == "palette" and float(metadata["detector.median_compute_ms"]) > 0.0


def test_localize_bag_reads_the_rows(camera_bag, tmp_path):
    from vizloc_msgs_py.ros.localize_bag import load_inputs

    out = tmp_path / "out"
    assert main([str(camera_bag), "--out", str(out)]) == 0
    inputs = load_inputs(out, contract_of(out).camera.width)
    assert len(inputs.images) == 5 and not inputs.defects.kinds


def test_bad_input_is_summarised_one_line_per_kind(tmp_path, capsys):
    def edit(index, image, info):
        if index == 1:
            image.encoding, image.step, image.data = "mono8", 320, np.zeros(320 * 240, np.uint8)
        elif index == 2:
            info.k = np.zeros(9)
        elif index == 3:
            image.data = image.data[:1000]
        return image, info

    source = tmp_path / "bad"
    write_camera_bag(source, Scene(FIELD), POSES + POSES[:1], edit=edit)
    out = tmp_path / "out"
    assert main([str(source), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    warnings = [line for line in captured.err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 3
    assert any("1 x image_no_colour" in w and "carries no colour" in w for w in warnings)
    assert any("1 x camera_info_invalid" in w and "focal length" in w for w in warnings)
    assert any("1 x image_size" in w for w in warnings)
    # image 2's camera_info was ignored: the first one serves it; only images 1 and 3 are lost
    assert "detect_bag: 4 rows of 6 images" in captured.out
    assert len(list(read_raw(out, [CAMERA_INFO]))) == 6  # copied as they were


def test_no_camera_info_at_all(tmp_path, capsys):
    source = tmp_path / "noinfo"
    write_camera_bag(source, Scene(FIELD), POSES[:2], edit=lambda i, image, info: (image, None))
    assert main([str(source), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "2 x no_camera_info" in err and "no usable /camera/image_raw (2 images)" in err


def test_a_bag_without_images_or_with_rows_is_refused(camera_bag, tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(camera_bag), "--out", str(out)]) == 0
    assert main([str(out), "--out", str(tmp_path / "again")]) == 1
    assert "already has /camera/image" in capsys.readouterr().err


def test_tf_static_mount_is_used(tmp_path):
    """A camera 30 cm high (on /tf_static): with the mount from the bag the ranges are right; told to
    ignore it (the 20 cm default), the model check refuses the beacons."""
    from vizloc_vision.params import Mount

    source = tmp_path / "high"
    scene = Scene(FIELD, mount=Mount(height=0.3))
    write_camera_bag(source, scene, POSES[:1])
    assert main([str(source), "--out", str(tmp_path / "a")]) == 0
    row = messages.msg_to_image(next(iter(read_messages(tmp_path / "a", [topics.CAMERA_IMAGE]))).msg)
    assert row[40] == 6
    assert main([str(source), "--out", str(tmp_path / "b"), "--no-tf-static"]) == 0
    row = messages.msg_to_image(next(iter(read_messages(tmp_path / "b", [topics.CAMERA_IMAGE]))).msg)
    assert not row.any()
