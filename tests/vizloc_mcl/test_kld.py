"""KLD sampling (vizloc_mcl.kld): Fox's bound by hand, the bins, and where a set is cut."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_mcl.kld import bin_keys, kld_bound, kld_count


def test_kld_bound_by_hand() -> None:
    # k = 2: (1 / 0.1) (1 - 2/9 + sqrt(2/9) 2.326)^3 = 10 * 1.87426^3 = 65.84 -> 66
    # k = 3: (2 / 0.1) (1 - 1/9 + 2.326 / 3)^3 = 20 * 1.66422^3 = 92.18 -> 93
    np.testing.assert_array_equal(kld_bound(np.array([0, 1, 2, 3]), 0.05, 2.326), [1.0, 1.0, 66.0, 93.0])
    assert kld_bound(3, 0.05, 2.326).shape == ()
    # Wilson-Hilferty against the tabled chi-square quantile: chi2(0.99, 99) = 134.642 -> 1346.4
    assert float(kld_bound(100, 0.05, 2.326)) == 1347.0
    assert float(kld_bound(100, 0.05, 2.326)) == pytest.approx(134.642 / (2 * 0.05), rel=0.002)
    # a tighter epsilon needs more samples, and more bins more samples
    k = np.arange(2, 200)
    assert np.all(kld_bound(k, 0.02, 2.326) > kld_bound(k, 0.05, 2.326))
    assert np.all(np.diff(kld_bound(k, 0.05, 2.326)) > 0)


def test_bin_keys() -> None:
    samples = np.array(
        [
            [0.01, 0.01, -math.pi],
            [0.09, 0.09, -math.pi + 0.17],  # same bins as the first (0.1 m, 10 degrees = 0.1745)
            [0.11, 0.01, -math.pi],  # next x bin
            [0.01, 0.11, -math.pi],  # next y bin
            [0.01, 0.01, -math.pi + 0.18],  # next heading bin
        ]
    )
    keys = bin_keys(samples, 0.1, math.radians(10.0))
    assert keys.dtype == np.int64
    assert keys[0] == keys[1]
    assert len(set(keys.tolist())) == 4


def test_kld_count_cuts_at_the_bound() -> None:
    bin_theta = math.radians(10.0)
    one = np.tile([0.55, 0.55, 0.05], (200, 1))
    # one bin: the bound is 1, so the count is n_min
    assert kld_count(one, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=10) == 10
    assert kld_count(one, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=1) == 1
    # two bins from the second sample on: the bound is 66 (see test_kld_bound_by_hand)
    two = one.copy()
    two[1, 0] = 1.55
    assert kld_count(two, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=10) == 66
    assert kld_count(two, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=100) == 100
    # the second bin first seen at sample 80: k = 1 until then, so n_min = 10 is enough
    late = one.copy()
    late[79, 0] = 1.55
    assert kld_count(late, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=10) == 10
    # a third bin at sample 50 (k = 3, bound 93) before 66 is reached
    three = two.copy()
    three[49, 1] = 1.55
    assert kld_count(three, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=10) == 93
    # never enough: every sample in a bin of its own -> all of them
    spread = np.column_stack([np.arange(200) * 0.1 + 0.05, np.full(200, 0.05), np.zeros(200)])
    assert kld_count(spread, bin_xy=0.1, bin_theta=bin_theta, epsilon=0.05, z=2.326, n_min=10) == 200


def test_a_spread_set_needs_more_samples_than_a_concentrated_one() -> None:
    rng = np.random.default_rng(0)
    n = 20000
    spread = np.column_stack([rng.uniform(0, 3, n), rng.uniform(0, 2, n), rng.uniform(-math.pi, math.pi, n)])
    tight = np.column_stack(
        [
            1.0 + 0.03 * rng.standard_normal(n),
            1.0 + 0.03 * rng.standard_normal(n),
            0.03 * rng.standard_normal(n),
        ]
    )
    kwargs = {"bin_xy": 0.1, "bin_theta": math.radians(10.0), "epsilon": 0.05, "z": 2.326, "n_min": 500}
    n_tight = kld_count(tight, **kwargs)
    n_spread = kld_count(spread, **kwargs)
    assert n_tight == 500  # a few dozen bins: the bound is below n_min
    assert n_spread == n  # 21600 bins: more than the whole set


def _full_count(samples: np.ndarray, n_min: int, **kwargs: float) -> int:
    """Every sample binned, then the smallest n >= n_min at the bound (the definition, no shortcut)."""
    keys = bin_keys(samples, kwargs["bin_xy"], kwargs["bin_theta"])
    _, first = np.unique(keys, return_index=True)
    is_new = np.zeros(keys.shape[0], dtype=np.int64)
    is_new[first] = 1
    n = np.arange(1, keys.shape[0] + 1)
    enough = (n >= kld_bound(np.cumsum(is_new), kwargs["epsilon"], kwargs["z"])) & (n >= n_min)
    return int(np.argmax(enough)) + 1 if enough.any() else keys.shape[0]


@pytest.mark.parametrize("spread", [0.02, 0.1, 0.3, 1.0])
@pytest.mark.parametrize("n_min", [1, 300, 2000])
def test_kld_count_bins_the_first_n_min_first_and_gives_the_count_of_every_sample_binned(
    spread, n_min
) -> None:
    rng = np.random.default_rng(int(spread * 100) + n_min)
    n = 3000
    samples = np.column_stack(
        [
            1.5 + spread * rng.standard_normal(n),
            1.0 + spread * rng.standard_normal(n),
            spread * rng.standard_normal(n),
        ]
    )
    kwargs = {"bin_xy": 0.1, "bin_theta": math.radians(10.0), "epsilon": 0.05, "z": 2.326}
    expected = _full_count(samples, n_min, **kwargs)
    assert kld_count(samples, n_min=n_min, **kwargs) == expected
    order = rng.permutation(n)
    assert kld_count(samples, order=order, n_min=n_min, **kwargs) == _full_count(
        samples[order], n_min, **kwargs
    )
    if spread == 0.02:
        assert expected == n_min  # concentrated: the first n_min decide
    if spread == 1.0 and n_min >= 300:
        assert expected > n_min  # spread: the whole count is needed
