"""The float32 fast path of ``ideal_pixels`` (used by the MCL update) equals the scalar eq. 5 exactly,
also on the poses built to sit on its borders: a beacon exactly on a pixel boundary or the edge of the
view, exactly at range L, at or next to the robot, and headings outside (-pi, pi]."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_msgs_py.camera import (
    Camera,
    ideal_image,
    ideal_pixels,
    ideal_pixels_by_beacon,
    render_images,
)
from vizloc_msgs_py.map_model import FieldMap, load_map


def border_poses(field: FieldMap, camera: Camera, rng: np.random.Generator, n: int) -> np.ndarray:
    """``(4 n, 3)`` poses on the fast path's borders (see the module docstring)."""
    beacons = field.beacon_xy[rng.integers(0, len(field.beacons), 4 * n)]
    out = np.empty((4 * n, 3))
    # 1. a beacon exactly on a pixel boundary (k = 0 and k = W are the edges of the view)
    pos = np.column_stack([rng.uniform(0, field.width, n), rng.uniform(0, field.height, n)])
    k = rng.integers(0, camera.width + 1, n)
    beta = np.arctan2(beacons[:n, 1] - pos[:, 1], beacons[:n, 0] - pos[:, 0])
    delta = camera.alpha / 2.0 - k * camera.alpha / camera.width
    out[:n] = np.column_stack([pos, beta - delta])
    # 2. a beacon exactly at range L (and nearly: +-1e-9 m), facing it
    phi = rng.uniform(-math.pi, math.pi, n)
    r = camera.L + rng.choice([0.0, 1e-9, -1e-9], n)
    out[n : 2 * n] = np.column_stack(
        [beacons[n : 2 * n, 0] - r * np.cos(phi), beacons[n : 2 * n, 1] - r * np.sin(phi), phi]
    )
    # 3. at a beacon or within 0.2 m of it
    r = rng.choice([0.0, 1e-12, 0.05, 0.15], n) * rng.random(n)
    out[2 * n : 3 * n] = np.column_stack(
        [beacons[2 * n : 3 * n, 0] - r * np.cos(phi), beacons[2 * n : 3 * n, 1] - r * np.sin(phi), phi]
    )
    # 4. headings outside (-pi, pi], and exactly +-pi
    theta = rng.choice([math.pi, -math.pi, 7.0, -9.5, 4 * math.pi + 0.3], n)
    out[3 * n :] = np.column_stack([rng.uniform(0, field.width, n), rng.uniform(0, field.height, n), theta])
    return out


@pytest.mark.parametrize(
    ("map_name", "alpha_deg", "L"),
    [("robocup", 60.0, 2.5), ("large", 60.0, 2.5), ("robocup", 5.0, 1.0), ("large", 360.0, 2.0)],
)
def test_fast_path_equals_scalar_on_its_borders(map_name: str, alpha_deg: float, L: float) -> None:
    field = load_map(map_name)
    camera = Camera(alpha=math.radians(alpha_deg), L=L)
    poses = border_poses(field, camera, np.random.default_rng(int(alpha_deg * 10 + L)), 500)
    images = render_images(ideal_pixels(field.beacon_xy, poses, camera), field.beacon_colour_ids)
    expected = np.array([ideal_image(field, tuple(p), camera) for p in poses])
    np.testing.assert_array_equal(images, expected)
    assert (images > 0).any(axis=1).mean() > 0.3  # not a comparison of empty images


def test_beacon_major_layout_and_chunks() -> None:
    field = load_map("robocup")
    camera = Camera()
    rng = np.random.default_rng(5)
    n = 20_000  # more than one chunk
    poses = np.column_stack(
        [rng.uniform(0, field.width, n), rng.uniform(0, field.height, n), rng.uniform(-np.pi, np.pi, n)]
    )
    by_beacon = ideal_pixels_by_beacon(field.beacon_xy, poses, camera)
    assert by_beacon.shape == (len(field.beacons), n) and by_beacon.flags.c_contiguous
    assert by_beacon.dtype == np.int16
    np.testing.assert_array_equal(ideal_pixels(field.beacon_xy, poses, camera), by_beacon.T)
    # The chunked result equals the poses one by one (spot check across the chunk seams).
    for i in (0, 8191, 8192, 16383, 16384, n - 1):
        one = ideal_pixels(field.beacon_xy, poses[i : i + 1], camera)[0]
        np.testing.assert_array_equal(one, by_beacon[:, i])
    wide = ideal_pixels_by_beacon(field.beacon_xy, poses, camera, dtype=np.intp)
    assert wide.dtype == np.intp
    np.testing.assert_array_equal(wide, by_beacon)
    assert ideal_pixels(field.beacon_xy, np.empty((0, 3)), camera).shape == (0, len(field.beacons))
