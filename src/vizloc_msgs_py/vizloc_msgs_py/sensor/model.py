"""The sensor model ``p(image | pose)``: one value, handed to both localizers.

A :class:`SensorModel` is a frozen parameter block (``sensor.*`` in both filters'
parameter files) that scores received images against ideal images. Two forms:

- ``eq4``, the paper's: ``p = exp(-d^2 / scale)`` with ``d`` the image distance of eq. 4
  (:mod:`vizloc_msgs_py.sensor.eq4`), less ``d_tolerance`` pixels, a beacon without
  counterpart at ``penalty`` pixels. The paper's Bayes filter has ``scale = 1``
  (``e^{-d^2}``, section 2.1), its Monte Carlo filter ``scale = 256`` (``e^{-d^2/256}``,
  section 2.2);
- ``beacons``, the per-beacon likelihood of :mod:`vizloc_msgs_py.sensor.beacons`
  (``sigma``, ``p_miss``, ``p_false``).

Both are clamped to ``[p_min, p_max]`` (the paper: ``[0.000001, 0.999999]`` for the grid,
``[0.30, 0.95]`` for the samples). The filters call :meth:`SensorModel.log_likelihoods`
(poses in the pixel representation) or :meth:`SensorModel.grid_log_likelihoods` (a
:class:`~vizloc_msgs_py.sensor.grid_cache.GridCache`), then :meth:`SensorModel.clamp`; the
choice between the forms is made here, never in a filter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.params import check_ranges, param
from vizloc_msgs_py.sensor.beacons import BeaconLikelihood, log_likelihoods_to_image
from vizloc_msgs_py.sensor.eq4 import DEFAULT_PENALTY, distances_to_image
from vizloc_msgs_py.sensor.grid_cache import GridCache

__all__ = ["MODELS", "SensorModel"]

#: The forms of :attr:`SensorModel.model`.
MODELS = ("eq4", "beacons")


@dataclass(frozen=True)
class SensorModel:
    """``p(image | pose)`` for both localizers (see the module docstring)."""

    model: str = param(
        "eq4",
        "Sensor model: eq4 (the paper: p = exp(-d^2 / scale), d the eq. 4 image distance) or beacons "
        "(the per-beacon likelihood, sensor.sigma, sensor.p_miss, sensor.p_false).",
    )
    scale: float = param(
        1.0,
        "eq4: p = exp(-d^2 / scale), pixels^2 (the paper: 1 for the grid, 256 for the samples).",
        1e-6,
        1e12,
    )
    penalty: float = param(
        DEFAULT_PENALTY, "eq4: distance of a beacon with no counterpart, pixels.", 0.0, 1e4
    )
    d_tolerance: float = param(
        0.0,
        "eq4: pixels taken off d first, d -> max(d - d_tolerance, 0) (0 = the paper).",
        0.0,
        80.0,
    )
    sigma: float = param(
        1.0, "beacons: deviation of a beacon's pixel (camera, pose error), pixels.", 1e-3, 1e3
    )
    p_miss: float = param(0.01, "beacons: probability that a beacon in view is not in the image.", 1e-12, 0.5)
    p_false: float = param(
        0.002, "beacons: probability of a received beacon the ideal image lacks.", 1e-12, 0.5
    )
    p_min: float = param(1e-6, "Lowest p(image | pose) of one image (the clamp's floor).", 0.0, 1.0)
    p_max: float = param(0.999999, "Highest p(image | pose) of one image (the clamp's ceiling).", 0.0, 1.0)

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ParameterError(f"model: must be one of {', '.join(MODELS)}, got {self.model!r}")
        check_ranges(self)
        if self.p_min > self.p_max:
            raise ParameterError(f"p_min: must not exceed p_max ({self.p_max:g}), got {self.p_min:g}")

    @property
    def beacons(self) -> BeaconLikelihood:
        """The per-beacon likelihood of ``sigma``, ``p_miss``, ``p_false``."""
        return BeaconLikelihood(self.sigma, self.p_miss, self.p_false)

    @property
    def log_p_min(self) -> float:
        """``log p_min`` (``-inf`` for 0)."""
        return math.log(self.p_min) if self.p_min > 0.0 else -math.inf

    @property
    def log_p_max(self) -> float:
        """``log p_max`` (``-inf`` for 0)."""
        return math.log(self.p_max) if self.p_max > 0.0 else -math.inf

    def log_likelihoods(
        self, pixels: np.ndarray, beacon_colour_ids: np.ndarray, image: np.ndarray, width: int
    ) -> np.ndarray:
        """Unclamped ``log p(image | pose)`` of many poses, ``(P,) float64``.

        pixels : (P, B) int, the ideal images in pixel representation (-1 = unseen)
        beacon_colour_ids : (B,) uint8; image : (W,) uint8
        """
        if self.model == "beacons":
            log_p = log_likelihoods_to_image(pixels, beacon_colour_ids, image, self.beacons, width=width)
            return log_p.astype(np.float64)
        d = distances_to_image(pixels, beacon_colour_ids, image, self.penalty, width=width).astype(np.float64)
        if self.d_tolerance > 0.0:
            np.maximum(d - self.d_tolerance, 0.0, out=d)
        d *= d
        d *= -1.0 / self.scale
        return d

    def grid_log_likelihoods(
        self, cache: GridCache, image: np.ndarray, out: np.ndarray | None = None
    ) -> np.ndarray:
        """Unclamped ``log p(image | cell)`` of every cell of ``cache``, ``(N,) float32`` (into ``out``).

        The cache must have been built with this model's ``penalty``.
        """
        if self.model == "beacons":
            return cache.log_likelihood(image, self.beacons, out=out)
        d = cache.distance(image, out=out)
        if self.d_tolerance > 0.0:
            np.subtract(d, np.float32(self.d_tolerance), out=d)
            np.maximum(d, np.float32(0.0), out=d)
        np.multiply(d, d, out=d)
        d *= np.float32(-1.0 / self.scale)
        return d

    def clamp(self, log_p: np.ndarray) -> np.ndarray:
        """``log_p`` clamped in place to ``[log p_min, log p_max]``; returns it."""
        lo, hi = self.log_p_min, self.log_p_max
        if log_p.dtype == np.float32:
            return np.clip(log_p, np.float32(max(lo, -3.0e38)), np.float32(max(hi, -3.0e38)), out=log_p)
        return np.clip(log_p, lo, hi, out=log_p)
