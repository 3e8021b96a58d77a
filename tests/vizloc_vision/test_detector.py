"""The detector on synthetic renders: bearings, the row against eq. 5, illumination, distractors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from vizloc_msgs_py import Camera, ideal_image, load_map
from vizloc_msgs_py.pinhole import RATIONAL
from vizloc_vision.detector import Detector, row_alpha
from vizloc_vision.params import DetectorParams, Mount

from .render import Ball, Scene, camera_of, render, true_bearings

FIELD = load_map("robocup")
TOLERANCE_DEG = 0.25


def _poses(n: int, seed: int) -> list[tuple[float, float, float]]:
    rng = np.random.default_rng(seed)
    return [(rng.uniform(0.3, 2.6), rng.uniform(0.3, 2.1), rng.uniform(-math.pi, math.pi)) for _ in range(n)]


def _in_view(scene: Scene, pose, margin_deg: float = 1.5):
    """True beacons fully in view (centre within the fov less the margin), at least 8 px tall, and
    not behind a nearer beacon."""
    half = 0.5 * row_alpha(scene.camera, scene.mount) - math.radians(margin_deg)
    seen = [t for t in true_bearings(scene, pose) if abs(t[1]) < half and t[3] >= 8.0]
    out = []
    for i, b, r, _h in seen:
        beacon = FIELD.beacons[i]
        hidden = any(
            r2 < r and abs(b2 - b) < math.asin(beacon.radius / r) + math.asin(FIELD.beacons[j].radius / r2)
            for j, b2, r2, _ in true_bearings(scene, pose)
            if j != i
        )
        if not hidden:
            out.append((i, b, r))
    return out


def _check_bearings(scene: Scene, poses, detector: Detector | None = None) -> tuple[int, list[float]]:
    detector = Detector(FIELD) if detector is None else detector
    errors, count = [], 0
    for pose in poses:
        result = detector.detect(render(scene, pose), scene.camera)
        beacons = result.beacons
        for i, bearing, _ in _in_view(scene, pose):
            cid = FIELD.beacons[i].colour.id
            match = [d for d in beacons if d.colour_id == cid and abs(d.bearing - bearing) < math.radians(3)]
            assert match, (
                f"pose {pose}: beacon {i} ({FIELD.beacons[i].colour.name}) at {math.degrees(bearing):.2f} deg missed"
            )
            errors.append(math.degrees(match[0].bearing - bearing))
            count += 1
        for d in beacons:  # no false beacon: each matches a beacon of its colour in front
            assert any(
                FIELD.beacons[j].colour.id == d.colour_id and abs(b - d.bearing) < math.radians(3)
                for j, b, _, _ in true_bearings(scene, pose)
            ), f"pose {pose}: false {d}"
    return count, errors


@pytest.mark.parametrize(
    "scene",
    [
        Scene(FIELD),
        Scene(FIELD, camera=camera_of(640, 480)),
        Scene(FIELD, camera=camera_of(208, 160, 56.9)),  # the Aibo's camera
        Scene(FIELD, camera=camera_of(320, 240, 70.0, (-0.25, 0.07, 0.001, -0.0008, -0.01))),
        Scene(
            FIELD,
            camera=camera_of(320, 240, 60.0, (0.6, -0.3, 0.0005, 0.0004, 0.02, 0.9, -0.2, 0.05), RATIONAL),
        ),
        Scene(FIELD, mount=Mount(height=0.25, pitch=math.radians(8.0), forward=0.05)),
    ],
    ids=["320x240", "640x480", "aibo", "plumb_bob", "rational", "pitched"],
)
def test_bearings_within_a_quarter_degree(scene):
    detector = Detector(FIELD, DetectorParams(mount=scene.mount))
    count, errors = _check_bearings(scene, _poses(12, 1000), detector)
    assert count >= 15
    assert np.max(np.abs(errors)) <= TOLERANCE_DEG, errors


def _well_conditioned(scene: Scene, pose, camera: Camera) -> bool:
    """No beacon near a row pixel's boundary, the view's edge or L, or cut by the image, or hidden:
    where the row is decided by less than the detector's error."""
    for _i, b, r, h in true_bearings(scene, pose):
        value = camera.width * (camera.alpha / 2 - b) / camera.alpha
        if abs(b) < camera.alpha / 2 + math.radians(2) and (
            abs(value - round(value)) < 0.25 * (camera.width / math.degrees(camera.alpha)) * 0.5
            or abs(abs(b) - camera.alpha / 2) < math.radians(2.5)
            or abs(r - camera.L) < 0.15
            or h < 8.0
        ):
            return False
    seen = [
        t for t in true_bearings(scene, pose) if abs(t[1]) < camera.alpha / 2 + 0.05 and t[2] < camera.L + 0.2
    ]
    return len(_in_view(scene, pose, 0.0)) == len([t for t in seen if t[3] >= 8.0])


@pytest.mark.parametrize("shape", [(320, 240), (640, 480)])
def test_row_is_the_cone_models_eq5_row(shape):
    """On ideal renders the row is the cone camera's ideal image at the true pose, pixel for pixel,
    with the camera's field of view and the detector's L (the camera recorded with the rows)."""
    scene = Scene(FIELD, camera=camera_of(*shape))
    detector = Detector(FIELD)
    camera = detector.row_camera(scene.camera)
    assert camera.alpha == pytest.approx(math.radians(60.0))
    checked = with_beacons = 0
    for pose in _poses(60, 1001):
        if not _well_conditioned(scene, pose, camera):
            continue
        row = detector.detect(render(scene, pose), scene.camera).row
        np.testing.assert_array_equal(row, ideal_image(FIELD, pose, camera), err_msg=str(pose))
        checked += 1
        with_beacons += bool(row.any())
    assert checked >= 15 and with_beacons >= 10


@pytest.mark.parametrize(
    "light",
    [(0.5, 0.5, 0.5), (1.5, 1.5, 1.5), (1.2, 1.0, 0.7), (0.8, 0.9, 1.25)],
    ids=["x0.5", "x1.5", "warm", "cold"],
)
def test_global_illumination_changes(light):
    """Darker, brighter, a warm and a cold tint: the carpet gains take them out (no colour file)."""
    scene = Scene(FIELD, light=light)
    count, errors = _check_bearings(scene, _poses(12, 1002))
    assert count >= 15
    assert np.max(np.abs(errors)) <= TOLERANCE_DEG


def test_clipped_colours():
    """Light x1.5 on a brighter exposure (0.9): the lit side of every beacon clips (an orange reads (255, 178, 0)
    there, a yellow (255, 255, 0)); a clipped pixel takes the class its colour fits once its clipped
    channels may be brighter, or joins the blob it touches where two classes fit."""
    scene = Scene(FIELD, light=(1.5, 1.5, 1.5), exposure=0.9)
    image = render(scene, _poses(1, 1002)[0])
    clipped = (image.max(axis=2) >= 250) & (image.min(axis=2) < 150)
    assert np.count_nonzero(clipped) > 300
    count, errors = _check_bearings(scene, _poses(12, 1002))
    assert count >= 15
    assert np.max(np.abs(errors)) <= TOLERANCE_DEG


def test_without_the_gains_a_warm_tint_breaks_the_colours():
    """The same warm tint with the adaptation off loses or mistakes beacons: the gains are what copes."""
    scene = Scene(FIELD, light=(1.35, 1.0, 0.55))
    fixed = Detector(FIELD, DetectorParams(adapt_rate=0.0))
    with pytest.raises(AssertionError):
        _check_bearings(scene, _poses(12, 1002), fixed)
    count, errors = _check_bearings(scene, _poses(12, 1002))
    assert count >= 15 and np.max(np.abs(errors)) <= TOLERANCE_DEG


@pytest.mark.parametrize("radius", [0.033, 0.05, 0.1])
def test_a_ball_of_a_beacons_colour_is_not_a_beacon(radius):
    """An orange ball on the floor in front of the robot: an orange blob, refused by the model check."""
    pose = (1.45, 1.2, math.pi / 2)  # looking at the top edge, beacons 1.2 m away
    scene = Scene(FIELD, balls=(Ball(1.35, 1.8, radius, (255, 140, 0)),))
    result = Detector(FIELD).detect(render(scene, pose), scene.camera)
    orange = [d for d in result.detections if d.colour_id == 4]
    assert orange and not any(d.is_beacon for d in orange), orange
    plain = Detector(FIELD).detect(render(Scene(FIELD), pose), scene.camera)
    np.testing.assert_array_equal(result.row, plain.row)
    assert plain.row.any()


def test_beacons_at_or_beyond_the_scope_are_left_out_of_the_row():
    pose = (0.3, 1.2, 0.0)  # the blue beacon (2.9, 1.2) 2.6 m ahead
    scene = Scene(FIELD)
    result = Detector(FIELD).detect(render(scene, pose), scene.camera)
    blue = [d for d in result.beacons if d.colour_id == 6]
    assert blue and blue[0].range == pytest.approx(2.6, abs=0.1)
    assert blue[0].column == -1 and "scope L" in blue[0].reason
    assert not result.row.any()
    wide = Detector(FIELD, DetectorParams(L=3.0)).detect(render(scene, pose), scene.camera)
    assert wide.row[40] == 6


def test_range_from_apparent_height():
    scene = Scene(FIELD)
    for pose, index in (((1.45, 1.2, 0.0), 5), ((1.45, 0.6, -math.pi / 2), 2), ((0.5, 1.2, math.pi), 11)):
        result = Detector(FIELD).detect(render(scene, pose), scene.camera)
        beacon = FIELD.beacons[index]
        truth = math.hypot(beacon.x - pose[0], beacon.y - pose[1])
        found = [d for d in result.beacons if d.colour_id == beacon.colour.id]
        assert found and found[0].range == pytest.approx(truth, rel=0.03)


def test_nearer_beacon_wins_a_shared_pixel():
    """Two beacons in line: the row holds the nearer, the farther is reported hidden."""
    field = dataclasses.replace(
        FIELD,
        beacons=(
            dataclasses.replace(FIELD.beacons[5], x=1.6, y=1.2),
            dataclasses.replace(FIELD.beacons[0], x=2.2, y=1.18),
        ),
    )
    scene = Scene(field)
    result = Detector(field).detect(render(scene, (1.0, 1.2, 0.0)), scene.camera)
    assert result.row[40] == field.beacons[0].colour.id or result.row[40] == field.beacons[1].colour.id
    assert np.count_nonzero(result.row) <= 2
    assert result.row[40] == field.beacons[0].colour.id  # the nearer (1.6 m)
