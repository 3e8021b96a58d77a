"""Pixels to colour ids: the colour model's lookup table, applied through the illumination gains.

The gains and the 5-bit quantisation are folded into three 256-entry tables (one per channel,
``cv2.LUT``) that give each channel's share of the cell index, so a frame costs one ``cv2.LUT``,
two ``or`` and one table look-up per pixel.

**Clipped pixels.** Where a channel of the raw pixel is at ``CLIP`` or more, the camera clipped it:
its true value is that or more. A bright orange reads (255, 178, 0): not a yellow's ratio of green to
red, but an orange's once its red is allowed to be brighter than 255. So a clipped pixel of a
saturated colour (its smallest channel less than ``SATURATED`` of its largest: not a white line or
wall) takes the class that its colour fits best with its clipped channels scaled up by 1 to 2.5;
when two classes fit it about equally well (squared distances within 1 of each other: a yellow
clipped in red alone fits an orange whose red is brighter still) it
is labelled :data:`WILD`, "a bright beacon colour", which the detector lets join the blob of the
colour it touches. A 16th bit of the cell index marks a clipped pixel; which of its channels are
clipped depends on the gains, so the clipped half of the table is rebuilt when the gains move by
more than 3 %.
"""

from __future__ import annotations

import cv2
import numpy as np

from vizloc_vision.colours import BITS, ColourModel, features

__all__ = ["CLIP", "SATURATED", "Classifier", "wild_label"]

_SHIFTS = np.array([2 * BITS, BITS, 0], dtype=np.uint16)
#: A raw channel value at or above this is taken as clipped by the camera.
CLIP = 250
#: A clipped pixel is a saturated colour (WILD) when its smallest channel is below this fraction of its largest.
SATURATED = 0.6
_CLIPPED_BIT = np.uint16(1 << (3 * BITS))
# The factors a clipped channel is tried at, and the change of gains that rebuilds the clipped half.
_SCALES = np.array([1.0, 1.1, 1.25, 1.4, 1.6, 1.8, 2.0, 2.5])
_REBUILD = 0.03
# Two classes whose best squared distances to a clipped colour differ by less than this both fit it.
_AMBIGUOUS = 1.0


class Classifier:
    """The per-pixel decision of a :class:`~vizloc_vision.colours.ColourModel` (see the module)."""

    def __init__(self, model: ColourModel, gate: float, min_intensity: float) -> None:
        self.model = model
        self.gate = gate
        self.base_labels, carpet = model.lut(gate, min_intensity)
        self.wild = wild_label(model)
        self.carpet_lut = np.concatenate([carpet, np.zeros_like(carpet)])
        self._ids = np.array([c.id for c in model.classes], dtype=np.uint8)
        self._lut: np.ndarray | None = None
        self._lut_gains = np.ones(3)
        self._tables: tuple[bytes, np.ndarray] | None = None

    def lut(self, gains: np.ndarray) -> np.ndarray:
        """The ``(65536,) uint8`` table for ``gains``: the colour model's lower half, the clipped upper half."""
        gains = np.asarray(gains, dtype=np.float64)
        if self._lut is None or float(np.max(np.abs(np.log(gains / self._lut_gains)))) > _REBUILD:
            self._lut = np.concatenate([self.base_labels, self._clipped_half(gains)])
            self._lut_gains = gains.copy()
        return self._lut

    def _clipped_half(self, gains: np.ndarray) -> np.ndarray:
        """Labels of the cells of pixels with a clipped channel (see the module docstring)."""
        step = 256 >> BITS
        index = np.arange(1 << BITS)
        r, g, b = np.meshgrid(index, index, index, indexing="ij")
        cells = np.stack([r, g, b], axis=-1).reshape(-1, 3)
        rgb = (cells + 0.5) * step
        clipped = (cells + 1) * step > CLIP * gains[None, :]  # the cell holds a clipped raw value
        saturated = rgb.min(axis=1) < SATURATED * rgb.max(axis=1)
        todo = np.flatnonzero(saturated & clipped.any(axis=1))
        out = self.base_labels.copy()
        if todo.size == 0 or not self.model.classes:
            return out
        scaled = rgb[None, todo, :] * np.where(clipped[None, todo, :], _SCALES[:, None, None], 1.0)
        f = features(scaled)
        d2 = np.stack([c.mahalanobis2(f).min(axis=0) for c in self.model.classes])  # (K, N)
        order = np.argsort(d2, axis=0)
        best = np.take_along_axis(d2, order[:1], axis=0)[0]
        second = (
            np.take_along_axis(d2, order[1:2], axis=0)[0] if d2.shape[0] > 1 else np.full(best.shape, np.inf)
        )
        labels = np.where(best <= self.gate, self._ids[order[0]], 0).astype(np.uint8)
        ambiguous = (best <= self.gate) & (second - best < _AMBIGUOUS)
        labels[ambiguous] = self.wild
        out[todo] = labels
        return out

    def tables(self, gains: np.ndarray) -> np.ndarray:
        """``(1, 256, 3) uint16``: for each channel value, its gain-corrected cell-index share."""
        gains = np.asarray(gains, dtype=np.float64)
        key = gains.tobytes()
        if self._tables is None or self._tables[0] != key:
            scaled = np.clip(np.arange(256.0)[:, None] * gains[None, :] + 0.5, 0.0, 255.0).astype(np.uint16)
            shares = ((scaled >> (8 - BITS)) << _SHIFTS).astype(np.uint16)
            shares[CLIP:] |= _CLIPPED_BIT
            self._tables = (key, shares.reshape(1, 256, 3))
        return self._tables[1]

    def index(self, rgb: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """The cell index ``(...) uint16`` of each pixel of ``rgb (..., 3) uint8``."""
        shaped = rgb.reshape(-1, 1, 3) if rgb.ndim == 2 else rgb
        q: np.ndarray = cv2.LUT(np.ascontiguousarray(shaped), self.tables(gains))
        idx: np.ndarray = np.bitwise_or(np.bitwise_or(q[..., 0], q[..., 1]), q[..., 2])
        return idx.reshape(rgb.shape[:-1])

    def labels(self, rgb: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """Colour ids ``(H, W) uint8`` of an ``(H, W, 3) uint8`` RGB image (0: no beacon colour)."""
        out: np.ndarray = self.lut(gains)[self.index(rgb, gains)]
        return out

    def is_carpet(self, pixels: np.ndarray, gains: np.ndarray) -> np.ndarray:
        """Whether each of ``pixels (N, 3) uint8`` is carpet under ``gains``: ``(N,) bool``."""
        out: np.ndarray = self.carpet_lut[self.index(np.asarray(pixels, dtype=np.uint8), gains)]
        return out


def wild_label(model: ColourModel) -> int:
    """The label of a clipped saturated pixel: the largest id (255 down) that no class of ``model`` has."""
    used = {c.id for c in model.classes}
    return next(v for v in range(255, 0, -1) if v not in used)
