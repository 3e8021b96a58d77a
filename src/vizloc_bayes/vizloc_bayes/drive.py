"""The heading motion model of the probability cube (beyond the paper): the robot drives along its heading.

The simulated robot (and a differential-drive one) drives its distance along its heading, with a
noise along that heading, then turns, with a noise in the turn (paper section 3; the simulator's
``_move``). So, within one heading slice of the cube, the belief moves by the odometry increment
turned into that slice's heading and spreads *along* that direction only: an isotropic blur
(:func:`vizloc_bayes.motion.blur`) spreads it sideways, where the robot cannot have gone. Here,
on the probabilities ``values : (NT, NX, NY) float32`` (zero outside the map: what leaves is lost):

- :func:`translate`: slice ``k`` moves by its displacement ``D_k`` (cells, not rounded: no
  residual is carried) and spreads by a Gaussian of ``sigma`` cells along the direction of travel.
  The spread is applied along the nearest of the four grid directions (x, the diagonal ``(1, 1)``,
  y, the diagonal ``(1, -1)``; :func:`direction_classes`) with its deviation chosen so that the
  spread along the true direction is ``sigma``: off by at most 22.5 degrees, the sideways spread
  stays under ``tan(22.5 deg) sigma = 0.41 sigma``. The displacement's component along that grid
  direction is the centre of the same kernel; the rest is one interpolating shift along the other
  axis. Two batched matrix products per slice, over the kernels' band only
  (:func:`vizloc_bayes.kernels.band_product`); along a diagonal the slice is first skewed so that
  diagonals are lines of the array (a strided view, no gather).
- :func:`rotate`: the headings roll by the rotation, the whole cells by moving the cube's index
  offset (:class:`vizloc_bayes.motion.MotionState`), the fraction and the rotation noise as one
  circular kernel along the heading axis (:func:`vizloc_bayes.kernels.circular_convolve`).

:func:`vizloc_bayes.motion.blur_sigmas` gives the two deviations of one motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import as_strided
from numpy.typing import NDArray

from vizloc_bayes.estimation import slice_runs
from vizloc_bayes.kernels import (
    band_matrices,
    band_product,
    circular_convolve,
    circular_spread,
    shifted_kernels,
)
from vizloc_bayes.motion import MotionState, shift_slices

__all__ = ["Scratch", "direction_classes", "predict", "runs", "translate"]

#: The four grid directions (radians modulo pi): x, diagonal (1, 1), y, diagonal (1, -1).
DIRECTIONS = (0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4)


@dataclass
class Scratch:
    """Buffers of :func:`translate` for a cube of ``shape = (NT, NX, NY)``, allocated once.

    skew : (NT, NX + NY - 1, NY) float32, zero off the band the skewed view writes (kept so)
    product : the same shape, the skewed product; plain, values, moved : (NT, NX, NY) float32
    """

    skew: NDArray[np.float32]
    product: NDArray[np.float32]
    plain: NDArray[np.float32]
    values: NDArray[np.float32]
    moved: NDArray[np.float32]

    @classmethod
    def for_shape(cls, shape: tuple[int, int, int]) -> Scratch:
        """Buffers for a cube of ``shape``: ``skew`` zeroed, the others uninitialised (each is written
        before it is read)."""
        nt, nx, ny = shape
        return cls(
            np.zeros((nt, nx + ny - 1, ny), dtype=np.float32),
            np.empty((nt, nx + ny - 1, ny), dtype=np.float32),
            np.empty(shape, dtype=np.float32),
            np.empty(shape, dtype=np.float32),
            np.empty(shape, dtype=np.float32),
        )


def direction_classes(angles: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """The nearest grid direction of each angle (radians) and the cosine of the angle off it.

    returns : ``(index into DIRECTIONS (N,) int64, cos(off) (N,) float64)``, ``|off| <= pi / 8``
    """
    line = np.mod(np.asarray(angles, dtype=np.float64), math.pi)  # a direction is a line: modulo pi
    index = np.rint(line / (math.pi / 4)).astype(np.int64)
    off = line - index * (math.pi / 4)
    return index % 4, np.cos(off)


def runs(labels: NDArray[np.int64]) -> list[tuple[int, int, int]]:
    """``[(start, stop, label)]``: the runs of equal consecutive ``labels (N,)``."""
    change = np.flatnonzero(labels[1:] != labels[:-1]) + 1
    bounds = [0, *change.tolist(), len(labels)]
    return [(bounds[i], bounds[i + 1], int(labels[bounds[i]])) for i in range(len(bounds) - 1)]


@dataclass(frozen=True)
class _Band:
    """Per line a kernel as a matrix ``(K, n, n)`` (:func:`~vizloc_bayes.kernels.band_matrices`), its
    taps' first lag and their count: what :func:`~vizloc_bayes.kernels.band_product` takes."""

    matrices: NDArray[np.float32]
    lag0: int
    width: int

    def rows(self, a: int, b: int) -> _Band:
        """The kernels of lines ``a .. b - 1``."""
        return _Band(self.matrices[a:b], self.lag0, self.width)

    def apply(self, values: NDArray[np.float32], out: NDArray[np.float32], left: bool) -> NDArray[np.float32]:
        """``out = matrices @ values`` (``left``) or ``values @ matrices``, over the band."""
        return band_product(self.matrices, self.lag0, self.width, values, out, left=left)


def _matrices(
    shift: NDArray[np.float64], sigma: NDArray[np.float64], n: int, max_radius: int, transpose: bool
) -> _Band:
    """Per line the kernel of :func:`~vizloc_bayes.kernels.shifted_kernels` as a matrix ``(K, n, n)``
    (its transpose with ``transpose``, to multiply from the right)."""
    lag0, taps = shifted_kernels(shift, sigma, max_radius)
    return _Band(band_matrices(lag0, taps, n, transpose), lag0, taps.shape[1])


def _skewed(buffer: NDArray[np.float32], count: int, nx: int, ny: int) -> NDArray[np.float32]:
    """The view ``V[k, i, j] = buffer[k, i - j + ny - 1, j]`` of ``buffer : (>= count, nx + ny - 1, ny)``:
    the diagonals ``(i + s, j + s)`` of ``V`` are the lines of fixed ``q`` of ``buffer``."""
    width = nx + ny - 1
    item = buffer.itemsize
    start = buffer.reshape(-1)[(ny - 1) * ny :]
    view: NDArray[np.float32] = as_strided(
        start, shape=(count, nx, ny), strides=(width * ny * item, ny * item, -(ny - 1) * item)
    )
    return view


def translate(
    values: NDArray[np.float32],
    headings: NDArray[np.float64],
    move: NDArray[np.float64],
    travel: float,
    *,
    sigma: float,
    max_radius: int,
    out: NDArray[np.float32],
    scratch: Scratch,
    slices: NDArray[np.bool_] | None = None,
) -> NDArray[np.float32]:
    """Move and spread each slice of ``values : (NT, NX, NY) float32`` along its direction of travel.

    headings : (NT,) radians, the heading of each slice; move : (NT, 2) cells, the displacement of
    each slice in x and y; travel : radians, the direction of travel relative to the heading
    (``atan2(lateral, forward)``); ``sigma`` cells, the deviation along the direction of travel
    (kernels reach at most ``max_radius`` cells). Into ``out`` (not ``values``), for the slices of
    ``slices : (NT,) bool`` (default all; the others are left as they are); returns ``out``.
    """
    nt, nx, ny = values.shape
    dx, dy = move[:, 0], move[:, 1]
    index, cos_off = direction_classes(np.asarray(headings, dtype=np.float64) + travel)
    along = sigma / cos_off  # the deviation along the grid direction used
    flip = index == 3  # (1, -1) is (1, 1) with y flipped
    label = np.where(flip, 1, index)
    if slices is not None:
        label = np.where(slices, label, -1)  # -1: left out
    # main: the displacement along the grid direction (x, y, or diagonal steps); rest: across it, along
    # the other axis (y for x and the diagonals, x for y), in the working frame (y flipped for (1, -1))
    main = np.where(label == 2, dy, dx)
    rest = np.where(label == 0, dy, np.where(label == 2, dx, np.where(flip, -dy, dy) - dx))
    zero = np.zeros(nt)
    across = np.where(flip, -rest, rest)  # the shift across, in the frame of the array (y not flipped)
    built = {}  # per class, for its slices in one go: the main kernels and the (interpolating) shifts across
    for kind, n_main, n_rest in ((0, nx, ny), (2, ny, nx), (1, ny, ny)):
        k = np.flatnonzero(label == kind)
        if len(k):
            steps = along[k] / math.sqrt(2.0) if kind == 1 else along[k]  # a diagonal step is sqrt(2) cells
            built[kind] = (
                k,
                _matrices(main[k], steps, n_main, max_radius, kind != 0),
                _matrices(across[k], zero[k], n_rest, 1, kind != 2),
            )
    for a, b, kind in runs(label):
        if kind < 0:
            continue
        src, dst, tmp = values[a:b], out[a:b], scratch.plain[a:b]
        members, kernels, shifts = built[kind]
        at = int(np.searchsorted(members, a))
        kernels, shifts = kernels.rows(at, at + b - a), shifts.rows(at, at + b - a)
        if kind == 0:  # along x, then the shift across, in y
            shifts.apply(kernels.apply(src, tmp, left=True), dst, left=False)
        elif kind == 2:  # along y, then the shift across, in x
            shifts.apply(kernels.apply(src, tmp, left=False), dst, left=True)
        else:  # the shift across, in y; then skewed (diagonals are lines of fixed q), along them
            shifts.apply(src, tmp, left=False)
            for (p0, p1), flipped in _flip_runs(flip[a:b]):
                count = p1 - p0
                skew = _skewed(scratch.skew, count, nx, ny)
                skew[...] = tmp[p0:p1, :, ::-1] if flipped else tmp[p0:p1]
                kernels.rows(p0, p1).apply(scratch.skew[:count], scratch.product[:count], left=False)
                moved = _skewed(scratch.product, count, nx, ny)
                dst[p0:p1] = moved[:, :, ::-1] if flipped else moved
    return out


def _flip_runs(flip: NDArray[np.bool_]) -> list[tuple[tuple[int, int], bool]]:
    """The runs of equal ``flip`` values: ``[((start, stop), flipped)]``."""
    return [((a, b), bool(label)) for a, b, label in runs(flip.astype(np.int64))]


def _less(values: NDArray[np.float32], top: float, out: NDArray[np.float32]) -> NDArray[np.float32]:
    """``values - top`` into ``out``, or ``values`` itself when ``top`` is 0 (after an observation it
    is: the subtraction would change nothing)."""
    return np.subtract(values, np.float32(top), out=out) if top != 0.0 else values


def _uniform_at(
    cube: NDArray[np.float32], peaks: NDArray[np.float32], value: np.float32
) -> NDArray[np.bool_]:
    """``(NT,) bool``: the slices of ``cube : (NT, NX, NY)`` whose every cell equals ``value`` (``peaks``:
    their maxima; only the slices whose maximum is ``value`` are read)."""
    uniform = peaks == value
    for a, b in slice_runs(uniform):
        uniform[a:b] = cube[a:b].reshape(b - a, -1).min(axis=1) == value
    return uniform


def predict(
    logbel: NDArray[np.float32],
    state: MotionState,
    increment: tuple[float, float, float],
    *,
    resolution: float,
    dtheta: float,
    sigma_xy: float,
    sigma_t: float,
    max_cells: int,
    max_heading_cells: int,
    belief_floor: float,
    threshold: float,
    scratch: Scratch,
    peaks: NDArray[np.float32] | None = None,
) -> None:
    """The heading motion model on the normalised cube ``logbel : (NT, NX, NY) float32`` (log of the
    belief up to a constant), in place; ``state`` gives and takes the heading offset and residuals.

    Slices whose most probable cell is at least ``threshold`` times the cube's (all, for 0) are moved
    exactly: :func:`translate` by the increment ``(forward, lateral)`` turned into each slice's heading
    (``sigma_xy`` cells along the direction of travel), then the rotation: whole cells into
    ``state.offset``, the fraction and ``sigma_t`` heading cells spread to the neighbouring slices
    (:func:`~vizloc_bayes.kernels.circular_spread`). The other slices (all their cells below
    ``threshold`` of the maximum: they weigh nothing in the estimate) only shift by whole cells (the
    rest kept in ``state.residual_xy``) and keep their heading, plus what the others spread into
    them; the cost follows the slices that matter. Each cell ends at least ``belief_floor`` times the
    new maximum; the cube's maximum is left where the motion puts it. ``peaks``: the cube's
    :func:`~vizloc_bayes.estimation.slice_peaks`, if the caller has them (read only).
    """
    nt = logbel.shape[0]
    forward, lateral, rotation = increment
    peaks = logbel.reshape(nt, -1).max(axis=1) if peaks is None else peaks
    top = float(peaks.max())
    exact = peaks >= np.float32(top + math.log(threshold)) if threshold > 0.0 else np.ones(nt, dtype=bool)
    values = scratch.values
    for a, b in slice_runs(exact):  # the maximum at 1 (in place: no temporary of the cube's size)
        np.exp(_less(logbel[a:b], top, values[a:b]), out=values[a:b])
    floor_before = top + math.log(belief_floor)
    if forward != 0.0 or lateral != 0.0:
        headings = (((np.arange(nt) + state.offset) % nt) + state.residual_theta) * dtheta
        c, s = np.cos(headings), np.sin(headings)
        step = np.stack([c * forward - s * lateral, s * forward + c * lateral], axis=1) / resolution
        move = state.residual_xy + step
        translate(
            values,
            headings,
            np.where(exact[:, None], move, 0.0),
            math.atan2(lateral, forward),
            sigma=sigma_xy,
            max_radius=max_cells,
            out=scratch.moved,
            scratch=scratch,
            slices=exact,
        )
        cells = np.where(exact[:, None], 0, np.rint(move)).astype(np.int64)
        state.residual_xy = np.where(exact[:, None], 0.0, move - cells)
        # whole cells for the others, in log space; a slice all at the floor is what the shift makes of it
        cells[_uniform_at(logbel, peaks, np.float32(floor_before))] = 0
        shift_slices(logbel, cells, floor_before)
        values, spare = scratch.moved, values
    else:
        spare = scratch.moved
    turn = state.residual_theta + rotation / dtheta
    whole = round(turn)
    state.offset = (state.offset + whole) % nt
    state.residual_theta = 0.0
    lag0, taps = shifted_kernels(np.array([turn - whole]), np.array([sigma_t]), max_heading_cells)
    width = taps.shape[1]
    reach = np.zeros(nt, dtype=bool)  # the slices the exact ones spread into
    reach[(np.flatnonzero(exact)[:, None] + (lag0 + np.arange(width))[None, :]) % nt] = True
    spread = spare
    if reach.all():
        for a, b in slice_runs(~exact):  # the others spread nothing (their scratch slices: free)
            values[a:b] = 0.0
        circular_convolve(values, lag0, taps[0], spread)
    else:
        for a, b in slice_runs(reach):
            spread[a:b] = 0.0
        circular_spread(values, exact, lag0, taps[0], spread)
    for a, b in slice_runs(reach & ~exact):  # the others' own content stays, unspread (values: free now)
        own = values[a:b]
        spread[a:b] += np.exp(_less(logbel[a:b], top, own), out=own)
    reached = slice_runs(reach)
    new_top = max(max((float(spread[a:b].max()) for a, b in reached), default=0.0), 1e-30)
    for a, b in reached:
        block = spread[a:b]  # floored by a two-sided clip: 3x a maximum's speed
        np.clip(block, np.float32(new_top * belief_floor), np.float32(np.inf), out=block)
        np.log(block, out=logbel[a:b])
        if top != 0.0:  # after an observation the maximum is 0 already
            logbel[a:b] += np.float32(top)
