"""Recovery of a lost or kidnapped robot: augmented MCL and sensor resetting (beyond the paper).

The paper's CONDENSATION (section 2.2) never adds a sample that its resampling did not
draw from the last set: once every sample is far from the robot (a kidnap, or a
convergence on the wrong mode) the filter cannot find the robot again. Two remedies, both
switched off in the ``PAPER`` preset:

- **Augmented MCL** (Thrun, Burgard and Fox, *Probabilistic Robotics*, table 8.3). The mean
  observation likelihood ``w_avg = sum_i omega_i p(v | phi_i)`` under the prior weights is
  followed by two exponential averages, a slow one ``w_slow`` (rate ``alpha_slow``) and a
  fast one ``w_fast`` (rate ``alpha_fast > alpha_slow``; :func:`update_averages`). When the
  images suddenly fit the samples worse than they used to, ``w_fast`` drops below
  ``w_slow``, and each new sample is drawn at random instead of from the set with
  probability ``max(0, 1 - w_fast / w_slow)``, here capped at ``injection_max``
  (:func:`injection_probability`); the number of such samples in a set of ``n`` is
  binomial (:func:`injection_count`).
- **Sensor resetting** (after Lenser and Veloso 2000, who draw the new samples from the
  sensor reading itself): instead of uniformly over the field, the injected samples are
  drawn from a larger number of uniform candidates, each in proportion to its clamped
  likelihood for the current image (:func:`sensor_resetting`): an approximate draw from the
  poses that explain the image, so most of them land where it could have been taken.

Poses are ``(x, y, theta)`` rows, ``(N, 3) float64``; randomness comes only from the
``rng`` passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vizloc_mcl.resampling import systematic
from vizloc_msgs_py.geometry import wrap_angle

__all__ = [
    "Averages",
    "candidate_count",
    "injection_count",
    "injection_probability",
    "kidnap_probability",
    "mean_likelihood",
    "sensor_resetting",
    "uniform_poses",
    "update_averages",
]


@dataclass(frozen=True)
class Averages:
    """The running averages of the mean observation likelihood (table 8.3's ``w_slow``, ``w_fast``)."""

    #: The slow average (rate ``alpha_slow``).
    w_slow: float
    #: The fast average (rate ``alpha_fast``).
    w_fast: float


def mean_likelihood(weights: NDArray[np.float64], likelihoods: NDArray[np.float64]) -> float:
    """``w_avg = sum_i weights_i * likelihoods_i`` for ``weights, likelihoods : (N,)`` (weights sum to 1)."""
    return float(weights @ likelihoods)


def update_averages(
    averages: Averages | None, w_avg: float, alpha_slow: float, alpha_fast: float
) -> Averages:
    """Both averages moved towards ``w_avg``: ``w += alpha * (w_avg - w)``.

    The first update (``averages`` None) starts both at ``w_avg``.
    """
    if averages is None:
        return Averages(w_slow=w_avg, w_fast=w_avg)
    return Averages(
        w_slow=averages.w_slow + alpha_slow * (w_avg - averages.w_slow),
        w_fast=averages.w_fast + alpha_fast * (w_avg - averages.w_fast),
    )


def injection_probability(averages: Averages | None, injection_max: float) -> float:
    """``min(max(0, 1 - w_fast / w_slow), injection_max)``; 0 before the first update or when ``w_slow <= 0``."""
    if averages is None or averages.w_slow <= 0.0:
        return 0.0
    return min(max(0.0, 1.0 - averages.w_fast / averages.w_slow), injection_max)


def kidnap_probability(w_avg: float, w_uniform: float, prior: float) -> float:
    """Posterior probability that the robot was carried away before the image:
    ``prior * w_uniform / (prior * w_uniform + (1 - prior) * w_avg)``.

    ``w_avg`` is the image's mean likelihood under the predicted set, ``w_uniform`` its mean
    likelihood over uniform poses (the evidence of "anywhere on the field"); 0 when both vanish.
    """
    kidnapped = prior * w_uniform
    total = kidnapped + (1.0 - prior) * w_avg
    return kidnapped / total if total > 0.0 else 0.0


def injection_count(n: int, probability: float, rng: np.random.Generator) -> int:
    """How many of ``n`` new samples are injected: ``Binomial(n, probability)``; 0 (no draw) if it is 0."""
    return int(rng.binomial(n, probability)) if probability > 0.0 else 0


def uniform_poses(n: int, width: float, height: float, rng: np.random.Generator) -> NDArray[np.float64]:
    """``n`` poses ``(n, 3)`` uniform over ``[0, width] x [0, height]`` and headings in ``(-pi, pi]``."""
    u = rng.random((n, 3))
    u[:, 0] *= width
    u[:, 1] *= height
    u[:, 2] = wrap_angle(u[:, 2] * (2.0 * math.pi) - math.pi)
    return u


def candidate_count(n: int, per_sample: int, budget: int) -> int:
    """Uniform candidates for ``n`` injected samples: ``per_sample`` each, at most ``budget`` (but ``>= n``).

    The budget is the size of the set, so an injecting step costs at most one more
    observation update.
    """
    return max(n, min(n * per_sample, budget))


def sensor_resetting(
    candidates: NDArray[np.float64], likelihoods: NDArray[np.float64], n: int, rng: np.random.Generator
) -> NDArray[np.float64]:
    """``n`` poses ``(n, 3)`` drawn from ``candidates : (K, 3)`` in proportion to ``likelihoods : (K,)``.

    The likelihoods are the clamped ``p(v | candidate)`` for the current image (any positive
    scale); the draw is systematic (:func:`vizloc_mcl.resampling.systematic`, one uniform), so a
    candidate with ``n * l_i / sum(l)`` expected copies gets its floor or its ceiling.
    """
    return np.take(candidates, systematic(likelihoods, n, rng), axis=0)
