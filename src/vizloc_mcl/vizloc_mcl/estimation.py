"""The pose estimate of a weighted sample set (paper section 2.2; numpy only).

The paper reports the samples' mean. A multimodal set (early on, or after a kidnap) would
then report a pose between its modes, where no sample is; the estimate is therefore the
weighted mean of the *main cluster* (:func:`main_cluster`), in the spirit of Beluga's and
AMCL's cluster-based estimation:

1. the mode of a coarse weighted ``(x, y)`` histogram (``cell`` metres, smoothed over 3 x 3
   cells) gives a first centre;
2. two mean-shift steps move it to the weighted mean of the samples within ``radius``;
3. among those samples, the mode of a 16-bin weighted heading histogram (smoothed over 3
   bins, circularly); the circular mean of the samples within ``heading_window`` of it is the
   cluster's heading, and the cluster the samples within ``radius`` and ``heading_window``.

The centre and the heading are searched on at most ``_SEARCH_SAMPLES`` evenly strided
samples (the mode of a weighted histogram needs no more); the mask then tests every sample.

A tracking set needs no search (the fast path of :func:`cluster_estimate`): when every sample
lies within ``0.49 radius`` of the weighted mean position, every centre the search can reach is
a weighted mean of samples, so within ``0.49 radius`` of it too, and the spatial cluster is every
sample; when moreover every heading lies within ``(heading_window - 1.5 bin) / 2`` of the circular
mean (``bin`` the 22.5 degree heading bin: the smoothed mode is at most 1.5 bins from a sample),
the heading window holds them all and the cluster is the whole set. The search itself is
:func:`main_cluster_reference`, which the fast path equals mask for mask.

:func:`weighted_pose_stats` gives the weighted mean pose (circular in the heading) and its
covariance, :func:`cluster_estimate` the cluster and the statistics of its samples in one call
(on contiguous copies of the columns, shared by the search and the statistics), and
:func:`circular_mean` the weighted circular mean of angles
``atan2(sum w sin theta, sum w cos theta)``, correct across +-pi.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py.geometry import wrap_near

__all__ = [
    "circular_mean",
    "cluster_estimate",
    "main_cluster",
    "main_cluster_reference",
    "weighted_pose_stats",
]

_HEADING_BINS = 16
_TWO_PI = 2.0 * math.pi
#: Samples the main-cluster search looks at (evenly strided); the mask covers them all.
_SEARCH_SAMPLES = 4096
#: Each heading bin's circular neighbours.
_PREVIOUS_BIN = np.roll(np.arange(_HEADING_BINS), 1)
_NEXT_BIN = np.roll(np.arange(_HEADING_BINS), -1)


def circular_mean(theta: NDArray[np.float64], weights: NDArray[np.float64] | None = None) -> float:
    """Weighted circular mean of angles ``theta : (N,)`` (weights ``(N,)``, default equal), in ``(-pi, pi]``.

    The sines and cosines are taken in float32 (numpy's float64 ones cost five times as much) and
    summed in float64: about 1e-7 rad.
    """
    theta32 = theta.astype(np.float32)
    sin, cos = np.sin(theta32), np.cos(theta32)
    if weights is None:
        angle = math.atan2(float(sin.sum(dtype=np.float64)), float(cos.sum(dtype=np.float64)))
    else:
        angle = math.atan2(float(weights @ sin), float(weights @ cos))
    return angle if angle > -math.pi else math.pi  # atan2 gives [-pi, pi]


def _angular_distance(theta: NDArray[np.float64], centre: float) -> NDArray[np.float64]:
    """``|wrap_angle(theta - centre)|`` for ``theta : (N,)`` and ``centre`` in ``[-pi, pi]``, without
    wrapping each angle: ``|d|`` folded at pi (``d`` lies in ``(-2 pi, 2 pi]``)."""
    d = theta - centre
    np.abs(d, out=d)
    return np.minimum(d, _TWO_PI - d, out=d)


def weighted_pose_stats(
    samples: NDArray[np.float64], weights: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Weighted mean pose ``(3,)`` (circular in theta) and ``(3, 3)`` covariance.

    samples : (N, 3); weights : (N,), any positive scale. Heading deviations from the
    circular mean are wrapped into ``(-pi, pi]`` before they enter the covariance. The
    mean heading's sines and cosines are taken in float32 (:func:`circular_mean`): ~1e-7 rad.
    Column by column: numpy's ``(N, 3)`` broadcasts cost several times a contiguous ``(N,)`` pass.
    """
    return _column_stats(samples[:, 0], samples[:, 1], samples[:, 2], weights)


def _column_stats(
    x: NDArray[np.float64], y: NDArray[np.float64], theta: NDArray[np.float64], weights: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`weighted_pose_stats` of the samples whose columns are ``x, y, theta : (N,)``."""
    w = weights * (1.0 / float(weights.sum()))
    mean = np.array([float(w @ x), float(w @ y), circular_mean(theta, w)])
    dev = (x - mean[0], y - mean[1], wrap_near(theta - mean[2]))
    return mean, _covariance(w, dev)


def _covariance(w: NDArray[np.float64], dev: tuple[NDArray[np.float64], ...]) -> NDArray[np.float64]:
    """``(3, 3)`` covariance ``sum w d_i d_j`` of the deviations ``dev`` (three ``(N,)``) with the
    normalised weights ``w : (N,)``."""
    weighted = [w * d for d in dev]
    cov = np.empty((3, 3))
    for i in range(3):
        for j in range(i, 3):
            cov[i, j] = cov[j, i] = float(weighted[i] @ dev[j])
    return cov


def _squared_distance(
    x: NDArray[np.float64], y: NDArray[np.float64], cx: float, cy: float
) -> NDArray[np.float64]:
    """``(x - cx)^2 + (y - cy)^2`` for ``x, y : (N,)``, ``(N,)``."""
    dx = x - cx
    dx *= dx
    dy = y - cy
    dy *= dy
    dx += dy
    return dx


def _within(
    x: NDArray[np.float64], y: NDArray[np.float64], cx: float, cy: float, radius2: float
) -> NDArray[np.bool_]:
    """``(x - cx)^2 + (y - cy)^2 <= radius2`` for ``x, y : (N,)``, bool ``(N,)``."""
    return _squared_distance(x, y, cx, cy) <= radius2


def _cell_index(values: NDArray[np.float64], cell: float, count: int) -> NDArray[np.int64]:
    """The histogram cell ``(N,) int64`` of ``values : (N,)``, cells of ``cell`` from 0, clamped into
    ``[0, count)`` (two ufuncs: ``numpy.clip``'s wrapper costs as much again)."""
    index = (values * (1.0 / cell)).astype(np.int64)
    np.maximum(index, 0, out=index)
    return np.minimum(index, count - 1, out=index)


def _one_cluster(
    columns: NDArray[np.float64], weights: NDArray[np.float64], radius: float, heading_window: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The fast path of the module docstring: :func:`weighted_pose_stats` ``(mean, cov)`` of a set
    that is one cluster already, None for any other set. ``columns : (3, N)`` holds the samples'
    ``x, y, theta``; the weighted mean and the deviations the test computes are the statistics' own."""
    total = float(weights.sum())
    half = 0.5 * (heading_window - 1.5 * _TWO_PI / _HEADING_BINS)
    if not (columns.shape[1] and total > 0.0 and math.isfinite(total) and half > 0.0):
        return None
    x, y, theta = columns
    w = weights * (1.0 / total)
    mx, my = float(w @ x), float(w @ y)
    dx, dy = x - mx, y - my
    squared = dx * dx
    squared += dy * dy
    if float(np.max(squared)) > (0.49 * radius) ** 2:
        return None
    mean = np.array([mx, my, circular_mean(theta, w)])
    dtheta = wrap_near(theta - mean[2])
    if float(np.max(np.abs(dtheta))) > half:
        return None
    return mean, _covariance(w, (dx, dy, dtheta))


def cluster_estimate(
    samples: NDArray[np.float64],
    weights: NDArray[np.float64],
    *,
    width: float,
    height: float,
    cell: float,
    radius: float,
    heading_window: float,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """The estimate of a sample set: the main cluster's mask ``(N,) bool`` (:func:`main_cluster`'s)
    and :func:`weighted_pose_stats` ``(mean, cov)`` of the samples in it, weights ``(N,)`` positive
    in all. A set that is one cluster already needs neither the search nor a second pass for the
    statistics. Parameters as for :func:`main_cluster_reference`."""
    columns = samples.T.copy()  # contiguous columns: strided ones cost twice as much
    one = _one_cluster(columns, weights, radius, heading_window)
    if one is not None:
        return np.ones(samples.shape[0], dtype=bool), *one
    mask = main_cluster_reference(
        columns.T,
        weights,
        width=width,
        height=height,
        cell=cell,
        radius=radius,
        heading_window=heading_window,
    )
    x, y, theta = columns
    mean, cov = _column_stats(x, y, theta, weights * mask)
    return mask, mean, cov


def main_cluster(
    samples: NDArray[np.float64],
    weights: NDArray[np.float64],
    *,
    width: float,
    height: float,
    cell: float,
    radius: float,
    heading_window: float,
) -> NDArray[np.bool_]:
    """The mask ``(N,) bool`` of the main cluster; equal to :func:`main_cluster_reference`, with
    the fast path of the module docstring for a set that is one cluster already. The headings
    lie in ``(-pi, pi]``, as every phase of the filter leaves them."""
    columns = samples.T.copy()  # contiguous columns: strided ones cost twice as much
    if _one_cluster(columns, weights, radius, heading_window) is not None:
        return np.ones(samples.shape[0], dtype=bool)
    return main_cluster_reference(
        columns.T,
        weights,
        width=width,
        height=height,
        cell=cell,
        radius=radius,
        heading_window=heading_window,
    )


def main_cluster_reference(
    samples: NDArray[np.float64],
    weights: NDArray[np.float64],
    *,
    width: float,
    height: float,
    cell: float,
    radius: float,
    heading_window: float,
) -> NDArray[np.bool_]:
    """The mask ``(N,) bool`` of the main cluster of ``samples : (N, 3)`` (headings in ``(-pi, pi]``)
    with ``weights : (N,)``, by the full search (the straightforward form :func:`main_cluster` is
    tested against).

    ``width x height`` is the field's extent (the histogram's), ``cell`` the histogram cell and
    ``radius`` the cluster's radius (metres), ``heading_window`` the half-width of the heading
    window (radians); see the module docstring. If the samples in the heading window carry no
    weight, the mask is the spatial cluster alone; if no weight at all is within ``radius`` of
    the histogram's mode, the spatial cluster is every sample. ``samples`` may be the transpose of
    contiguous ``(3, N)`` columns (as :func:`main_cluster` and :func:`cluster_estimate` pass them):
    those are read as they are, other samples are copied into such columns first.
    """
    columns = np.ascontiguousarray(samples.T)  # contiguous columns: strided ones cost twice as much
    stride = max(1, -(-columns.shape[1] // _SEARCH_SAMPLES))
    x, y, theta = columns[:, ::stride].copy() if stride > 1 else columns  # contiguous: strided costs twice
    w = weights[::stride]
    nx = max(1, math.ceil(width / cell))
    ny = max(1, math.ceil(height / cell))
    ix = _cell_index(x, cell, nx)
    iy = _cell_index(y, cell, ny)
    ix *= ny
    ix += iy
    mass = np.bincount(ix, weights=w, minlength=nx * ny).reshape(nx, ny)
    padded = np.zeros((nx + 2, ny + 2))  # numpy.pad(mass, 1), without its overhead
    padded[1:-1, 1:-1] = mass
    smooth = padded[:nx, :ny].copy()  # the 3 x 3 box sum, offsets in row-major order
    for offset in range(1, 9):
        i, j = divmod(offset, 3)
        smooth += padded[i : i + nx, j : j + ny]
    mx, my = np.unravel_index(int(np.argmax(smooth)), smooth.shape)
    cx, cy = (float(mx) + 0.5) * cell, (float(my) + 0.5) * cell
    radius2 = radius**2
    near = np.ones(x.shape[0], dtype=bool)
    w_near = w  # the weights, zero outside ``near``
    tested: tuple[float, float] | None = None  # the centre that selected ``near``
    for _ in range(2):  # mean shift towards the cluster's centre of mass
        candidate = _within(x, y, cx, cy, radius2)
        wn = w * candidate
        total = float(wn.sum())
        if total <= 0.0:
            break
        near, w_near, tested = candidate, wn, (cx, cy)
        cx = float(wn @ x) / total
        cy = float(wn @ y) / total
    # Heading mode among the near samples (circular histogram, smoothed over 3 bins); the
    # samples outside ``near`` carry no weight in it, nor in the mean of the window.
    bins = _cell_index(theta + math.pi, _TWO_PI / _HEADING_BINS, _HEADING_BINS)
    hist = np.bincount(bins, weights=w_near, minlength=_HEADING_BINS)
    smooth_h = hist + hist[_PREVIOUS_BIN] + hist[_NEXT_BIN]  # numpy.roll by 1 and -1
    mode = -math.pi + (int(np.argmax(smooth_h)) + 0.5) * _TWO_PI / _HEADING_BINS
    window = _angular_distance(theta, mode) <= heading_window
    centre = circular_mean(theta, w_near * window)
    # The mask over all samples: within the radius of the centre that selected ``near``,
    # and within the heading window.
    if stride > 1:
        near = (
            _within(columns[0], columns[1], *tested, radius2)
            if tested is not None
            else np.ones(columns.shape[1], dtype=bool)
        )
    mask: NDArray[np.bool_] = near & (_angular_distance(columns[2], centre) <= heading_window)
    if float(weights @ mask) <= 0.0:
        return near
    return mask
