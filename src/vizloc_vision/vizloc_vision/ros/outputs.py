"""The detector's messages per image, for the node and ``detect_bag`` alike, stamped as the input:

- ``/camera/image``: the row, ``mono8``, height 1, width 80, each byte a colour id
  (:func:`vizloc_msgs_py.ros.messages.image_to_msg`, what the cone world publishes);
- ``/camera/detections_image``: ``rgb8``, the camera image with the detections drawn.
"""

from __future__ import annotations

from typing import Any

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_vision.driver import DetectorOutputs

__all__ = ["DETECTIONS_IMAGE", "output_messages"]

DETECTIONS_IMAGE = topics.CAMERA_DETECTIONS


def output_messages(outputs: DetectorOutputs) -> list[tuple[str, Any]]:
    """``[(topic, message)]`` of one image's outputs (the detections image when it was drawn)."""
    frame = outputs.frame_id or topics.FRAME_CAMERA
    out: list[tuple[str, Any]] = [
        (topics.CAMERA_IMAGE, messages.image_to_msg(outputs.row, outputs.stamp, frame))
    ]
    if outputs.detections_image is not None:
        out.append(
            (DETECTIONS_IMAGE, messages.rgb_to_image_raw(outputs.detections_image, outputs.stamp, frame))
        )
    return out
