"""Image distance ``d`` between an ideal and a real image (paper eq. 4).

Eq. 4::

    d = ( sum_{i=1..B_ideal} d_i / B_real  +  sum_{j=1..B_real} d_j / B_ideal ) / 2

A *beacon of an image* is one non-zero pixel (one pixel per beacon, as the camera
model draws them); its colour is the pixel value. ``d_i`` is the distance in pixels
from beacon ``i`` of the ideal image to its corresponding beacon in the real image,
``d_j`` the same from the real image to the ideal one. The paper leaves some cases
open; vizloc decides them so:

- corresponding beacons are beacons of the same colour; where a colour appears more
  than once in the other image, the nearest pixel of that colour corresponds;
- a beacon whose colour does not appear in the other image gets the ``penalty``
  distance (default: the image width, 80 pixels);
- both images empty: ``d = 0``; exactly one empty: ``d = penalty`` (eq. 4 would
  divide by zero).

When both images hold the same number of beacons, eq. 4 is the mean of the two
directed mean distances. The result is in pixels.

Three forms, equal to one another: :func:`image_distance` on two plain images (the
readable reference); :func:`distances_to_image` for many ideal images in the pixel
representation of :mod:`vizloc_msgs_py.camera` against one real image, built on lookup
tables so that a million poses cost a few dozen array gathers; and
:meth:`vizloc_msgs_py.sensor.grid_cache.GridCache.distance` for a fixed grid of poses.
"""

from __future__ import annotations

import numpy as np

from vizloc_msgs_py.errors import ImageError

__all__ = ["DEFAULT_PENALTY", "distances_to_image", "image_beacons", "image_distance", "pixel_inputs"]

#: The distance given to a beacon with no counterpart: the paper's image width.
DEFAULT_PENALTY = 80.0


def image_beacons(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The beacons of an image: ``(pixels : (R,) int64, colours : (R,) uint8)``."""
    image = np.asarray(image)
    if image.ndim != 1:
        raise ImageError(f"image must be one row of pixels, got shape {image.shape}")
    pixels = np.flatnonzero(image)
    return pixels, image[pixels].astype(np.uint8)


def image_distance(ideal: np.ndarray, real: np.ndarray, penalty: float = DEFAULT_PENALTY) -> float:
    """Eq. 4 between two images ``(W,) uint8``, written plainly. Pixels."""
    ideal_px, ideal_col = image_beacons(ideal)
    real_px, real_col = image_beacons(real)
    n_ideal, n_real = len(ideal_px), len(real_px)
    if n_ideal == 0 and n_real == 0:
        return 0.0
    if n_ideal == 0 or n_real == 0:
        return float(penalty)

    def directed(src_px: np.ndarray, src_col: np.ndarray, dst_px: np.ndarray, dst_col: np.ndarray) -> float:
        total = 0.0
        for pixel, colour in zip(src_px, src_col, strict=True):
            same = dst_px[dst_col == colour]
            total += float(np.min(np.abs(same - pixel))) if len(same) else float(penalty)
        return total

    d_ideal = directed(ideal_px, ideal_col, real_px, real_col)
    d_real = directed(real_px, real_col, ideal_px, ideal_col)
    return (d_ideal / n_real + d_real / n_ideal) / 2.0


def pixel_inputs(
    pixels: np.ndarray, beacon_colour_ids: np.ndarray, real: np.ndarray, width: int | None
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
    """Checked inputs of the pixel-representation forms: ``(pixels, colours, width, real_px, real_col)``."""
    real = np.asarray(real)
    width = real.shape[0] if width is None else width
    if real.ndim != 1 or real.shape[0] != width:
        raise ImageError(f"real image must have shape ({width},), got {real.shape}")
    real_px, real_col = image_beacons(real)
    return np.asarray(pixels), np.asarray(beacon_colour_ids, dtype=np.uint8), width, real_px, real_col


def distances_to_image(
    pixels: np.ndarray,
    beacon_colour_ids: np.ndarray,
    real: np.ndarray,
    penalty: float = DEFAULT_PENALTY,
    width: int | None = None,
) -> np.ndarray:
    """Eq. 4 between many ideal images and one real image.

    pixels : (P, B) int, the ideal images in pixel representation (-1 = unseen)
    beacon_colour_ids : (B,) uint8, colour id of each map beacon
    real : (W,) uint8, the received image
    returns : (P,) float32, pixels

    Equal to :func:`image_distance` on the rendered ideal images.
    """
    pixels, colours, width, real_px, real_col = pixel_inputs(pixels, beacon_colour_ids, real, width)
    n_real = len(real_px)
    seen = pixels >= 0
    n_ideal = seen.sum(axis=1)
    positions = np.arange(width, dtype=np.float32)

    # Ideal -> real: for beacon b, a table over its pixel (index -1 = unseen -> 0).
    sum_ideal = np.zeros(pixels.shape[0], dtype=np.float32)
    for b, colour in enumerate(colours):
        targets = real_px[real_col == colour]
        table = np.zeros(width + 1, dtype=np.float32)
        if len(targets):
            table[:width] = np.min(np.abs(positions[:, None] - targets[None, :]), axis=1)
        else:
            table[:width] = penalty
        sum_ideal += table[pixels[:, b]]

    # Real -> ideal: for real beacon j, the nearest same-coloured visible beacon.
    sum_real = np.zeros(pixels.shape[0], dtype=np.float32)
    for pixel, colour in zip(real_px, real_col, strict=True):
        candidates = np.flatnonzero(colours == colour)
        if len(candidates) == 0:
            sum_real += penalty
            continue
        table = np.empty(width + 1, dtype=np.float32)
        table[:width] = np.abs(positions - pixel)
        table[width] = penalty
        nearest = table[pixels[:, candidates[0]]]
        for b in candidates[1:]:
            np.minimum(nearest, table[pixels[:, b]], out=nearest)
        sum_real += nearest

    with np.errstate(divide="ignore", invalid="ignore"):
        d = (sum_ideal / max(n_real, 1) + sum_real / np.maximum(n_ideal, 1)) / 2.0
    if n_real == 0:
        d = np.where(n_ideal == 0, 0.0, penalty)
    else:
        d = np.where(n_ideal == 0, penalty, d)
    return d.astype(np.float32)
