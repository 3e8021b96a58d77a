"""Colour classes learnt from images with ground truth (``calibrate_colours``), as RoboCup teams
learn colour tables from a colour-coded model of their field.

For each image, the robot's true pose puts every beacon of the map in the camera frame; the
inner part of each beacon's cylinder that the camera sees (heights 15-85 %, the middle 60 % of
its width, so no pixel of its silhouette's edge) is projected into the image through the pinhole
geometry (distortion included) and its pixels are collected for the beacon's colour. A beacon
partly hidden by a nearer one, less than ``min_height_px`` tall, or out of view gives none. The
carpet's pixels come from the floor band, where the floor point of the pixel's ray lies inside
the field and away from every beacon; the carpet's colour is their median (per image, then over
images), and each image's pixels are corrected by that image's carpet gains before the classes
are fitted (:func:`vizloc_vision.colours.fit_class`), as the detector corrects them. Colours the
images never show keep the palette's default class.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.pinhole import body_to_optical, pixel_rays, project
from vizloc_vision.camera_info import Intrinsics
from vizloc_vision.colours import CARPET, ColourModel, fit_class, palette_model
from vizloc_vision.errors import ColourFileError
from vizloc_vision.illumination import floor_band
from vizloc_vision.params import Mount

__all__ = ["CalibrationSamples", "beacon_pixels", "calibrate", "carpet_pixels"]

_HEIGHTS = np.linspace(0.15, 0.85, 12)
_ACROSS = np.linspace(-0.6, 0.6, 9)
_MAX_PER_IMAGE = 400  # pixels per beacon and image (a near beacon would outweigh the rest)


@dataclass
class CalibrationSamples:
    """Pixels collected per colour name (gain-corrected RGB, ``(N, 3)`` float) and the images used."""

    pixels: dict[str, list[np.ndarray]] = field(default_factory=dict)
    carpet: list[np.ndarray] = field(default_factory=list)
    images: int = 0


def _camera_xy(pose: np.ndarray, mount: Mount) -> tuple[float, float]:
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return pose[0] + c * mount.forward - s * mount.left, pose[1] + s * mount.forward + c * mount.left


def beacon_pixels(
    rgb: np.ndarray,
    intrinsics: Intrinsics,
    pose: np.ndarray,
    field_map: FieldMap,
    mount: Mount,
    min_height_px: float = 6.0,
) -> dict[int, np.ndarray]:
    """The pixels ``(N, 3) uint8`` of the inner part of each visible beacon, by beacon index."""
    pose = np.asarray(pose, dtype=np.float64)
    cx, cy = _camera_xy(pose, mount)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    # each beacon's bearing interval from the camera and its range, for the occlusion test
    spans = []
    for beacon in field_map.beacons:
        dx, dy = beacon.x - cx, beacon.y - cy
        d = math.hypot(dx, dy)
        half = math.asin(min(1.0, beacon.radius / max(d, 1e-9)))
        spans.append((math.atan2(dy, dx), half, d))
    out: dict[int, np.ndarray] = {}
    K, D = intrinsics.K, intrinsics.D
    for index, beacon in enumerate(field_map.beacons):
        bearing, half, d = spans[index]
        if d <= beacon.radius:
            continue
        hidden = any(
            other_d < d and abs(math.remainder(bearing - b, 2.0 * math.pi)) < half + h + 0.01
            for j, (b, h, other_d) in enumerate(spans)
            if j != index
        )
        if hidden:
            continue
        # points on the visible face: around the axis, across the silhouette, at several heights
        angles = bearing + math.pi + _ACROSS * (math.pi / 2.0)  # surface normals facing the camera
        px = beacon.x + beacon.radius * np.cos(angles)
        py = beacon.y + beacon.radius * np.sin(angles)
        pts = np.array([(x, y, z * beacon.height) for z in _HEIGHTS for x, y in zip(px, py, strict=True)])
        rel = pts - np.array([pose[0], pose[1], 0.0])
        body = np.column_stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1], rel[:, 2]])
        foot = body[:1] * [1.0, 1.0, 0.0]  # the first point's column at the floor and at the top
        optical = body_to_optical(
            np.concatenate([body, foot, np.add(foot, [0.0, 0.0, beacon.height])]),
            mount.height,
            mount.pitch,
            mount.forward,
            mount.left,
            mount.yaw,
        )
        if np.any(optical[:, 2] <= 0.05):
            continue
        projected = project(optical, K, D, intrinsics.model)
        uv, bottom, top = projected[:-2], projected[-2:-1], projected[-1:]
        if abs(float(bottom[0, 1] - top[0, 1])) < min_height_px:
            continue
        iu, iv = np.rint(uv[:, 0]).astype(int), np.rint(uv[:, 1]).astype(int)
        inside = (iu >= 0) & (iu < intrinsics.width) & (iv >= 0) & (iv < intrinsics.height)
        if np.count_nonzero(inside) < 0.8 * inside.size:
            continue  # mostly out of view: its projection's edges are the image's
        out[index] = rgb[iv[inside], iu[inside]]
    return out


def carpet_pixels(
    rgb: np.ndarray, intrinsics: Intrinsics, pose: np.ndarray, field_map: FieldMap, mount: Mount
) -> np.ndarray:
    """The floor band's pixels ``(N, 3) uint8`` whose floor point lies in the field, 0.1 m or more
    inside its edge and 0.4 m or more from every beacon."""
    pose = np.asarray(pose, dtype=np.float64)
    K = intrinsics.K
    band = floor_band(intrinsics.height, float(K[1, 2] - K[1, 1] * math.tan(mount.pitch)))
    vs, us = np.mgrid[band, 0 : intrinsics.width : 2]
    uv = np.column_stack([us.ravel(), vs.ravel()]).astype(np.float64)
    rays = pixel_rays(uv, K, intrinsics.D, intrinsics.model, mount.pitch, mount.yaw)
    down = rays[:, 2] < -1e-6
    t = np.where(down, -mount.height / np.where(down, rays[:, 2], -1.0), 0.0)
    bx, by = mount.forward + t * rays[:, 0], mount.left + t * rays[:, 1]
    c, s = math.cos(pose[2]), math.sin(pose[2])
    mx, my = pose[0] + c * bx - s * by, pose[1] + s * bx + c * by
    keep = down & (mx > 0.1) & (mx < field_map.width - 0.1) & (my > 0.1) & (my < field_map.height - 0.1)
    if field_map.beacons:
        xy = field_map.beacon_xy
        near = np.hypot(mx[:, None] - xy[None, :, 0], my[:, None] - xy[None, :, 1]).min(axis=1) < 0.4
        keep &= ~near
    out: np.ndarray = rgb[uv[keep, 1].astype(int), uv[keep, 0].astype(int)]
    return out


def _robust(pixels: np.ndarray) -> np.ndarray:
    """Pixels within 3 scaled MADs of the median in every channel (the white lines left out)."""
    med = np.median(pixels, axis=0)
    mad = np.median(np.abs(pixels - med), axis=0) * 1.4826 + 1.0
    keep = np.all(np.abs(pixels - med) <= 3.0 * mad, axis=1)
    out: np.ndarray = pixels[keep]
    return out


def calibrate(
    frames: Iterable[tuple[np.ndarray, Intrinsics, np.ndarray]],
    field_map: FieldMap,
    mount: Mount,
    min_height_px: float = 6.0,
) -> tuple[ColourModel, CalibrationSamples]:
    """Learn the colour classes from ``frames`` of ``(rgb (H, W, 3) uint8, intrinsics, true pose (3,))``.

    Returns the model and the samples it was fitted on. ColourFileError when no image shows the carpet.
    """
    raw: list[tuple[np.ndarray, dict[int, np.ndarray]]] = []
    for rgb, intrinsics, pose in frames:
        floor = carpet_pixels(rgb, intrinsics, pose, field_map, mount)
        if floor.shape[0] < 20:
            continue
        raw.append(
            (
                _robust(floor.astype(np.float64)),
                beacon_pixels(rgb, intrinsics, pose, field_map, mount, min_height_px),
            )
        )
    if not raw:
        raise ColourFileError("calibration: no image shows enough of the carpet (the floor inside the field)")
    per_image = np.array([np.median(floor, axis=0) for floor, _ in raw])
    carpet_rgb = np.median(per_image, axis=0)
    samples = CalibrationSamples(images=len(raw))
    rng = np.random.default_rng(0)
    for (floor, beacons), observed in zip(raw, per_image, strict=True):
        gains = carpet_rgb / np.maximum(observed, 1.0)
        samples.carpet.append(np.clip(floor * gains, 0.0, 255.0))
        for index, pixels in beacons.items():
            name = field_map.beacons[index].colour.name
            if pixels.shape[0] > _MAX_PER_IMAGE:
                pixels = pixels[rng.choice(pixels.shape[0], _MAX_PER_IMAGE, replace=False)]
            samples.pixels.setdefault(name, []).append(np.clip(pixels * gains, 0.0, 255.0))
    defaults = palette_model(field_map)
    classes = []
    for default in defaults.classes:
        collected = samples.pixels.get(default.name)
        if collected and sum(p.shape[0] for p in collected) >= 10:
            classes.append(fit_class(default.name, default.id, np.concatenate(collected)))
        else:
            classes.append(default)
    background = tuple(
        fit_class(CARPET, 0, np.concatenate(samples.carpet)) if c.name == CARPET else c
        for c in defaults.background
    )
    carpet = (float(carpet_rgb[0]), float(carpet_rgb[1]), float(carpet_rgb[2]))
    return ColourModel(tuple(classes), background, carpet, "calibration"), samples
