"""Pinhole camera geometry, once for everyone (numpy only): the renderer's tests, the beacon
detector and the colour calibration all use these functions.

Frames and conventions (REP 103 / REP 105, ROS ``sensor_msgs/CameraInfo``):

- **Body frame** of the robot: ``x`` forward, ``y`` left, ``z`` up, metres; the robot's heading
  ``theta`` turns counter-clockwise, so a *bearing* is positive to the left.
- **Optical frame** of the camera (REP 103's ``*_optical`` frame): ``z`` forward along the optical
  axis, ``x`` right, ``y`` down. A point ``(X, Y, Z)`` there with ``Z > 0`` projects to the
  normalised coordinates ``(x, y) = (X / Z, Y / Z)`` and, through the intrinsics
  ``K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``, to the pixel ``(u, v) = (fx x + cx, fy y + cy)``.
- **Pixels**: ``u`` grows to the right, ``v`` downwards, integer coordinates at pixel *centres*
  (OpenCV's and ROS's convention). An image ``W`` pixels wide spans ``u`` in ``[-0.5, W - 0.5]``,
  so its centre is ``cx = (W - 1) / 2`` and a horizontal field of view ``fov`` gives
  ``fx = (W / 2) / tan(fov / 2)`` (:func:`intrinsics`).
- **Mount**: the camera sits ``height`` metres above the floor, ``forward`` / ``left`` metres from
  the body origin, pitched down by ``pitch`` radians (0 = level; a pitch about the body's ``y``
  axis, positive nose-down as REP 103's right-hand rule gives) and turned by ``yaw`` (positive left).
- **Distortion** (:data:`PLUMB_BOB`, :data:`RATIONAL`): the models and coefficient order of ROS's
  ``CameraInfo.d`` and OpenCV's ``distCoeffs``, ``(k1, k2, p1, p2, k3)`` and
  ``(k1, k2, p1, p2, k3, k4, k5, k6)``; :func:`distort` is the forward model,
  :func:`undistort_normalized` its iterative inverse as ``cv2.undistortPoints`` computes it.

The 80-pixel row of the cone camera (paper eq. 5, :mod:`vizloc_msgs_py.camera`): a bearing
``delta`` (positive left, ``|delta| <= alpha / 2``) falls on ``floor(W (alpha/2 - delta) / alpha)``,
pixel 0 at the left edge of the view (:func:`bearing_to_column`).
"""

from __future__ import annotations

import math

import numpy as np

from vizloc_msgs_py.errors import ParameterError

__all__ = [
    "DISTORTION_MODELS",
    "PLUMB_BOB",
    "RATIONAL",
    "bearing_to_column",
    "body_to_optical",
    "distort",
    "horizontal_fov",
    "intrinsics",
    "pixel_bearing",
    "pixel_rays",
    "project",
    "undistort_normalized",
    "undistort_pixels",
]

#: ROS's name of the five-coefficient model ``(k1, k2, p1, p2, k3)``.
PLUMB_BOB = "plumb_bob"
#: ROS's name of the eight-coefficient model ``(k1, k2, p1, p2, k3, k4, k5, k6)``.
RATIONAL = "rational_polynomial"
#: Number of coefficients of each supported model (ROS ``CameraInfo.distortion_model``).
DISTORTION_MODELS = {PLUMB_BOB: 5, RATIONAL: 8}

# Rounding guard of eq. 5, the one of vizloc_msgs_py.camera: a boundary bearing lands in the pixel it starts.
_EPS = 1e-9


def intrinsics(width: int, height: int, fov: float, fov_vertical: float | None = None) -> np.ndarray:
    """The camera matrix ``K (3, 3) float64`` of a ``width x height`` image whose edges span the
    horizontal field of view ``fov`` (radians), principal point at the image centre
    ``((W - 1) / 2, (H - 1) / 2)``; square pixels unless ``fov_vertical`` is given."""
    if width < 1 or height < 1:
        raise ParameterError(f"intrinsics: image size must be at least 1 x 1, got {width} x {height}")
    for name, angle in (("fov", fov), ("fov_vertical", fov_vertical)):
        if angle is not None and not 0.0 < angle < math.pi:
            raise ParameterError(
                f"intrinsics: {name} must be in (0, 180) degrees, got {math.degrees(angle):g}"
            )
    fx = 0.5 * width / math.tan(0.5 * fov)
    fy = fx if fov_vertical is None else 0.5 * height / math.tan(0.5 * fov_vertical)
    return np.array([[fx, 0.0, 0.5 * (width - 1)], [0.0, fy, 0.5 * (height - 1)], [0.0, 0.0, 1.0]])


def _coefficients(d: np.ndarray | None, model: str) -> np.ndarray:
    """The 8 rational coefficients ``(k1, k2, p1, p2, k3, k4, k5, k6)`` of ``d`` (zeros where absent)."""
    out = np.zeros(8)
    if d is None:
        return out
    coeffs = np.asarray(d, dtype=np.float64).ravel()
    if model not in DISTORTION_MODELS:
        raise ParameterError(
            f"distortion model {model!r} is not supported (supported: {', '.join(DISTORTION_MODELS)})"
        )
    n = DISTORTION_MODELS[model]
    if coeffs.size == 0:
        return out
    if coeffs.size != n:
        raise ParameterError(f"distortion model {model!r} takes {n} coefficients, got {coeffs.size}")
    out[:n] = coeffs
    return out


def distort(xy: np.ndarray, d: np.ndarray | None = None, model: str = PLUMB_BOB) -> np.ndarray:
    """The forward distortion of normalised coordinates (OpenCV's ``projectPoints`` model).

    xy : (..., 2) float, ideal normalised coordinates ``(X / Z, Y / Z)``
    returns : (..., 2) float64, distorted normalised coordinates
    """
    k1, k2, p1, p2, k3, k4, k5, k6 = _coefficients(d, model)
    xy = np.asarray(xy, dtype=np.float64)
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    radial = (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))) / (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6)))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return np.stack([xd, yd], axis=-1)


def undistort_normalized(
    uv: np.ndarray,
    K: np.ndarray,
    d: np.ndarray | None = None,
    model: str = PLUMB_BOB,
    iterations: int = 20,
) -> np.ndarray:
    """Ideal normalised coordinates of pixels: the inverse of :func:`distort` after ``K``.

    The fixed-point iteration of OpenCV's ``undistortPoints`` (``x = (x_d - tangential(x)) / radial(x)``,
    started at the distorted point), ``iterations`` times; for the moderate distortion of real
    lenses it converges to far below a micro-pixel in 20.

    uv : (..., 2) float, pixel coordinates; K : (3, 3)
    returns : (..., 2) float64, ``(X / Z, Y / Z)`` of the ray through each pixel
    """
    k1, k2, p1, p2, k3, k4, k5, k6 = _coefficients(d, model)
    K = np.asarray(K, dtype=np.float64)
    uv = np.asarray(uv, dtype=np.float64)
    x0 = (uv[..., 0] - K[0, 2]) / K[0, 0]
    y0 = (uv[..., 1] - K[1, 2]) / K[1, 1]
    x, y = x0, y0
    if d is not None and np.any(_coefficients(d, model)):
        for _ in range(iterations):
            r2 = x * x + y * y
            icdist = (1.0 + r2 * (k4 + r2 * (k5 + r2 * k6))) / (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)))
            dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
            dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
            x = (x0 - dx) * icdist
            y = (y0 - dy) * icdist
    return np.stack([x, y], axis=-1)


def undistort_pixels(
    uv: np.ndarray, K: np.ndarray, d: np.ndarray | None = None, model: str = PLUMB_BOB
) -> np.ndarray:
    """Pixel coordinates in the ideal (undistorted) image of the same ``K``: ``(..., 2) float64``."""
    K = np.asarray(K, dtype=np.float64)
    xy = undistort_normalized(uv, K, d, model)
    return np.stack([K[0, 0] * xy[..., 0] + K[0, 2], K[1, 1] * xy[..., 1] + K[1, 2]], axis=-1)


def project(
    points: np.ndarray, K: np.ndarray, d: np.ndarray | None = None, model: str = PLUMB_BOB
) -> np.ndarray:
    """Pixels of 3-D points in the optical frame (``z`` forward, ``x`` right, ``y`` down).

    points : (..., 3) float, metres; K : (3, 3)
    returns : (..., 2) float64 ``(u, v)``; NaN for a point at or behind the camera (``Z <= 0``)
    """
    points = np.asarray(points, dtype=np.float64)
    K = np.asarray(K, dtype=np.float64)
    z = points[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        xy = np.stack([points[..., 0] / z, points[..., 1] / z], axis=-1)
    xy[z <= 0.0] = np.nan
    xy = distort(xy, d, model)
    return np.stack([K[0, 0] * xy[..., 0] + K[0, 2], K[1, 1] * xy[..., 1] + K[1, 2]], axis=-1)


def body_to_optical(
    points: np.ndarray,
    height: float = 0.2,
    pitch: float = 0.0,
    forward: float = 0.0,
    left: float = 0.0,
    yaw: float = 0.0,
) -> np.ndarray:
    """Points in the body frame (``x`` forward, ``y`` left, ``z`` up, origin on the floor) in the
    optical frame of a camera mounted at ``(forward, left, height)``, turned by ``yaw`` (left) and
    pitched down by ``pitch``.

    points : (..., 3) float; returns : (..., 3) float64 ``(X right, Y down, Z forward)``
    """
    p = np.asarray(points, dtype=np.float64) - np.array([forward, left, height])
    cy, sy = math.cos(yaw), math.sin(yaw)
    fwd = cy * p[..., 0] + sy * p[..., 1]  # the camera's level frame: turned by yaw
    lft = -sy * p[..., 0] + cy * p[..., 1]
    up = p[..., 2]
    cp, sp = math.cos(pitch), math.sin(pitch)
    fwd_c = cp * fwd - sp * up  # pitched down by pitch: the optical axis points below the horizon
    up_c = sp * fwd + cp * up
    return np.stack([-lft, -up_c, fwd_c], axis=-1)


def pixel_rays(
    uv: np.ndarray,
    K: np.ndarray,
    d: np.ndarray | None = None,
    model: str = PLUMB_BOB,
    pitch: float = 0.0,
    yaw: float = 0.0,
) -> np.ndarray:
    """Directions of the rays through pixels in the body frame (not normalised; ``x`` forward,
    ``y`` left, ``z`` up), undistorted, for a camera pitched down by ``pitch`` and turned by ``yaw``.

    uv : (..., 2) float; returns : (..., 3) float64
    """
    xy = undistort_normalized(uv, K, d, model)
    fwd_c, lft, up_c = np.ones(xy.shape[:-1]), -xy[..., 0], -xy[..., 1]
    cp, sp = math.cos(pitch), math.sin(pitch)
    fwd = cp * fwd_c + sp * up_c  # the inverse of body_to_optical's rotations
    up = -sp * fwd_c + cp * up_c
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.stack([cy * fwd - sy * lft, sy * fwd + cy * lft, up], axis=-1)


def pixel_bearing(
    uv: np.ndarray,
    K: np.ndarray,
    d: np.ndarray | None = None,
    model: str = PLUMB_BOB,
    pitch: float = 0.0,
    yaw: float = 0.0,
) -> np.ndarray:
    """The bearing of pixels: the horizontal angle of their ray from the body's forward axis,
    positive to the left (counter-clockwise, as theta), radians; undistorted. For a level camera
    with no yaw it is ``-atan(x)`` of the pixel's ideal normalised ``x``, whatever its row.

    uv : (..., 2) float; returns : (...,) float64
    """
    ray = pixel_rays(uv, K, d, model, pitch, yaw)
    out: np.ndarray = np.arctan2(ray[..., 1], ray[..., 0])
    return out


def horizontal_fov(
    K: np.ndarray,
    width: int,
    d: np.ndarray | None = None,
    model: str = PLUMB_BOB,
    row: float | None = None,
) -> float:
    """The horizontal field of view (radians) between the image's left and right edges
    (``u = -0.5`` and ``u = W - 0.5``) along pixel row ``row`` (default the principal row ``cy``),
    undistorted, for a level camera."""
    K = np.asarray(K, dtype=np.float64)
    v = float(K[1, 2]) if row is None else row
    edges = pixel_bearing(np.array([[-0.5, v], [width - 0.5, v]]), K, d, model)
    return float(edges[0] - edges[1])


def bearing_to_column(bearing: np.ndarray | float, alpha: float, width: int = 80) -> np.ndarray:
    """The row pixel of a bearing (paper eq. 5): ``floor(W (alpha/2 - bearing) / alpha)``, clipped
    to ``[0, W - 1]``, pixel 0 at the left edge of the view; -1 outside ``|bearing| <= alpha / 2``
    (or NaN). The arithmetic of :func:`vizloc_msgs_py.camera.ideal_pixel`, so a bearing gives the
    pixel the cone camera gives for it.

    bearing : (...) float, radians, positive left; returns : (...) int64
    """
    b = np.asarray(bearing, dtype=np.float64)
    half = alpha / 2.0
    with np.errstate(invalid="ignore"):
        inside = np.abs(b) <= half
        value = np.floor(width * (half - np.where(inside, b, 0.0)) / alpha + _EPS)
    pixel = np.clip(value, 0, width - 1).astype(np.int64)
    out: np.ndarray = np.where(inside, pixel, -1)
    return out
