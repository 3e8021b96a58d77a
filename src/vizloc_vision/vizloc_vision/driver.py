"""The loop around the detector, shared by the ``beacon_detector`` node and ``detect_bag`` (no ROS).

:meth:`DetectorDriver.step` takes one ``sensor_msgs/Image`` and the ``sensor_msgs/CameraInfo``
that goes with it (any objects with those messages' fields: ``rosbags`` or rclpy messages), and
gives :class:`DetectorOutputs` (the row, the detections image, the detections), or None for an
image that cannot be used. The cases decided here, the same live and offline, each one a kind of
:class:`~vizloc_msgs_py.driver.Defects` (one line per kind, then counted):

- ``image_no_colour``: mono8 (and the other grey encodings): no colour to tell beacons apart, skipped;
- ``image_encoding``: an encoding the detector does not know: skipped;
- ``image_size``: a ``data`` or ``step`` that disagrees with the size and encoding: skipped;
- ``no_camera_info``: an image before any usable camera_info: skipped;
- ``camera_info_invalid``: a camera_info with a zero focal length, an empty size or an unsupported
  distortion: ignored (the previous one, if any, stays in use);
- ``camera_info_size``: an image whose size is not its camera_info's: skipped;
- ``camera_info_changed``: a usable camera_info other than the first: its intrinsics are used from
  then on for the bearings, and the row keeps the first camera's field of view (the row's camera,
  recorded once, stays true; beacons outside it are left out).

The row's camera (:attr:`DetectorDriver.row_camera`) is fixed by the first usable camera_info.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import Defects
from vizloc_msgs_py.errors import ImageError
from vizloc_vision.camera_info import Intrinsics, intrinsics_of
from vizloc_vision.detector import DetectionResult, Detector
from vizloc_vision.draw import detections_image
from vizloc_vision.errors import CameraInfoError
from vizloc_vision.images import BYTES_PER_PIXEL, GREY_ENCODINGS, to_rgb
from vizloc_vision.params import Mount

__all__ = ["DetectorDriver", "DetectorOutputs", "stamp_ns"]


def stamp_ns(stamp: Any) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


@dataclass
class DetectorOutputs:
    """One image's outputs: its stamp (ns) and frame, the row ``(W,) uint8``, the detections image
    ``(H, W, 3) uint8`` (None when not drawn), the detections, and the detector's time in ms."""

    stamp: int
    frame_id: str
    row: np.ndarray
    detections_image: np.ndarray | None
    result: DetectionResult
    compute_ms: float


class DetectorDriver:
    """Pairs images with their camera_info, guards both, runs the :class:`~vizloc_vision.detector.Detector`."""

    def __init__(self, detector: Detector, defects: Defects | None = None, draw: bool = True) -> None:
        self.detector = detector
        self.defects = Defects() if defects is None else defects
        self.draw = draw
        self.intrinsics: Intrinsics | None = None
        self.row_camera: Camera | None = None
        self._first: Intrinsics | None = None
        self._last_info: tuple[Any, ...] | None = None

    def set_mount(self, mount: Mount) -> None:
        """Use ``mount`` (from ``/tf_static``) from now on; the row's camera stays the first one's."""
        self.detector.mount = mount

    def camera_info(self, msg: Any) -> bool:
        """Take a camera_info; False when it cannot be used (noted as a defect)."""
        key = (tuple(msg.k), tuple(msg.d), str(msg.distortion_model), int(msg.width), int(msg.height))
        if key == self._last_info:
            return self.intrinsics is not None
        self._last_info = key
        stamp = stamp_ns(msg.header.stamp)
        try:
            intrinsics = intrinsics_of(msg)
        except CameraInfoError as error:
            self.defects.note("camera_info_invalid", stamp, f"camera_info ignored: {error}")
            return False
        if self._first is None:
            self._first = intrinsics
            self.row_camera = self.detector.row_camera(intrinsics)
        elif intrinsics != self.intrinsics:
            old = self.intrinsics or self._first
            self.defects.note(
                "camera_info_changed",
                stamp,
                f"camera_info changed mid-run ({old.width} x {old.height}, fx {old.K[0, 0]:g} -> "
                f"{intrinsics.width} x {intrinsics.height}, fx {intrinsics.K[0, 0]:g}): the new intrinsics "
                "give the bearings, the row keeps the first camera's field of view",
            )
        self.intrinsics = intrinsics
        return True

    def step(self, image: Any, info: Any | None = None) -> DetectorOutputs | None:
        """One image and (if given) its camera_info -> the outputs, or None when the image is skipped."""
        stamp = stamp_ns(image.header.stamp)
        if info is not None:
            self.camera_info(info)
        encoding, width, height = str(image.encoding), int(image.width), int(image.height)
        try:
            rgb = to_rgb(encoding, height, width, int(image.step), image.data)
        except ImageError as error:
            if encoding in BYTES_PER_PIXEL:
                kind = "image_size"
            else:
                kind = "image_no_colour" if encoding in GREY_ENCODINGS else "image_encoding"
            self.defects.note(kind, stamp, f"/camera/image_raw skipped: {error}")
            return None
        intrinsics = self.intrinsics
        if intrinsics is None or self.row_camera is None:
            self.defects.note("no_camera_info", stamp, "/camera/image_raw skipped: no usable camera_info yet")
            return None
        if (intrinsics.width, intrinsics.height) != (width, height):
            self.defects.note(
                "camera_info_size",
                stamp,
                f"/camera/image_raw skipped: the image is {width} x {height}, its camera_info "
                f"{intrinsics.width} x {intrinsics.height}",
            )
            return None
        started = time.perf_counter()
        result = self.detector.detect(rgb, intrinsics, alpha=self.row_camera.alpha)
        elapsed = 1000.0 * (time.perf_counter() - started)
        drawn = detections_image(rgb, result, self.detector.field) if self.draw else None
        return DetectorOutputs(stamp, str(image.header.frame_id), result.row, drawn, result, elapsed)
