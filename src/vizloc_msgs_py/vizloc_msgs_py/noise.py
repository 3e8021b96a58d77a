"""Image noise of the paper's simulator (section 3): offset and mutation.

- ``P_offset``: with this probability the whole image is displaced by a random whole
  number of pixels, uniform in ``[-max_offset, max_offset]`` without 0. Pixels pushed
  off one edge are lost; those entering at the other edge are empty.
- ``P_mutation``: each pixel independently flips with this probability: a beacon
  pixel becomes empty (a false negative), an empty pixel takes a colour drawn
  uniformly from the map's palette (a false positive).

Offset is applied first, then mutation. Randomness comes only from the ``rng`` given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.params import check_ranges, param

__all__ = ["ImageNoise", "apply_noise"]


@dataclass(frozen=True)
class ImageNoise:
    """Sensor-noise parameters."""

    p_offset: float = param(0.0, "Probability that an image is displaced (the paper's P_offset).", 0.0, 1.0)
    max_offset: int = param(4, "Largest displacement in pixels when an offset happens.", 1, 4096)
    p_mutation: float = param(0.0, "Per-pixel flip probability (the paper's P_mutation).", 0.0, 1.0)

    def __post_init__(self) -> None:
        check_ranges(self)


def apply_noise(
    image: np.ndarray, noise: ImageNoise, colour_ids: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """A noisy copy of ``image : (W,) uint8``; ``colour_ids : (C,)`` is the palette for false positives."""
    out = np.asarray(image, dtype=np.uint8).copy()
    width = out.shape[0]
    if rng.random() < noise.p_offset:
        shift = int(rng.integers(1, noise.max_offset + 1)) * (1 if rng.random() < 0.5 else -1)
        shifted = np.zeros_like(out)
        if shift > 0:
            shifted[shift:] = out[: width - shift] if shift < width else shifted[shift:]
        else:
            shifted[: width + shift] = out[-shift:] if -shift < width else shifted[: width + shift]
        out = shifted
    flips = np.less(rng.random(width), noise.p_mutation)
    if flips.any():
        palette = np.asarray(colour_ids, dtype=np.uint8)
        new_colours = palette[rng.integers(0, len(palette), size=width)]
        out = np.where(flips, np.where(out == 0, new_colours, 0), out).astype(np.uint8)
    return out
