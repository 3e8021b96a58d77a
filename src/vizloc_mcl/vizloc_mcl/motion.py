"""The prediction step of CONDENSATION: the motion model of the samples (paper section 2.2, step 1).

Every sample moves by the odometry increment ``a = (forward, lateral, rotation)`` expressed in
its own heading, plus independent Gaussian noise on each of the three components. The
paper's "random movement" makes the noise deviation a fraction of the motion (best at
15 %); here it has floors, so that the samples of a robot standing still keep a little
spread and never collapse onto one pose (:func:`sigmas`):

    sigma_xy    = max(random_movement * |(forward, lateral)|, min_sigma_xy)
    sigma_theta = max(random_movement * |rotation|, min_sigma_theta)

The lateral component's deviation is ``lateral_ratio * sigma_xy`` (1 in the paper; the
simulated robot drives along its heading, so its lateral error comes mostly from the
heading). Samples that leave the field are put back on its border (:func:`clip_to_field`).

The noise is drawn as float32 (:func:`standard_normals`, Box-Muller on float32 uniforms):
a relative error of about 1e-7 on a motion blurred by at least ``min_sigma_xy``, for about
half the time of float64 normals. The poses themselves stay float64.

With numba (:mod:`vizloc_msgs_py.jit`) the arithmetic after the draws and the transcendental
functions (float32 ``log``, ``cos``, ``sin``, left to numpy, whose results the compiled code might
not reproduce to the last bit) is one compiled loop, :func:`_move`: the same operations in the same
precisions, so the same samples bit for bit, with some twenty numpy calls fewer per step.

:func:`predict_groups` moves consecutive groups of the samples with deviations of their own (the
self-tuning noise's levels) in one draw and one pass: the cost of a single group.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vizloc_msgs_py import jit
from vizloc_msgs_py.geometry import wrap_angle, wrap_near

__all__ = [
    "Increment",
    "as_increment",
    "clip_to_field",
    "predict",
    "predict_groups",
    "sigmas",
    "standard_normals",
]

_TWO_PI = 2.0 * math.pi

#: A robot-frame motion ``(forward, lateral, rotation)``: metres, metres, radians.
Increment = tuple[float, float, float]


def as_increment(increment: ArrayLike) -> Increment:
    """The :data:`Increment` of an array-like of shape ``(3,)``, as Python floats.

    Python floats matter: they enter the float32 noise arithmetic of :func:`predict` without
    promoting it to float64.
    """
    forward, lateral, rotation = np.asarray(increment, dtype=np.float64).reshape(3).tolist()
    return float(forward), float(lateral), float(rotation)


def sigmas(
    increment: Increment, random_movement: float, min_sigma_xy: float, min_sigma_theta: float
) -> tuple[float, float]:
    """The prediction noise deviations ``(sigma_xy, sigma_theta)`` for ``increment``.

    ``sigma_xy = max(random_movement * hypot(forward, lateral), min_sigma_xy)`` (metres) and
    ``sigma_theta = max(random_movement * |rotation|, min_sigma_theta)`` (radians).
    """
    forward, lateral, rotation = increment
    sigma_xy = max(random_movement * math.hypot(forward, lateral), min_sigma_xy)
    sigma_theta = max(random_movement * abs(rotation), min_sigma_theta)
    return sigma_xy, sigma_theta


def _box_muller_parts(
    rng: np.random.Generator, n: int
) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.float32]]:
    """``log(1 - u)``, ``cos(2 pi v)``, ``sin(2 pi v)`` of ``ceil(n / 2)`` float32 uniforms ``u`` then ``v``
    (the draws and the transcendental functions of :func:`standard_normals`)."""
    h = (n + 1) // 2
    uniforms = rng.random(2 * h, dtype=np.float32)  # the same stream as two draws of h (tested)
    log_u, angle = uniforms[:h], uniforms[h:]
    np.subtract(np.float32(1.0), log_u, out=log_u)  # (0, 1]: the log is finite
    np.log(log_u, out=log_u)
    angle *= np.float32(_TWO_PI)
    return log_u, np.cos(angle), np.sin(angle)


def standard_normals(rng: np.random.Generator, n: int) -> NDArray[np.float32]:
    """``n`` independent standard normals ``(n,) float32`` by Box-Muller on float32 uniforms.

    About twice as fast as ``rng.standard_normal`` for the prediction noise, where float32 is
    plenty (24-bit uniforms: the tails end near 5.8 sigma). Uses ``2 * ceil(n / 2)`` uniforms.
    """
    radius, cos, sin = _box_muller_parts(rng, n)
    radius *= np.float32(-2.0)
    np.sqrt(radius, out=radius)
    h = radius.shape[0]
    out = np.empty(2 * h, dtype=np.float32)
    np.multiply(cos, radius, out=out[:h])
    np.multiply(sin, radius, out=out[h:])
    return out[:n]


@jit.jit
def _move(
    samples: NDArray[np.float64],
    c: NDArray[np.float32],
    si: NDArray[np.float32],
    log_u: NDArray[np.float32],
    cos_v: NDArray[np.float32],
    sin_v: NDArray[np.float32],
    noise: NDArray[np.float32],
    ends: NDArray[np.int64],
    width: float,
    height: float,
) -> bool:
    """:func:`predict_groups`' arithmetic after the draws, in place and in its precisions.

    The noise block is :func:`standard_normals`' (``k < h``: ``cos_v[k] r[k]``, else
    ``sin_v[k - h] r[k - h]``, ``r = sqrt(-2 log_u)``); component ``j`` (forward, lateral, rotation)
    of sample ``i`` of group ``g`` (``ends[g - 1] <= i < ends[g]``) is its normal ``j N + i`` times
    ``noise[g, 0, j]`` plus ``noise[g, 1, j]``. Positions are
    clipped to ``[0, width] x [0, height]`` when ``width >= 0``. Returns False, with the
    headings left unwrapped, when one lies outside ``(-3 pi, 3 pi]`` (the caller wraps them then).
    """
    n = samples.shape[0]
    h = log_u.shape[0]
    normals = np.empty(2 * h, dtype=np.float32)  # standard_normals' block
    for k in range(h):
        radius = np.float32(math.sqrt(np.float32(-2.0) * log_u[k]))
        normals[k] = cos_v[k] * radius
        normals[h + k] = sin_v[k] * radius
    near = True
    g = 0
    for i in range(n):
        while i >= ends[g]:
            g += 1
        df = normals[i] * noise[g, 0, 0] + noise[g, 1, 0]
        dl = normals[n + i] * noise[g, 0, 1] + noise[g, 1, 1]
        dr = normals[2 * n + i] * noise[g, 0, 2] + noise[g, 1, 2]
        samples[i, 0] += np.float64(c[i] * df - si[i] * dl)
        samples[i, 1] += np.float64(si[i] * df + c[i] * dl)
        theta = samples[i, 2] + np.float64(dr)
        samples[i, 2] = theta
        if not (-3.0 * math.pi < theta <= 3.0 * math.pi):
            near = False
    if near:
        for i in range(n):
            if samples[i, 2] > math.pi:
                samples[i, 2] -= 2.0 * math.pi
            if samples[i, 2] <= -math.pi:
                samples[i, 2] += 2.0 * math.pi
    if width >= 0.0:  # numpy.clip's values, a NaN kept
        for i in range(n):
            for column, top in ((0, width), (1, height)):
                if samples[i, column] < 0.0:
                    samples[i, column] = 0.0
                elif samples[i, column] > top:
                    samples[i, column] = top
    return near


def predict(
    samples: NDArray[np.float64],
    increment: Increment,
    *,
    sigma_xy: float,
    sigma_theta: float,
    lateral_ratio: float,
    rng: np.random.Generator,
    bounds: tuple[float, float] | None = None,
) -> None:
    """Move ``samples : (N, 3) float64`` in place by ``increment`` in each one's frame, plus noise.

    The noise on ``(forward, lateral, rotation)`` has deviations ``(sigma_xy, lateral_ratio *
    sigma_xy, sigma_theta)``; it is drawn as one block of ``3 N`` float32 normals (forward,
    then lateral, then rotation), and the heading's cos/sin are taken in float32 too. With both
    deviations 0 no randomness is used and the motion is exact (float64), equal to
    :func:`vizloc_msgs_py.geometry.compose`. Headings are wrapped into ``(-pi, pi]``; the
    positions are clipped to ``[0, width] x [0, height]`` for ``bounds = (width, height)``
    (:func:`clip_to_field`), and left as they are without.
    """
    groups = [(samples.shape[0], sigma_xy, sigma_theta)]
    predict_groups(samples, increment, groups, lateral_ratio=lateral_ratio, rng=rng, bounds=bounds)


def predict_groups(
    samples: NDArray[np.float64],
    increment: Increment,
    groups: Sequence[tuple[int, float, float]],
    *,
    lateral_ratio: float,
    rng: np.random.Generator,
    bounds: tuple[float, float] | None = None,
) -> None:
    """:func:`predict` with consecutive groups of the samples each on deviations of its own: ``groups``
    holds ``(end, sigma_xy, sigma_theta)`` per group, the ends ascending to ``N`` (a group may be
    empty). One draw of ``3 N`` normals for all; with every deviation 0, the exact motion."""
    forward, lateral, rotation = float(increment[0]), float(increment[1]), float(increment[2])
    s = samples
    n = s.shape[0]
    theta = s[:, 2]
    if any(sxy > 0.0 or st > 0.0 for _, sxy, st in groups):
        theta32 = theta.astype(np.float32)
        c, si = np.cos(theta32), np.sin(theta32)
        motion = (forward, lateral, rotation)
        if jit.AVAILABLE and n:
            noise = np.array(
                [[(sxy, sxy * lateral_ratio, st), motion] for _, sxy, st in groups], dtype=np.float32
            )
            ends = np.array([end for end, _, _ in groups], dtype=np.int64)
            limits = (-1.0, -1.0) if bounds is None else bounds
            if not _move(s, c, si, *_box_muller_parts(rng, 3 * n), noise, ends, *limits):
                s[:, 2] = wrap_angle(s[:, 2])
            return
        noise = standard_normals(rng, 3 * n).reshape(3, n)
        df, dl, dr = noise
        sigma_xy: Any  # a float for one group, else each sample's, float32 as the compiled loop's
        sigma_theta: Any
        lateral_sigma: Any
        if len(groups) == 1:
            _, sigma_xy, sigma_theta = groups[0]
            lateral_sigma = sigma_xy * lateral_ratio
        else:
            sizes = np.diff([0, *(end for end, _, _ in groups)])
            sigma_xy = np.repeat(np.array([g[1] for g in groups], dtype=np.float32), sizes)
            sigma_theta = np.repeat(np.array([g[2] for g in groups], dtype=np.float32), sizes)
            lateral_sigma = np.repeat(
                np.array([g[1] * lateral_ratio for g in groups], dtype=np.float32), sizes
            )
        df *= sigma_xy
        df += forward
        dl *= lateral_sigma
        dl += lateral
        dr *= sigma_theta
        dr += rotation
        move = c * df
        move -= si * dl
        s[:, 0] += move
        np.multiply(si, df, out=move)
        move += c * dl
        s[:, 1] += move
        s[:, 2] = wrap_near(theta + dr)  # the heading itself stays float64
    else:
        c64, si64 = np.cos(theta), np.sin(theta)
        s[:, 0] += c64 * forward - si64 * lateral
        s[:, 1] += si64 * forward + c64 * lateral
        s[:, 2] = wrap_angle(theta + rotation)
    if bounds is not None:
        clip_to_field(s, *bounds)


def clip_to_field(samples: NDArray[np.float64], width: float, height: float) -> None:
    """Put the positions of ``samples : (N, 3)`` back into ``[0, width] x [0, height]``, in place."""
    np.clip(samples[:, 0], 0.0, width, out=samples[:, 0])
    np.clip(samples[:, 1], 0.0, height, out=samples[:, 1])
