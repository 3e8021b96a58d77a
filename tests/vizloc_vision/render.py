"""A small ray caster for the detector's tests: the field's carpet, beacons as the upright cylinders
they are, balls on the floor, seen through the pinhole geometry of :mod:`vizloc_msgs_py.pinhole`
(distortion included: each pixel's ray is the undistorted one).

Every pixel's ray from the camera (its mount on the robot, the robot at a map pose) is intersected
with the floor, each beacon's cylinder and each ball; the nearest hit gives the colour: the carpet,
a beacon's map RGB shaded by the angle at which the ray meets its surface (a head light), or the
wall colour above the horizon, all at ``exposure`` (0.8: the MuJoCo world's default lighting renders
its carpet at 0.8 of its material's RGB). ``light`` multiplies each channel before the 8-bit clip (a global
change of illumination: x0.5, x1.5, a warm tint).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.pinhole import intrinsics, pixel_rays
from vizloc_vision.camera_info import Intrinsics
from vizloc_vision.colours import DEFAULT_CARPET_RGB
from vizloc_vision.params import Mount

WALL_RGB = (150, 150, 160)


@dataclass(frozen=True)
class Ball:
    """A ball resting on the floor at ``(x, y)`` (map frame)."""

    x: float
    y: float
    radius: float
    rgb: tuple[int, int, int]


@dataclass
class Scene:
    field: FieldMap
    camera: Intrinsics = field(default_factory=lambda: camera_of(320, 240))
    mount: Mount = field(default_factory=Mount)
    carpet_rgb: tuple[int, int, int] = DEFAULT_CARPET_RGB
    balls: tuple[Ball, ...] = ()
    light: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shade_min: float = 0.6  # the darkest a beacon's side gets (grazing view), as a fraction of its RGB
    exposure: float = 0.8  # every surface's brightest, as a fraction of its RGB, under light (1, 1, 1)


def camera_of(
    width: int, height: int, fov_deg: float = 60.0, d: tuple[float, ...] = (), model: str = "plumb_bob"
) -> Intrinsics:
    K = intrinsics(width, height, math.radians(fov_deg))
    return Intrinsics(width, height, tuple(float(v) for v in K.ravel()), d, model)


def render(scene: Scene, pose: tuple[float, float, float]) -> np.ndarray:
    """The ``(H, W, 3) uint8`` RGB image the camera sees from the robot at ``pose (x, y, theta)``."""
    cam, mount = scene.camera, scene.mount
    us, vs = np.meshgrid(np.arange(cam.width, dtype=np.float64), np.arange(cam.height, dtype=np.float64))
    rays = pixel_rays(
        np.stack([us, vs], axis=-1).reshape(-1, 2), cam.K, cam.D, cam.model, mount.pitch, mount.yaw
    )
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    dx = c * rays[:, 0] - s * rays[:, 1]
    dy = s * rays[:, 0] + c * rays[:, 1]
    dz = rays[:, 2]
    ox = x + c * mount.forward - s * mount.left
    oy = y + s * mount.forward + c * mount.left
    oz = mount.height
    n = rays.shape[0]
    best = np.full(n, np.inf)
    colour = np.tile(np.asarray(WALL_RGB, dtype=np.float64), (n, 1))
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = np.where(dz < 0.0, -oz / dz, np.inf)
    hit = t_floor < best
    best[hit] = t_floor[hit]
    colour[hit] = scene.carpet_rgb
    a = dx * dx + dy * dy
    for beacon in scene.field.beacons:
        px, py = ox - beacon.x, oy - beacon.y
        b = 2.0 * (px * dx + py * dy)
        cc = px * px + py * py - beacon.radius**2
        disc = b * b - 4.0 * a * cc
        with np.errstate(invalid="ignore", divide="ignore"):
            t = (-b - np.sqrt(disc)) / (2.0 * a)
        z = oz + t * dz
        hit = (disc >= 0.0) & (t > 0.0) & (z >= 0.0) & (z <= beacon.height) & (t < best)
        if not hit.any():
            continue
        # the surface normal (horizontal) against the ray's direction: a head light's shading
        nx, ny = (px + t * dx) / beacon.radius, (py + t * dy) / beacon.radius
        cos = np.clip(-(nx * dx + ny * dy) / np.sqrt(a), 0.0, 1.0)
        shade = scene.shade_min + (1.0 - scene.shade_min) * cos
        best[hit] = t[hit]
        colour[hit] = shade[hit, None] * np.asarray(beacon.colour.rgb, dtype=np.float64)
    norm = np.sqrt(a + dz * dz)
    for ball in scene.balls:
        px, py, pz = ox - ball.x, oy - ball.y, oz - ball.radius
        b = 2.0 * (px * dx + py * dy + pz * dz)
        cc = px * px + py * py + pz * pz - ball.radius**2
        aa = a + dz * dz
        disc = b * b - 4.0 * aa * cc
        with np.errstate(invalid="ignore"):
            t = (-b - np.sqrt(disc)) / (2.0 * aa)
        hit = (disc >= 0.0) & (t > 0.0) & (t < best)
        if not hit.any():
            continue
        nx, ny, nz = (px + t * dx) / ball.radius, (py + t * dy) / ball.radius, (pz + t * dz) / ball.radius
        cos = np.clip(-(nx * dx + ny * dy + nz * dz) / norm, 0.0, 1.0)
        shade = scene.shade_min + (1.0 - scene.shade_min) * cos
        best[hit] = t[hit]
        colour[hit] = shade[hit, None] * np.asarray(ball.rgb, dtype=np.float64)
    colour *= scene.exposure * np.asarray(scene.light, dtype=np.float64)
    return np.clip(np.rint(colour), 0, 255).astype(np.uint8).reshape(cam.height, cam.width, 3)


def true_bearings(scene: Scene, pose: tuple[float, float, float]) -> list[tuple[int, float, float, float]]:
    """``(beacon index, bearing from the robot's origin (rad, left positive), range (m), apparent
    height in pixels)`` of every beacon in front of the camera (no occlusion test)."""
    out = []
    x, y, theta = pose
    fy = scene.camera.K[1, 1]
    for i, beacon in enumerate(scene.field.beacons):
        dx, dy = beacon.x - x, beacon.y - y
        r = math.hypot(dx, dy)
        bearing = math.atan2(dy, dx) - theta
        bearing = math.atan2(math.sin(bearing), math.cos(bearing))
        if abs(bearing) < math.pi / 2:
            depth = max(r * math.cos(bearing) - beacon.radius, 1e-6)
            out.append((i, bearing, r, fy * beacon.height / depth))
    return out
