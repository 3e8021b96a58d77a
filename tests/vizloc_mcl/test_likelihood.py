"""The observation update's scorer (vizloc_msgs_py.sensor.scorer, the image's tables built once)
against the straightforward forms: the per-beacon likelihood of log_likelihoods_to_image (float32),
the tables summed over every beacon at once (the same numbers), and eq. 4 of
SensorModel.log_likelihoods (the same numbers), on random poses and noisy images; and the camera
model of a concentrated set (a tracking filter's samples, where ideal_pixels_by_beacon leaves out the
beacons none of them sees) against the same poses one by one."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_mcl.params import PAPER, ROBUST
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels, ideal_pixels_by_beacon, render_images
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.sensor.eq4 import image_beacons
from vizloc_msgs_py.sensor.model import SensorModel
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


def _tables_at_once(
    model: SensorModel, colours: np.ndarray, image: np.ndarray, pixels: np.ndarray, width: int = 80
) -> np.ndarray:
    """The per-beacon log-likelihood from the scorer's tables, every beacon at once (the plain form)."""
    real_px, real_col = image_beacons(image)
    four_s2 = 4.0 * model.sigma**2
    distance = np.abs(np.arange(width, dtype=np.float64)[None, :] - real_px[:, None])
    same = colours[:, None] == real_col[None, :]
    nearest = np.where(same[:, :, None], distance[None, :, :], np.inf).min(axis=1, initial=np.inf)
    ideal = np.zeros((colours.shape[0], width + 1))
    ideal[:, 1:] = np.log((1.0 - model.p_miss) * np.exp(-np.square(nearest) / four_s2) + model.p_miss)
    real = np.zeros((real_px.shape[0], width + 1))
    real[:, 1:] = np.log((1.0 - model.p_false) * np.exp(-np.square(distance) / four_s2) + model.p_false)
    real[:, 1:] -= np.log(model.p_false)
    shifted = pixels + 1
    out = np.take_along_axis(ideal, shifted, axis=1).sum(axis=0) + real_px.shape[0] * np.log(model.p_false)
    for row, colour in zip(real, real_col, strict=True):
        members = np.flatnonzero(colours == colour)
        if members.shape[0]:
            out += np.take(row, shifted[members]).max(axis=0)
    result: np.ndarray = out
    return result


@pytest.mark.parametrize("map_name", ["robocup", "robocup_few", "large"])
def test_the_beacon_scorer_is_its_tables_summed_at_once_and_by_chunks(map_name: str) -> None:
    """Spread and concentrated poses (beacons seen by none of them add nothing), noisy images."""
    field = build_map(map_name) if map_name == "large" else load_map(map_name)
    rng = np.random.default_rng(11)
    noise = ImageNoise(p_offset=0.5, p_mutation=0.02)
    for truth in _poses(rng, 6, field.width, field.height):
        image = apply_noise(ideal_image(field, tuple(truth), CAMERA), noise, field.colour_ids, rng)
        for poses in (
            _poses(rng, 2000, field.width, field.height),
            truth + 0.05 * rng.normal(size=(2000, 3)),
        ):
            pixels = ideal_pixels_by_beacon(field.beacon_xy, poses, CAMERA, dtype=np.intp)
            score = image_scorer(ROBUST.sensor, field.beacon_colour_ids, image, CAMERA.width)
            whole = score(pixels)
            expected = _tables_at_once(ROBUST.sensor, field.beacon_colour_ids, image, pixels)
            np.testing.assert_allclose(whole, expected, rtol=1e-13, atol=1e-12)
            np.testing.assert_array_equal(
                np.concatenate([score(pixels[:, :700]), score(pixels[:, 700:])]), whole
            )


def _concentrated(rng: np.random.Generator, field, n: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``n`` poses around a random pose, a few mm to a metre and a few mrad to a radian apart; half
    the time the centre faces a beacon from near range L, at the edge of the view."""
    centre = np.array([rng.uniform(0, field.width), rng.uniform(0, field.height), rng.uniform(-np.pi, np.pi)])
    if rng.random() < 0.5:
        beacon = field.beacon_xy[rng.integers(len(field.beacons))]
        phi = rng.uniform(-np.pi, np.pi)
        centre[:2] = beacon - CAMERA.L * rng.choice([1.0, 0.999, 0.5]) * np.array([np.cos(phi), np.sin(phi)])
        centre[2] = phi + rng.choice([-1.0, 1.0]) * CAMERA.alpha / 2.0 * rng.choice([1.0, 0.99, 1.01])
    spread = 10.0 ** rng.uniform([-3.0, -3.0, -3.0], [0.0, 0.0, 0.0])
    poses: np.ndarray = centre + spread * rng.normal(size=(n, 3))
    return poses


@pytest.mark.parametrize("map_name", ["robocup", "large"])
def test_the_camera_model_of_a_concentrated_set_is_the_poses_one_by_one(map_name: str) -> None:
    """40 sets of 1200 poses per map (most of them leave beacons out; a single pose never does): pose
    for pose the same pixels, and the same images as eq. 5 written plainly (ideal_image) on a tenth."""
    field = build_map(map_name) if map_name == "large" else load_map(map_name)
    rng = np.random.default_rng(7)
    for _ in range(40):
        poses = _concentrated(rng, field, 1200)
        together = ideal_pixels_by_beacon(field.beacon_xy, poses, CAMERA, dtype=np.intp)
        one_by_one = np.concatenate([ideal_pixels(field.beacon_xy, pose[None, :], CAMERA) for pose in poses])
        np.testing.assert_array_equal(together.T, one_by_one)
        images = render_images(together.T[::10], field.beacon_colour_ids)
        plain = np.array([ideal_image(field, tuple(pose), CAMERA) for pose in poses[::10]])
        np.testing.assert_array_equal(images, plain)
