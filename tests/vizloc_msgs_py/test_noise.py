"""Image noise: offset and mutation statistics with a fixed seed."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py import ImageNoise, ParameterError, apply_noise

PALETTE = np.array([1, 2, 3, 4, 5, 6], dtype=np.uint8)


def base_image() -> np.ndarray:
    image = np.zeros(80, dtype=np.uint8)
    image[[10, 40, 70]] = [1, 2, 3]
    return image


def test_no_noise_is_identity():
    rng = np.random.default_rng(0)
    np.testing.assert_array_equal(apply_noise(base_image(), ImageNoise(), PALETTE, rng), base_image())


def test_flip_count_within_binomial_bounds():
    rng = np.random.default_rng(1)
    p, trials = 0.01, 2000
    noise = ImageNoise(p_mutation=p)
    flips = sum(
        int((apply_noise(base_image(), noise, PALETTE, rng) != base_image()).sum()) for _ in range(trials)
    )
    n = 80 * trials
    mean, sd = n * p, np.sqrt(n * p * (1 - p))
    assert abs(flips - mean) < 4 * sd, (flips, mean, sd)


def test_mutation_flips_beacons_off_and_empties_to_palette_colours():
    rng = np.random.default_rng(2)
    noisy = apply_noise(base_image(), ImageNoise(p_mutation=1.0), PALETTE, rng)
    assert np.all(noisy[[10, 40, 70]] == 0)
    others = np.delete(noisy, [10, 40, 70])
    assert np.all(np.isin(others, PALETTE))


def test_offset_probability_and_range():
    rng = np.random.default_rng(4)
    noise = ImageNoise(p_offset=0.3, max_offset=4)
    shifts = []
    for _ in range(3000):
        noisy = apply_noise(base_image(), noise, PALETTE, rng)
        shifts.append(int(np.flatnonzero(noisy)[0]) - 10)
    shifts = np.array(shifts)
    moved = np.mean(shifts != 0)
    sd = np.sqrt(0.3 * 0.7 / 3000)
    assert abs(moved - 0.3) < 4 * sd
    assert set(np.unique(shifts[shifts != 0])) <= {-4, -3, -2, -1, 1, 2, 3, 4}
    assert len(np.unique(shifts[shifts != 0])) == 8


def test_offset_keeps_pattern_and_drops_pixels_pushed_out():
    image = np.zeros(80, dtype=np.uint8)
    image[[0, 1, 79]] = [1, 2, 3]
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(200):
        noisy = apply_noise(image, ImageNoise(p_offset=1.0, max_offset=1), PALETTE, rng)
        seen.add(tuple(np.flatnonzero(noisy)))
    assert seen == {(1, 2), (0, 78)}  # shift +1 loses pixel 79, shift -1 loses pixel 0


def test_same_seed_same_noise():
    noise = ImageNoise(p_offset=0.5, p_mutation=0.05)
    a = [apply_noise(base_image(), noise, PALETTE, np.random.default_rng(9)) for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])


@pytest.mark.parametrize("kwargs", [{"p_offset": -0.1}, {"p_mutation": 1.5}, {"max_offset": 0}])
def test_refuses_bad_parameters(kwargs):
    with pytest.raises(ParameterError):
        ImageNoise(**kwargs)
