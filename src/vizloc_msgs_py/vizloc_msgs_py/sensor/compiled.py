"""The per-beacon scorer's two loops compiled with numba: the same numbers, without numpy's per-call cost.

A particle filter at a few hundred samples spends its step in numpy's fixed cost per call: the camera
model (:func:`vizloc_msgs_py.camera.ideal_pixels_by_beacon`) and the scorer of
:mod:`vizloc_msgs_py.sensor.scorer` make some sixty calls whatever the number of poses. Here each is
one loop over the poses, compiled:

- :func:`score_pixels`: ``log p(image | pose)`` of beacon-major pixels ``(B, P)`` from the scorer's
  tables (:class:`~vizloc_msgs_py.sensor.scorer.BeaconTables`);
- :func:`score_poses`: eq. 5 with occlusion and the same score, pose by pose, without the pixels;
- :func:`score_views`: the same score of a range of poses kept beacon by beacon as the poses that see
  it (a candidate pool's :class:`~vizloc_msgs_py.sensor.scorer.Views`), touching those only: a pool's
  candidate sees 1.7 of the robocup map's 12 beacons on average, and 2,000 of them score in half the
  time of their pixels (11 against 23 us, ``timeit``, one run).

Both add the same terms in the same order as the numpy scorer, in float64, so the results are equal
bit for bit. Eq. 5 is decided as :func:`vizloc_msgs_py.camera.ideal_pixel` decides it, more cheaply:
a bound on the whole set leaves out the beacons no pose can see (:func:`_maybe_seen`), a range test and
a cone test with margins leave out those far out of a pose's view, and the pixel of a beacon in view
comes from the tangent of its bearing, ``lateral / ahead`` in the pose's frame, placed among the
tangents of the pixel boundaries (no ``atan2``). Where that tangent lies within 1e-11 of a boundary (its
error is some 1e-16), the pixel is computed by ``ideal_pixel``'s own formula (float64, the C library's
``atan2``). Where the C library's ``hypot`` could round a range to the other side of ``L``, or two beacons
on one pixel are at equal range to 1e-12, the pose is flagged and the caller scores it the numpy way.
The tests hold both to the numpy forms bit for bit, on poses built to sit on those boundaries.

Without numba (:data:`vizloc_msgs_py.jit.AVAILABLE` False) these run as plain Python, slowly: the
callers then use the numpy forms.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py.jit import jit

__all__ = ["score_pixels", "score_poses", "score_views"]

_EPS = 1e-9  # vizloc_msgs_py.camera._EPS: a bearing on a pixel boundary lands in the pixel it starts
_FRAGILE = 1e-12  # relative: ranges this close to L, or to each other, are left to the numpy form
_CONE_MARGIN = 1e-6  # radians beyond the half-cone that the cheap cone test still keeps
# tan(beta - theta) this close to a pixel boundary's tangent: the pixel is taken by ideal_pixel's formula
# (the tangent's error is some 1e-16, that formula's error in the angle some 1e-15)
_ANGLE_GUARD = 1e-11
_TINY_R2 = 1e-20  # squared ranges below this (underflow) take ideal_pixel's test itself


@jit
def _score_received(
    px: NDArray[np.intp],
    total: float,
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
) -> float:
    """``total`` (the ideal terms and the constant) plus each received beacon's best term, in order."""
    for j in range(real.shape[0]):
        best = 0.0  # an unseen beacon's term, the smallest a received beacon's term can be
        for m in range(starts[j], starts[j + 1]):
            best = max(best, real[j, px[members[m]] + 1])
        total += best
    return total


@jit
def _score_pixels(
    pixels: NDArray[np.intp],
    ideal: NDArray[np.float64],
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
    constant: float,
    out: NDArray[np.float64],
) -> None:
    # Beacon-major, as the rows lie; each pose's terms are added in the numpy scorer's order.
    n_beacons, n_poses = pixels.shape
    out[:] = 0.0
    # Without branches: an unseen beacon's ideal term is 0.0 (entry 0), and adding 0.0 to a sum that is
    # never -0.0 changes nothing.
    for b in range(n_beacons):
        terms = ideal[b]
        row = pixels[b]
        for i in range(n_poses):
            out[i] += terms[row[i] + 1]
    for i in range(n_poses):
        out[i] += constant
    best = np.empty(n_poses)
    for j in range(real.shape[0]):
        best[:] = 0.0  # an unseen beacon's term, the smallest a received beacon's term can be
        terms = real[j]
        for m in range(starts[j], starts[j + 1]):
            row = pixels[members[m]]
            for i in range(n_poses):
                best[i] = max(best[i], terms[row[i] + 1])
        for i in range(n_poses):
            out[i] += best[i]


@jit
def _score_views(
    offsets: NDArray[np.intp],
    poses: NDArray[np.intp],
    pixels: NDArray[np.intp],
    first: int,
    ideal: NDArray[np.float64],
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
    constant: float,
    out: NDArray[np.float64],
) -> None:
    # :func:`_score_pixels`'s sums, in its order, without its terms of unseen beacons (0.0, also the
    # start of each received beacon's best term): beacon by beacon, the poses of the range that see it.
    count = out.shape[0]
    stop = first + count
    lo = np.empty(ideal.shape[0], dtype=np.intp)
    hi = np.empty(ideal.shape[0], dtype=np.intp)
    for b in range(ideal.shape[0]):  # the beacon's entries of the range: poses ascending
        lo[b] = offsets[b] + np.searchsorted(poses[offsets[b] : offsets[b + 1]], first)
        hi[b] = offsets[b] + np.searchsorted(poses[offsets[b] : offsets[b + 1]], stop)
    out[:] = 0.0
    for b in range(ideal.shape[0]):
        terms = ideal[b]
        for e in range(lo[b], hi[b]):
            out[poses[e] - first] += terms[pixels[e] + 1]
    for i in range(count):
        out[i] += constant
    best = np.empty(count)
    for j in range(real.shape[0]):
        best[:] = 0.0
        terms = real[j]
        for m in range(starts[j], starts[j + 1]):
            b = members[m]
            for e in range(lo[b], hi[b]):
                i = poses[e] - first
                best[i] = max(best[i], terms[pixels[e] + 1])
        for i in range(count):
            out[i] += best[i]


@jit
def _maybe_seen(
    beacon_xy: NDArray[np.float64],
    poses: NDArray[np.float64],
    cos_t: NDArray[np.float64],
    sin_t: NDArray[np.float64],
    scope: float,
    half: float,
) -> NDArray[np.intp]:
    """The beacons ``(K,)`` that some pose of ``poses : (P, 3)`` (headings' ``cos_t``, ``sin_t``) may see:
    a bound, as :func:`vizloc_msgs_py.camera._maybe_seen`'s. The positions lie within ``rho`` of their
    bounding box's centre, the headings within ``h`` of their mean direction; a beacon at ``d > rho``
    from the centre is at a range of at least ``d - rho`` and a bearing within ``asin(rho / d)`` of its
    bearing from the centre, for every pose (margins 1e-9 L and 1e-6 rad)."""
    n_beacons, n_poses = beacon_xy.shape[0], poses.shape[0]
    x0 = x1 = poses[0, 0] if n_poses else 0.0
    y0 = y1 = poses[0, 1] if n_poses else 0.0
    sum_c = sum_s = 0.0
    for i in range(n_poses):
        x0, x1 = min(x0, poses[i, 0]), max(x1, poses[i, 0])
        y0, y1 = min(y0, poses[i, 1]), max(y1, poses[i, 1])
        sum_c += cos_t[i]
        sum_s += sin_t[i]
    kept = np.arange(n_beacons)
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    rho = 0.5 * math.hypot(x1 - x0, y1 - y0)
    if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(rho) and math.isfinite(sum_c + sum_s)):
        return kept  # a NaN or an infinity among the poses: no bound
    spread = math.pi  # the headings' largest angle from their mean direction
    norm = math.hypot(sum_c, sum_s)
    if norm > 1e-6 * n_poses:
        mc, ms = sum_c / norm, sum_s / norm
        lowest = 1.0
        for i in range(n_poses):
            lowest = min(lowest, cos_t[i] * mc + sin_t[i] * ms)
        spread = math.acos(max(-1.0, min(1.0, lowest)))
    mean = math.atan2(sum_s, sum_c)
    count = 0
    for b in range(n_beacons):
        bx, by = beacon_xy[b, 0] - cx, beacon_xy[b, 1] - cy
        d = math.hypot(bx, by)
        if d - rho >= scope * (1.0 + 1e-9) + 1e-12:
            continue
        if d > rho and spread < math.pi:
            off = abs((math.atan2(by, bx) - mean + math.pi) % (2.0 * math.pi) - math.pi)
            if off - math.asin(min(rho / d, 1.0)) - spread > half + 1e-6:
                continue
        kept[count] = b
        count += 1
    return kept[:count]


@jit
def _score_poses(
    beacon_xy: NDArray[np.float64],
    poses: NDArray[np.float64],
    alpha: float,
    scope: float,
    width: int,
    ideal: NDArray[np.float64],
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
    constant: float,
    tangents: NDArray[np.float64],
    counts: NDArray[np.intp],
    out: NDArray[np.float64],
    fragile: NDArray[np.bool_],
) -> None:
    n_beacons = beacon_xy.shape[0]
    half = alpha / 2.0
    two_pi = 2.0 * math.pi
    cull = half + _CONE_MARGIN < 0.5 * math.pi - 1e-3  # the cone test needs a cone under 180 degrees
    tan_cone = math.tan(half + _CONE_MARGIN) if cull else 0.0
    tan_half = math.tan(half) if cull else 0.0
    cell_scale = (counts.shape[0] - 1) / (2.0 * tan_half) if cull else 0.0
    scope2 = scope * scope
    reach2 = scope2 * (1.0 + 1e-9)
    n_poses = poses.shape[0]
    cos_t, sin_t = np.empty(n_poses), np.empty(n_poses)
    for i in range(n_poses):
        cos_t[i], sin_t[i] = math.cos(poses[i, 2]), math.sin(poses[i, 2])
    kept = _maybe_seen(beacon_xy, poses, cos_t, sin_t, scope, half)
    px = np.full(n_beacons, -1, dtype=np.intp)
    r = np.empty(n_beacons)
    seen = np.empty(n_beacons, dtype=np.intp)  # the pose's beacons in view, ascending
    for i in range(n_poses):
        x, y, theta = poses[i, 0], poses[i, 1], poses[i, 2]
        c, s = cos_t[i], sin_t[i]
        weak = False
        count = 0
        for b in kept:
            px[b] = -1
            dx = beacon_xy[b, 0] - x
            dy = beacon_xy[b, 1] - y
            if not dx * dx + dy * dy <= reach2:  # also a NaN position: unseen, as in ideal_pixel
                continue
            if cull:
                ahead = dx * c + dy * s
                if not (ahead > 0.0 and abs(dy * c - dx * s) <= tan_cone * ahead):  # a NaN heading too
                    continue
            r2 = dx * dx + dy * dy
            if abs(r2 - scope2) <= 4.0 * _FRAGILE * scope2 or r2 < _TINY_R2:
                rb = math.hypot(dx, dy)  # near the edge of the scope: ideal_pixel's test itself
                if abs(rb - scope) <= _FRAGILE * scope:
                    weak = True
                if not (0.0 < rb < scope):
                    continue
            elif r2 > scope2:
                continue
            pixel = -1
            if cull:  # the pixel from the tangent of the bearing, unless it sits on a boundary
                t = (dy * c - dx * s) / ahead  # tan(beta - theta): ahead > 0 in the cone
                if abs(abs(t) - tan_half) > _ANGLE_GUARD:
                    if abs(t) > tan_half:
                        continue
                    # tangents decrease: lo counts those >= t, from the count at the cell's upper edge
                    cell = min(int((t + tan_half) * cell_scale), counts.shape[0] - 2)
                    lo = counts[cell + 1]
                    while lo < tangents.shape[0] and tangents[lo] >= t:
                        lo += 1
                    if (lo == 0 or tangents[lo - 1] - t > _ANGLE_GUARD) and (
                        lo == tangents.shape[0] or t - tangents[lo] > _ANGLE_GUARD
                    ):
                        pixel = lo
            if pixel < 0:  # eq. 5 as ideal_pixel computes it
                v = math.atan2(dy, dx) - theta
                w = math.pi - v
                if not 0.0 <= w < two_pi:  # fmod of w in [0, 2 pi) is w itself
                    w %= two_pi
                delta = math.pi - w  # geometry.wrap_angle(beta - theta), the same operations
                if not abs(delta) <= half:
                    continue
                pixel = min(max(math.floor(width * (half - delta) / alpha + _EPS), 0), width - 1)
            px[b] = pixel
            r[b] = r2
            seen[count] = b
            count += 1
        for a in range(
            count if count > 1 else 0
        ):  # occlusion: the nearer of a shared pixel wins (ties: lower b)
            b = seen[a]
            for q in range(count):
                k = seen[q]
                if k != b and px[k] == px[b]:
                    if abs(r[k] - r[b]) <= 4.0 * _FRAGILE * r[b]:  # squared ranges
                        weak = True
                    if r[k] < r[b] or (r[k] == r[b] and k < b):
                        px[b] = -2  # hidden; -1 once every clash of this pose is settled
                        break
        total = (
            0.0  # the ideal terms, of the beacons in view only (the others' are 0.0), in the scorer's order
        )
        for a in range(count):
            b = seen[a]
            if px[b] == -2:
                px[b] = -1
            else:
                total += ideal[b, px[b] + 1]
        fragile[i] = weak
        out[i] = _score_received(px, total + constant, real, starts, members)


@functools.lru_cache(maxsize=8)
def _boundary_tangents(alpha: float, width: int) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The pixel boundaries as tangents, and a table to find a tangent's place among them.

    ``tangents (W - 1,)``: ``tan(alpha/2 - (k - EPS) alpha / W)`` for ``k = 1 .. W - 1``, decreasing: a
    bearing ``delta`` (from the heading, within the view) falls in pixel ``p`` (eq. 5,
    ``floor(W (alpha/2 - delta) / alpha + EPS)``) when ``p`` of them are ``>= tan(delta)``.
    ``counts (M + 1,)``: how many are ``>=`` each of ``M + 1`` tangents evenly spaced over
    ``[-tan(alpha/2), tan(alpha/2)]``, ``M = 4 W`` cells, so that a cell holds at most one boundary
    (for a view under 180 degrees: the boundaries are at least ``alpha / W`` apart in tangent).
    """
    half = alpha / 2.0
    k = np.arange(1, width, dtype=np.float64)
    tangents: NDArray[np.float64] = np.tan(half - (k - _EPS) * alpha / width)
    if not half < 0.5 * math.pi:
        return tangents, np.zeros(2, dtype=np.intp)
    edges = np.linspace(-math.tan(half), math.tan(half), 4 * width + 1)
    counts = (tangents[None, :] >= edges[:, None]).sum(axis=1).astype(np.intp)
    tangents.flags.writeable = False
    counts.flags.writeable = False
    return tangents, counts


def score_pixels(
    pixels: NDArray[np.intp],
    ideal: NDArray[np.float64],
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
    constant: float,
) -> NDArray[np.float64]:
    """``log p(image | pose)`` ``(P,)`` of beacon-major ``pixels : (B, P)`` (-1 unseen), from the tables
    ``ideal : (B, W + 1)``, ``real : (J, W + 1)``, ``starts (J + 1,)`` and ``members`` (the map beacons of
    received beacon ``j``'s colour are ``members[starts[j]:starts[j + 1]]``) and ``constant``
    (:class:`~vizloc_msgs_py.sensor.scorer.BeaconTables`)."""
    out = np.empty(pixels.shape[1])
    _score_pixels(pixels, ideal, real, starts, members, constant, out)
    return out


def score_views(
    offsets: NDArray[np.intp],
    poses: NDArray[np.intp],
    pixels: NDArray[np.intp],
    first: int,
    count: int,
    ideal: NDArray[np.float64],
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
    constant: float,
) -> NDArray[np.float64]:
    """``log p`` ``(count,)`` of poses ``first .. first + count`` kept as the poses that see each beacon
    (beacon ``b``'s are ``poses[offsets[b]:offsets[b + 1]]``, ascending, with its ``pixels`` in the same
    entries), scored as :func:`score_pixels` scores their beacon-major pixels, bit for bit."""
    out = np.empty(count)
    _score_views(offsets, poses, pixels, first, ideal, real, starts, members, constant, out)
    return out


def score_poses(
    beacon_xy: NDArray[np.float64],
    poses: NDArray[np.float64],
    alpha: float,
    scope: float,
    width: int,
    ideal: NDArray[np.float64],
    real: NDArray[np.float64],
    starts: NDArray[np.intp],
    members: NDArray[np.intp],
    constant: float,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``(log p (P,), fragile (P,) bool)`` of ``poses : (P, 3)``: eq. 5 with occlusion for the beacons
    ``beacon_xy : (B, 2)`` (camera ``alpha``, ``scope`` = L, ``width``), scored as :func:`score_pixels`
    scores; a pose flagged ``fragile`` is to be scored the numpy way (see the module docstring)."""
    out = np.empty(poses.shape[0])
    fragile = np.empty(poses.shape[0], dtype=np.bool_)
    tangents, counts = _boundary_tangents(alpha, width)
    _score_poses(
        beacon_xy,
        poses,
        alpha,
        scope,
        width,
        ideal,
        real,
        starts,
        members,
        constant,
        tangents,
        counts,
        out,
        fragile,
    )
    return out, fragile
