"""Localization error against ground truth (no ROS here).

The paper's measure of success: the estimate is *localized* once it stays within a
position tolerance (default 10 cm) and a heading tolerance (default 10 degrees) of
the truth until the end of the run. ``iterations`` counts images: a filter localized
from its first image on has ``iterations = 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.camera import wrap_angle

__all__ = ["Summary", "iterations_to_localize", "pose_errors", "summarize"]

POSITION_TOLERANCE = 0.10
HEADING_TOLERANCE = math.radians(10.0)


def pose_errors(estimates: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (metres) and absolute heading error (radians), ``(T,)`` each."""
    estimates = np.asarray(estimates, dtype=np.float64).reshape(-1, 3)
    truth = np.asarray(truth, dtype=np.float64).reshape(-1, 3)
    position = np.hypot(estimates[:, 0] - truth[:, 0], estimates[:, 1] - truth[:, 1])
    heading = np.abs(wrap_angle(estimates[:, 2] - truth[:, 2]))
    return position, np.asarray(heading, dtype=np.float64).reshape(-1)


def iterations_to_localize(
    position_error: np.ndarray,
    heading_error: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> int | None:
    """The number of images after which the error stays within both tolerances; None if never."""
    inside = (np.asarray(position_error) <= position_tolerance) & (
        np.asarray(heading_error) <= heading_tolerance
    )
    if inside.size == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return 1 if outside.size == 0 else int(outside[-1]) + 2


@dataclass(frozen=True)
class Summary:
    """One method on one run."""

    iterations: int | None
    final_position: float
    final_heading: float
    mean_position: float
    median_position: float
    max_position: float
    median_ms: float


def summarize(
    estimates: np.ndarray,
    truth: np.ndarray,
    compute_ms: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> Summary:
    """Errors and iterations to localize of one run."""
    position, heading = pose_errors(estimates, truth)
    return Summary(
        iterations=iterations_to_localize(position, heading, position_tolerance, heading_tolerance),
        final_position=float(position[-1]),
        final_heading=float(heading[-1]),
        mean_position=float(position.mean()),
        median_position=float(np.median(position)),
        max_position=float(position.max()),
        median_ms=float(np.median(compute_ms)) if len(compute_ms) else float("nan"),
    )
