"""Pinhole geometry: intrinsics, projection, undistortion (against OpenCV), bearings, eq. 5 columns."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_msgs_py import Camera, ParameterError, ideal_pixel
from vizloc_msgs_py.pinhole import (
    PLUMB_BOB,
    RATIONAL,
    bearing_to_column,
    body_to_optical,
    distort,
    horizontal_fov,
    intrinsics,
    pixel_bearing,
    project,
    undistort_normalized,
    undistort_pixels,
)

cv2 = pytest.importorskip("cv2")

K320 = intrinsics(320, 240, math.radians(60.0))
# A wide-angle lens's worth of barrel distortion (webcam-like), and a rational model of the same order.
D_PLUMB = np.array([-0.28, 0.09, 0.0012, -0.0008, -0.012])
D_RATIONAL = np.array([0.9, -0.4, 0.0009, 0.0011, 0.05, 1.2, -0.2, 0.08])
CASES = [(None, PLUMB_BOB), (D_PLUMB, PLUMB_BOB), (D_RATIONAL, RATIONAL)]


def _beacon_body(bearing_deg: float, r: float, z: float = 0.2) -> np.ndarray:
    b = math.radians(bearing_deg)
    return np.array([r * math.cos(b), r * math.sin(b), z])


def test_intrinsics_of_a_60_degree_320x240_camera():
    fx = 160.0 / math.tan(math.radians(30.0))
    np.testing.assert_allclose(K320, [[fx, 0, 159.5], [0, fx, 119.5], [0, 0, 1]])
    assert horizontal_fov(K320, 320) == pytest.approx(math.radians(60.0), abs=1e-12)


def test_intrinsics_refuse_an_impossible_fov():
    with pytest.raises(ParameterError, match="fov"):
        intrinsics(320, 240, math.pi)


def test_projection_of_points_in_the_optical_frame():
    fx = K320[0, 0]
    # z forward, x right, y down: a point right of and below the axis lands right of and below the centre.
    uv = project(np.array([[0.0, 0.0, 2.0], [0.5, 0.25, 2.0], [0.0, 0.0, -1.0]]), K320)
    np.testing.assert_allclose(uv[0], [159.5, 119.5])
    np.testing.assert_allclose(uv[1], [159.5 + fx * 0.25, 119.5 + fx * 0.125])
    assert np.isnan(uv[2]).all()  # behind the camera


@pytest.mark.parametrize(("d", "model"), CASES)
def test_projection_matches_opencv(d, model):
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-0.5, 0.5, 50), rng.uniform(-0.4, 0.4, 50), rng.uniform(1, 3, 50)])
    ours = project(pts, K320, d, model)
    theirs, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K320, np.zeros(5) if d is None else d)
    np.testing.assert_allclose(ours, theirs.reshape(-1, 2), atol=1e-9)


@pytest.mark.parametrize(("d", "model"), CASES)
def test_undistortion_matches_opencv(d, model):
    rng = np.random.default_rng(4)
    uv = np.column_stack([rng.uniform(0, 319, 200), rng.uniform(0, 239, 200)])
    coeffs = np.zeros(5) if d is None else d
    # OpenCV's default is 5 iterations; ours takes the count, so both are compared at 5 and at 20.
    for iterations in (5, 20):
        criteria = (cv2.TERM_CRITERIA_COUNT, iterations, 0.0)
        theirs = cv2.undistortPoints(uv.reshape(-1, 1, 2), K320, coeffs, None, None, None, criteria)
        ours = undistort_normalized(uv, K320, d, model, iterations=iterations)
        np.testing.assert_allclose(ours, theirs.reshape(-1, 2), atol=1e-9)


@pytest.mark.parametrize(("d", "model"), CASES[1:])
def test_undistortion_inverts_distortion(d, model):
    rng = np.random.default_rng(5)
    xy = np.column_stack([rng.uniform(-0.55, 0.55, 200), rng.uniform(-0.4, 0.4, 200)])
    uv = project(np.column_stack([xy, np.ones(200)]), K320, d, model)
    np.testing.assert_allclose(undistort_normalized(uv, K320, d, model), xy, atol=1e-7)
    ideal = undistort_pixels(uv, K320, d, model)
    np.testing.assert_allclose(ideal, project(np.column_stack([xy, np.ones(200)]), K320), atol=1e-4)


def test_distortion_coefficient_count_and_model_are_checked():
    with pytest.raises(ParameterError, match="takes 5 coefficients"):
        distort(np.zeros(2), np.zeros(8), PLUMB_BOB)
    with pytest.raises(ParameterError, match="equidistant"):
        distort(np.zeros(2), np.zeros(4), "equidistant")
    np.testing.assert_array_equal(distort(np.array([0.1, 0.2]), np.zeros(0), PLUMB_BOB), [0.1, 0.2])


def test_body_to_optical_of_a_level_camera():
    # 1 m ahead at the camera's height: on the optical axis; 1 m ahead and 1 m left: x = -1.
    pts = body_to_optical(np.array([[1.0, 0.0, 0.2], [1.0, 1.0, 0.2], [1.0, 0.0, 0.0]]), height=0.2)
    np.testing.assert_allclose(pts, [[0, 0, 1], [-1, 0, 1], [0, 0.2, 1]], atol=1e-15)


def test_pitched_camera_sees_the_floor_point_on_its_axis():
    pitch = math.radians(20.0)
    floor = np.array([0.2 / math.tan(pitch), 0.0, 0.0])  # where the pitched axis meets the floor
    pt = body_to_optical(floor, height=0.2, pitch=pitch)
    np.testing.assert_allclose(pt[:2], [0.0, 0.0], atol=1e-12)
    assert pt[2] == pytest.approx(0.2 / math.sin(pitch))


@pytest.mark.parametrize(("d", "model"), CASES)
@pytest.mark.parametrize("bearing_deg", [-29.0, -17.3, -0.4, 0.0, 6.0, 22.5, 29.5])
@pytest.mark.parametrize("z", [0.05, 0.2, 0.3])
def test_beacon_at_known_bearing_lands_on_its_column(d, model, bearing_deg, z):
    """A beacon at a known bearing and range, projected (with the lens' distortion), gives back its
    bearing once undistorted, and the row column of eq. 5 the cone camera gives for the same pose."""
    beacon = _beacon_body(bearing_deg, 1.7, z)
    uv = project(body_to_optical(beacon, height=0.2), K320, d, model)
    bearing = float(pixel_bearing(uv, K320, d, model))
    assert math.degrees(bearing) == pytest.approx(bearing_deg, abs=1e-6)
    alpha = horizontal_fov(K320, 320, d, model)
    cam = Camera(alpha=alpha, L=2.5, width=80)
    assert int(bearing_to_column(bearing, alpha)) == ideal_pixel((beacon[0], beacon[1]), (0.0, 0.0, 0.0), cam)


def test_distortion_matters_for_the_bearing():
    """Without undistortion the bearing of a beacon near the edge of a distorting lens is off by more than a degree."""
    uv = project(body_to_optical(_beacon_body(25.0, 1.5), height=0.2), K320, D_PLUMB, PLUMB_BOB)
    naive = math.degrees(float(pixel_bearing(uv, K320)))
    assert abs(naive - 25.0) > 1.0
    assert math.degrees(float(pixel_bearing(uv, K320, D_PLUMB, PLUMB_BOB))) == pytest.approx(25.0, abs=1e-6)


def test_pitched_and_turned_camera_bearing():
    pitch, yaw = math.radians(15.0), math.radians(10.0)
    for bearing_deg in (-20.0, 0.0, 18.0):
        for z in (0.0, 0.15, 0.3):
            beacon = _beacon_body(bearing_deg, 1.2, z)
            uv = project(body_to_optical(beacon, 0.2, pitch, yaw=yaw), K320)
            got = math.degrees(float(pixel_bearing(uv, K320, pitch=pitch, yaw=yaw)))
            assert got == pytest.approx(bearing_deg, abs=1e-9)


def test_bearing_to_column_is_eq5():
    alpha = math.radians(60.0)
    cam = Camera(alpha=alpha, L=2.5, width=80)
    bearings = np.radians(np.linspace(-31.0, 31.0, 2001))
    cols = bearing_to_column(bearings, alpha)
    expected = [ideal_pixel((math.cos(b), math.sin(b)), (0.0, 0.0, 0.0), cam) for b in bearings]
    np.testing.assert_array_equal(cols, expected)
    # hand-computed: dead ahead 40, the left edge 0, 15 degrees left 20, outside -1
    np.testing.assert_array_equal(
        bearing_to_column(np.radians([0.0, 30.0, 15.0, -30.0, 30.5, np.nan]), alpha), [40, 0, 20, 79, -1, -1]
    )
