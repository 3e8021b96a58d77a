"""The motion update of the probability cube (paper section 2.1), as functions over the cube array.

The observation update of eq. 1-3 multiplies each cell's odds by the evidence of one image
for "the robot is in this cell"; that is only right if, between two images, the evidence has
moved with the robot. The paper does it by displacement: "a forward movement of 10 cells
causes the corresponding displacement of the robot's evidence". Here:

- :func:`translate`: each heading slice of ``cube : (NT, NX, NY) float32`` moves by the
  odometry increment ``(forward, lateral)`` turned into that slice's heading, in whole cells
  (:func:`shift_slices`, :func:`shift_block`). The part smaller than a cell is kept per
  slice (:class:`MotionState` ``residual_xy``) and added to the next motion, so slow motion
  is not lost. Cells entering from outside the map take the value ``entering`` (the prior,
  log-odds 0, in the paper's mode).
- :func:`rotate`: the heading axis rolls by the rotation, keeping the fraction of a cell
  likewise (``residual_theta``). The roll moves an index ``offset``, not data: physical slice
  ``k`` holds logical heading ``(k + offset) mod NT``.

Beyond the paper, :func:`blur`: a separable Gaussian blur of the odds (or, in the normalised
mode, of the probabilities), with 1-D kernels (:func:`gaussian_kernel`) applied as one
matrix product per axis with a banded convolution matrix (:func:`convolution_matrix`,
:func:`convolve_axis`), circular in heading: about 1 ms per axis of the million-cell cube for
x and y and 9 ms for the heading, whatever the kernel's width. :func:`blur_sigmas` gives the
sigmas of one motion.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MotionState",
    "blur",
    "blur_sigmas",
    "convolution_matrix",
    "convolve_axis",
    "gaussian_kernel",
    "rotate",
    "shift",
    "shift_block",
    "shift_slices",
    "translate",
]

#: Blur sigmas (cells) below this are not applied.
MIN_SIGMA = 0.2


@dataclass
class MotionState:
    """What the motion update keeps between steps.

    offset : physical slice ``k`` of the cube holds logical heading ``(k + offset) mod NT``
    residual_xy : (NT, 2) float64, per physical slice, the motion in x and y (cells) not yet applied
    residual_theta : the rotation (heading cells) not yet applied
    """

    offset: int
    residual_xy: NDArray[np.float64]
    residual_theta: float = 0.0

    @classmethod
    def zeros(cls, nt: int) -> MotionState:
        """No motion pending, no roll, for a cube of ``nt`` headings."""
        return cls(0, np.zeros((nt, 2)))

    @property
    def nt(self) -> int:
        """Number of headings of the cube."""
        return int(self.residual_xy.shape[0])

    def reset(self) -> None:
        """Back to :meth:`zeros`, in place."""
        self.offset = 0
        self.residual_xy[:] = 0.0
        self.residual_theta = 0.0


def shift(
    cube: NDArray[np.float32],
    state: MotionState,
    increment: tuple[float, float, float],
    *,
    resolution: float,
    dtheta: float,
    entering: float,
) -> None:
    """The motion update without blur: :func:`translate` by ``increment[:2]`` (metres, robot
    frame), then :func:`rotate` by ``increment[2]`` (radians); ``cube : (NT, NX, NY) float32``
    and ``state`` in place."""
    forward, lateral, rotation = increment
    translate(cube, state, forward, lateral, resolution=resolution, dtheta=dtheta, entering=entering)
    rotate(state, rotation, dtheta)


def translate(
    cube: NDArray[np.float32],
    state: MotionState,
    forward: float,
    lateral: float,
    *,
    resolution: float,
    dtheta: float,
    entering: float,
) -> None:
    """Move each slice of ``cube : (NT, NX, NY) float32`` by ``(forward, lateral)`` metres turned
    into its heading (logical heading plus ``state.residual_theta``), in whole cells of
    ``resolution`` metres; the sub-cell rest stays in ``state.residual_xy``."""
    nt = cube.shape[0]
    heading = ((np.arange(nt) + state.offset) % nt + state.residual_theta) * dtheta
    c, s = np.cos(heading), np.sin(heading)
    step = np.stack([c * forward - s * lateral, s * forward + c * lateral], axis=1)
    move = state.residual_xy + step / resolution
    cells = np.rint(move).astype(np.int64)
    state.residual_xy = move - cells
    shift_slices(cube, cells, entering)


def rotate(state: MotionState, rotation: float, dtheta: float) -> None:
    """Roll the headings by ``rotation`` radians: whole cells of ``dtheta`` into ``state.offset``,
    the rest into ``state.residual_theta``."""
    turn = state.residual_theta + rotation / dtheta
    whole = round(turn)
    state.residual_theta = turn - whole
    state.offset = (state.offset + whole) % state.nt


def shift_slices(cube: NDArray[np.float32], cells: NDArray[np.int64], entering: float = 0.0) -> None:
    """Shift slice ``k`` of ``cube : (NT, NX, NY)`` by ``cells[k] : (NT, 2) int`` in place.

    Consecutive slices with equal shifts move as one block (:func:`shift_block`): the one loop
    of the motion update, over runs of equal shifts (a few dozen per step).
    """
    if not cells.any():
        return
    changes = np.flatnonzero(np.any(cells[1:] != cells[:-1], axis=1)) + 1
    bounds = [0, *changes.tolist(), cube.shape[0]]
    for a, b in itertools.pairwise(bounds):
        if cells[a, 0] or cells[a, 1]:
            shift_block(cube[a:b], int(cells[a, 0]), int(cells[a, 1]), entering)


def shift_block(block: NDArray[np.float32], sx: int, sy: int, entering: float = 0.0) -> None:
    """Move the content of ``block : (K, NX, NY)`` by ``(sx, sy)`` cells in place; the cells
    entering from outside take the value ``entering`` (log-odds 0 = the prior)."""
    nx, ny = block.shape[1], block.shape[2]
    if abs(sx) >= nx or abs(sy) >= ny:
        block.fill(entering)
        return
    # One move of the flat block by sx rows and sy columns: numpy moves overlapping 1-D data in place
    # (a 3-D view would go through a copy of the source). The cells it fills wrongly, those whose
    # source lies across a row or slice edge, are the entering ones, set below.
    if block.flags.c_contiguous:
        flat = block.reshape(-1)
        offset = sx * ny + sy
        if offset > 0:
            flat[offset:] = flat[:-offset]
        elif offset < 0:
            flat[:offset] = flat[-offset:]
    else:  # a strided block: the 3-D move
        dst_x, src_x = slice(max(0, sx), nx + min(0, sx)), slice(max(0, -sx), nx - max(0, sx))
        dst_y, src_y = slice(max(0, sy), ny + min(0, sy)), slice(max(0, -sy), ny - max(0, sy))
        block[:, dst_x, dst_y] = block[:, src_x, src_y]
    if sx > 0:
        block[:, :sx, :] = entering
    elif sx < 0:
        block[:, nx + sx :, :] = entering
    if sy > 0:
        block[:, :, :sy] = entering
    elif sy < 0:
        block[:, :, ny + sy :] = entering


def blur_sigmas(
    forward: float,
    lateral: float,
    rotation: float,
    *,
    resolution: float,
    dtheta: float,
    motion_blur: float,
    floor_cells: float,
    floor_heading_cells: float,
    rotation_blur: float | None = None,
) -> tuple[float, float]:
    """Blur sigmas ``(sigma_xy, sigma_t)`` in cells of one motion: ``motion_blur`` times the distance
    and ``rotation_blur`` (default: ``motion_blur``) times the rotation, in cells, each added in
    quadrature to its floor (``floor_cells``, ``floor_heading_cells``)."""
    rotation_blur = motion_blur if rotation_blur is None else rotation_blur
    sigma_xy = math.hypot(motion_blur * math.hypot(forward, lateral) / resolution, floor_cells)
    sigma_t = math.hypot(rotation_blur * abs(rotation) / dtheta, floor_heading_cells)
    return sigma_xy, sigma_t


def gaussian_kernel(sigma: float, max_radius: int) -> NDArray[np.float64]:
    """A normalised Gaussian kernel ``(2R + 1,)``, ``R = min(ceil(2 sigma), max_radius)``; sigma
    is first capped at ``max_radius / 2`` so that the kernel stays a (2-sigma) Gaussian."""
    sigma = min(sigma, 0.5 * max_radius)
    radius = min(math.ceil(2.0 * sigma), max_radius)
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    kernel: NDArray[np.float64] = taps / taps.sum()
    return kernel


def convolution_matrix(n: int, kernel: NDArray[np.float64], circular: bool) -> NDArray[np.float32]:
    """``K : (n, n) float32`` with ``(K v)[i] = sum_k kernel[R + k] v[i - k]``: the
    convolution of a line of ``n`` values with a symmetric ``kernel : (2R + 1,)``, either
    circular or with the values beyond the ends left out."""
    radius = len(kernel) // 2
    lag = np.arange(n)[:, None] - np.arange(n)[None, :]
    if circular:
        lag = (lag + n // 2) % n - n // 2  # the shortest signed lag around the circle
    matrix = np.zeros((n, n), dtype=np.float64)
    if circular and 2 * radius + 1 > n:  # taps that wrap more than once: sum them per lag
        for k in range(-radius, radius + 1):
            matrix[(np.arange(n) + k) % n, np.arange(n)] += kernel[radius + k]
        return matrix.astype(np.float32)
    band = np.abs(lag) <= radius
    matrix[band] = kernel[radius + lag[band]]
    return matrix.astype(np.float32)


def convolve_axis(
    values: NDArray[np.float32],
    kernel: NDArray[np.float64],
    axis: int,
    *,
    circular: bool,
    outside: float = 0.0,
    out: NDArray[np.float32] | None = None,
) -> NDArray[np.float32]:
    """Convolve ``values : (NT, NX, NY) float32`` with a symmetric ``kernel`` along ``axis``.

    Circular along that axis, or with the constant ``outside`` beyond its ends. One matrix
    product with the banded :func:`convolution_matrix` (BLAS: about 1 ms per axis of the
    million-cell cube, whatever the kernel's width). ``out`` must not be ``values``.
    """
    n = values.shape[axis]
    matrix = convolution_matrix(n, kernel, circular)
    out = np.empty_like(values) if out is None else out
    if axis == 0:
        np.matmul(matrix, values.reshape(n, -1), out=out.reshape(n, -1))
    elif axis == values.ndim - 1:
        np.matmul(values.reshape(-1, n), matrix.T, out=out.reshape(-1, n))
    else:
        moved_out = np.moveaxis(out, axis, -2)
        np.matmul(matrix, np.moveaxis(values, axis, -2), out=moved_out)
    if outside and not circular:
        missing = (1.0 - matrix.sum(axis=1, dtype=np.float64)) * outside
        shape = [1] * values.ndim
        shape[axis] = n
        out += missing.astype(values.dtype).reshape(shape)
    return out


def blur(
    logodds: NDArray[np.float32],
    sigma_xy: float,
    sigma_t: float,
    *,
    max_cells: int,
    max_heading_cells: int,
    normalised: bool,
    l_min: np.float32,
    l_max: np.float32,
    buffer: NDArray[np.float32],
) -> None:
    """Convolve the belief ``logodds : (NT, NX, NY) float32`` in place with a Gaussian of sigma
    ``sigma_xy`` cells in x and y (kernel radius at most ``max_cells``) and ``sigma_t`` cells
    in heading (circular, at most ``max_heading_cells``); sigmas below 0.2 cell are skipped.

    What is blurred: the probabilities ``exp(log bel)`` in the normalised mode (nothing
    outside the map; the maximum is then moved back to 0), else the odds (the prior odds 1
    outside). The result is clamped to ``[l_min, l_max]``. ``buffer``: scratch of the cube's
    shape and dtype.
    """
    if max(sigma_xy, sigma_t) < MIN_SIGMA:
        return
    values = np.exp(logodds, out=buffer)
    scratch = logodds  # rebuilt from the blurred values below
    outside = 0.0 if normalised else 1.0
    passes = ((1, sigma_xy, max_cells), (2, sigma_xy, max_cells), (0, sigma_t, max_heading_cells))
    for axis, sigma, radius in passes:
        if sigma >= MIN_SIGMA:
            kernel = gaussian_kernel(sigma, radius)
            convolve_axis(values, kernel, axis, circular=axis == 0, outside=outside, out=scratch)
            values, scratch = scratch, values
    np.maximum(values, np.exp(l_min), out=values)
    np.log(values, out=logodds)
    if normalised:
        logodds -= logodds.max()
    np.clip(logodds, l_min, l_max, out=logodds)
