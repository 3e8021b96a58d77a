"""The detections image, for people: the camera image with each blob framed and the row above it.

A beacon in the row is framed in its palette colour (2 pixels thick), a beacon left out of the row
(beyond ``L``, out of its view, hidden) in white, a refused blob in grey; the top strip is the
row itself, each of its pixels in its beacon's colour (black: no beacon).
"""

from __future__ import annotations

import cv2
import numpy as np

from vizloc_msgs_py.map_model import FieldMap
from vizloc_vision.detector import DetectionResult

__all__ = ["detections_image"]

_STRIP = 8  # rows of the row strip


def detections_image(rgb: np.ndarray, result: DetectionResult, field_map: FieldMap) -> np.ndarray:
    """``(H, W, 3) uint8`` RGB: ``rgb`` with the detections of ``result`` drawn (a copy)."""
    out = np.ascontiguousarray(rgb, dtype=np.uint8).copy()
    palette = {c.id: tuple(int(v) for v in c.rgb) for c in field_map.colours}
    for d in result.detections:
        x, y, w, h = d.bbox
        if d.column >= 0:
            colour, thickness = palette.get(d.colour_id, (255, 255, 255)), 2
        elif d.is_beacon:
            colour, thickness = (255, 255, 255), 1
        else:
            colour, thickness = (128, 128, 128), 1
        cv2.rectangle(out, (x, y), (x + w - 1, y + h - 1), colour, thickness)
    lut = np.zeros((256, 3), dtype=np.uint8)
    for colour_id, rgb_value in palette.items():
        lut[colour_id] = rgb_value
    strip = lut[result.row][None, :, :]
    width = out.shape[1]
    out[: min(_STRIP, out.shape[0])] = cv2.resize(
        strip, (width, min(_STRIP, out.shape[0])), interpolation=cv2.INTER_NEAREST
    )
    return out
