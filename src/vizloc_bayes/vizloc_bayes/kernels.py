"""1-D motion kernels with a sub-cell centre, and the matrices that apply them (beyond the paper).

The heading motion model (:mod:`vizloc_bayes.drive`) moves each line of the cube by a
displacement that is rarely a whole number of cells, and spreads it by the motion noise. Both
are one convolution with a kernel whose centre is the displacement:

- :func:`shifted_kernels`: per line ``k``, a Gaussian of deviation ``sigma[k]`` cells centred on
  ``shift[k]`` cells, as taps on a common range of lags: the sampled zero-mean Gaussian convolved
  with the linear interpolation of the fractional part (mean exactly ``shift``; the
  interpolation's variance ``f (1 - f)`` is taken out of the Gaussian's where it fits, so the
  variance is ``max(sigma^2, f (1 - f))``, up to the truncation at :data:`REACH` deviations).
  ``sigma = 0`` is plain linear interpolation.
- :func:`band_matrices`: the kernels as ``(K, n, n)`` matrices, ``(M_k v)[i] = sum_c
  taps[k, i - c - lag0] v[c]``: one batched matrix product applies a different kernel to each
  line; what the kernel moves beyond the ends is lost (nothing enters). :func:`band_product` applies
  them over their band only, in blocks of lines.
- :func:`circular_convolve`: one kernel along the (circular) heading axis 0 of the cube, as
  banded blocks: each block of output slices is one matrix product with the input slices its
  kernel reaches, not the dense ``NT x NT`` product (about 4x less work for the kernels of the
  motion noise). :func:`circular_spread`: the same from chosen input slices only, accumulated:
  the cost follows the slices spread, not the circle.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import NDArray

__all__ = ["band_matrices", "band_product", "circular_convolve", "circular_spread", "shifted_kernels"]

#: Kernels reach this many deviations on each side.
REACH = 2.5
#: Below this deviation (cells) the Gaussian is three taps of the same variance (a sampled
#: Gaussian that narrow has too little).
SMALL = 0.7
#: Output slices per block of :func:`circular_convolve`: the kernel's width, within these bounds.
BLOCK_MIN, BLOCK_MAX = 24, 48
#: Input slices per block of :func:`circular_spread` (at least the kernel's width).
BLOCK = 32
#: Output lines per block of :func:`band_product` (at least the kernel's width).
BAND_BLOCK = 24


def shifted_kernels(
    shift: NDArray[np.float64], sigma: NDArray[np.float64], max_radius: int
) -> tuple[int, NDArray[np.float32]]:
    """Per line a kernel of mean ``shift[k]`` and deviation ``sigma[k]`` cells, on common lags.

    shift, sigma : (K,) float64, cells (sigma is capped at ``max_radius / REACH``)
    returns : ``(lag0, taps)``, taps ``(K, L) float32`` summing to 1 per row; ``taps[k, m]`` is the
        weight moved by ``lag0 + m`` cells
    """
    shift = np.asarray(shift, dtype=np.float64).reshape(-1)
    sigma = np.minimum(np.asarray(sigma, dtype=np.float64).reshape(-1), max_radius / REACH)
    base = np.floor(shift)
    frac = shift - base
    if not sigma.any():  # plain linear interpolation: the two taps (1 - f, f) at floor(shift) and the next
        lo = int(base.min())
        taps = np.zeros((len(shift), int(base.max()) - lo + 2), dtype=np.float32)
        rows, first = np.arange(len(shift)), (base - lo).astype(np.int64)
        taps[rows, first] = 1.0 - frac
        taps[rows, first + 1] = frac
        return lo, taps
    # the Gaussian's variance less the interpolation's, where it fits
    sigma_g = np.sqrt(np.maximum(sigma * sigma - frac * (1.0 - frac), 0.0))
    radius = min(max_radius, max(1, math.ceil(REACH * float(sigma_g.max(initial=0.0)))))
    offsets = np.arange(-radius, radius + 1, dtype=np.float64)
    scale = np.where(sigma_g > SMALL, sigma_g, 1.0)[:, None]
    gauss = np.exp(-0.5 * (offsets / scale) ** 2)
    small = sigma_g <= SMALL  # three taps (w, 1 - 2w, w) of variance exactly sigma_g^2
    gauss[small] = 0.0
    w = 0.5 * sigma_g[small] ** 2
    gauss[small, radius - 1], gauss[small, radius], gauss[small, radius + 1] = w, 1.0 - 2.0 * w, w
    gauss /= gauss.sum(axis=1, keepdims=True)
    lo, hi = int(base.min()), int(base.max())
    width = hi - lo + 2 * radius + 2
    taps = np.zeros((len(shift), width), dtype=np.float64)
    rows = np.arange(len(shift))[:, None]
    first = (base - lo).astype(np.int64)[:, None] + np.arange(2 * radius + 1)[None, :]
    taps[rows, first] += gauss * (1.0 - frac)[:, None]  # no column twice within one row
    taps[rows, first + 1] += gauss * frac[:, None]
    return lo - radius, taps.astype(np.float32)


def band_matrices(
    lag0: int, taps: NDArray[np.float32], n: int, transpose: bool = False
) -> NDArray[np.float32]:
    """``(K, n, n) float32``: ``M[k, i, c] = taps[k, i - c - lag0]`` (zero off the kernel), or its
    transpose ``M[k, c, i]`` with ``transpose`` (to multiply from the right).

    Built as a sliding window over one padded row per kernel (one copy, no per-diagonal writes).
    """
    count, width = taps.shape
    padded = np.zeros((count, 2 * n - 1), dtype=np.float32)  # padded[k, n - 1 + d]: the weight of lag d
    lo, hi = max(lag0, 1 - n), min(lag0 + width, n)  # lags that stay on the line
    if lo < hi:
        padded[:, n - 1 + lo : n - 1 + hi] = taps[:, lo - lag0 : hi - lag0]
    # M[k, i, :] = padded[k, n - 1 + i - (0 .. n - 1)]; M^T[k, c, :] = padded[k, n - 1 - c + (0 .. n - 1)]
    source = padded if transpose else np.ascontiguousarray(padded[:, ::-1])  # forward strides: a fast copy
    windows = sliding_window_view(source, n, axis=1)[:, ::-1, :]
    return np.ascontiguousarray(windows)


def band_product(
    matrices: NDArray[np.float32],
    lag0: int,
    width: int,
    values: NDArray[np.float32],
    out: NDArray[np.float32],
    *,
    left: bool,
) -> NDArray[np.float32]:
    """The batched product with :func:`band_matrices` ``(K, n, n)`` of kernels of ``width`` taps from lag
    ``lag0``, over their band only; returns ``out``.

    ``left``: ``out = matrices @ values`` (``values : (K, n, m)``, the kernels act along axis 1; the
    matrices as built without ``transpose``), else ``out = values @ matrices`` (``values : (K, m, n)``,
    along axis 2; built with ``transpose``). Output lines ``a .. b - 1`` read only the input lines
    ``a - lag0 - width + 1 .. b - 1 - lag0``: blocks of :data:`BAND_BLOCK` lines (at least the width),
    each one matrix product, instead of the dense ``n x n`` one (a kernel of a few taps on a line of a
    hundred cells: several times less work). ``out`` must not be ``values``.
    """
    n = matrices.shape[1]
    block = max(BAND_BLOCK, width)
    if block >= n:
        return np.matmul(matrices, values, out=out) if left else np.matmul(values, matrices, out=out)
    for a in range(0, n, block):
        b = min(n, a + block)
        c0, c1 = max(0, a - lag0 - width + 1), min(n, b - lag0)
        if left:
            if c0 < c1:
                np.matmul(matrices[:, a:b, c0:c1], values[:, c0:c1, :], out=out[:, a:b, :])
            else:  # nothing reaches these lines
                out[:, a:b, :] = 0.0
        elif c0 < c1:
            np.matmul(values[:, :, c0:c1], matrices[:, c0:c1, a:b], out=out[:, :, a:b])
        else:
            out[:, :, a:b] = 0.0
    return out


def circular_convolve(
    values: NDArray[np.float32],
    lag0: int,
    taps: NDArray[np.float32],
    out: NDArray[np.float32],
    scratch: NDArray[np.float32] | None = None,
) -> NDArray[np.float32]:
    """``out[h] = sum_m taps[m] values[(h - lag0 - m) mod NT]`` along axis 0 of ``values : (NT, ...)``.

    taps : (L,) float32, one kernel for every slice (weight moved by ``lag0 + m`` slices); ``out``
    must not be ``values``. Banded blocks of output slices (about the kernel's width, within
    :data:`BLOCK_MIN` .. :data:`BLOCK_MAX`), each one matrix product with the input slices it reads
    (gathered into ``scratch`` where they wrap round the circle; allocated if too small); a dense
    product when the kernel reaches round most of the circle.
    """
    nt = values.shape[0]
    flat = values.reshape(nt, -1)
    dst = out.reshape(nt, -1)
    width = len(taps)
    if 2 * width >= nt:  # the dense circular matrix
        lags = (np.arange(nt)[:, None] - np.arange(nt)[None, :] - lag0) % nt
        dense = np.zeros((nt, nt), dtype=np.float32)
        for m in range(width):
            dense[lags == m % nt] += taps[m]
        np.matmul(dense, flat, out=dst)
        return out
    # output slice h reads slices h + start .. h + start + width - 1 (mod NT), start = -lag0 - width + 1
    start = -lag0 - width + 1
    size_block = min(max(width, BLOCK_MIN), BLOCK_MAX)  # measured: about the kernel's width is best
    rows = np.arange(size_block)[:, None]
    cols = np.arange(size_block + width - 1)[None, :]
    tap = rows - cols + width - 1
    block = np.where((tap >= 0) & (tap < width), taps[np.clip(tap, 0, width - 1)], 0.0).astype(np.float32)
    for a in range(0, nt, size_block):
        b = min(nt, a + size_block)
        lo, hi = a + start, b + start + width - 1
        if 0 <= lo and hi <= nt:
            source = flat[lo:hi]
        else:  # the rows of a block that wraps round the circle, gathered
            size = hi - lo
            if scratch is None or scratch.size < size * flat.shape[1]:
                scratch = np.empty((size, flat.shape[1]), dtype=np.float32)
            source = scratch.reshape(-1)[: size * flat.shape[1]].reshape(size, flat.shape[1])
            done = 0
            while done < size:  # runs of consecutive slices
                first = (lo + done) % nt
                count = min(size - done, nt - first)
                source[done : done + count] = flat[first : first + count]
                done += count
        np.matmul(block[: b - a, : b - a + width - 1], source, out=dst[a:b])
    return out


def circular_spread(
    values: NDArray[np.float32],
    inputs: NDArray[np.bool_],
    lag0: int,
    taps: NDArray[np.float32],
    out: NDArray[np.float32],
) -> NDArray[np.float32]:
    """``out[(h + lag0 + m) mod NT] += taps[m] values[h]`` for the slices ``h`` of ``inputs``.

    values, out : (NT, ...) float32 (``out`` must not be ``values``; the caller zeroes the slices
    the inputs reach); inputs : (NT,) bool; taps : (L,) float32, one kernel for every slice (weight
    moved by ``lag0 + m`` slices). The inputs are taken in runs of consecutive slices, at most
    :data:`BLOCK` at a time, each one matrix product with the ``(n + L - 1) x n`` band of the kernel:
    the cost follows the inputs, not the circle.
    """
    nt = values.shape[0]
    flat = values.reshape(nt, -1)
    dst = out.reshape(nt, -1)
    width = len(taps)
    block = max(BLOCK, width)
    rows = np.arange(block + width - 1)[:, None]
    cols = np.arange(block)[None, :]
    tap = rows - cols
    band = np.where((tap >= 0) & (tap < width), taps[np.clip(tap, 0, width - 1)], 0.0).astype(np.float32)
    change = np.flatnonzero(inputs[1:] != inputs[:-1]) + 1
    bounds = [0, *change.tolist(), nt]
    for a, b in itertools.pairwise(bounds):
        if not inputs[a]:
            continue
        for i0 in range(a, b, block):
            i1 = min(b, i0 + block)
            n = i1 - i0
            spread = band[: n + width - 1, :n] @ flat[i0:i1]  # output slices i0 + lag0 .. i1 + lag0 + L - 2
            first, done = i0 + lag0, 0
            while done < len(spread):  # runs of consecutive output slices round the circle
                start = (first + done) % nt
                count = min(len(spread) - done, nt - start)
                dst[start : start + count] += spread[done : done + count]
                done += count
    return out
