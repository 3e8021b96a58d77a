"""The sub-cell motion kernels and the matrices that apply them (vizloc_bayes.kernels)."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_bayes import kernels
from vizloc_bayes.kernels import (
    band_matrices,
    band_product,
    circular_convolve,
    circular_spread,
    shifted_kernels,
)


def moments(lag0: int, taps: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per row: total weight, mean lag and variance of the lag."""
    lags = lag0 + np.arange(taps.shape[1], dtype=np.float64)
    w = taps.astype(np.float64)
    total = w.sum(axis=1)
    mean = (w * lags).sum(axis=1) / total
    var = (w * (lags - mean[:, None]) ** 2).sum(axis=1) / total
    return total, mean, var


def test_shifted_kernels_have_the_shift_as_mean_and_the_sigma_as_deviation() -> None:
    shift = np.array([0.0, 0.25, -1.5, 3.7, 2.0])
    sigma = np.array([0.0, 0.1, 1.0, 2.0, 0.5])
    lag0, taps = shifted_kernels(shift, sigma, max_radius=10)
    total, mean, var = moments(lag0, taps)
    np.testing.assert_allclose(total, 1.0, atol=1e-6)
    np.testing.assert_allclose(mean, shift, atol=1e-5)
    frac = shift - np.floor(shift)
    # the variance is the larger of sigma^2 and the interpolation's f (1 - f) (truncation: a few %)
    np.testing.assert_allclose(var, np.maximum(sigma**2, frac * (1 - frac)), rtol=0.05, atol=1e-6)


def test_shifted_kernels_without_deviation_are_the_two_interpolation_taps() -> None:
    shift = np.array([0.0, 0.25, -1.5, 3.7, 2.0])
    lag0, taps = shifted_kernels(shift, np.zeros(5), max_radius=1)
    base = np.floor(shift).astype(int)
    dense = np.zeros((5, 12))  # weight of lags -5 .. 6
    dense[np.arange(5), base + 5] += 1.0 - (shift - base)
    dense[np.arange(5), base + 6] += shift - base
    got = np.zeros((5, 12))
    got[:, lag0 + 5 : lag0 + 5 + taps.shape[1]] = taps
    np.testing.assert_allclose(got, dense, atol=1e-7)
    total, mean, var = moments(lag0, taps)
    np.testing.assert_allclose(total, 1.0, atol=1e-6)
    np.testing.assert_allclose(mean, shift, atol=1e-6)
    np.testing.assert_allclose(var, (shift - base) * (1 - (shift - base)), atol=1e-6)


def test_shifted_kernels_cap_the_deviation_at_the_radius() -> None:
    lag0, taps = shifted_kernels(np.array([0.0]), np.array([100.0]), max_radius=5)
    assert lag0 >= -6 and lag0 + taps.shape[1] <= 7
    _, _, var = moments(lag0, taps)
    assert var[0] < 5.0**2


@pytest.mark.parametrize("transpose", [False, True])
def test_band_matrices_apply_each_kernel_to_its_line(transpose: bool) -> None:
    rng = np.random.default_rng(0)
    n = 12
    lag0, taps = shifted_kernels(np.array([1.3, -2.0, 0.0]), np.array([0.8, 0.3, 1.5]), max_radius=4)
    m = band_matrices(lag0, taps, n, transpose)
    v = rng.random((3, n)).astype(np.float32)
    for k in range(3):
        expect = np.zeros(n)
        for c in range(n):  # weight taps[m] of cell c goes to c + lag0 + m, if on the line
            for j, t in enumerate(taps[k]):
                i = c + lag0 + j
                if 0 <= i < n:
                    expect[i] += t * v[k, c]
        got = v[k] @ m[k] if transpose else m[k] @ v[k]
        np.testing.assert_allclose(got, expect, atol=1e-5)


@pytest.mark.parametrize("left", [True, False])
@pytest.mark.parametrize(
    ("n", "shift", "sigma"),
    [(58, 2.6, 1.2), (116, -3.4, 2.0), (96, 0.3, 0.0), (20, 1.0, 0.5), (30, 45.0, 0.0), (80, -70.2, 1.0)],
)
def test_band_product_is_the_dense_product(left: bool, n: int, shift: float, sigma: float) -> None:
    """Over the band only (blocks of lines, lines nothing reaches set to 0): the dense product."""
    rng = np.random.default_rng(n)
    k = 5
    lag0, taps = shifted_kernels(shift + rng.uniform(-0.5, 0.5, k), np.full(k, sigma), max_radius=10)
    matrices = band_matrices(lag0, taps, n, transpose=not left)
    values = rng.random((k, n, 7) if left else (k, 7, n)).astype(np.float32)
    out = np.full_like(values, np.nan)
    band_product(matrices, lag0, taps.shape[1], values, out, left=left)
    expect = matrices @ values if left else values @ matrices
    np.testing.assert_allclose(out, expect, rtol=1e-6, atol=1e-7)


def reference_circular(
    values: np.ndarray, lag0: int, taps: np.ndarray, inputs: np.ndarray | None = None
) -> np.ndarray:
    out = np.zeros_like(values, dtype=np.float64)
    nt = values.shape[0]
    for h in range(nt):
        if inputs is not None and not inputs[h]:
            continue
        for m, t in enumerate(taps):
            out[(h + lag0 + m) % nt] += t * values[h]
    return out


@pytest.mark.parametrize(("shift", "sigma"), [(0.4, 1.0), (-3.0, 5.0), (2.5, 0.0), (0.0, 40.0)])
def test_circular_convolve_is_the_circular_sum(shift: float, sigma: float) -> None:
    rng = np.random.default_rng(1)
    values = rng.random((90, 3, 4)).astype(np.float32)
    lag0, taps = shifted_kernels(np.array([shift]), np.array([sigma]), max_radius=90)
    out = np.empty_like(values)
    circular_convolve(values, lag0, taps[0], out)
    np.testing.assert_allclose(out, reference_circular(values, lag0, taps[0]), rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(out.sum(), values.sum(), rtol=1e-5)  # nothing lost round the circle


def test_circular_spread_spreads_only_the_chosen_slices() -> None:
    rng = np.random.default_rng(2)
    values = rng.random((72, 2, 3)).astype(np.float32)
    inputs = np.zeros(72, dtype=bool)
    inputs[[0, 1, 2, 40, 70, 71]] = True
    lag0, taps = shifted_kernels(np.array([-1.2]), np.array([2.0]), max_radius=20)
    out = np.zeros_like(values)
    circular_spread(values, inputs, lag0, taps[0], out)
    np.testing.assert_allclose(out, reference_circular(values, lag0, taps[0], inputs), rtol=1e-4, atol=1e-5)


def test_circular_spread_of_the_widest_kernel_over_a_long_run() -> None:
    # a 92-tap kernel (the best preset's cap of 45 cells, shifted) over a run of 187 inputs (several
    # blocks), across the seam: outputs sum the products of more than one block
    rng = np.random.default_rng(5)
    values = rng.random((360, 2, 3)).astype(np.float32)
    inputs = np.zeros(360, dtype=bool)
    inputs[300:] = inputs[:127] = True
    lag0, taps = shifted_kernels(np.array([0.4]), np.array([20.0]), max_radius=45)
    assert taps.shape[1] == 92 and taps.shape[1] > kernels.BLOCK  # 2 x 45 + 1, and one for the shift
    out = np.zeros_like(values)
    circular_spread(values, inputs, lag0, taps[0], out)
    np.testing.assert_allclose(out, reference_circular(values, lag0, taps[0], inputs), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(out.sum(), values[inputs].sum(), rtol=1e-5)  # nothing lost round the circle
