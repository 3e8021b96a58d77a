"""One received image scored against the ideal images of many poses, its tables built once.

:func:`image_scorer` turns a :class:`~vizloc_msgs_py.sensor.model.SensorModel`, the map's beacon
colours and one received image into a function of the beacon-major pixels ``(B, P)`` (what
:func:`vizloc_msgs_py.camera.ideal_pixels_by_beacon` returns) that gives the unclamped
``log p(image | pose)`` of every pose, ``(P,) float64``. A particle filter scores its samples and
its sensor-resetting candidates for the same image, so what depends on the image alone is computed
once; the choice between the forms is made here, as in :mod:`vizloc_msgs_py.sensor.model`:

- ``eq4``: :meth:`SensorModel.log_likelihoods` itself (no tables to share);
- ``beacons``: the per-beacon likelihood of :mod:`vizloc_msgs_py.sensor.beacons` from two kinds of
  table over the pixels of an ideal beacon (row entry 0: unseen, entry ``1 + p``: pixel ``p``), so
  that scoring a pose is a few gathers: the ideal beacons' terms ``(B, W + 1)`` (against the
  nearest received beacon of their colour, ``log p_miss`` without one, 0 unseen) summed over the
  beacons, and for each received beacon ``j`` the best term over the map beacons of its colour,
  ``(W + 1,)`` less ``log p_false`` (0 unseen), plus ``log p_false``. Equal to
  :func:`~vizloc_msgs_py.sensor.beacons.log_likelihoods_to_image` up to float32 rounding (that one
  sums in float32, this in float64). The terms are gathered one map beacon at a time, and only for
  the beacons some pose sees (an unseen beacon's terms are 0, the smallest received-beacon term): a
  tracking filter's samples see a few of the map's beacons, and no ``(B, P)`` temporaries are made.

:meth:`Scorer.poses` scores poses themselves (the camera model, then the scorer), and
:meth:`Scorer.views` a range of poses kept as :class:`Views` (:func:`views`: for each beacon, the poses
that see it; for a particle filter's candidate pool, whose pixels are kept). For the per-beacon
form, the first two and the scorer of pixels run the compiled loops of :mod:`vizloc_msgs_py.sensor.compiled`
when numba is there (:mod:`vizloc_msgs_py.jit`): the same numbers bit for bit, without numpy's
fixed cost per call. Measured here on the robocup map (``timeit`` minima, compiled against numpy):
poses around one pose 0.08-0.09 against 0.31-0.53 ms at 500 (three runs), 5.1 against 6.7 ms at
50,000; poses spread over the field 0.47 against 1.36 ms at 2,000, 12.7 against 25.9 ms at 50,000;
the pixels of 2,000 spread poses 0.024 against 0.115 ms (one run each).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import UNSEEN, Camera, ideal_pixels_by_beacon
from vizloc_msgs_py.sensor import compiled
from vizloc_msgs_py.sensor.eq4 import image_beacons
from vizloc_msgs_py.sensor.model import SensorModel

__all__ = ["BeaconTables", "Scorer", "Views", "beacon_tables", "image_scorer", "views"]

#: ``pixels (B, P) int (-1 = unseen) -> log p (P,) float64``.
PixelScorer = Callable[[NDArray[np.intp]], NDArray[np.float64]]


@dataclass(frozen=True)
class BeaconTables:
    """The per-beacon model's tables for one received image (see the module docstring).

    ideal : (B, W + 1), the ideal beacons' terms; real : (J, W + 1), the received beacons' terms less
    ``log p_false``; the map beacons of received beacon ``j``'s colour are
    ``members[starts[j]:starts[j + 1]]`` (ascending); constant : ``J log p_false``.
    """

    ideal: NDArray[np.float64]
    real: NDArray[np.float64]
    starts: NDArray[np.intp]
    members: NDArray[np.intp]
    constant: float


@dataclass(frozen=True)
class Views:
    """Beacon-major pixels ``(B, P)`` beacon by beacon, of the poses that see it only: beacon ``b`` is in
    view of poses ``poses[offsets[b]:offsets[b + 1]]``, ascending, at the ``pixels`` of the same entries.

    offsets : (B + 1,); poses, pixels : (E,), one entry per beacon in view of a pose; size : P.
    """

    offsets: NDArray[np.intp]
    poses: NDArray[np.intp]
    pixels: NDArray[np.intp]
    size: int


def views(pixels: NDArray[np.intp]) -> Views:
    """The :class:`Views` of beacon-major ``pixels : (B, P)`` (-1 unseen)."""
    pixels = np.asarray(pixels)
    beacons, poses = np.nonzero(pixels >= 0)  # beacon-major (C order), poses ascending
    offsets = np.searchsorted(beacons, np.arange(pixels.shape[0] + 1)).astype(np.intp)
    return Views(offsets, poses.astype(np.intp), pixels[beacons, poses].astype(np.intp), pixels.shape[1])


@dataclass(frozen=True)
class Scorer:
    """The unclamped ``log p(image | pose)`` of one received image, for pixels or for poses.

    score : the numpy scorer of beacon-major pixels; tables : the per-beacon form's tables (None for
    ``eq4``), which the compiled loop of :meth:`poses` reads.
    """

    score: PixelScorer
    tables: BeaconTables | None = None

    def __call__(self, pixels: NDArray[np.intp]) -> NDArray[np.float64]:
        """``log p`` ``(P,)`` of beacon-major ``pixels : (B, P)`` (-1 unseen)."""
        tables = self.tables
        if tables is None or not jit.AVAILABLE:
            return self.score(pixels)
        return compiled.score_pixels(
            pixels, tables.ideal, tables.real, tables.starts, tables.members, tables.constant
        )

    @property
    def compiled(self) -> bool:
        """Whether the compiled loops score (the per-beacon form, numba there): :meth:`views` needs them."""
        return self.tables is not None and jit.AVAILABLE

    def views(self, kept: Views, first: int, count: int) -> NDArray[np.float64]:
        """``log p`` ``(count,)`` of the poses ``first .. first + count`` of ``kept``: equal to scoring
        their beacon-major pixels. Only where :attr:`compiled` (the caller scores the pixels otherwise)."""
        tables = self.tables
        if tables is None or not jit.AVAILABLE:
            raise RuntimeError("Scorer.views needs the per-beacon form and numba (see Scorer.compiled)")
        if not 0 <= first <= first + count <= kept.size:
            raise ValueError(f"poses {first} .. {first + count} are not all among the {kept.size} kept")
        return compiled.score_views(
            kept.offsets,
            kept.poses,
            kept.pixels,
            first,
            count,
            tables.ideal,
            tables.real,
            tables.starts,
            tables.members,
            tables.constant,
        )

    def poses(
        self, beacon_xy: NDArray[np.float64], poses: NDArray[np.float64], camera: Camera
    ) -> NDArray[np.float64]:
        """``log p`` ``(P,)`` of ``poses : (P, 3)`` for the beacons ``beacon_xy : (B, 2) float64``:
        equal to scoring :func:`~vizloc_msgs_py.camera.ideal_pixels_by_beacon`'s pixels (compiled for the
        per-beacon form where numba is there)."""
        tables = self.tables
        if tables is None or not jit.AVAILABLE:
            return self.score(ideal_pixels_by_beacon(beacon_xy, poses, camera, dtype=np.intp))
        log_p, fragile = compiled.score_poses(
            beacon_xy,
            poses,
            camera.alpha,
            camera.L,
            camera.width,
            tables.ideal,
            tables.real,
            tables.starts,
            tables.members,
            tables.constant,
        )
        if fragile.any():  # a range at L or a tie to 1e-12: the numpy camera model decides
            rows = np.flatnonzero(fragile)
            log_p[rows] = self.score(ideal_pixels_by_beacon(beacon_xy, poses[rows], camera, dtype=np.intp))
        return log_p


def image_scorer(
    model: SensorModel, beacon_colour_ids: NDArray[np.uint8], image: NDArray[np.uint8], width: int
) -> Scorer:
    """The scorer of ``image : (W,) uint8`` under ``model`` for a map whose beacons have
    ``beacon_colour_ids : (B,)`` (see the module docstring)."""
    if model.model != "beacons":

        def eq4(pixels: NDArray[np.intp]) -> NDArray[np.float64]:
            log_p: NDArray[np.float64] = model.log_likelihoods(pixels.T, beacon_colour_ids, image, width)
            return log_p

        return Scorer(eq4)
    tables = beacon_tables(model, np.asarray(beacon_colour_ids, dtype=np.uint8), image, width)
    return Scorer(_beacon_scorer(tables), tables)


def beacon_tables(
    model: SensorModel, colours: NDArray[np.uint8], image: NDArray[np.uint8], width: int
) -> BeaconTables:
    """The tables of ``image : (W,) uint8`` under the per-beacon ``model`` for a map whose beacons have
    the colour ids ``colours : (B,)``."""
    if image.shape != (width,):
        raise ValueError(f"real image must have shape ({width},), got {image.shape}")
    real_px, real_col = image_beacons(image)
    n_beacons = colours.shape[0]
    four_s2 = 4.0 * model.sigma**2
    p_miss, p_false = model.p_miss, model.p_false
    distance = np.abs(np.arange(width, dtype=np.float64)[None, :] - real_px[:, None])  # (J, W)
    # Ideal beacons: the term against the nearest received beacon of the same colour.
    same = colours[:, None] == real_col[None, :]  # (B, J)
    nearest = np.where(same[:, :, None], distance[None, :, :], np.inf).min(axis=1, initial=np.inf)
    ideal = np.zeros((n_beacons, width + 1))
    ideal[:, 1:] = np.log((1.0 - p_miss) * np.exp(-np.square(nearest) / four_s2) + p_miss)
    # Received beacons: the term of each one if a map beacon of its colour were at each pixel.
    real = np.zeros((real_px.shape[0], width + 1))
    real[:, 1:] = np.log((1.0 - p_false) * np.exp(-np.square(distance) / four_s2) + p_false) - math.log(
        p_false
    )
    rows, members = np.nonzero(same.T)  # row-major: each received beacon's map beacons, ascending
    starts = np.searchsorted(rows, np.arange(real_px.shape[0] + 1)).astype(np.intp)
    return BeaconTables(ideal, real, starts, members.astype(np.intp), real_px.shape[0] * math.log(p_false))


def _beacon_scorer(tables: BeaconTables) -> PixelScorer:
    ideal, real, constant = tables.ideal, tables.real, tables.constant
    members = [
        tables.members[a:b].tolist() for a, b in zip(tables.starts[:-1], tables.starts[1:], strict=True)
    ]

    def score(pixels: NDArray[np.intp]) -> NDArray[np.float64]:
        # One beacon at a time, and only those some pose sees: an unseen beacon's terms are 0 (its
        # ideal term, and the smallest of the received beacons' terms, which are >= 0).
        out = np.zeros(pixels.shape[1])
        shifted: dict[int, NDArray[np.intp]] = {}  # entry 0 for unseen
        for b in np.flatnonzero(pixels.max(axis=1, initial=UNSEEN) != UNSEEN).tolist():
            shifted[b] = pixels[b] + 1
            out += np.take(ideal[b], shifted[b])
        out += constant
        for row, m in zip(real, members, strict=True):
            best: NDArray[np.float64] | None = None
            for b in m:
                if b in shifted:
                    term = np.take(row, shifted[b])
                    best = term if best is None else np.maximum(best, term, out=best)
            if best is not None:
                out += best
        return out

    return score
