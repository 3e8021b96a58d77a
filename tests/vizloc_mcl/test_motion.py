"""The prediction piece (vizloc_mcl.motion): deviations, exact motion without noise, the noise's
shape along and across the heading, the float32 normals, clipping to the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_mcl.motion import as_increment, clip_to_field, predict, sigmas, standard_normals
from vizloc_msgs_py.geometry import compose, wrap_angle


def test_as_increment_gives_python_floats() -> None:
    a = as_increment(np.array([[0.3], [0.4], [-0.5]], dtype=np.float32))
    assert a == pytest.approx((0.3, 0.4, -0.5)) and all(type(v) is float for v in a)
    assert as_increment([1, 2, 3]) == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError):
        as_increment(np.zeros(4))


def test_sigmas_are_the_random_movement_fraction_with_floors() -> None:
    # |(0.3, 0.4)| = 0.5 m and |-0.5| rad, 10 % of each
    assert sigmas((0.3, 0.4, -0.5), 0.10, 0.01, 0.02) == pytest.approx((0.05, 0.05))
    # standing still: the floors
    assert sigmas((0.0, 0.0, 0.0), 0.15, 0.01, 0.02) == (0.01, 0.02)
    # a tiny motion: the floor wins in x, y and the fraction in theta
    assert sigmas((0.01, 0.0, 1.0), 0.15, 0.01, 0.02) == pytest.approx((0.01, 0.15))


def test_zero_noise_is_compose_and_uses_no_randomness() -> None:
    samples = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, math.pi / 2], [2.0, 1.5, -3.0], [1.5, 1.2, math.pi]])
    increment = (0.2, 0.05, 0.4)
    expected = compose(samples, np.array(increment))
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    predict(samples, increment, sigma_xy=0.0, sigma_theta=0.0, lateral_ratio=1.0, rng=rng)
    assert rng.bit_generator.state == state
    np.testing.assert_allclose(samples, expected, atol=1e-12)
    # by hand: facing +y, forward 0.2 is +y and lateral 0.05 is -x
    np.testing.assert_allclose(samples[1], [0.95, 1.2, math.pi / 2 + 0.4], atol=1e-12)
    # -3.0 + 0.4 stays; pi + 0.4 wraps to -pi + 0.4
    assert samples[3, 2] == pytest.approx(-math.pi + 0.4, abs=1e-12)
    assert np.all((samples[:, 2] > -math.pi) & (samples[:, 2] <= math.pi))


def test_noise_along_and_across_the_heading() -> None:
    # 20000 samples at heading 0.7 rad, forward 0.5 m with sigma_xy 0.075 and lateral_ratio 0.2:
    # along the heading deviation 0.075, across it 0.015, uncorrelated; heading noise 0.1 rad.
    # Tolerances: 3 % on a deviation is 6 standard errors at N = 20000 (0.5 %); passes on seeds 0-9.
    n, heading = 20000, 0.7
    for seed in (0, 1, 2):
        samples = np.tile([1.0, 1.0, heading], (n, 1))
        predict(
            samples,
            (0.5, 0.0, 0.0),
            sigma_xy=0.075,
            sigma_theta=0.1,
            lateral_ratio=0.2,
            rng=np.random.default_rng(seed),
        )
        dx, dy = samples[:, 0] - 1.0, samples[:, 1] - 1.0
        along = dx * math.cos(heading) + dy * math.sin(heading)
        across = -dx * math.sin(heading) + dy * math.cos(heading)
        turn = np.asarray(wrap_angle(samples[:, 2] - heading))
        assert np.mean(along) == pytest.approx(0.5, abs=0.003)
        assert np.mean(across) == pytest.approx(0.0, abs=0.001)
        assert np.std(along) == pytest.approx(0.075, rel=0.03)
        assert np.std(across) == pytest.approx(0.2 * 0.075, rel=0.03)
        assert abs(np.corrcoef(along, across)[0, 1]) < 0.03
        assert np.std(turn) == pytest.approx(0.1, rel=0.03)
        assert abs(np.mean(turn)) < 0.003


def test_no_rotation_noise_leaves_the_heading() -> None:
    samples = np.tile([1.0, 1.0, -2.5], (1000, 1))
    predict(
        samples,
        (0.3, 0.0, 0.0),
        sigma_xy=0.05,
        sigma_theta=0.0,
        lateral_ratio=1.0,
        rng=np.random.default_rng(4),
    )
    assert np.all(samples[:, 2] == -2.5)
    assert np.std(samples[:, 0]) > 0.0


def test_standard_normals() -> None:
    rng = np.random.default_rng(11)
    z = standard_normals(rng, 200_001)  # odd: one Box-Muller pair is cut in half
    assert z.shape == (200_001,) and z.dtype == np.float32
    assert np.all(np.isfinite(z))
    # moments within 5 standard errors (1/sqrt(n) for the mean, 1/sqrt(2n) for the deviation)
    assert abs(float(np.mean(z))) < 5.0 / math.sqrt(z.size)
    assert float(np.std(z)) == pytest.approx(1.0, abs=5.0 / math.sqrt(2 * z.size))
    assert abs(float(np.mean(z**3))) < 5.0 * math.sqrt(15.0 / z.size)  # skewness 0
    # 24-bit uniforms: |z| <= sqrt(-2 ln 2^-24) = 5.768
    assert float(np.abs(z).max()) <= 5.77
    # one-sigma mass 0.6827 (binomial standard error 0.001)
    assert float(np.mean(np.abs(z) < 1.0)) == pytest.approx(0.6827, abs=0.005)
    again = standard_normals(np.random.default_rng(11), 200_001)
    np.testing.assert_array_equal(z, again)
    assert standard_normals(rng, 0).shape == (0,)


def test_clip_to_field() -> None:
    samples = np.array([[-0.1, 0.5, 3.0], [3.2, -2.0, -3.0], [1.0, 2.5, 0.0], [2.0, 1.0, 1.0]])
    clip_to_field(samples, 3.0, 2.0)
    np.testing.assert_array_equal(
        samples, [[0.0, 0.5, 3.0], [3.0, 0.0, -3.0], [1.0, 2.0, 0.0], [2.0, 1.0, 1.0]]
    )
