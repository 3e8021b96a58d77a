"""The cone camera: which beacons a pose sees, and at which pixel (paper section 3, eq. 5/6).

A beacon ``B`` at range ``r`` and bearing ``beta`` (map frame) is seen from the pose
``(x, y, theta)`` when ``r < L`` and ``beta`` lies in ``[theta - alpha/2, theta + alpha/2]``.
Its pixel follows eq. 5::

    pixel = W * ((theta + alpha/2) - beta) / alpha

with ``W = 80``: pixel 0 at the left edge of the view, ``W/2`` dead ahead. Eq. 6,
``W - W * (beta - (theta - alpha/2)) / alpha``, is the same expression written from the
right edge, so one formula serves both. The bearing difference ``beta - theta`` is
wrapped into ``(-pi, pi]`` first, so a view across the +-pi seam works. The real
pixel is ``floor`` of that value, clipped to ``[0, W - 1]`` (the right edge itself,
``pixel = W``, falls into the last pixel). One pixel per beacon, as in the paper; where
two beacons fall on one pixel the nearer one wins (the farther one is hidden).

Images are ``(W,) uint8`` arrays of colour ids, 0 meaning "no beacon". The vectorised
form works on the *pixel representation* ``pixels : (P, B) int16``: for each of ``P``
poses and ``B`` map beacons, the pixel where the beacon appears, or -1 when unseen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.params import check_ranges, param

__all__ = [
    "UNSEEN",
    "Camera",
    "grid_pixels",
    "ideal_image",
    "ideal_pixel",
    "ideal_pixels",
    "render_images",
    "wrap_angle",
]

#: Pixel value of the pixel representation for a beacon that is not in view.
UNSEEN = -1

_CHUNK = 1 << 16
# Rounding guard: a bearing exactly on a pixel boundary lands in the pixel it starts.
_EPS = 1e-9


@dataclass(frozen=True)
class Camera:
    """The cone camera model (paper Fig. 1, right)."""

    alpha: float = param(
        math.radians(60.0), "Camera field of view alpha, radians (0, 2 pi].", 1e-6, 2 * math.pi
    )
    L: float = param(2.5, "Camera scope L: beacons at range r >= L metres are not seen.", 1e-6, None)
    width: int = param(80, "Image width in pixels (the paper's 80).", 1, 4096)

    def __post_init__(self) -> None:
        if isinstance(self.alpha, (int, float)) and not (0.0 < self.alpha <= 2.0 * math.pi):
            raise ParameterError(
                f"alpha: field of view must be in (0, 360] degrees, got {math.degrees(self.alpha):g} degrees"
            )
        check_ranges(self)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles into ``(-pi, pi]``."""
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=np.float64), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def ideal_pixel(beacon_xy: tuple[float, float], pose: tuple[float, float, float], camera: Camera) -> int:
    """Scalar eq. 5 for one beacon and one pose, ignoring other beacons: pixel or -1."""
    dx = beacon_xy[0] - pose[0]
    dy = beacon_xy[1] - pose[1]
    r = math.hypot(dx, dy)
    if not 0.0 < r < camera.L:
        return UNSEEN
    beta = math.atan2(dy, dx)
    delta = float(wrap_angle(beta - pose[2]))  # beta - theta
    half = camera.alpha / 2.0
    if abs(delta) > half:
        return UNSEEN
    pixel = math.floor(camera.width * (half - delta) / camera.alpha + _EPS)
    return min(max(pixel, 0), camera.width - 1)


def ideal_image(field: FieldMap, pose: tuple[float, float, float], camera: Camera) -> np.ndarray:
    """The ideal image at one pose, ``(W,) uint8``, written plainly (reference for the vectorised form)."""
    image = np.zeros(camera.width, dtype=np.uint8)
    nearest = np.full(camera.width, np.inf)
    for beacon in field.beacons:
        pixel = ideal_pixel((beacon.x, beacon.y), pose, camera)
        if pixel == UNSEEN:
            continue
        r = math.hypot(beacon.x - pose[0], beacon.y - pose[1])
        if r < nearest[pixel]:
            nearest[pixel] = r
            image[pixel] = beacon.colour.id
    return image


def ideal_pixels(beacon_xy: np.ndarray, poses: np.ndarray, camera: Camera) -> np.ndarray:
    """Eq. 5 for many poses at once, with occlusion.

    beacon_xy : (B, 2) float, metres
    poses : (P, 3) float, ``(x, y, theta)``
    returns : (P, B) int16, the pixel of each beacon or -1 (unseen or hidden by a nearer beacon)

    Poses are processed in chunks, so memory stays bounded for a million poses.
    """
    beacon_xy = np.asarray(beacon_xy, dtype=np.float64).reshape(-1, 2)
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    out = np.empty((poses.shape[0], beacon_xy.shape[0]), dtype=np.int16)
    for start in range(0, poses.shape[0], _CHUNK):
        chunk = poses[start : start + _CHUNK]
        out[start : start + chunk.shape[0]] = _ideal_pixels_chunk(beacon_xy, chunk, camera)
    return out


def grid_pixels(
    beacon_xy: np.ndarray, xs: np.ndarray, ys: np.ndarray, thetas: np.ndarray, camera: Camera
) -> np.ndarray:
    """Eq. 5 with occlusion on a regular grid of poses: equal to :func:`ideal_pixels` on the
    poses ``(xs[i], ys[j], thetas[h])``, but range, bearing and the near-to-far order of the
    beacons are computed once per position instead of once per pose.

    beacon_xy : (B, 2) float; xs : (NX,), ys : (NY,), thetas : (NT,) float
    returns : (NT, NX, NY, B) int16, the pixel of each beacon or -1
    """
    beacon_xy = np.asarray(beacon_xy, dtype=np.float64).reshape(-1, 2)
    xs = np.asarray(xs, dtype=np.float64).ravel()
    ys = np.asarray(ys, dtype=np.float64).ravel()
    thetas = np.asarray(thetas, dtype=np.float64).ravel()
    n_beacons = beacon_xy.shape[0]
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    dx = beacon_xy[None, :, 0] - gx.reshape(-1, 1)  # (XY, B), same arithmetic as ideal_pixels
    dy = beacon_xy[None, :, 1] - gy.reshape(-1, 1)
    r = np.hypot(dx, dy)
    beta = np.arctan2(dy, dx)
    in_range = (r > 0.0) & (r < camera.L)
    order = np.argsort(np.where(in_range, r, np.inf), axis=1, kind="stable")  # near to far
    half = camera.alpha / 2.0
    out = np.empty((thetas.shape[0], xs.shape[0] * ys.shape[0], n_beacons), dtype=np.int16)
    for h, theta in enumerate(thetas):
        delta = wrap_angle(beta - theta)
        visible = in_range & (np.abs(delta) <= half)
        pixel = np.floor(camera.width * (half - delta) / camera.alpha + _EPS)
        pixel = np.clip(pixel, 0, camera.width - 1).astype(np.int16)
        pixel[~visible] = UNSEEN
        # Occlusion as in _hide_farther: the order depends on the position only.
        sorted_pixel = np.take_along_axis(pixel, order, axis=1)
        for k in range(1, n_beacons):
            column = sorted_pixel[:, k : k + 1]
            hidden = (column[:, 0] != UNSEEN) & (sorted_pixel[:, :k] == column).any(axis=1)
            sorted_pixel[hidden, k] = UNSEEN
        np.put_along_axis(out[h], order, sorted_pixel, axis=1)
    return out.reshape(thetas.shape[0], xs.shape[0], ys.shape[0], n_beacons)


def _ideal_pixels_chunk(beacon_xy: np.ndarray, poses: np.ndarray, camera: Camera) -> np.ndarray:
    """Eq. 5 on the pose x beacon pairs that can be in view, then occlusion where pixels clash.

    A cheap conservative test, one beacon at a time on float32 buffers (squared range,
    and the offset's component along the heading against ``r cos(alpha/2)`` with a
    margin), selects the candidate pairs; eq. 5 and the exact visibility test then run
    on those only, in float64 and with the arithmetic of :func:`ideal_pixel`. Occlusion
    is resolved only on the poses where two visible beacons share a pixel.
    """
    n_poses, n_beacons = poses.shape[0], beacon_xy.shape[0]
    half = camera.alpha / 2.0
    x = poses[:, 0].astype(np.float32)
    y = poses[:, 1].astype(np.float32)
    theta32 = poses[:, 2].astype(np.float32)
    cos_t, sin_t = np.cos(theta32), np.sin(theta32)
    reach = np.float32((camera.L * (1.0 + 1e-4)) ** 2)
    cos_half = np.float32(math.cos(min(half + 1e-3, math.pi)))
    dx, dy, r2, forward, tmp = (np.empty(n_poses, dtype=np.float32) for _ in range(5))
    rows_of, cols_of = [], []
    for b in range(n_beacons):
        np.subtract(np.float32(beacon_xy[b, 0]), x, out=dx)
        np.subtract(np.float32(beacon_xy[b, 1]), y, out=dy)
        np.multiply(dx, dx, out=r2)
        np.multiply(dy, dy, out=tmp)
        r2 += tmp
        np.multiply(cos_t, dx, out=forward)  # |offset| cos(beta - theta)
        np.multiply(sin_t, dy, out=tmp)
        forward += tmp
        np.sqrt(r2, out=tmp)
        tmp *= cos_half
        tmp -= np.float32(1e-5)
        found = np.flatnonzero((r2 < reach) & (forward >= tmp))
        rows_of.append(found)
        cols_of.append(np.full(found.size, b, dtype=np.intp))
    rows, cols = np.concatenate(rows_of), np.concatenate(cols_of)

    cdx = beacon_xy[cols, 0] - poses[rows, 0]
    cdy = beacon_xy[cols, 1] - poses[rows, 1]
    r = np.hypot(cdx, cdy)
    delta = wrap_angle(np.arctan2(cdy, cdx) - poses[rows, 2])
    visible = (r > 0.0) & (r < camera.L) & (np.abs(delta) <= half)
    pixel = np.floor(camera.width * (half - delta[visible]) / camera.alpha + _EPS)
    out = np.full((n_poses, n_beacons), UNSEEN, dtype=np.int16)
    seen_rows = rows[visible]
    out[seen_rows, cols[visible]] = np.clip(pixel, 0, camera.width - 1).astype(np.int16)

    several = np.flatnonzero(np.bincount(seen_rows, minlength=n_poses) >= 2)
    if several.size:
        block = out[several]
        unique_unseen = -2 - np.arange(n_beacons, dtype=np.int16)  # never equal to a pixel or each other
        keys = np.sort(np.where(block != UNSEEN, block, unique_unseen[None, :]), axis=1)
        clash = several[(keys[:, 1:] == keys[:, :-1]).any(axis=1)]
        if clash.size:
            offset = beacon_xy[None, :, :] - poses[clash, None, :2]
            r_clash = np.where(out[clash] != UNSEEN, np.hypot(offset[..., 0], offset[..., 1]), np.inf)
            out[clash] = _hide_farther(out[clash], r_clash)
    return out


def _hide_farther(pixel: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Where several beacons share a pixel, keep the nearest (ties: the lower beacon index)."""
    order = np.argsort(r, axis=1, kind="stable")
    sorted_pixel = np.take_along_axis(pixel, order, axis=1)
    hidden = np.zeros(sorted_pixel.shape, dtype=bool)
    for k in range(1, sorted_pixel.shape[1]):
        column = sorted_pixel[:, k : k + 1]
        hidden[:, k] = (column[:, 0] != UNSEEN) & (sorted_pixel[:, :k] == column).any(axis=1)
    sorted_pixel[hidden] = UNSEEN
    result = np.empty_like(pixel)
    np.put_along_axis(result, order, sorted_pixel, axis=1)
    return result


def render_images(pixels: np.ndarray, colour_ids: np.ndarray, width: int = 80) -> np.ndarray:
    """Images from the pixel representation.

    pixels : (P, B) int, -1 for unseen
    colour_ids : (B,) uint8, the colour id of each beacon
    returns : (P, W) uint8
    """
    pixels = np.asarray(pixels).reshape(-1, len(colour_ids))
    images = np.zeros((pixels.shape[0], width), dtype=np.uint8)
    rows, beacons = np.nonzero(pixels != UNSEEN)
    images[rows, pixels[rows, beacons]] = np.asarray(colour_ids, dtype=np.uint8)[beacons]
    return images
