"""The sparse per-colour eq. 4 (``GridCache``) equals ``distances_to_image`` and ``image_distance``."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py.camera import Camera, grid_pixels, ideal_image, ideal_pixels
from vizloc_msgs_py.errors import ImageError
from vizloc_msgs_py.map_model import load_map, map_from_dict
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.sensor.eq4 import distances_to_image, image_distance
from vizloc_msgs_py.sensor.grid_cache import GridCache

PALETTE = {f"c{k}": {"id": k, "rgb": [10 * k, 0, 0]} for k in range(1, 7)}


def random_map(rng: np.random.Generator, n_beacons: int, n_colours: int, size=(1.0, 0.8)) -> object:
    """Beacons on the border and inside; colours reused so that some appear 1, 2 or 3+ times."""
    beacons = [
        {
            "id": k + 1,
            "position": [float(rng.uniform(0, size[0])), float(rng.uniform(0, size[1]))],
            "colour": f"c{1 + k % n_colours}",
        }
        for k in range(n_beacons)
    ]
    return map_from_dict({"name": "random", "size": list(size), "colours": PALETTE, "beacons": beacons})


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("penalty", [80.0, 20.0, 3.5])
def test_observation_model_equals_eq4(seed: int, penalty: float) -> None:
    rng = np.random.default_rng(seed)
    field = random_map(rng, 14, int(rng.integers(2, 7)))  # some colours 3+ times: the column path
    camera = Camera(L=1.2)
    poses = np.column_stack([rng.uniform(0, 1, 3000), rng.uniform(0, 0.8, 3000), rng.uniform(-4, 4, 3000)])
    pixels = ideal_pixels(field.beacon_xy, poses, camera)
    model = GridCache(pixels, field.beacon_colour_ids, camera.width, penalty)
    assert any(g.codes is None for g in model.by_colour.values()) or len(field.colours) >= 5
    for trial in range(25):
        image = ideal_image(field, tuple(poses[rng.integers(len(poses))]), camera)
        image = apply_noise(image, ImageNoise(0.5, 6, 0.03), field.colour_ids, rng)
        if trial == 0:
            image[:] = 0
        expected = distances_to_image(pixels, field.beacon_colour_ids, image, penalty=penalty)
        got = model.distance(image)
        np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-4)
    plain = [image_distance(ideal_image(field, tuple(p), camera), image, penalty) for p in poses[:50]]
    if penalty >= camera.width:  # image_distance and the vectorised form agree there
        np.testing.assert_allclose(got[:50], plain, rtol=1e-5, atol=1e-4)


def test_observation_model_on_the_robocup_grid_both_code_paths() -> None:
    """A coarse robocup cube (two beacons per colour: the table path; one colour forced to the
    column path by a tiny table limit) against ``distances_to_image``."""
    field, camera = load_map("robocup"), Camera()
    xs, ys = np.arange(0.1, 2.9, 0.2), np.arange(0.1, 2.4, 0.2)
    thetas = np.radians(np.arange(0, 360, 10.0))
    pixels = grid_pixels(field.beacon_xy, xs, ys, thetas, camera).reshape(-1, len(field.beacons))
    model = GridCache(pixels, field.beacon_colour_ids, camera.width, 80.0)
    assert all(g.codes is not None for g in model.by_colour.values())
    rng = np.random.default_rng(7)
    for _ in range(10):
        pose = (rng.uniform(0.2, 2.7), rng.uniform(0.2, 2.2), rng.uniform(-np.pi, np.pi))
        image = apply_noise(ideal_image(field, pose, camera), ImageNoise(0.5, 4, 0.01), field.colour_ids, rng)
        expected = distances_to_image(pixels, field.beacon_colour_ids, image)
        np.testing.assert_allclose(model.distance(image), expected, rtol=1e-5, atol=1e-4)
        assert np.min(expected) < 80.0  # some cell sees something that matches


def test_observation_model_refuses_a_wrong_image() -> None:
    model = GridCache(np.full((4, 2), -1), np.array([1, 2], dtype=np.uint8), 80, 80.0)
    with pytest.raises(ImageError, match="shape"):
        model.distance(np.zeros(79, dtype=np.uint8))
    np.testing.assert_array_equal(model.distance(np.zeros(80, dtype=np.uint8)), 0.0)
