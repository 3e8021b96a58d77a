"""Pixels to colour ids: the colour model's lookup table, applied through the illumination gains.

The gains and the 5-bit quantisation are folded into three 256-entry tables (one per channel,
``cv2.LUT``) that give each channel's share of the cell index, so a frame costs one ``cv2.LUT``,
two ``or`` and one table look-up per pixel.
"""

from __future__ import annotations

import cv2
import numpy as np

from vizloc_vision.colours import BITS, ColourModel

__all__ = ["Classifier"]

_SHIFTS = np.array([2 * BITS, BITS, 0], dtype=np.uint16)


class Classifier:
    """The per-pixel decision of a :class:`~vizloc_vision.colours.ColourModel` (see the module)."""

    def __init__(self, model: ColourModel, gate: float, min_intensity: float) -> None:
        self.model = model
        self.labels_lut, self.carpet_lut = model.lut(gate, min_intensity)
        self._tables: tuple[bytes, np.ndarray] | None = None

    def tables(self, gains: np.ndarray) -> np.ndarray:
        """``(1, 256, 3) uint16``: for each channel value, its gain-corrected cell-index share."""
        gains = np.asarray(gains, dtype=np.float64)
        key = gains.tobytes()
        if self._tables is None or self._tables[0] != key:
            scaled = np.clip(np.arange(256.0)[:, None] * gains[None, :] + 0.5, 0.0, 255.0).astype(np.uint16)
            self._tables = (key, ((scaled >> (8 - BITS)) << _SHIFTS).astype(np.uint16).reshape(1, 256, 3))
        return self._tables[1]

    def index(self, rgb: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """The cell index ``(...) uint16`` of each pixel of ``rgb (..., 3) uint8``."""
        shaped = rgb.reshape(-1, 1, 3) if rgb.ndim == 2 else rgb
        q: np.ndarray = cv2.LUT(np.ascontiguousarray(shaped), self.tables(gains))
        idx: np.ndarray = np.bitwise_or(np.bitwise_or(q[..., 0], q[..., 1]), q[..., 2])
        return idx.reshape(rgb.shape[:-1])

    def labels(self, rgb: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """Colour ids ``(H, W) uint8`` of an ``(H, W, 3) uint8`` RGB image (0: no beacon colour)."""
        out: np.ndarray = self.labels_lut[self.index(rgb, gains)]
        return out

    def is_carpet(self, pixels: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """Whether each of ``pixels (N, 3) uint8`` is carpet under ``gains``: ``(N,) bool``."""
        out: np.ndarray = self.carpet_lut[self.index(np.asarray(pixels, dtype=np.uint8), gains)]
        return out
