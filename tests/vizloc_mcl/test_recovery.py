"""Augmented MCL, the kidnap test and sensor resetting (vizloc_mcl.recovery): the averages, the
injection and kidnap probabilities by hand, the injected count, uniform poses, and draws that fit the
image."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_mcl.params import ROBUST
from vizloc_mcl.recovery import (
    Averages,
    candidate_count,
    injection_count,
    injection_probability,
    kidnap_probability,
    mean_likelihood,
    sensor_resetting,
    uniform_poses,
    update_averages,
)
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels
from vizloc_msgs_py.map_model import load_map


def test_mean_likelihood_under_the_weights() -> None:
    assert mean_likelihood(np.array([0.5, 0.25, 0.25]), np.array([0.8, 0.4, 0.0])) == pytest.approx(0.5)


def test_averages_by_hand() -> None:
    first = update_averages(None, 0.8, 0.1, 0.5)
    assert first == Averages(w_slow=0.8, w_fast=0.8)
    second = update_averages(first, 0.4, 0.1, 0.5)  # w += alpha (0.4 - 0.8)
    assert second.w_slow == pytest.approx(0.76) and second.w_fast == pytest.approx(0.6)


def test_injection_probability_by_hand() -> None:
    assert injection_probability(Averages(0.8, 0.6), 0.5) == pytest.approx(0.25)  # 1 - 0.6 / 0.8
    assert injection_probability(Averages(0.8, 0.2), 0.5) == 0.5  # 0.75, capped
    assert injection_probability(Averages(0.5, 0.7), 0.5) == 0.0  # images fit better than usual
    assert injection_probability(Averages(0.0, 0.0), 0.5) == 0.0
    assert injection_probability(None, 0.5) == 0.0


def test_kidnap_probability_by_hand() -> None:
    # prior 0.01: 0.01 * 0.002 / (0.01 * 0.002 + 0.99 * 0.3)
    assert kidnap_probability(0.3, 0.002, 0.01) == pytest.approx(2e-5 / (2e-5 + 0.297))
    assert kidnap_probability(1e-7, 0.002, 0.01) == pytest.approx(2e-5 / (2e-5 + 9.9e-8))  # a collapse
    assert kidnap_probability(0.0, 0.002, 0.01) == 1.0  # no sample explains the image
    assert kidnap_probability(0.3, 0.002, 0.0) == 0.0
    assert kidnap_probability(0.0, 0.0, 0.01) == 0.0  # nothing explains it: no evidence either way


def test_a_sudden_drop_injects_then_fades() -> None:
    # 50 images that fit (w_avg 0.9), then a kidnap (0.1): the fast average follows first
    averages = None
    for _ in range(50):
        averages = update_averages(averages, 0.9, 0.02, 0.3)
    assert injection_probability(averages, 0.25) == 0.0
    probabilities = []
    for _ in range(300):
        averages = update_averages(averages, 0.1, 0.02, 0.3)
        probabilities.append(injection_probability(averages, 1.0))
    # step 1: w_fast = 0.9 - 0.3 * 0.8 = 0.66, w_slow = 0.9 - 0.02 * 0.8 = 0.884
    assert probabilities[0] == pytest.approx(1.0 - 0.66 / 0.884)
    peak = int(np.argmax(probabilities))
    assert 5 < peak < 100 and probabilities[peak] > 0.75  # grows while w_fast falls faster
    # and fades as w_slow follows: 1 - 0.1 / (0.1 + 0.8 * 0.98^300) = 0.018
    assert probabilities[-1] == pytest.approx(1.0 - 0.1 / (0.1 + 0.8 * 0.98**300), abs=1e-6)


def test_injection_count() -> None:
    rng = np.random.default_rng(2)
    state = rng.bit_generator.state
    assert injection_count(1000, 0.0, rng) == 0
    assert rng.bit_generator.state == state  # no draw
    counts = np.array([injection_count(1000, 0.25, rng) for _ in range(2000)])
    assert np.all((counts >= 0) & (counts <= 1000))
    # Binomial(1000, 0.25): mean 250, deviation 13.7; 5 standard errors of the mean
    assert counts.mean() == pytest.approx(250.0, abs=5.0 * 13.7 / math.sqrt(2000))
    assert counts.std() == pytest.approx(math.sqrt(1000 * 0.25 * 0.75), rel=0.1)


def test_uniform_poses() -> None:
    poses = uniform_poses(20000, 3.0, 2.0, np.random.default_rng(0))
    assert poses.shape == (20000, 3)
    assert poses[:, 0].min() >= 0.0 and poses[:, 0].max() <= 3.0
    assert poses[:, 1].min() >= 0.0 and poses[:, 1].max() <= 2.0
    assert poses[:, 2].min() > -math.pi and poses[:, 2].max() <= math.pi
    # uniform: means at the centre within 5 standard errors (width / sqrt(12 n))
    np.testing.assert_allclose(
        poses.mean(axis=0), [1.5, 1.0, 0.0], atol=5 * 2 * math.pi / math.sqrt(12 * 20000)
    )


def test_candidate_count() -> None:
    assert candidate_count(10, 10, 5000) == 100
    assert candidate_count(1000, 10, 5000) == 5000  # at most the set's size
    assert candidate_count(6000, 10, 5000) == 6000  # but never fewer than the samples drawn
    assert candidate_count(7, 1, 5000) == 7


def test_sensor_resetting_by_hand() -> None:
    candidates = np.arange(12.0).reshape(4, 3)
    # systematic with likelihoods 0 : 1 : 0 : 3 and n = 4: exactly one copy of 1 and three of 3
    drawn = sensor_resetting(candidates, np.array([0.0, 1.0, 0.0, 3.0]), 4, np.random.default_rng(0))
    np.testing.assert_array_equal(drawn, candidates[[1, 3, 3, 3]])


def test_sensor_resetting_draws_poses_that_fit_the_image() -> None:
    # 5000 uniform candidates, 200 drawn by their clamped per-beacon likelihood for an ideal image.
    # Mean likelihood of the drawn / of the candidates over seeds 0-9: 860x to 4100x; asserted 100x.
    field, camera, sensor = load_map("robocup"), Camera(), ROBUST.sensor
    image = ideal_image(field, (1.2, 1.0, 0.3), camera)

    def likelihood(poses: np.ndarray) -> np.ndarray:
        pixels = ideal_pixels(field.beacon_xy, poses, camera)
        log_p = sensor.log_likelihoods(pixels, field.beacon_colour_ids, image, camera.width)
        return np.clip(np.exp(log_p), sensor.p_min, sensor.p_max)

    for seed in (0, 1, 2):
        rng = np.random.default_rng(seed)
        candidates = uniform_poses(5000, field.width, field.height, rng)
        drawn = sensor_resetting(candidates, likelihood(candidates), 200, rng)
        assert drawn.shape == (200, 3)
        assert float(likelihood(drawn).mean()) > 100.0 * float(likelihood(candidates).mean()), seed
