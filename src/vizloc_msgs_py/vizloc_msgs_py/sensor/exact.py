"""The simulator's own image-noise likelihood (:mod:`vizloc_msgs_py.noise`), exactly.

``log p(real | ideal)`` for a noise-free ideal image and a received one: the offset is a
mixture over every shift (none with ``1 - P_offset``, each of the ``2 max_offset`` others
equally likely, pixels pushed off one edge lost, empty ones entering at the other), then
each pixel independently keeps its value with ``1 - P_mutation`` or flips (a beacon to
empty; empty to one of the palette's ``n_colours`` colours). A beacon's colour never
changes into another colour. This is what an ideal filter would weigh by; the exact-noise
oracle of the experiments uses it, the filters use cheaper models
(:mod:`vizloc_msgs_py.sensor.model`).
"""

from __future__ import annotations

import math

import numpy as np

from vizloc_msgs_py.noise import ImageNoise

__all__ = ["exact_log_likelihood"]


def exact_log_likelihood(
    ideal: np.ndarray, real: np.ndarray, noise: ImageNoise, n_colours: int
) -> np.ndarray:
    """``log p(real | ideal)`` under the simulator's image noise.

    ideal : (P, W) uint8 noise-free images; real : (W,) uint8
    returns : (P,) float64 (``-inf`` where the received image is impossible)
    """
    ideal = np.asarray(ideal)
    real = np.asarray(real)
    width = real.shape[0]
    keep, flip = math.log1p(-noise.p_mutation), math.log(max(noise.p_mutation, 1e-300))
    to_colour = flip - math.log(n_colours)
    total = np.full(ideal.shape[0], -np.inf)
    m = noise.max_offset
    for shift in range(-m, m + 1):
        prior = 1.0 - noise.p_offset if shift == 0 else noise.p_offset / (2 * m)
        if prior <= 0.0:
            continue
        shifted = np.zeros_like(ideal)
        if shift >= 0:
            shifted[:, shift:] = ideal[:, : width - shift]
        else:
            shifted[:, :shift] = ideal[:, -shift:]
        per_pixel = np.where(shifted == real, keep, np.where(real == 0, flip, to_colour))
        per_pixel[(shifted != real) & (shifted != 0) & (real != 0)] = -np.inf  # a colour never changes
        total = np.logaddexp(total, math.log(prior) + per_pixel.sum(axis=1))
    return total
