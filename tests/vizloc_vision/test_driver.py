"""The detector's loop: pairing with camera_info and every kind of bad input, one defect line each,
the good images around them still processed."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from vizloc_msgs_py import load_map
from vizloc_msgs_py.ros import messages
from vizloc_vision.detector import Detector
from vizloc_vision.driver import DetectorDriver

from .render import Scene, render

FIELD = load_map("robocup")
SCENE = Scene(FIELD)
POSE = (1.45, 1.2, 0.0)  # the blue beacon dead ahead: row pixel 40
IMAGE = render(SCENE, POSE)


def _image(stamp: int = 1_000_000_000, rgb: np.ndarray = IMAGE):
    return messages.rgb_to_image_raw(rgb, stamp, "camera")


def _info(stamp: int = 1_000_000_000, K=None, width=320, height=240):
    return messages.camera_info_msg(SCENE.camera.K if K is None else K, width, height, stamp, "camera")


def _driver() -> DetectorDriver:
    return DetectorDriver(Detector(FIELD))


def test_one_image_gives_the_row_stamped_as_the_image():
    out = _driver().step(_image(1_234), _info(1_234))
    assert out is not None and out.stamp == 1_234 and out.frame_id == "camera"
    assert out.row.shape == (80,) and out.row.dtype == np.uint8
    assert out.row[40] == 6 and np.count_nonzero(out.row) == 1
    assert out.detections_image.shape == (240, 320, 3)
    # the detection is drawn: the blue frame around the beacon
    assert (out.detections_image != IMAGE).any()


def test_bgr8_gives_the_same_row_as_rgb8():
    bgr = _image()
    bgr.encoding = "bgr8"
    bgr.data = np.ascontiguousarray(IMAGE[:, :, ::-1]).reshape(-1)
    np.testing.assert_array_equal(_driver().step(bgr, _info()).row, _driver().step(_image(), _info()).row)


def _bad(kind: str):
    image, info = _image(2_000_000_000), None
    if kind == "image_no_colour":
        image.encoding, image.step, image.data = "mono8", 320, np.zeros(320 * 240, np.uint8)
    elif kind == "image_encoding":
        image.encoding = "bayer_rggb8"
    elif kind == "image_size":
        image.data = image.data[:-7]
    elif kind == "camera_info_invalid":
        info = _info(2_000_000_000, K=np.zeros((3, 3)))
    elif kind == "camera_info_size":
        info = _info(2_000_000_000, width=640, height=480)
        info.k = np.asarray(info.k) * 2
    return image, info


@pytest.mark.parametrize(
    ("kind", "text"),
    [
        ("image_no_colour", "mono8 carries no colour"),
        ("image_encoding", "unknown encoding 'bayer_rggb8'"),
        ("image_size", "data holds 230393 bytes"),
        ("camera_info_size", "the image is 320 x 240, its camera_info 640 x 480"),
    ],
)
def test_bad_image_is_skipped_with_one_line_and_the_next_is_processed(kind, text):
    lines: list[str] = []
    driver = _driver()
    driver.defects.emit = lines.append
    assert driver.step(_image(1_000_000_000), _info()) is not None
    for i in range(3):  # three of a kind: one line, counted three times
        image, info = _bad(kind)
        image.header.stamp = messages.ns_to_stamp(2_000_000_000 + i)
        assert driver.step(image, info) is None
    assert driver.defects.count(kind) == 3
    mine = [
        line for line in lines if "changed mid-run" not in line
    ]  # a 640 x 480 camera_info is a change too
    assert len(mine) == 1 and text in mine[0] and "\n" not in mine[0]
    assert driver.defects.summary()[-1].startswith(f"3 x {kind}, first at stamp 2000000000 ns")
    if kind == "camera_info_size":  # the good camera_info again
        out = driver.step(_image(3_000_000_000), _info(3_000_000_000))
    else:
        out = driver.step(_image(3_000_000_000))
    assert out is not None and out.row[40] == 6


def test_images_before_any_camera_info_are_skipped():
    driver = _driver()
    assert driver.step(_image(1)) is None
    assert driver.step(_image(2)) is None
    assert driver.defects.count("no_camera_info") == 2
    assert driver.step(_image(3), _info(3)).row[40] == 6


def test_zero_focal_length_camera_info_is_ignored():
    driver = _driver()
    assert driver.step(_image(1), _info(1, K=np.zeros((3, 3)))) is None
    assert driver.defects.count("camera_info_invalid") == 1 and driver.defects.count("no_camera_info") == 1
    assert "focal length fx 0, fy 0" in driver.defects.summary()[0]
    assert driver.step(_image(2), _info(2)).row[40] == 6
    # a bad one after a good one: ignored, the good one stays in use
    out = driver.step(_image(3), _info(3, K=np.zeros((3, 3))))
    assert out is not None and out.row[40] == 6 and driver.defects.count("camera_info_invalid") == 2


def test_camera_info_changing_mid_run():
    """A new focal length mid-run: noted once; its intrinsics give the bearings, the row keeps the first
    camera's field of view (the camera recorded with the rows)."""
    driver = _driver()
    first = driver.step(_image(1), _info(1))
    alpha = driver.row_camera.alpha
    wider = render(Scene(FIELD, camera=_wide()), (1.45, 1.2, math.radians(10.0)))
    out = driver.step(_image(2, wider), _info(2, K=_wide().K))
    assert driver.defects.count("camera_info_changed") == 1
    assert "camera_info changed mid-run" in driver.defects.summary()[0]
    assert driver.row_camera.alpha == alpha
    # the beacon 10 degrees right of the heading: eq. 5 with the first camera's alpha
    assert out is not None and out.row[int(80 * (alpha / 2 + math.radians(10.0)) / alpha)] == 6
    assert first.row[40] == 6
    # the same camera_info again is no new change
    driver.step(_image(3, wider), _info(3, K=_wide().K))
    assert driver.defects.count("camera_info_changed") == 1


def _wide():
    from .render import camera_of

    return camera_of(320, 240, 75.0)


def test_messages_are_not_modified():
    image, info = _image(), _info()
    before = (copy.deepcopy(bytes(image.data)), tuple(info.k))
    _driver().step(image, info)
    assert (bytes(image.data), tuple(info.k)) == before
