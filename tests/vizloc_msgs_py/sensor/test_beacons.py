"""The per-beacon likelihood: hand-checked values, and its three forms equal to one another."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.vizloc_msgs_py.sensor.test_grid_cache import random_map
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels
from vizloc_msgs_py.errors import ImageError, ParameterError
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.sensor.beacons import BeaconLikelihood, image_log_likelihood, log_likelihoods_to_image
from vizloc_msgs_py.sensor.grid_cache import GridCache

MODEL = BeaconLikelihood(sigma=1.0, p_miss=0.01, p_false=0.002)


def image(**beacons: int) -> np.ndarray:
    """An 80-pixel image from ``pixel=colour`` pairs written ``p12=3``."""
    out = np.zeros(80, dtype=np.uint8)
    for key, colour in beacons.items():
        out[int(key[1:])] = colour
    return out


def test_a_perfect_match_scores_zero_and_agreeing_beacons_multiply() -> None:
    two = image(p10=1, p50=2)
    assert image_log_likelihood(two, two, MODEL) == pytest.approx(0.0, abs=1e-12)
    # one pixel off on each of two beacons: each pair weighs exp(-1 / (2 sigma^2)), with the floors
    shifted = image(p11=1, p51=2)
    term_ideal = math.log(0.99 * math.exp(-0.25) + 0.01)
    term_real = math.log(0.998 * math.exp(-0.25) + 0.002)
    expected = 2 * (term_ideal + term_real)
    assert image_log_likelihood(two, shifted, MODEL) == pytest.approx(expected, rel=1e-12)
    one = image(p10=1)
    assert image_log_likelihood(one, image(p11=1), MODEL) == pytest.approx(expected / 2, rel=1e-12)


def test_missing_and_false_beacons_cost_their_probabilities() -> None:
    ideal = image(p10=1, p50=2)
    # the camera missed beacon 2: ideal term log p_miss, nothing else unmatched
    assert image_log_likelihood(ideal, image(p10=1), MODEL) == pytest.approx(math.log(0.01), rel=1e-12)
    # a received beacon of a colour the ideal image lacks: log p_false
    extra = image(p10=1, p50=2, p70=3)
    assert image_log_likelihood(ideal, extra, MODEL) == pytest.approx(math.log(0.002), rel=1e-12)
    # both empty: nothing to explain
    empty = np.zeros(80, dtype=np.uint8)
    assert image_log_likelihood(empty, empty, MODEL) == 0.0
    assert image_log_likelihood(ideal, empty, MODEL) == pytest.approx(2 * math.log(0.01), rel=1e-12)


def test_eq4_averages_where_the_likelihood_multiplies() -> None:
    """Three beacons one pixel off score like one in eq. 4 but three times worse here."""
    from vizloc_msgs_py.sensor.eq4 import image_distance

    ideal3, real3 = image(p10=1, p30=2, p60=3), image(p11=1, p31=2, p61=3)
    ideal1, real1 = image(p10=1), image(p11=1)
    assert image_distance(ideal3, real3) == image_distance(ideal1, real1) == 1.0
    assert image_log_likelihood(ideal3, real3, MODEL) == pytest.approx(
        3 * image_log_likelihood(ideal1, real1, MODEL)
    )


@pytest.mark.parametrize("seed", range(4))
def test_the_three_forms_agree(seed: int) -> None:
    rng = np.random.default_rng(seed)
    field = random_map(rng, 14, int(rng.integers(2, 7)))  # colours seen 1, 2 and 3+ times
    camera = Camera(L=1.2)
    poses = np.column_stack([rng.uniform(0, 1, 3000), rng.uniform(0, 0.8, 3000), rng.uniform(-4, 4, 3000)])
    pixels = ideal_pixels(field.beacon_xy, poses, camera)
    grid = GridCache(pixels, field.beacon_colour_ids, camera.width, 80.0)
    model = BeaconLikelihood(sigma=float(rng.uniform(0.5, 3.0)), p_miss=0.02, p_false=0.005)
    for trial in range(20):
        real = ideal_image(field, tuple(poses[rng.integers(len(poses))]), camera)
        real = apply_noise(real, ImageNoise(0.5, 6, 0.03), field.colour_ids, rng)
        if trial == 0:
            real[:] = 0
        vectorised = log_likelihoods_to_image(pixels, field.beacon_colour_ids, real, model)
        np.testing.assert_allclose(grid.log_likelihood(real, model), vectorised, rtol=1e-5, atol=1e-4)
        assert vectorised.max() <= 1e-4  # 0 at best, up to float32 rounding
    plain = [image_log_likelihood(ideal_image(field, tuple(p), camera), real, model) for p in poses[:60]]
    np.testing.assert_allclose(vectorised[:60], plain, rtol=1e-5, atol=1e-4)


def test_refusals() -> None:
    with pytest.raises(ParameterError, match="sigma"):
        BeaconLikelihood(sigma=0.0)
    with pytest.raises(ParameterError, match="p_miss"):
        BeaconLikelihood(p_miss=0.9)
    grid = GridCache(np.full((4, 2), -1), np.array([1, 2], dtype=np.uint8), 80, 80.0)
    with pytest.raises(ImageError, match="shape"):
        grid.log_likelihood(np.zeros(79, dtype=np.uint8), MODEL)
    with pytest.raises(ImageError, match="shape"):
        log_likelihoods_to_image(np.full((4, 2), -1), np.array([1, 2]), np.zeros(81, np.uint8), MODEL, 80)
