"""The pose estimate of a weighted sample set (numpy only).

:func:`weighted_pose_stats`: the weighted mean pose (circular in the heading) and its covariance;
:func:`circular_mean`: the weighted circular mean of angles.
"""

from __future__ import annotations

import math

import numpy as np

from vizloc_msgs_py.geometry import wrap_angle, wrap_near

__all__ = ["circular_mean", "weighted_pose_stats"]


def circular_mean(theta: np.ndarray, weights: np.ndarray | None = None) -> float:
    """Weighted circular mean of angles ``theta : (N,)``, in ``(-pi, pi]``."""
    w = np.ones_like(theta) if weights is None else weights
    return float(wrap_angle(math.atan2(float(np.dot(w, np.sin(theta))), float(np.dot(w, np.cos(theta))))))


def weighted_pose_stats(samples: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Weighted mean pose ``(3,)`` (circular in theta) and ``(3, 3)`` covariance.

    samples : (N, 3); weights : (N,), any positive scale. Heading deviations from the
    circular mean are wrapped into ``(-pi, pi]`` before they enter the covariance. The
    mean heading's sines and cosines are taken in float32 (summed in float64): ~1e-7 rad.
    """
    samples = np.ascontiguousarray(samples, dtype=np.float64)
    w = weights / weights.sum()
    theta32 = samples[:, 2].astype(np.float32)
    heading = math.atan2(float(w @ np.sin(theta32)), float(w @ np.cos(theta32)))
    mean = w @ samples  # one BLAS pass (strided column dots are slow)
    mean[2] = wrap_angle(heading)
    dev = samples - mean
    dev[:, 2] = wrap_near(dev[:, 2])
    weighted = dev * w[:, None]
    cov = weighted.T @ dev
    return mean, 0.5 * (cov + cov.T)
