"""Resampling with replacement in proportion to the weights (paper section 2.2, step 3).

Each scheme takes normalised or unnormalised weights ``(N,)`` and returns ``(n,)`` indices
into the weighted set: the parents of the ``n`` new samples. All are unbiased: the
expected number of offspring of sample ``i`` is ``n * w_i / sum(w)``. They differ in
variance (Douc & Cappé 2005):

- ``multinomial``: ``n`` independent draws, as in the paper. Highest variance.
- ``stratified``: one uniform draw inside each of ``n`` equal strata of ``[0, 1)``.
- ``systematic``: one uniform offset shared by the ``n`` strata; every count is
  ``floor(n w_i)`` or ``ceil(n w_i)``. Lowest variance, cheapest.
- ``residual``: ``floor(n w_i)`` copies deterministically, the rest multinomially from the
  residual weights.

With numba (:mod:`vizloc_msgs_py.jit`) ``systematic`` is one compiled loop (:func:`_systematic`): the
same cumulative sums (numpy's are taken in order too), offsets and search, so the same indices.

``multinomial``, ``stratified`` and ``systematic`` return sorted indices, ``residual`` a sorted
deterministic part then random draws; callers that need an exchangeable ordering (KLD
sampling, which stops part-way through) shuffle.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py import jit

__all__ = ["SCHEMES", "multinomial", "resample_indices", "residual", "stratified", "systematic"]


def _cumulative(weights: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cumulative weights normalised so the last entry is exactly 1."""
    cumsum = np.cumsum(weights, dtype=np.float64)
    cumsum /= cumsum[-1]
    cumsum[-1] = 1.0
    return cumsum


def _pick(cumsum: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.intp]:
    """Index ``i`` with ``cumsum[i-1] <= u < cumsum[i]`` for ``u : (n,)`` in ``[0, 1)``."""
    idx = np.searchsorted(cumsum, u, side="right")
    np.minimum(idx, cumsum.shape[0] - 1, out=idx)
    return idx


def multinomial(weights: NDArray[np.float64], n: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """``n`` independent draws ``(n,) int64``, sorted (the paper's "resampling with substitution").

    The ``n`` uniforms are drawn directly in sorted order (normalised cumulative sums of
    ``n + 1`` exponentials are the order statistics of ``n`` uniforms), so the search runs
    through the cumulative weights in order: the same distribution as unsorted draws,
    several times faster for large ``n``.
    """
    spacings = np.cumsum(rng.standard_exponential(n + 1))
    u = spacings[:n] / spacings[n]
    return _pick(_cumulative(weights), u)


def stratified(weights: NDArray[np.float64], n: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """One draw in each stratum ``[k/n, (k+1)/n)``; ``(n,) int64``, sorted."""
    u = (np.arange(n, dtype=np.float64) + rng.random(n)) / n
    return _pick(_cumulative(weights), u)


def systematic(weights: NDArray[np.float64], n: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """One shared offset for all strata; ``(n,) int64``, sorted."""
    offset = rng.random()
    if jit.AVAILABLE and weights.dtype == np.float64 and weights.shape[0]:
        return _systematic(weights, n, offset)
    u = (np.arange(n, dtype=np.float64) + offset) / n
    return _pick(_cumulative(weights), u)


@jit.jit
def _systematic(weights: NDArray[np.float64], n: int, offset: float) -> NDArray[np.intp]:
    """:func:`systematic`'s ``_pick(_cumulative(weights), (arange(n) + offset) / n)`` as one loop."""
    m = weights.shape[0]
    cumsum = np.empty(m)
    total = 0.0
    for i in range(m):
        total += weights[i]
        cumsum[i] = total
    last = cumsum[m - 1]
    for i in range(m):
        cumsum[i] /= last
    cumsum[m - 1] = 1.0
    out = np.empty(n, dtype=np.intp)
    i = 0
    for k in range(n):
        u = (np.float64(k) + offset) / n
        while i < m and cumsum[i] <= u:  # the first cumulative weight above u (searchsorted, right)
            i += 1
        out[k] = min(i, m - 1)
    return out


def residual(weights: NDArray[np.float64], n: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """``floor(n w_i)`` copies of each sample, the remainder drawn multinomially; ``(n,) int64``."""
    w = np.asarray(weights, dtype=np.float64)
    scaled = n * w / w.sum()
    counts = np.floor(scaled).astype(np.int64)
    rest = n - int(counts.sum())
    fixed = np.repeat(np.arange(w.shape[0]), counts)
    if rest <= 0:
        return fixed[:n]
    remainder = scaled - counts
    if remainder.sum() <= 0.0:  # only by round-off: spread the rest by the weights themselves
        remainder = w
    return np.concatenate([fixed, _pick(_cumulative(remainder), rng.random(rest))])


#: The schemes by parameter name.
SCHEMES: dict[str, Callable[[NDArray[np.float64], int, np.random.Generator], NDArray[np.intp]]] = {
    "multinomial": multinomial,
    "systematic": systematic,
    "stratified": stratified,
    "residual": residual,
}


def resample_indices(
    scheme: str, weights: NDArray[np.float64], n: int, rng: np.random.Generator
) -> NDArray[np.intp]:
    """Parents ``(n,) int64`` drawn by the named scheme (one of :data:`SCHEMES`)."""
    return SCHEMES[scheme](weights, n, rng)
