"""The pose estimate of a weighted sample set (paper section 2.2; numpy only).

The paper reports the samples' mean. A multimodal set (early on, or after a kidnap) would
then report a pose between its modes, where no sample is; the estimate is therefore the
weighted mean of the *main cluster* (:func:`main_cluster`), in the spirit of Beluga's and
AMCL's cluster-based estimation; the search for it:

1. the mode of a coarse weighted ``(x, y)`` histogram (``cell`` metres, smoothed over 3 x 3
   cells) gives a first centre;
2. two mean-shift steps move it to the weighted mean of the samples within ``radius``;
3. among those samples, the mode of a 16-bin weighted heading histogram (smoothed over 3
   bins, circularly); the circular mean of the samples within ``heading_window`` of it is the
   cluster's heading, and the cluster the samples within ``radius`` and ``heading_window``.

The centre and the heading are searched on at most ``_SEARCH_SAMPLES`` evenly strided
samples (the mode of a weighted histogram needs no more); the mask then tests every sample.

A concentrated set needs no search (:func:`cluster_estimate`): when all but ``OUTSIDE_SLACK``
(1 %) of its weight lies within ``radius`` and ``heading_window`` of the set's weighted mean
(circular in the heading), the mean is at the main mode already and the cluster is the samples in
that window: the search would only move the centre, by a fraction of the spread of the few samples
at the window's edge. On filter runs (best preset, seeds 1000-1005 of 50 images, 30 % and 10 %
motion, a kidnap, the 6-beacon and the large map) the two masks are equal on 83-97 % of the
images and the poses within 2.5 mm and 0.06 degrees, and the estimate took 0.25 ms instead of 0.46
(N = 10,000, robocup; 0.33 against 0.51 and 0.44 against 0.53 on the sparser maps). Any other set
(early on, several modes, after a kidnap) is searched: :func:`main_cluster_reference`.

:func:`weighted_pose_stats` gives the weighted mean pose (circular in the heading) and its
covariance, :func:`cluster_estimate` the cluster and the statistics of its samples in one call: it
takes the statistics of the whole set first (the test above, and the estimate whenever the
cluster is the whole set), on :func:`sample_columns`, contiguous copies of the columns and the
float32 sines and cosines of the headings, shared by the test, the search and the statistics (the
filter's metrics read them too); and
:func:`circular_mean` the weighted circular mean of angles
``atan2(sum w sin theta, sum w cos theta)``, correct across +-pi.

With numba (:mod:`vizloc_msgs_py.jit`) the concentrated set's statistics and mask are one compiled
pass, :func:`_concentrated`, instead of some thirty numpy calls: the same formulas, with the sums
taken in order where numpy's dot products take them in blocks, so the mean and covariance agree
to rounding (1e-15 relative) and the mask is the same but where a sample sits on its edge to that
rounding. A set that is not concentrated is searched by numpy either way.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py import jit
from vizloc_msgs_py.geometry import wrap_near

__all__ = [
    "SampleColumns",
    "circular_mean",
    "cluster_estimate",
    "main_cluster",
    "main_cluster_reference",
    "sample_columns",
    "weighted_pose_stats",
]

_HEADING_BINS = 16
_TWO_PI = 2.0 * math.pi
#: Samples the main-cluster search looks at (evenly strided); the mask covers them all.
_SEARCH_SAMPLES = 4096
#: A set with at most this fraction of its weight outside the cluster's radius and heading window
#: around its weighted mean is one cluster (no search; the module docstring).
OUTSIDE_SLACK = 0.01
#: Each heading bin's circular neighbours.
_PREVIOUS_BIN = np.roll(np.arange(_HEADING_BINS), 1)
_NEXT_BIN = np.roll(np.arange(_HEADING_BINS), -1)


def circular_mean(theta: NDArray[np.float64], weights: NDArray[np.float64] | None = None) -> float:
    """Weighted circular mean of angles ``theta : (N,)`` (weights ``(N,)``, default equal), in ``(-pi, pi]``.

    The sines and cosines are taken in float32 (numpy's float64 ones cost five times as much) and
    summed in float64: about 1e-7 rad.
    """
    sin, cos = _unit_vectors(theta)
    if weights is None:
        angle = math.atan2(float(sin.sum(dtype=np.float64)), float(cos.sum(dtype=np.float64)))
        return angle if angle > -math.pi else math.pi  # atan2 gives [-pi, pi]
    return _angle_of(weights, sin, cos)


def _unit_vectors(theta: NDArray[np.float64]) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """The float32 ``sin, cos`` of ``theta : (N,)`` that :func:`circular_mean` sums."""
    theta32 = theta.astype(np.float32)
    return np.sin(theta32), np.cos(theta32)


def _angle_of(weights: NDArray[np.float64], sin: NDArray[np.float32], cos: NDArray[np.float32]) -> float:
    """:func:`circular_mean` with ``weights : (N,)`` of the angles whose float32 ``sin, cos`` are given."""
    angle = math.atan2(float(weights @ sin), float(weights @ cos))
    return angle if angle > -math.pi else math.pi  # atan2 gives [-pi, pi]


class SampleColumns(NamedTuple):
    """A sample set as the estimate reads it (:func:`sample_columns`): its ``x, y, theta`` as
    contiguous rows ``xyt : (3, N)`` (strided columns cost twice as much) and the float32 ``sin, cos``
    of theta ``(N,)`` that :func:`circular_mean` sums. The filter's metrics read them too."""

    xyt: NDArray[np.float64]
    sin: NDArray[np.float32]
    cos: NDArray[np.float32]


def sample_columns(samples: NDArray[np.float64]) -> SampleColumns:
    """The :class:`SampleColumns` of ``samples : (N, 3)``."""
    xyt = samples.T.copy()
    return SampleColumns(xyt, *_unit_vectors(xyt[2]))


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
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    weights: NDArray[np.float64],
    unit: tuple[NDArray[np.float32], NDArray[np.float32]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`weighted_pose_stats` of the samples whose columns are ``x, y, theta : (N,)`` (``unit``:
    the float32 ``sin, cos`` of theta when the caller has them)."""
    w = weights * (1.0 / float(weights.sum()))
    heading = circular_mean(theta, w) if unit is None else _angle_of(w, *unit)
    mean = np.array([float(w @ x), float(w @ y), heading])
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


class _WholeSet(NamedTuple):
    """The statistics of a whole set: normalised weights ``w``, deviations ``dev`` (three ``(N,)``:
    x, y, the wrapped heading) from the weighted ``mean (3,)``, and the mask ``(N,) bool`` of the
    samples within the cluster's radius and heading window of that mean."""

    w: NDArray[np.float64]
    dev: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    mean: NDArray[np.float64]
    near: NDArray[np.bool_]


def _whole_set(
    columns: SampleColumns, weights: NDArray[np.float64], radius: float, heading_window: float
) -> _WholeSet | None:
    """The :class:`_WholeSet` of a set with weights ``(N,)``; None when they sum to 0 or inf."""
    x, y, theta = columns.xyt
    total = float(weights.sum())
    if not (x.shape[0] and total > 0.0 and math.isfinite(total)):
        return None
    w = weights * (1.0 / total)
    mx, my = float(w @ x), float(w @ y)
    dx, dy = x - mx, y - my
    squared = dx * dx
    squared += dy * dy
    mean = np.array([mx, my, _angle_of(w, columns.sin, columns.cos)])
    dtheta = wrap_near(theta - mean[2])
    near = squared <= radius**2
    near &= np.abs(dtheta) <= heading_window
    return _WholeSet(w, (dx, dy, dtheta), mean, near)


@jit.jit
def _wrap_near(angle: float) -> float:
    """:func:`~vizloc_msgs_py.geometry.wrap_near` of one angle in ``(-3 pi, 3 pi]``."""
    if angle > math.pi:
        angle -= 2.0 * math.pi
    if angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


@jit.jit
def _weighted_mean(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    sin: NDArray[np.float32],
    cos: NDArray[np.float32],
    w: NDArray[np.float64],
    mean: NDArray[np.float64],
) -> None:
    """:func:`_column_stats`' mean pose under normalised weights ``w : (N,)`` into ``mean (3,)`` (sums in
    order; the heading is :func:`_angle_of`'s)."""
    mx = my = s = c = 0.0
    for i in range(x.shape[0]):
        mx += w[i] * x[i]
        my += w[i] * y[i]
        s += w[i] * np.float64(sin[i])
        c += w[i] * np.float64(cos[i])
    heading = math.atan2(s, c)
    mean[0], mean[1], mean[2] = mx, my, heading if heading > -math.pi else math.pi


@jit.jit
def _weighted_covariance(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    w: NDArray[np.float64],
    mean: NDArray[np.float64],
    cov: NDArray[np.float64],
) -> None:
    """:func:`_covariance` of the deviations from ``mean (3,)`` (the heading's wrapped) into ``cov (3, 3)``."""
    sxx = sxy = sxt = syy = syt = stt = 0.0
    for i in range(x.shape[0]):
        dx, dy = x[i] - mean[0], y[i] - mean[1]
        dt = _wrap_near(theta[i] - mean[2])
        sxx += w[i] * dx * dx
        sxy += w[i] * dx * dy
        sxt += w[i] * dx * dt
        syy += w[i] * dy * dy
        syt += w[i] * dy * dt
        stt += w[i] * dt * dt
    cov[0, 0], cov[0, 1], cov[0, 2] = sxx, sxy, sxt
    cov[1, 0], cov[1, 1], cov[1, 2] = sxy, syy, syt
    cov[2, 0], cov[2, 1], cov[2, 2] = sxt, syt, stt


@jit.jit
def _concentrated(
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    theta: NDArray[np.float64],
    sin: NDArray[np.float32],
    cos: NDArray[np.float32],
    weights: NDArray[np.float64],
    radius2: float,
    heading_window: float,
    mask: NDArray[np.bool_],
    mean: NDArray[np.float64],
    cov: NDArray[np.float64],
) -> bool:
    """:func:`cluster_estimate` of a concentrated set (headings in ``(-pi, pi]``) into ``mask (N,)``,
    ``mean (3,)`` and ``cov (3, 3)``; False, with them unset, for any other set (or weights that sum
    to 0 or inf), which the caller searches."""
    n = x.shape[0]
    total = 0.0
    for i in range(n):
        total += weights[i]
    if not (n > 0 and total > 0.0 and math.isfinite(total)):
        return False
    w = weights * (1.0 / total)
    _weighted_mean(x, y, sin, cos, w, mean)
    inside = outside = 0.0
    every = True
    for i in range(n):
        dx, dy = x[i] - mean[0], y[i] - mean[1]
        dt = _wrap_near(theta[i] - mean[2])
        mask[i] = dx * dx + dy * dy <= radius2 and abs(dt) <= heading_window
        if mask[i]:
            inside += w[i]
        else:
            every = False
            outside += w[i]
            if outside > OUTSIDE_SLACK + 1e-9:  # the weights sum to 1 within 1e-15: not concentrated
                return False
    if inside < 1.0 - OUTSIDE_SLACK:
        return False
    if not every:  # the statistics of the samples in the window
        kept = 0.0
        for i in range(n):
            w[i] = weights[i] if mask[i] else 0.0
            kept += w[i]
        w *= 1.0 / kept
        _weighted_mean(x, y, sin, cos, w, mean)
    _weighted_covariance(x, y, theta, w, mean, cov)
    return True


def cluster_estimate(
    samples: NDArray[np.float64],
    weights: NDArray[np.float64],
    *,
    width: float,
    height: float,
    cell: float,
    radius: float,
    heading_window: float,
    columns: SampleColumns | None = None,
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """The estimate of a sample set: the main cluster's mask ``(N,) bool`` and
    :func:`weighted_pose_stats` ``(mean, cov)`` of the samples in it, weights ``(N,)`` positive in
    all; ``columns``: :func:`sample_columns` of ``samples`` when the caller has them.

    A concentrated set (all but :data:`OUTSIDE_SLACK` of the weight within ``radius`` and
    ``heading_window`` of the weighted mean, as while the filter tracks) is one cluster: the
    samples within that window of the mean, without the search (the module docstring). Any other
    set is searched: the mask of :func:`main_cluster_reference`. Parameters as for it.
    """
    columns = sample_columns(samples) if columns is None else columns
    if jit.AVAILABLE:
        mask = np.empty(samples.shape[0], dtype=np.bool_)
        mean, cov = np.empty(3), np.empty((3, 3))
        x, y, theta = columns.xyt
        if _concentrated(
            x, y, theta, columns.sin, columns.cos, weights, radius**2, heading_window, mask, mean, cov
        ):
            return mask, mean, cov
    columns, whole, mask = _clustered(
        samples, weights, _Search(width, height, cell, radius, heading_window), columns
    )
    if whole is not None and mask.all():  # weights * mask is the weights: the whole set's statistics
        return mask, whole.mean, _covariance(whole.w, whole.dev)
    x, y, theta = columns.xyt
    return mask, *_column_stats(x, y, theta, weights * mask, (columns.sin, columns.cos))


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
    """The mask ``(N,) bool`` of the main cluster, :func:`cluster_estimate`'s: the window around the
    mean of a concentrated set, else :func:`main_cluster_reference`'s. The headings lie in
    ``(-pi, pi]``, as every phase of the filter leaves them."""
    return _clustered(samples, weights, _Search(width, height, cell, radius, heading_window))[2]


class _Search(NamedTuple):
    """The parameters of the cluster, as :func:`main_cluster_reference` takes them."""

    width: float
    height: float
    cell: float
    radius: float
    heading_window: float


def _clustered(
    samples: NDArray[np.float64],
    weights: NDArray[np.float64],
    search: _Search,
    columns: SampleColumns | None = None,
) -> tuple[SampleColumns, _WholeSet | None, NDArray[np.bool_]]:
    """The set's :class:`SampleColumns` (``columns``, when the caller has them), its
    :class:`_WholeSet` and the main cluster's mask: the window around the mean of a concentrated
    set, else the search's."""
    columns = sample_columns(samples) if columns is None else columns
    whole = _whole_set(columns, weights, search.radius, search.heading_window)
    if whole is not None and float(whole.w @ whole.near) >= 1.0 - OUTSIDE_SLACK:
        return columns, whole, whole.near
    return columns, whole, _search(columns.xyt, weights, columns, search)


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
    with ``weights : (N,)``, by the full search, in its straightforward form (:func:`main_cluster`
    gives it for a set that is not concentrated).

    ``width x height`` is the field's extent (the histogram's), ``cell`` the histogram cell and
    ``radius`` the cluster's radius (metres), ``heading_window`` the half-width of the heading
    window (radians); see the module docstring. If the samples in the heading window carry no
    weight, the mask is the spatial cluster alone; if no weight at all is within ``radius`` of
    the histogram's mode, the spatial cluster is every sample. ``samples`` may be the transpose of
    contiguous ``(3, N)`` columns: those are read as they are, other samples are copied into such
    columns first.
    """
    columns = np.ascontiguousarray(samples.T)  # contiguous columns: strided ones cost twice as much
    return _search(columns, weights, None, _Search(width, height, cell, radius, heading_window))


def _search(
    columns: NDArray[np.float64],
    weights: NDArray[np.float64],
    unit: SampleColumns | None,
    search: _Search,
) -> NDArray[np.bool_]:
    """:func:`main_cluster_reference` of the samples whose contiguous ``x, y, theta`` rows are
    ``columns : (3, N)``; ``unit``: their :class:`SampleColumns`, whose float32 ``sin, cos`` the heading
    window's mean then reads (equal, bit for bit, to those of the strided headings)."""
    width, height, cell, radius, heading_window = search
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
    if unit is None:
        centre = circular_mean(theta, w_near * window)
    else:
        centre = _angle_of(w_near * window, unit.sin[::stride], unit.cos[::stride])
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
