"""Each resampling scheme is unbiased: mean offspring counts match n * w_i."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_mcl.resampling import SCHEMES, resample_indices

WEIGHTS = np.array([0.40, 0.25, 0.15, 0.10, 0.05, 0.03, 0.015, 0.005])
N_OUT = 20
REPEATS = 4000


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
def test_offspring_counts_are_unbiased(scheme: str) -> None:
    rng = np.random.default_rng(12345)
    counts = np.zeros((REPEATS, WEIGHTS.size))
    for r in range(REPEATS):
        idx = resample_indices(scheme, WEIGHTS * 7.0, N_OUT, rng)  # unnormalised on purpose
        assert idx.shape == (N_OUT,)
        counts[r] = np.bincount(idx, minlength=WEIGHTS.size)
    expected = N_OUT * WEIGHTS
    # Tolerance: 5 standard errors of the mean under multinomial variance n w (1 - w), the
    # largest of the four schemes' per-sample variances; passes on seeds 0-9 and 12345.
    tolerance = 5.0 * np.sqrt(N_OUT * WEIGHTS * (1 - WEIGHTS) / REPEATS)
    assert np.all(np.abs(counts.mean(axis=0) - expected) <= tolerance), (counts.mean(axis=0), expected)


@pytest.mark.parametrize("scheme", ["systematic", "residual"])
def test_low_variance_schemes_keep_the_integer_part(scheme: str) -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        counts = np.bincount(resample_indices(scheme, WEIGHTS, N_OUT, rng), minlength=WEIGHTS.size)
        assert np.all(counts >= np.floor(N_OUT * WEIGHTS))
        if scheme == "systematic":
            assert np.all(counts <= np.ceil(N_OUT * WEIGHTS))


def test_multinomial_variance_exceeds_systematic() -> None:
    rng = np.random.default_rng(7)

    def variance(scheme: str) -> float:
        runs = [np.bincount(resample_indices(scheme, WEIGHTS, N_OUT, rng), minlength=8) for _ in range(500)]
        return float(np.var(np.array(runs), axis=0).sum())

    assert variance("systematic") < variance("multinomial")


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
def test_zero_weights_are_never_chosen(scheme: str) -> None:
    weights = np.array([0.0, 0.5, 0.0, 0.5, 0.0])
    idx = resample_indices(scheme, weights, 1000, np.random.default_rng(0))
    assert set(np.unique(idx)) <= {1, 3}
