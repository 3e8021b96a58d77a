"""KLD sampling: a sample set as large as the belief's spread needs (Fox 2003; beyond the paper).

The paper's CONDENSATION (section 2.2) keeps ``N`` fixed. Fox ("Adapting the sample size in
particle filters through KLD-sampling", IJRR 2003) chooses the size of each new set instead:
if the true posterior were piecewise constant over the ``k`` histogram bins that the new
samples occupy, then with probability ``1 - delta`` the Kullback-Leibler divergence between
the sample-based estimate and it stays below ``epsilon`` once the set has

    n >= (k - 1) / (2 epsilon) * (1 - 2 / (9 (k - 1)) + sqrt(2 / (9 (k - 1))) z)^3

samples (:func:`kld_bound`; the Wilson-Hilferty approximation of the chi-square quantile,
``z`` the upper ``1 - delta`` standard-normal quantile). Samples are drawn one after the
other and the set is cut as soon as the bound for the bins seen so far is met
(:func:`kld_count`): a concentrated belief gets few samples, a spread one many.

Here the new samples are taken from a full draw of ``n_max`` parents in random order, and
their bins are those of the parents (the set before the next prediction): ``(x, y)`` cells
of ``bin_xy`` metres and heading bins of ``bin_theta`` radians.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["bin_keys", "kld_bound", "kld_count"]

#: Multiplier that packs the three bin indices into one integer key (more bins than any field has).
_KEY_BASE = 100_003


def kld_bound(k: ArrayLike, epsilon: float, z: float) -> NDArray[np.float64]:
    """Fox's sample-size bound for ``k`` occupied bins, same shape as ``k``, float64.

    ``ceil((k - 1) / (2 epsilon) * (1 - a + sqrt(a) z)^3)`` with ``a = 2 / (9 (k - 1))``; 1 where
    ``k <= 1`` (one bin needs one sample).
    """
    k = np.asarray(k, dtype=np.float64)
    km1 = np.maximum(k - 1.0, 1.0)
    a = 2.0 / (9.0 * km1)
    n = km1 / (2.0 * epsilon) * (1.0 - a + np.sqrt(a) * z) ** 3
    return np.where(k <= 1.0, 1.0, np.ceil(n))


def bin_keys(samples: NDArray[np.float64], bin_xy: float, bin_theta: float) -> NDArray[np.int64]:
    """One integer per histogram bin of ``samples : (N, 3)``, ``(N,) int64``.

    Bins are ``floor(x / bin_xy)``, ``floor(y / bin_xy)`` and ``floor((theta + pi) / bin_theta)``;
    two samples share a key exactly when they share all three.
    """
    ix = np.floor(samples[:, 0] / bin_xy).astype(np.int64)
    iy = np.floor(samples[:, 1] / bin_xy).astype(np.int64)
    it = np.floor((samples[:, 2] + math.pi) / bin_theta).astype(np.int64)
    keys: NDArray[np.int64] = (ix * _KEY_BASE + iy) * _KEY_BASE + it
    return keys


def kld_count(
    samples: NDArray[np.float64],
    *,
    bin_xy: float,
    bin_theta: float,
    epsilon: float,
    z: float,
    n_min: int,
    order: NDArray[np.intp] | None = None,
) -> int:
    """How many of ``samples : (M, 3)``, taken in order, KLD sampling keeps: ``1 <= n <= M``.

    The smallest ``n >= n_min`` with ``n >= kld_bound(k_n, epsilon, z)``, ``k_n`` the number of
    bins occupied by the first ``n`` samples; ``M`` (all) if there is none. The samples must be
    in random order (the draws of the new set, one after the other); with ``order : (M,)``, they
    are ``samples[order]`` (gathered only as far as needed).

    The first ``n_min`` are binned first: where the bound of their bins is at most ``n_min`` (a
    concentrated set, the tracking case), that is the answer and the rest is never binned.
    """
    m = samples.shape[0] if order is None else order.shape[0]

    def drawn(part: slice) -> NDArray[np.int64]:
        return bin_keys(samples[part] if order is None else samples[order[part]], bin_xy, bin_theta)

    head = n_min if 0 < n_min < m else m
    keys = drawn(slice(0, head))
    if head < m:
        if kld_bound(np.unique(keys).size, epsilon, z) <= n_min:
            return n_min
        keys = np.concatenate([keys, drawn(slice(head, None))])
    _, first = np.unique(keys, return_index=True)
    is_new = np.zeros(keys.shape[0], dtype=np.int64)
    is_new[first] = 1
    k = np.cumsum(is_new)
    n = np.arange(1, keys.shape[0] + 1)
    enough = (n >= kld_bound(k, epsilon, z)) & (n >= n_min)
    return int(np.argmax(enough)) + 1 if enough.any() else keys.shape[0]
