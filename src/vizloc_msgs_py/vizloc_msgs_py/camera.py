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
from vizloc_msgs_py.geometry import wrap_angle
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.params import check_ranges, param

__all__ = [
    "UNSEEN",
    "Camera",
    "grid_pixels",
    "ideal_image",
    "ideal_pixel",
    "ideal_pixels",
    "ideal_pixels_by_beacon",
    "render_images",
]

#: Pixel value of the pixel representation for a beacon that is not in view.
UNSEEN = -1

_CHUNK = 8192  # poses per chunk: the (B, chunk) float32 buffers stay in cache
# Squared ranges (m^2) below this are recomputed exactly (float32 squares underflow near 1e-38).
_TINY_R2 = 1e-20
# Rounding guard: a bearing exactly on a pixel boundary lands in the pixel it starts.
_EPS = 1e-9
# Poses from which the beacons none of them sees are left out (:func:`_maybe_seen`; fewer: it costs
# about what it saves).
_BOUND_MIN_POSES = 1024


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
    returns : (P, B) int16, the pixel of each beacon or -1 (unseen or hidden by a nearer beacon);
        a transposed view of a beacon-major ``(B, P)`` array (see :func:`ideal_pixels_by_beacon`)

    Equal, pair for pair, to :func:`ideal_pixel` with the occlusion of :func:`ideal_image`.
    """
    return ideal_pixels_by_beacon(beacon_xy, poses, camera).T


def ideal_pixels_by_beacon(
    beacon_xy: np.ndarray, poses: np.ndarray, camera: Camera, dtype: type = np.int16
) -> np.ndarray:
    """:func:`ideal_pixels` laid out beacon-major: ``(B, P)``, C-contiguous, ``dtype`` (int16).

    Each row (one beacon over all poses) is contiguous, which is what a per-beacon lookup
    (eq. 4 tables) reads; ``dtype=numpy.intp`` saves the lookups converting their index
    arrays. Poses are processed in chunks that keep the float32 work buffers in cache;
    memory stays bounded for a million poses. From ``_BOUND_MIN_POSES`` poses on, the beacons
    that none of them can see (:func:`_maybe_seen`, a bound from their spread) are left out of
    the work: their rows are -1, as eq. 5 gives them.
    """
    beacon_xy = np.asarray(beacon_xy, dtype=np.float64).reshape(-1, 2)
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if poses.shape[0] < _BOUND_MIN_POSES:
        rows = np.arange(beacon_xy.shape[0])
    else:
        rows = np.flatnonzero(_maybe_seen(beacon_xy, poses, camera))
    if rows.shape[0] == beacon_xy.shape[0]:
        out: np.ndarray = np.empty((beacon_xy.shape[0], poses.shape[0]), dtype=dtype)
        for start in range(0, poses.shape[0], _CHUNK):
            chunk = poses[start : start + _CHUNK]
            out[:, start : start + chunk.shape[0]] = _ideal_pixels_chunk(beacon_xy, chunk, camera)
        return out
    # The beacons no pose can see stay unseen; the others are computed as above (a beacon that is
    # unseen everywhere hides nothing, so the occlusion among the others is the same).
    out = np.full((beacon_xy.shape[0], poses.shape[0]), UNSEEN, dtype=dtype)
    if rows.shape[0]:
        some = beacon_xy[rows]
        for start in range(0, poses.shape[0], _CHUNK):
            chunk = poses[start : start + _CHUNK]
            out[rows, start : start + chunk.shape[0]] = _ideal_pixels_chunk(some, chunk, camera)
    return out


def _maybe_seen(beacon_xy: np.ndarray, poses: np.ndarray, camera: Camera) -> np.ndarray:
    """``(B,) bool``: False only for a beacon that none of ``poses : (P, 3)`` sees (a bound).

    The positions lie within ``rho`` (half the diagonal of their bounding box) of its centre ``c``,
    the headings within ``h`` of a middle heading ``theta_m`` (half their range; for headings on both
    sides of +-pi, of the range of the headings taken in ``[0, 2 pi)``). A beacon at ``d > rho`` from
    ``c`` is at a range of at least ``d - rho`` from every pose and at a bearing within
    ``asin(rho / d)`` of its bearing from ``c``: it is out of view of every pose when ``d - rho >= L``
    or when its bearing from ``c`` less ``theta_m`` is more than ``alpha / 2 + asin(rho / d) + h``
    from 0 (with margins of 1e-9 L and 1e-6 radians, far above the rounding of eq. 5). A set
    concentrated around one pose (a tracking filter's samples) sees a few beacons; the others need
    no eq. 5. A NaN keeps every beacon.
    """
    n_beacons = beacon_xy.shape[0]
    if poses.shape[0] == 0:
        return np.zeros(n_beacons, dtype=bool)
    some = poses[:: max(1, poses.shape[0] // 16)]  # spread over the field: keep every beacon
    if float(np.ptp(some[:, 0])) + float(np.ptp(some[:, 1])) > camera.L:
        return np.ones(n_beacons, dtype=bool)
    x, y, theta = poses[:, 0], poses[:, 1], poses[:, 2]
    x0, x1, y0, y1 = float(x.min()), float(x.max()), float(y.min()), float(y.max())
    t0, t1 = float(theta.min()), float(theta.max())
    if t1 - t0 > math.pi and t0 > -math.pi and t1 <= math.pi:  # around +-pi: look at [0, 2 pi)
        shifted = np.where(theta < 0.0, theta + 2.0 * math.pi, theta)
        s0, s1 = float(shifted.min()), float(shifted.max())
        if s1 - s0 < t1 - t0:
            t0, t1 = s0, s1
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    rho = 0.5 * math.hypot(x1 - x0, y1 - y0)
    theta_m, h = 0.5 * (t0 + t1), 0.5 * (t1 - t0)
    bx, by = beacon_xy[:, 0] - cx, beacon_xy[:, 1] - cy
    d = np.hypot(bx, by)
    far = d - rho >= camera.L * (1.0 + 1e-9) + 1e-12
    with np.errstate(invalid="ignore", divide="ignore"):
        spread = np.where(d > rho, np.arcsin(np.minimum(rho / d, 1.0)), math.pi)
    off = np.abs(np.mod(np.arctan2(by, bx) - theta_m + math.pi, 2.0 * math.pi) - math.pi)
    aside = off - spread - h > camera.alpha / 2.0 + 1e-6
    out: np.ndarray = ~(far | aside)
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


def _exact_pairs(
    beacon_xy: np.ndarray, poses: np.ndarray, cols: np.ndarray, rows: np.ndarray, camera: Camera
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 5 on pose ``rows`` x beacon ``cols`` pairs with the arithmetic of :func:`ideal_pixel`.

    numpy's ``hypot``/``arctan2`` may differ from ``math``'s in the last bit; the pairs whose
    range, view test or floor sits within ``1e-12`` of its threshold (where one bit could
    matter) are recomputed by :func:`ideal_pixel` itself.

    returns : (visible (K,) bool, pixel (K,) int16, meaningful where visible)
    """
    cdx = beacon_xy[cols, 0] - poses[rows, 0]
    cdy = beacon_xy[cols, 1] - poses[rows, 1]
    r = np.hypot(cdx, cdy)
    half = camera.alpha / 2.0
    delta = wrap_angle(np.arctan2(cdy, cdx) - poses[rows, 2])
    visible = (r > 0.0) & (r < camera.L) & (np.abs(delta) <= half)
    value = camera.width * (half - delta) / camera.alpha + _EPS
    pixel = np.floor(value)
    fragile = np.abs(r - camera.L) <= 1e-12 * camera.L
    fragile |= np.abs(np.abs(delta) - half) <= 1e-12
    fragile |= np.abs(value - np.rint(value)) <= 1e-12 * camera.width
    pixel = np.clip(np.where(visible, pixel, 0.0), 0, camera.width - 1).astype(np.int16)
    for k in np.flatnonzero(fragile):
        b, i = cols[k], rows[k]
        exact = ideal_pixel((beacon_xy[b, 0], beacon_xy[b, 1]), tuple(poses[i]), camera)
        visible[k] = exact != UNSEEN
        pixel[k] = max(exact, 0)
    return visible, pixel


def _ideal_pixels_chunk(beacon_xy: np.ndarray, poses: np.ndarray, camera: Camera) -> np.ndarray:
    """Eq. 5 with occlusion for one chunk of poses, ``(B, n) int16``.

    A fast path in float32, then the exact float64 form where the fast one could differ:

    1. dense over all ``(B, n)`` pairs: the bearing ``beta = atan2(dy, dx)``,
       ``x = beta - theta`` (in ``(-2 pi, 2 pi)`` for a wrapped heading) and
       ``|wrap(x)| = min(|x|, 2 pi - |x|)``; the candidates are the pairs within the
       half-cone plus a margin;
    2. on the candidates: the squared range and the real-valued pixel
       ``v = W (alpha/2 - wrap(x)) / alpha``. Where ``v`` lies within ``band`` pixels of an
       integer (a pixel boundary, or the edges 0 and ``W`` of the view), the squared range
       within ``band_r2`` of ``L^2``, or the beacon (almost) at the pose, the pair is recomputed in
       float64 exactly as :func:`ideal_pixel` does. ``band`` and ``band_r2`` are a few
       times the worst float32 error, so on every other pair the floor, the view test and
       the range test agree with the exact form: the result is identical;
    3. occlusion (the nearer beacon wins a shared pixel) only on the poses where two
       visible beacons share a pixel, with exact float64 ranges.
    """
    n_poses, n_beacons = poses.shape[0], beacon_xy.shape[0]
    width, alpha, L = camera.width, camera.alpha, camera.L
    half = alpha / 2.0
    theta = poses[:, 2].astype(np.float32)
    pi32 = np.float32(math.pi)
    if not (float(theta.max(initial=0.0)) <= pi32 and float(theta.min(initial=0.0)) >= -pi32):
        theta = np.asarray(wrap_angle(poses[:, 2])).astype(np.float32)  # also catches NaN
    # The offsets are taken in float64 and only then rounded, so the float32 bearing is
    # within a few ulps whatever the range; the worst errors (bearing, the difference with
    # the heading, the pixel value) set the border bands.
    eps_angle = 1e-5
    band = 4.0 * (eps_angle * width / alpha + width * 2.0**-21)
    band_r2 = L * L * 2.0**-18

    dx = np.empty((n_beacons, n_poses), dtype=np.float32)  # (B, n): float64 differences, rounded
    np.subtract(beacon_xy[:, 0:1], np.ascontiguousarray(poses[:, 0]), out=dx, casting="same_kind")
    dy = np.empty((n_beacons, n_poses), dtype=np.float32)
    np.subtract(beacon_xy[:, 1:2], np.ascontiguousarray(poses[:, 1]), out=dy, casting="same_kind")
    off = np.arctan2(dy, dx)
    at_robot = off == 0.0  # includes atan2(0, 0) of a beacon at the pose: never skip those
    off -= theta  # beta - theta
    mag = np.abs(off)
    np.minimum(mag, np.float32(2.0 * math.pi) - mag, out=mag)  # |wrap(beta - theta)|
    cand = mag < np.float32(half + band * alpha / width)
    cand |= at_robot
    flat = np.flatnonzero(cand)
    dxc = dx.reshape(-1)[flat]
    dyc = dy.reshape(-1)[flat]
    r2c = dxc * dxc
    r2c += dyc * dyc
    xc = off.reshape(-1)[flat]
    xc[xc > pi32] -= np.float32(2.0 * math.pi)
    xc[xc <= -pi32] += np.float32(2.0 * math.pi)
    vc = np.float32(half) - xc
    vc *= np.float32(width / alpha)
    near_int = np.floor(vc + np.float32(0.5))
    near_int -= vc
    border = np.abs(near_int, out=near_int) < np.float32(band)
    border |= np.abs(r2c - np.float32(L * L)) < np.float32(band_r2)
    border |= r2c < np.float32(_TINY_R2)  # float32 underflow
    sure = ~border
    sure &= vc > 0.0
    sure &= vc < np.float32(width)
    sure &= r2c < np.float32(L * L)

    out = np.full((n_beacons, n_poses), UNSEEN, dtype=np.int16)
    flat_out = out.reshape(-1)
    seen = flat[sure]
    flat_out[seen] = vc[sure].astype(np.int16)  # v > 0: truncation is the floor
    redo = flat[border]
    if redo.size:
        cols, rows = np.divmod(redo, n_poses)
        visible, pixel = _exact_pairs(beacon_xy, poses, cols, rows, camera)
        flat_out[redo] = np.where(visible, pixel, np.int16(UNSEEN))
        seen = np.concatenate([seen, redo[visible]])
    if seen.size < 2:
        return out
    # Clashes: two visible beacons of one pose on one pixel; key = pose * W + pixel.
    seen32 = seen.astype(np.int32)  # B * n < 2^31: n is at most _CHUNK
    keys = seen32 // n_poses  # beacon; integer division by a scalar is fast, % is not
    keys *= -n_poses
    keys += seen32  # pose
    keys *= width
    keys += flat_out[seen]
    keys.sort()
    dup = keys[1:][keys[1:] == keys[:-1]]
    if dup.size:
        clash = np.unique(dup // width)
        block = np.ascontiguousarray(out[:, clash].T)  # (C, B)
        offset = beacon_xy[None, :, :] - poses[clash, None, :2]
        r_clash = np.where(block != UNSEEN, np.hypot(offset[..., 0], offset[..., 1]), np.inf)
        out[:, clash] = _hide_farther(block, r_clash).T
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
