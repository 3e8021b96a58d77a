"""Cone camera, paper eq. 5/6: hand-computed pixels and the vectorised form against the scalar one."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_msgs_py import UNSEEN, Camera, ParameterError, ideal_image, ideal_pixel, ideal_pixels, load_map
from vizloc_msgs_py.camera import render_images
from vizloc_msgs_py.geometry import wrap_angle

CAM = Camera(alpha=math.radians(60.0), L=2.5, width=80)


def test_beacon_dead_ahead_is_pixel_40():
    assert ideal_pixel((1.0, 0.0), (0.0, 0.0, 0.0), CAM) == 40


def test_beacon_at_left_edge_is_pixel_0():
    # beta = theta + alpha/2: eq. 5 gives exactly 0.
    beacon = (math.cos(math.radians(30.0)), math.sin(math.radians(30.0)))
    assert ideal_pixel(beacon, (0.0, 0.0, 0.0), CAM) == 0


def test_beacon_at_right_edge_falls_in_last_pixel():
    beacon = (math.cos(math.radians(-29.999)), math.sin(math.radians(-29.999)))
    assert ideal_pixel(beacon, (0.0, 0.0, 0.0), CAM) == 79


def test_known_bearing_gives_eq5_pixel():
    # beta - theta = 15 degrees: pixel = 80 * (30 - 15) / 60 = 20.
    beacon = (2.0 * math.cos(math.radians(55.0)), 2.0 * math.sin(math.radians(55.0)))
    assert ideal_pixel(beacon, (0.0, 0.0, math.radians(40.0)), CAM) == 20


@pytest.mark.parametrize(
    ("beacon", "pose", "why"),
    [
        ((-1.0, 0.0), (0.0, 0.0, 0.0), "behind"),
        ((3.0, 0.0), (0.0, 0.0, 0.0), "beyond L"),
        ((2.5, 0.0), (0.0, 0.0, 0.0), "exactly at L (r < L is required)"),
        ((1.0, 1.0), (0.0, 0.0, 0.0), "45 degrees left, outside the 30 degree half-cone"),
        ((0.0, 0.0), (0.0, 0.0, 0.0), "at the robot itself"),
    ],
)
def test_not_seen(beacon, pose, why):
    assert ideal_pixel(beacon, pose, CAM) == UNSEEN, why


def test_view_across_the_pi_seam():
    # Robot looking at theta = 179 degrees; beacon at bearing -179 degrees (2 degrees to its left).
    beta = math.radians(-179.0)
    beacon = (math.cos(beta), math.sin(beta))
    pixel = ideal_pixel(beacon, (0.0, 0.0, math.radians(179.0)), CAM)
    assert pixel == math.floor(80 * (30.0 - 2.0) / 60.0)


def test_nearer_beacon_wins_a_shared_pixel():
    field = load_map("robocup")
    # Two beacons on one line of sight: (0.725, 0) and (1.45, 0) seen from (0, 0) are both dead ahead... use
    # the scalar image from a pose looking along the bottom line.
    pose = (0.3, 0.0 + 1e-9, 0.0)
    image = ideal_image(field, pose, CAM)
    near = next(b for b in field.beacons if (b.x, b.y) == (0.725, 0.0))
    assert image[40] == near.colour.id
    pixels = ideal_pixels(field.beacon_xy, np.array([pose]), CAM)[0]
    far_index = next(i for i, b in enumerate(field.beacons) if (b.x, b.y) == (1.45, 0.0))
    assert pixels[far_index] == UNSEEN


def test_vectorised_equals_scalar_on_random_poses():
    field = load_map("robocup")
    rng = np.random.default_rng(7)
    poses = np.column_stack(
        [
            rng.uniform(0, field.width, 3000),
            rng.uniform(0, field.height, 3000),
            rng.uniform(-np.pi, np.pi, 3000),
        ]
    )
    images = render_images(ideal_pixels(field.beacon_xy, poses, CAM), field.beacon_colour_ids)
    expected = np.array([ideal_image(field, tuple(p), CAM) for p in poses])
    np.testing.assert_array_equal(images, expected)
    assert (images > 0).sum(axis=1).mean() > 0.5  # the comparison is not between empty images


def test_wrap_angle_range():
    angles = np.linspace(-10, 10, 1001)
    wrapped = wrap_angle(angles)
    assert np.all(wrapped > -np.pi) and np.all(wrapped <= np.pi)
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), atol=1e-12)
    assert wrap_angle(-np.pi) == pytest.approx(np.pi)


@pytest.mark.parametrize(
    "kwargs", [{"alpha": 0.0}, {"alpha": 7.0}, {"L": 0.0}, {"L": float("nan")}, {"width": 0}]
)
def test_camera_refuses_bad_parameters(kwargs):
    with pytest.raises(ParameterError):
        Camera(**kwargs)


@pytest.mark.parametrize(("alpha_deg", "L"), [(5.0, 1.0), (120.0, 3.0), (300.0, 7.0), (360.0, 2.0)])
def test_vectorised_equals_scalar_for_other_cameras(alpha_deg, L):
    # The vectorised form pre-filters candidate pairs with margins; other cones must agree too.
    field = load_map("large")
    camera = Camera(alpha=math.radians(alpha_deg), L=L)
    rng = np.random.default_rng(int(alpha_deg))
    poses = np.column_stack(
        [
            rng.uniform(0, field.width, 1500),
            rng.uniform(0, field.height, 1500),
            rng.uniform(-np.pi, np.pi, 1500),
        ]
    )
    images = render_images(ideal_pixels(field.beacon_xy, poses, camera), field.beacon_colour_ids)
    expected = np.array([ideal_image(field, tuple(p), camera) for p in poses])
    np.testing.assert_array_equal(images, expected)
