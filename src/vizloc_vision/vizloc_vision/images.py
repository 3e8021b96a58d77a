"""Camera images from their raw bytes (``sensor_msgs/Image`` fields) to ``(H, W, 3) uint8`` RGB.

The encodings cameras give (ROS ``sensor_msgs/image_encodings``): ``rgb8``, ``bgr8``,
``rgba8`` / ``bgra8`` (the alpha dropped), and YUV 4:2:2 in both byte orders: ``yuv422`` /
``uyvy`` (U Y0 V Y1, ROS's ``yuv422``) and ``yuv422_yuy2`` / ``yuyv`` (Y0 U Y1 V), converted
with OpenCV. ``mono8`` (and every other single-channel encoding) is refused: a grey image
carries no colour, and the beacons are told apart by their colour only. Rows may be padded
(``step`` larger than ``width`` times the pixel size); a ``data`` whose length disagrees with
``step * height``, or a ``step`` too short for the width, is refused with the numbers.
"""

from __future__ import annotations

import cv2
import numpy as np

from vizloc_msgs_py.errors import ImageError

__all__ = ["BYTES_PER_PIXEL", "GREY_ENCODINGS", "to_rgb"]

#: Bytes per pixel of each supported encoding.
BYTES_PER_PIXEL = {
    "rgb8": 3,
    "bgr8": 3,
    "rgba8": 4,
    "bgra8": 4,
    "yuv422": 2,
    "uyvy": 2,
    "yuv422_yuy2": 2,
    "yuyv": 2,
}
#: Single-channel encodings: refused, they carry no colour.
GREY_ENCODINGS = ("mono8", "mono16", "8UC1", "16UC1", "32FC1")
_YUV = {
    "yuv422": cv2.COLOR_YUV2RGB_UYVY,
    "uyvy": cv2.COLOR_YUV2RGB_UYVY,
    "yuv422_yuy2": cv2.COLOR_YUV2RGB_YUYV,
    "yuyv": cv2.COLOR_YUV2RGB_YUYV,
}


def to_rgb(encoding: str, height: int, width: int, step: int, data: bytes | np.ndarray) -> np.ndarray:
    """The image as ``(H, W, 3) uint8`` RGB (a view of ``data`` where no conversion is needed).

    Raises :class:`~vizloc_msgs_py.errors.ImageError` for mono8 (no colour), an unknown encoding,
    or a size that disagrees with the encoding.
    """
    if encoding in GREY_ENCODINGS:
        raise ImageError(
            f"image: encoding {encoding} carries no colour; the beacon detector needs a colour image "
            f"({', '.join(BYTES_PER_PIXEL)})"
        )
    bpp = BYTES_PER_PIXEL.get(encoding)
    if bpp is None:
        raise ImageError(f"image: unknown encoding {encoding!r} (supported: {', '.join(BYTES_PER_PIXEL)})")
    if height < 1 or width < 1:
        raise ImageError(f"image: empty ({width} x {height})")
    if bpp == 2 and width % 2:
        raise ImageError(f"image: {encoding} needs an even width, got {width}")
    if step < width * bpp:
        raise ImageError(
            f"image: step {step} is too short for {width} pixels of {encoding} ({width * bpp} bytes a row)"
        )
    buffer = np.frombuffer(data, dtype=np.uint8) if not isinstance(data, np.ndarray) else data.reshape(-1)
    if buffer.dtype != np.uint8:
        buffer = buffer.view(np.uint8)
    if buffer.size != step * height:
        raise ImageError(
            f"image: data holds {buffer.size} bytes, {width} x {height} {encoding} with step {step} "
            f"needs {step * height}"
        )
    rows = buffer.reshape(height, step)[:, : width * bpp]
    if bpp == 2:
        out: np.ndarray = cv2.cvtColor(np.ascontiguousarray(rows).reshape(height, width, 2), _YUV[encoding])
        return out
    pixels = rows.reshape(height, width, bpp)
    if encoding == "rgb8":
        return pixels
    if encoding == "rgba8":
        return pixels[:, :, :3]
    return np.ascontiguousarray(pixels[:, :, 2::-1])  # bgr8, bgra8: channels reversed
