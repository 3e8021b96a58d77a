"""The beacon model check: does a blob of a beacon colour look like a beacon, and where is it?

A beacon is an upright cylinder of radius ``R`` and height ``H`` standing on the floor
(:mod:`vizloc_msgs_py.map_model`); the camera sits ``h_c`` above the floor (the mount). For a blob
the rays through its silhouette (undistorted, in the body frame: :func:`vizloc_msgs_py.pinhole.pixel_rays`)
give, with ``s = z / hypot(x, y)`` the slope of a ray:

- **range** of its front surface from its apparent height, ``r = H / (s_top - s_bottom)``; the floor
  line gives it again, ``r_floor = -h_c / s_bottom`` (the bottom ray meets the floor there), and the
  blob is a beacon only if the two agree: the object standing on the floor at ``r_floor`` has the
  height ``h_c + s_top r_floor``, which must be ``H`` within ``height_tolerance``. A ball on the floor
  of a beacon's colour is a third of that tall (or less) and wider than a beacon: refused. A blob cut
  by the top (bottom) image border takes its range from the floor line (from its top and ``H``);
  one cut by both, from its width;
- **width**: its angular width must be at most ``(1 + width_tolerance)`` times the cylinder's
  ``2 asin(R / d)`` at the axis range ``d = r + R`` (narrower, down to ``min_width_fraction``, is a
  beacon partly hidden by another);
- **upright**: the centre of its rows may drift by at most half the cylinder's width between its top
  and bottom quarter;
- **bearing**: the median over its rows of the middle of the left and right silhouette bearings
  (a cylinder's silhouette is symmetric about its axis, whatever the range); a blob cut by the left
  (right) image border takes its bearing from its inner edge and the cylinder's half width.

Range and bearing are then taken from the robot's origin (the camera may sit ahead of it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.pinhole import pixel_rays
from vizloc_vision.params import DetectorParams, Mount

__all__ = ["CameraGeometry", "Detection", "fit_beacon"]


@dataclass(frozen=True)
class CameraGeometry:
    """What the model check needs of the camera: the working image's size, ``K``, distortion, mount."""

    width: int
    height: int
    K: np.ndarray
    D: np.ndarray | None
    model: str
    mount: Mount

    def rays(self, uv: np.ndarray) -> np.ndarray:
        """Body-frame rays ``(N, 3)`` through pixels ``uv (N, 2)``."""
        return pixel_rays(uv, self.K, self.D, self.model, self.mount.pitch, self.mount.yaw)


@dataclass(frozen=True)
class Detection:
    """A blob and what the model check made of it.

    ``bearing`` (radians, positive left) and ``range`` (m, to the beacon's axis) are from the robot's
    origin; NaN for a blob that is no beacon. ``bbox`` is ``(x, y, w, h)`` in the input image's pixels.
    ``column`` is its pixel in the row (-1: not in it); ``reason`` says why it is not a beacon, or
    not in the row ("" for a beacon in the row).
    """

    colour_id: int
    bearing: float
    range: float
    bbox: tuple[int, int, int, int]
    column: int = -1
    reason: str = ""

    @property
    def is_beacon(self) -> bool:
        """Whether the blob passed the model check (it may still be out of the row)."""
        return math.isfinite(self.bearing)


def _median(values: np.ndarray) -> float:
    """The median of a small 1-D array (``numpy.median``'s value, without its overhead)."""
    ordered = np.sort(values)
    n = ordered.shape[0]
    return 0.5 * float(ordered[(n - 1) // 2] + ordered[n // 2])


def _slope(ray: np.ndarray) -> float:
    return float(ray[2] / math.hypot(ray[0], ray[1]))


def fit_beacon(
    mask: np.ndarray,
    x: int,
    y: int,
    colour_id: int,
    camera: CameraGeometry,
    shapes: list[tuple[float, float]],
    params: DetectorParams,
    scale: int = 1,
) -> Detection:
    """The model check of one blob: ``mask (h, w) bool`` its pixels in its bounding box at ``(x, y)``
    of the working image; ``shapes`` the ``(radius, height)`` of the map's beacons of its colour (the
    first that fits is taken); ``scale`` the input image's pixels per working pixel (for ``bbox``)."""
    h, w = mask.shape
    bbox = (x * scale, y * scale, w * scale, h * scale)
    rows = np.flatnonzero(mask.any(axis=1))
    left = np.argmax(mask[rows], axis=1)
    right = w - 1 - np.argmax(mask[rows, ::-1], axis=1)
    v = (y + rows).astype(np.float64)
    u_left, u_right = x + left - 0.5, x + right + 0.5
    rays = camera.rays(np.concatenate([np.column_stack([u_left, v]), np.column_stack([u_right, v])]))
    bearings = np.arctan2(rays[:, 1], rays[:, 0])
    b_left, b_right = bearings[: rows.size], bearings[rows.size :]
    centres, widths = 0.5 * (b_left + b_right), b_left - b_right
    u_mid = float(_median(0.5 * (u_left + u_right)))
    ends = camera.rays(np.array([[u_mid, y - 0.5], [u_mid, y + h - 0.5]]))
    s_top, s_bottom = _slope(ends[0]), _slope(ends[1])
    cut_top, cut_bottom = y == 0, y + h == camera.height
    cut_left, cut_right = x == 0, x + w == camera.width
    h_c = camera.mount.height
    tol = params.height_tolerance
    first_reason = ""
    for radius, height in shapes:
        if not cut_bottom and s_bottom >= 0.0:
            reason = "its bottom is above the horizon: not standing on the floor"
        elif not cut_top and not cut_bottom:
            r_floor = -h_c / s_bottom
            standing = h_c + s_top * r_floor
            reason = (
                ""
                if abs(standing / height - 1.0) <= tol
                else f"standing on the floor {r_floor:.2f} m away it would be {100 * standing:.0f} cm tall, "
                f"not {100 * height:.0f}"
            )
            r_front = height / (s_top - s_bottom)
        elif cut_top and not cut_bottom:
            r_front = -h_c / s_bottom
            visible = h_c + s_top * r_front
            reason = "" if visible <= height * (1.0 + tol) else f"taller than {100 * height:.0f} cm"
        elif cut_bottom and not cut_top:
            if height <= h_c or s_top <= 0.0:
                reason = "cut by the image's bottom and its top below the camera: no range"
                r_front = math.nan
            else:
                r_front = (height - h_c) / s_top
                floor_slope = -h_c / r_front
                reason = (
                    ""
                    if floor_slope <= s_bottom * (1.0 - tol) or s_bottom >= 0.0
                    else "its bottom would be in view above the image's lower edge"
                )
        else:
            a = float(_median(widths))
            r_front = radius / math.sin(min(0.5 * a, 1.5)) - radius
            reason = "" if not (cut_left or cut_right) and h >= w else "fills the view: no range"
        if reason == "" and not r_front > 0.0:
            reason = "no positive range"
        if reason == "":
            d = r_front + radius
            expected = 2.0 * math.asin(min(1.0, radius / d))
            a = float(_median(widths))
            if a > expected * (1.0 + params.width_tolerance):
                reason = f"{math.degrees(a):.1f} degrees wide, a beacon {d:.2f} m away {math.degrees(expected):.1f}"
            elif not (cut_left or cut_right) and a < expected * params.min_width_fraction:
                reason = f"{math.degrees(a):.1f} degrees wide, too narrow for a beacon {d:.2f} m away"
            else:
                quarter = max(1, rows.size // 4)
                drift = abs(float(_median(centres[:quarter])) - float(_median(centres[-quarter:])))
                pixel = 1.0 / float(camera.K[0, 0])
                if drift > 0.5 * expected + pixel:
                    reason = f"leans: its centre moves {math.degrees(drift):.1f} degrees from top to bottom"
                else:
                    if cut_left and not cut_right:
                        bearing = float(_median(b_right)) + 0.5 * expected
                    elif cut_right and not cut_left:
                        bearing = float(_median(b_left)) - 0.5 * expected
                    else:
                        bearing = float(_median(centres))
                    m = camera.mount
                    px, py = m.forward + d * math.cos(bearing), m.left + d * math.sin(bearing)
                    return Detection(colour_id, math.atan2(py, px), math.hypot(px, py), bbox)
        first_reason = first_reason or reason
    return Detection(colour_id, math.nan, math.nan, bbox, reason=first_reason)
