"""The per-beacon observation likelihood (beyond the paper).

Eq. 4 averages over beacons, so an image of three beacons, each one pixel off, scores
as well as an image of one beacon one pixel off, and one missing beacon of three
costs a third of the penalty whatever the rest. :class:`BeaconLikelihood` scores the
same correspondences as eq. 4 (:mod:`vizloc_msgs_py.sensor.eq4`: nearest beacon of the same colour, both directions) as
a product of per-beacon terms instead, the sensor model of the simulator's noise
(:mod:`vizloc_msgs_py.noise`) with a tolerance for the pose error of a grid cell or a
sample::

    log p(real | ideal) = sum_i log((1 - p_miss)  g(d_i) + p_miss)
                        + sum_j log((1 - p_false) g(d_j) + p_false),   g(d) = exp(-d^2 / (4 sigma^2))

with ``d_i``, ``d_j`` as in eq. 4 (``g = 0`` when the colour is absent from the other
image). A matched pair enters twice, so it weighs ``exp(-d^2 / (2 sigma^2))``: ``sigma``
is the deviation of a beacon's pixel in pixels. An ideal beacon with no counterpart
costs ``p_miss`` (the camera missed it), a received one with none ``p_false`` (a false
positive). A perfect match scores 0, and every beacon that agrees multiplies the
evidence. Whole-image offsets (``P_offset``) need no term of their own: the pixel is
linear in the bearing, so an offset of ``k`` pixels is exactly the image of the robot
turned by ``k alpha / W``, within the filters' heading tolerance. Three forms, equal to one another:
:func:`image_log_likelihood` (plain), :func:`log_likelihoods_to_image` (pixel
representation) and :meth:`vizloc_msgs_py.sensor.grid_cache.GridCache.log_likelihood` (a fixed grid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.params import check_ranges, param
from vizloc_msgs_py.sensor.eq4 import image_beacons, pixel_inputs

__all__ = ["BeaconLikelihood", "image_log_likelihood", "log_likelihoods_to_image"]


@dataclass(frozen=True)
class BeaconLikelihood:
    """The per-beacon observation likelihood (see the module docstring)."""

    sigma: float = param(
        1.0, "Per-beacon likelihood: deviation of a beacon's pixel (camera, pose error), pixels.", 1e-3, 1e3
    )
    p_miss: float = param(
        0.01, "Per-beacon likelihood: probability that a beacon in view is not in the image.", 1e-12, 0.5
    )
    p_false: float = param(
        0.002, "Per-beacon likelihood: probability of a received beacon the ideal image lacks.", 1e-12, 0.5
    )

    def __post_init__(self) -> None:
        check_ranges(self)

    def term(self, d: np.ndarray | float, floor: float) -> np.ndarray:
        """``log((1 - floor) g(d) + floor)`` for distances ``d`` in pixels (inf: no counterpart)."""
        g = np.exp(-np.square(np.asarray(d, dtype=np.float64)) / (4.0 * self.sigma**2))
        return np.log((1.0 - floor) * g + floor)

    def ideal_table(self, targets: np.ndarray, width: int) -> np.ndarray:
        """``(W + 1,) float32``: the term of an ideal beacon at each pixel against the received
        beacons of its colour ``targets``, less ``log p_miss`` (index ``W``, unseen: 0)."""
        table = np.zeros(width + 1, dtype=np.float32)
        if len(targets):
            near = np.min(np.abs(np.arange(width)[:, None] - np.asarray(targets)[None, :]), axis=1)
            table[:width] = self.term(near, self.p_miss) - math.log(self.p_miss)
        return table

    def real_table(self, target: int, width: int) -> np.ndarray:
        """``(W + 1,) float32``: the term of the received beacon at ``target`` if an ideal beacon
        of its colour were at each pixel, less ``log p_false`` (index ``W``, unseen: 0)."""
        table = np.zeros(width + 1, dtype=np.float32)
        table[:width] = self.term(np.abs(np.arange(width) - target), self.p_false) - math.log(self.p_false)
        return table

    def baseline(self, n_ideal: np.ndarray, n_real: int) -> np.ndarray:
        """The log-likelihood when no beacon has a counterpart, float32."""
        return (np.asarray(n_ideal, dtype=np.float32) * np.float32(math.log(self.p_miss))) + np.float32(
            n_real * math.log(self.p_false)
        )


def image_log_likelihood(ideal: np.ndarray, real: np.ndarray, model: BeaconLikelihood) -> float:
    """``log p(real | ideal)`` of the per-beacon likelihood on two plain images, written plainly."""
    ideal_px, ideal_col = image_beacons(ideal)
    real_px, real_col = image_beacons(real)

    def nearest(pixel: int, colour: int, px: np.ndarray, col: np.ndarray) -> float:
        same = px[col == colour]
        return float(np.min(np.abs(same - pixel))) if len(same) else math.inf

    total = 0.0
    for pixel, colour in zip(ideal_px, ideal_col, strict=True):
        total += float(model.term(nearest(pixel, colour, real_px, real_col), model.p_miss))
    for pixel, colour in zip(real_px, real_col, strict=True):
        total += float(model.term(nearest(pixel, colour, ideal_px, ideal_col), model.p_false))
    return total


def log_likelihoods_to_image(
    pixels: np.ndarray,
    beacon_colour_ids: np.ndarray,
    real: np.ndarray,
    model: BeaconLikelihood,
    width: int | None = None,
) -> np.ndarray:
    """The per-beacon log-likelihood of one real image for many ideal images.

    pixels : (P, B) int, the ideal images in pixel representation (-1 = unseen)
    beacon_colour_ids : (B,) uint8; real : (W,) uint8
    returns : (P,) float32, at most 0 (a perfect match)

    Equal to :func:`image_log_likelihood` on the rendered ideal images.
    """
    pixels, colours, width, real_px, real_col = pixel_inputs(pixels, beacon_colour_ids, real, width)
    out = model.baseline((pixels >= 0).sum(axis=1), len(real_px))
    for colour in np.unique(real_col):
        members = np.flatnonzero(colours == colour)
        if len(members) == 0:
            continue
        targets = real_px[real_col == colour]
        table = model.ideal_table(targets, width)
        for b in members:
            out += table[pixels[:, b]]
        for target in targets:
            table = model.real_table(int(target), width)
            best = table[pixels[:, members[0]]]
            for b in members[1:]:
                np.maximum(best, table[pixels[:, b]], out=best)
            out += best
    return out
