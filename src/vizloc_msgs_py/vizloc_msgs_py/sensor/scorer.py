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
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py.camera import UNSEEN
from vizloc_msgs_py.sensor.eq4 import image_beacons
from vizloc_msgs_py.sensor.model import SensorModel

__all__ = ["Scorer", "image_scorer"]

#: ``pixels (B, P) int (-1 = unseen) -> log p (P,) float64``.
Scorer = Callable[[NDArray[np.intp]], NDArray[np.float64]]


def image_scorer(
    model: SensorModel, beacon_colour_ids: NDArray[np.uint8], image: NDArray[np.uint8], width: int
) -> Scorer:
    """The scorer of ``image : (W,) uint8`` under ``model`` for a map whose beacons have
    ``beacon_colour_ids : (B,)`` (see the module docstring)."""
    if model.model != "beacons":

        def eq4(pixels: NDArray[np.intp]) -> NDArray[np.float64]:
            log_p: NDArray[np.float64] = model.log_likelihoods(pixels.T, beacon_colour_ids, image, width)
            return log_p

        return eq4
    return _beacon_scorer(model, np.asarray(beacon_colour_ids, dtype=np.uint8), image, width)


def _beacon_scorer(
    model: SensorModel, colours: NDArray[np.uint8], image: NDArray[np.uint8], width: int
) -> Scorer:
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
    members = [np.flatnonzero(colours == c).tolist() for c in real_col]
    constant = real_px.shape[0] * math.log(p_false)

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
