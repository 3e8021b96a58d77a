"""Image bytes to RGB: the camera encodings, padded rows, and the refusals."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from vizloc_msgs_py.errors import ImageError
from vizloc_vision.images import to_rgb

RNG = np.random.default_rng(7)
RGB = RNG.integers(0, 256, (6, 8, 3), dtype=np.uint8)


def test_rgb8_bgr8_rgba8_bgra8():
    np.testing.assert_array_equal(to_rgb("rgb8", 6, 8, 24, RGB.tobytes()), RGB)
    np.testing.assert_array_equal(to_rgb("bgr8", 6, 8, 24, RGB[:, :, ::-1].tobytes()), RGB)
    rgba = np.concatenate([RGB, np.full((6, 8, 1), 255, np.uint8)], axis=2)
    np.testing.assert_array_equal(to_rgb("rgba8", 6, 8, 32, rgba.tobytes()), RGB)
    bgra = np.concatenate([RGB[:, :, ::-1], np.full((6, 8, 1), 255, np.uint8)], axis=2)
    np.testing.assert_array_equal(to_rgb("bgra8", 6, 8, 32, bgra.tobytes()), RGB)


def test_padded_rows():
    padded = np.zeros((6, 30), np.uint8)
    padded[:, :24] = RGB.reshape(6, 24)
    np.testing.assert_array_equal(to_rgb("rgb8", 6, 8, 30, padded.tobytes()), RGB)


@pytest.mark.parametrize("encoding", ["yuv422", "yuyv"])
def test_yuv422_both_byte_orders(encoding):
    """A flat colour in 4:2:2 (UYVY for ROS's yuv422, YUYV for yuyv / yuv422_yuy2) converts back to it
    (its Y, U and V from OpenCV's own BT.601 conversion, I420's planes of a flat 2 x 2 image)."""
    colour = np.array([[[200, 60, 30]]], np.uint8)
    planes = cv2.cvtColor(np.tile(colour, (2, 2, 1)), cv2.COLOR_RGB2YUV_I420).ravel()
    y, u, v = planes[0], planes[4], planes[5]
    pair = [u, y, v, y] if encoding == "yuv422" else [y, u, y, v]
    data = np.tile(np.array(pair, np.uint8), 6 * 4)  # 6 rows of 8 pixels, 2 bytes a pixel
    out = to_rgb(encoding, 6, 8, 16, data.tobytes())
    assert out.shape == (6, 8, 3)
    np.testing.assert_allclose(out.reshape(-1, 3).astype(int), np.tile(colour.reshape(1, 3), (48, 1)), atol=3)
    same = to_rgb("yuv422_yuy2" if encoding == "yuyv" else "uyvy", 6, 8, 16, data.tobytes())
    np.testing.assert_array_equal(out, same)


def test_mono8_is_refused_for_carrying_no_colour():
    with pytest.raises(ImageError, match="mono8 carries no colour"):
        to_rgb("mono8", 6, 8, 8, bytes(48))


def test_unknown_encoding_is_refused():
    with pytest.raises(ImageError, match="unknown encoding 'bayer_rggb8'"):
        to_rgb("bayer_rggb8", 6, 8, 8, bytes(48))


@pytest.mark.parametrize(
    ("height", "width", "step", "size", "match"),
    [
        (6, 8, 24, 100, "data holds 100 bytes"),
        (6, 8, 20, 120, "step 20 is too short"),
        (0, 8, 24, 0, "empty"),
    ],
)
def test_size_disagreeing_with_encoding(height, width, step, size, match):
    with pytest.raises(ImageError, match=match):
        to_rgb("rgb8", height, width, step, bytes(size))


def test_yuv_needs_an_even_width():
    with pytest.raises(ImageError, match="even width"):
        to_rgb("yuv422", 2, 7, 14, bytes(28))
