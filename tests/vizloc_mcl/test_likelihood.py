"""The observation update's scorer (vizloc_msgs_py.sensor.scorer, the image's tables built once)
against the straightforward forms: the per-beacon likelihood of log_likelihoods_to_image (float32)
and eq. 4 of SensorModel.log_likelihoods (the same numbers), on random poses and noisy images."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_mcl.params import PAPER, ROBUST
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels_by_beacon
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.sensor.scorer import image_scorer
from vizloc_sim.maps import build_map

CAMERA = Camera()


def _poses(rng: np.random.Generator, n: int, width: float, height: float) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(0, width, n), rng.uniform(0, height, n), rng.uniform(-np.pi, np.pi, n)]
    )


@pytest.mark.parametrize("map_name", ["robocup", "robocup_few", "large"])
@pytest.mark.parametrize("seed", range(4))
def test_the_beacon_scorer_equals_the_per_beacon_likelihood(map_name: str, seed: int) -> None:
    field = build_map(map_name) if map_name == "large" else load_map(map_name)
    rng = np.random.default_rng(seed)
    poses = _poses(rng, 3000, field.width, field.height)
    noise = ImageNoise(p_offset=0.5, p_mutation=0.02)  # false positives of absent colours too
    for truth in _poses(rng, 5, field.width, field.height):
        image = apply_noise(ideal_image(field, tuple(truth), CAMERA), noise, field.colour_ids, rng)
        for sensor in (ROBUST.sensor, ROBUST.sensor.__class__(model="beacons", sigma=0.6, p_miss=1e-3)):
            pixels = ideal_pixels_by_beacon(field.beacon_xy, poses, CAMERA, dtype=np.intp)
            fast = image_scorer(sensor, field.beacon_colour_ids, image, CAMERA.width)(pixels)
            plain = sensor.log_likelihoods(pixels.T, field.beacon_colour_ids, image, CAMERA.width)
            assert fast.dtype == np.float64 and fast.shape == (3000,)
            np.testing.assert_allclose(fast, plain, rtol=1e-5, atol=1e-4)


def test_the_eq4_scorer_is_the_model_itself() -> None:
    field = load_map("robocup")
    rng = np.random.default_rng(0)
    poses = _poses(rng, 500, field.width, field.height)
    image = ideal_image(field, (1.2, 1.0, 0.3), CAMERA)
    pixels = ideal_pixels_by_beacon(field.beacon_xy, poses, CAMERA, dtype=np.intp)
    fast = image_scorer(PAPER.sensor, field.beacon_colour_ids, image, CAMERA.width)(pixels)
    plain = PAPER.sensor.log_likelihoods(pixels.T, field.beacon_colour_ids, image, CAMERA.width)
    np.testing.assert_array_equal(fast, plain)


def test_an_empty_image_costs_each_beacon_in_view_p_miss() -> None:
    field = load_map("robocup")
    pixels = np.array([[-1, 3], [-1, -1], [10, 20]] + [[-1, -1]] * 9, dtype=np.intp)  # (B, 2)
    score = image_scorer(ROBUST.sensor, field.beacon_colour_ids, np.zeros(80, np.uint8), 80)(pixels)
    np.testing.assert_allclose(score, [np.log(ROBUST.sensor.p_miss), 2 * np.log(ROBUST.sensor.p_miss)])
