"""The pose estimate of the probability cube (paper section 2.1), as functions over the cube array.

The paper takes the most probable cell of the cube as the robot's pose. After eq. 1-3 each
cell holds ``log r_map``, the log-odds of "the robot is in this cell"; the odds ``r_map`` are,
up to a constant, that cell's posterior under a uniform prior (in the normalised mode the cube
holds ``log bel`` and ``exp(log bel)`` is the posterior up to a constant). Here:

- :func:`mode`: the most probable cell. The cube's clamps make many cells tie at the ceiling;
  among the tied ones the cell whose 3 x 3 x 3 neighbourhood holds the most odds wins.
- :func:`window_estimate`: the mode refined by the odds-weighted mean of the cells in a
  window around it, with their weighted covariance, its position and heading floored at the spread
  of a pose uniform over one cell (:func:`cell_variance`: ``res^2 / 12``, ``dtheta^2 / 12``;
  :func:`marginal_floored_covariance`). A floor, not a sum: the spread of the cell centres already holds
  the spread of a belief over several cells (adding the cell's variance to it counts it twice,
  and made the published covariance cautious: median 2-D NEES 0.66 against 0.82 with the floor,
  best preset, 30% motion noise, seeds 1000-1019); a belief on one cell, or on a line of cells
  in any direction, still gets the cell's own spread across it.
- :func:`top_indices`: the most probable cells, most probable first (the grid's particles).

The heading axis is circular; the cube may be stored rolled (physical slice ``k`` holding
logical heading ``(k + offset) mod NT``, :mod:`vizloc_bayes.motion`): these functions work on
physical indices and leave the offset to the caller.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "cell_variance",
    "cells_at_least",
    "floored_covariance",
    "marginal_floored_covariance",
    "mode",
    "slice_peaks",
    "top_indices",
    "window_estimate",
]

#: Cells within this much log-odds of the maximum count as tied with it.
TIE_TOLERANCE = 1e-3
#: At most this many tied cells (evenly sampled) are scored by :func:`mode`.
MAX_TIED = 20_000


def cell_variance(resolution: float, dtheta: float) -> NDArray[np.float64]:
    """``(3,) float64``: the variance of a pose uniform over one cell, ``(res^2, res^2, dtheta^2) / 12``."""
    return np.array([resolution**2 / 12, resolution**2 / 12, dtheta**2 / 12])


#: The 27 offsets ``(dk, di, dj)`` of a cell's 3 x 3 x 3 neighbourhood, in the order they are summed.
_NEIGHBOURS = np.array([(dk, di, dj) for dk in (-1, 0, 1) for di in (-1, 0, 1) for dj in (-1, 0, 1)])


#: :func:`cells_at_least` reads the slices in at most this many runs (else the whole cube, in one pass).
_MAX_RUNS = 16


def slice_peaks(cube: NDArray[np.float32]) -> NDArray[np.float32]:
    """``(NT,) float32``: the largest value of each heading slice of ``cube : (NT, NX, NY)``."""
    peaks: NDArray[np.float32] = cube.reshape(cube.shape[0], -1).max(axis=1)
    return peaks


def cells_at_least(
    cube: NDArray[np.float32], peaks: NDArray[np.float32], threshold: np.floating
) -> NDArray[np.intp]:
    """Flat indices (ascending) of the cells of ``cube`` ``>= threshold``, as
    ``np.flatnonzero(cube.reshape(-1) >= threshold)``, reading only the slices whose peak
    (:func:`slice_peaks`) reaches it (a concentrated belief: a few slices, not the cube)."""
    flat = cube.reshape(-1)
    wanted = peaks >= threshold
    runs = slice_runs(wanted)
    if np.count_nonzero(wanted) * 2 > len(peaks) or len(runs) > _MAX_RUNS // 2:
        found: NDArray[np.intp] = np.flatnonzero(flat >= threshold)
        return found
    per = flat.shape[0] // cube.shape[0]
    parts = [np.flatnonzero(flat[a * per : b * per] >= threshold) + a * per for a, b in runs]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.intp)


def slice_runs(wanted: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """``[(start, stop)]``: the runs of consecutive True slices of ``wanted : (NT,) bool``.

    The runs of equal values alternate, so the True ones are every other run from the first True one
    (no look-up per run: numpy's scalar indexing would be most of the cost here).
    """
    if len(wanted) == 0:
        return []
    change = np.flatnonzero(wanted[1:] != wanted[:-1]) + 1
    bounds = [0, *change.tolist(), len(wanted)]
    first = 0 if wanted[0] else 1
    return list(zip(bounds[first:-1:2], bounds[first + 1 :: 2], strict=True))


def mode(cube: NDArray[np.float32], peaks: NDArray[np.float32] | None = None) -> tuple[int, int, int]:
    """The most probable cell ``(k, i, j)`` of ``cube : (NT, NX, NY) float32`` (heading axis circular).

    Cells within :data:`TIE_TOLERANCE` of the maximum are tied; among them (at most
    :data:`MAX_TIED`, evenly sampled in flat order) the one whose 3 x 3 x 3 neighbourhood
    (wrapping in heading, cut at the x and y edges) has the largest sum of
    ``exp(value - max)`` wins; among equal sums the first in flat order. ``peaks``: the cube's
    :func:`slice_peaks`, if the caller has them.
    """
    nt, nx, ny = cube.shape
    peaks = slice_peaks(cube) if peaks is None else peaks
    top = peaks.max()
    tied = cells_at_least(cube, peaks, top - TIE_TOLERANCE)
    if len(tied) > MAX_TIED:
        tied = tied[np.linspace(0, len(tied) - 1, MAX_TIED).round().astype(np.int64)]
    if len(tied) == 1:
        k0, i0, j0 = np.unravel_index(int(tied[0]), cube.shape)
        return int(k0), int(i0), int(j0)
    k, i, j = np.unravel_index(tied, cube.shape)
    kk = (k[None, :] + _NEIGHBOURS[:, 0:1]) % nt  # (27, T): all the neighbourhoods in one gather
    ii = i[None, :] + _NEIGHBOURS[:, 1:2]
    jj = j[None, :] + _NEIGHBOURS[:, 2:3]
    inside = (ii >= 0) & (ii < nx) & (jj >= 0) & (jj < ny)
    values = cube[kk, np.clip(ii, 0, nx - 1), np.clip(jj, 0, ny - 1)]
    terms = np.where(inside, np.exp(values.astype(np.float64) - top), 0.0)
    score = np.zeros(len(tied))
    for row in terms:  # summed in the neighbours' order, as one would by hand
        score += row
    best = int(np.argmax(score))
    return int(k[best]), int(i[best]), int(j[best])


def window_estimate(
    cube: NDArray[np.float32],
    cell: tuple[int, int, int],
    *,
    half_xy: int,
    half_t: int,
    xs: NDArray[np.float64],
    ys: NDArray[np.float64],
    resolution: float,
    dtheta: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The odds-weighted mean and covariance of the window around ``cell = (k, i, j)``.

    cube : (NT, NX, NY) float32, log-odds (or log-belief); weights ``exp(value - max)``
    half_xy : half-width in x and y, cells (cut at the edges); half_t : in heading, cells
        (circular; at most ``(NT - 1) // 2``)
    xs : (NX,) and ys : (NY,) float64, the cell centres, metres; ``dtheta`` the heading cell, radians
    returns : mean ``(3,)`` = (x, y, heading *relative to slice k*, radians) and cov ``(3, 3)``,
        the weighted covariance, its marginals floored at :func:`cell_variance`
        (:func:`marginal_floored_covariance`)
    """
    nt, nx, ny = cube.shape
    k, i, j = cell
    half_t = min(half_t, (nt - 1) // 2)
    i0, i1 = max(0, i - half_xy), min(nx, i + half_xy + 1)
    j0, j1 = max(0, j - half_xy), min(ny, j + half_xy + 1)
    ks = (k + np.arange(-half_t, half_t + 1)) % nt
    window = cube[ks, i0:i1, j0:j1].astype(np.float64)
    weights = np.exp(window - window.max())
    weights /= weights.sum()
    dt = np.arange(-half_t, half_t + 1) * dtheta
    gx = xs[i0:i1][None, :, None]
    gy = ys[j0:j1][None, None, :]
    gt = dt[:, None, None]
    mean = np.array([(weights * gx).sum(), (weights * gy).sum(), (weights * gt).sum()])
    devs = [gx - mean[0], gy - mean[1], gt - mean[2]]
    cov = np.empty((3, 3))
    for a in range(3):
        for b in range(a, 3):
            cov[a, b] = cov[b, a] = float((weights * devs[a] * devs[b]).sum())
    return mean, marginal_floored_covariance(cov, cell_variance(resolution, dtheta))


def floored_covariance(cov: NDArray[np.float64], floor: NDArray[np.float64]) -> NDArray[np.float64]:
    """``cov (3, 3)`` with its spread in every direction of (x, y, heading) at least that of
    ``diag(floor) (3,)``.

    In units where the floor is the identity (each axis divided by its floor's deviation: a cell
    becomes a unit cube, whose spread is the same in every direction), the eigenvalues below 1
    are raised to 1 and the rest kept; an axis-aligned ``cov`` thus has each variance raised to at
    least its floor. The result is symmetric positive definite. The grid's self-tuning noise reads the
    estimate through it (:mod:`vizloc_bayes.adapt` inverts it: a direction left narrow would carry
    information no cell resolves); the published covariance floors the marginals only
    (:func:`marginal_floored_covariance`).
    """
    return _raised(cov, floor)


def _raised(cov: NDArray[np.float64], floor: NDArray[np.float64]) -> NDArray[np.float64]:
    """``cov (D, D)`` with its eigenvalues below 1 raised to 1 in units where ``diag(floor) (D,)`` is the
    identity."""
    scale = np.sqrt(floor)
    unit = cov / np.outer(scale, scale)
    values, vectors = np.linalg.eigh(0.5 * (unit + unit.T))
    raised: NDArray[np.float64] = ((vectors * np.maximum(values, 1.0)) @ vectors.T) * np.outer(scale, scale)
    return raised


def marginal_floored_covariance(cov: NDArray[np.float64], floor: NDArray[np.float64]) -> NDArray[np.float64]:
    """``cov (3, 3)`` with its position spread at least that of ``diag(floor[:2])`` in every direction
    of the plane and its heading variance at least ``floor[2]``: the covariance the grid publishes.

    In units where the position floor is the identity (a cell's footprint, whose spread is the same in
    every direction), the position block's eigenvalues below 1 are raised to 1; the heading variance is
    raised to its floor; the covariances between position and heading are kept. What is added is
    positive semidefinite, so the result is at least ``cov`` in every direction. Where the two
    marginals alone leave a direction of (x, y, heading) with no spread (a belief on two cells along a
    diagonal of position and heading, both marginals above a cell's), it is :func:`floored_covariance`.
    The result is symmetric positive definite.

    The marginals, not every direction: position and heading correlate under bearings (a sideways
    error is a heading error), and a floor in all three directions raised the position marginal past
    a cell's spread (the best grid on camera walks, seeds 1000-1011: median 2-D NEES 0.72 with it,
    0.83 with the marginals floored, the estimates the same).
    """
    cov = 0.5 * (cov + cov.T)
    out = cov.copy()
    out[:2, :2] = _raised(cov[:2, :2], floor[:2])
    out[2, 2] = max(cov[2, 2], floor[2])
    whole = np.sqrt(floor)
    if np.linalg.eigvalsh(out / np.outer(whole, whole)).min() > 1e-9:
        return out
    return floored_covariance(cov, floor)


def top_indices(
    values: NDArray[np.float32], count: int, peaks: NDArray[np.float32] | None = None
) -> NDArray[np.intp]:
    """Indices of the ``count`` largest of ``values : (N,)``, largest first (``count <= N``).

    A threshold from a strided sample keeps the exact selection to few candidates. Where
    many values tie at the threshold (a cube mostly at the floor), the tied ones are taken
    evenly spread over the array (in index order after the larger ones). ``peaks``: when
    ``values`` is a flattened cube, its :func:`slice_peaks`; the cells above a threshold are then
    looked for in the slices that reach it only (:func:`cells_at_least`).
    """
    n = values.shape[0]

    def above_of(threshold: np.floating) -> NDArray[np.intp]:
        if peaks is None:
            return np.flatnonzero(values > threshold)
        cube = values.reshape(len(peaks), -1)
        return cells_at_least(cube, peaks, np.nextafter(threshold, np.inf, dtype=values.dtype))

    stride = 64 if n > 4096 else 1
    sample = np.sort(values[::stride])[::-1]  # largest first
    rank = min(len(sample) - 1, 2 * (count // stride) + 4)
    threshold = sample[rank]
    above = above_of(threshold)
    # a clustered belief puts fewer cells above the sample's threshold than the stride promises:
    # lower it (a few passes) rather than sort the cells below it
    while len(above) < count and threshold > sample[-1]:
        rank = min(len(sample) - 1, 4 * rank + 4)
        threshold = sample[rank]
        above = above_of(threshold)
    while len(above) >= 4 * count + 4096:  # the sample misjudged: raise the threshold
        threshold = np.partition(values[above], len(above) - count)[len(above) - count]
        above = above_of(threshold)
        if len(above) < count:
            break
    if len(above) < count:
        need = count - len(above)
        if threshold == values.min():  # every other cell ties (a cube mostly at its floor): no list of them
            n_ties = n - len(above)
            ranks = (
                np.linspace(0, n_ties - 1, need).round().astype(np.int64)
                if need < n_ties
                else np.arange(n_ties)
            )
            # the tie of rank r is r plus the cells above before it; a_j - j ties precede above[j]
            picked = ranks + np.searchsorted(above - np.arange(len(above)), ranks, side="right")
        else:
            ties = np.flatnonzero(values == threshold)
            picked = (
                ties[np.linspace(0, len(ties) - 1, need).round().astype(np.int64)]
                if need < len(ties)
                else ties
            )
        above = np.concatenate([above, picked])
        if len(above) < count:  # values below the threshold are needed too
            rest = np.flatnonzero(values < threshold)
            rest = rest[np.argsort(-values[rest], kind="stable")[: count - len(above)]]
            above = np.concatenate([above, rest])
    elif len(above) > count:
        above = above[np.argpartition(values[above], len(above) - count)[len(above) - count :]]
    order: NDArray[np.intp] = above[np.argsort(-values[above], kind="stable")]
    return order
