"""Online adaptation to the illumination: per-channel gains that bring the carpet to its colour.

A global change of the light (brighter, darker, a warm tint) multiplies each channel of every
pixel by about the same factor (von Kries). The field's carpet fills the lower image, so its
observed colour gives those factors: ``gain_c = carpet_c / observed_c``. The carpet is observed
as the per-channel median of a sparse grid of pixels in the floor band (the lowest third of the
rows below the horizon), taken again over the pixels that the first gains classify as carpet
(beacons and lines in the band do not bias it; a band that is 90 % carpet at the first estimate is
taken as it is). An image updates the gains only when at least
``min_carpet_fraction`` of its band is carpet (a robot facing a wall keeps its gains), blended
geometrically with the previous gains by ``adapt_rate``. No file is needed; a colour file's
carpet RGB only sets the colour the gains aim at.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["CarpetGains", "CarpetTest", "floor_band"]

#: ``is_carpet(pixels (N, 3) uint8, gains (3,)) -> (N,) bool``: the colour model's carpet test.
CarpetTest = Callable[[np.ndarray, np.ndarray], np.ndarray]

_STRIDE = 4  # sample every 4th pixel of the band, in both directions
_MAX_GAIN = 8.0
_SURE = 0.9  # a band this much carpet at the first estimate needs no second one


def floor_band(height: int, horizon_row: float) -> slice:
    """The rows of the floor band: the lowest third of those below ``horizon_row`` (at least 4)."""
    top = max(0.0, min(float(height - 4), horizon_row + 1.0))
    start = int(top + 2.0 * (height - top) / 3.0)
    return slice(min(start, height - 4), height)


class CarpetGains:
    """The gains ``(3,) float64`` that map the observed carpet onto ``carpet_rgb``."""

    def __init__(
        self, carpet_rgb: tuple[float, float, float], adapt_rate: float, min_fraction: float
    ) -> None:
        self.carpet = np.asarray(carpet_rgb, dtype=np.float64)
        self.adapt_rate = adapt_rate
        self.min_fraction = min_fraction
        self.gains = np.ones(3)
        self.updated = False  # whether any image has set the gains yet

    def reset(self) -> None:
        """Forget the adaptation (gains 1)."""
        self.gains = np.ones(3)
        self.updated = False

    def update(self, rgb: np.ndarray, band: slice, is_carpet: CarpetTest) -> np.ndarray:
        """Update from one image ``(H, W, 3) uint8`` and return the gains to classify it with.

        ``is_carpet(pixels (N, 3) uint8, gains (3,)) -> (N,) bool`` is the colour model's carpet test.
        """
        if self.adapt_rate <= 0.0:
            return self.gains
        sample = rgb[band][::_STRIDE, ::_STRIDE].reshape(-1, 3)
        if sample.shape[0] < 8:
            return self.gains
        candidate = self._gains(np.median(sample, axis=0))
        carpet = is_carpet(sample, candidate)
        if _SURE * sample.shape[0] > np.count_nonzero(carpet) >= 8:  # not all carpet: again without the rest
            candidate = self._gains(np.median(sample[carpet], axis=0))
            carpet = is_carpet(sample, candidate)
        if np.count_nonzero(carpet) < self.min_fraction * sample.shape[0]:
            return self.gains
        if not self.updated or self.adapt_rate >= 1.0:
            self.gains = candidate
        else:
            self.gains = np.exp(
                (1.0 - self.adapt_rate) * np.log(self.gains) + self.adapt_rate * np.log(candidate)
            )
        self.updated = True
        return self.gains

    def _gains(self, observed: np.ndarray) -> np.ndarray:
        out: np.ndarray = np.clip(self.carpet / np.maximum(observed, 1.0), 1.0 / _MAX_GAIN, _MAX_GAIN)
        return out
