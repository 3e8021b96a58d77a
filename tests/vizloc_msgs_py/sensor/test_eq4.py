"""Image distance, paper eq. 4: known answers, the open cases, and the vectorised form."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py import Camera, ImageNoise, apply_noise, load_map
from vizloc_msgs_py.camera import ideal_pixels, render_images
from vizloc_msgs_py.sensor.eq4 import distances_to_image, image_distance


def image(**beacons: int) -> np.ndarray:
    """An 80-pixel image from ``p<pixel>=<colour>`` keywords."""
    out = np.zeros(80, dtype=np.uint8)
    for key, colour in beacons.items():
        out[int(key[1:])] = colour
    return out


def test_identical_images_are_at_distance_zero():
    a = image(p10=1, p50=2)
    assert image_distance(a, a) == 0.0


def test_both_empty_is_zero():
    assert image_distance(image(), image()) == 0.0


def test_one_empty_is_the_penalty():
    assert image_distance(image(p3=1), image()) == 80.0
    assert image_distance(image(), image(p3=1), penalty=50.0) == 50.0


def test_same_beacons_shifted():
    # Two beacons each 3 pixels off: d = (6/2 + 6/2) / 2 = 3.
    assert image_distance(image(p10=1, p50=2), image(p13=1, p47=2)) == 3.0


def test_colour_missing_from_other_image_takes_penalty():
    # ideal: colour 1 at 10 and colour 2 at 50; real: only colour 1 at 12.
    # sum_ideal = 2 + 80, divided by B_real = 1; sum_real = 2, divided by B_ideal = 2.
    expected = ((2 + 80) / 1 + 2 / 2) / 2
    assert image_distance(image(p10=1, p50=2), image(p12=1)) == pytest.approx(expected)


def test_colour_twice_matches_nearest_pixel():
    # real has colour 1 at 10 and at 60; ideal has colour 1 at 58 -> nearest is 60 (distance 2).
    # sum_ideal = 2 / B_real(2) ; sum_real = (48 + 2) / B_ideal(1)
    expected = (2 / 2 + (48 + 2) / 1) / 2
    assert image_distance(image(p58=1), image(p10=1, p60=1)) == pytest.approx(expected)


def test_symmetric_in_its_arguments():
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = np.where(rng.random(80) < 0.05, rng.integers(1, 4, 80), 0).astype(np.uint8)
        b = np.where(rng.random(80) < 0.05, rng.integers(1, 4, 80), 0).astype(np.uint8)
        assert image_distance(a, b) == pytest.approx(image_distance(b, a))


def test_vectorised_equals_plain_on_noisy_images():
    field = load_map("robocup")
    camera = Camera()
    rng = np.random.default_rng(11)
    poses = np.column_stack(
        [rng.uniform(0, 2.9, 400), rng.uniform(0, 2.4, 400), rng.uniform(-np.pi, np.pi, 400)]
    )
    pixels = ideal_pixels(field.beacon_xy, poses, camera)
    ideals = render_images(pixels, field.beacon_colour_ids)
    noise = ImageNoise(p_offset=0.5, max_offset=4, p_mutation=0.02)
    for k in range(25):
        real = apply_noise(ideals[k], noise, field.colour_ids, rng)
        fast = distances_to_image(pixels, field.beacon_colour_ids, real)
        plain = np.array([image_distance(ideal, real) for ideal in ideals])
        np.testing.assert_allclose(fast, plain, rtol=1e-5, atol=1e-4)


def test_vectorised_refuses_wrong_width():
    from vizloc_msgs_py import ImageError

    with pytest.raises(ImageError):
        distances_to_image(
            np.zeros((2, 3), dtype=np.int16), np.array([1, 2, 3], np.uint8), np.zeros(79, np.uint8), width=80
        )
