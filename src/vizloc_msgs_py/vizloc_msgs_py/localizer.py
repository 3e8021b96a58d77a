"""What both localizers offer to the shared node and offline drivers (no ROS here)."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from vizloc_msgs_py.geometry import PoseEstimate

__all__ = ["Localizer"]


class Localizer(Protocol):
    """A localization core: the grid Bayes filter and CONDENSATION both implement it."""

    def reset(self) -> None:
        """Forget everything: position unknown (uniform belief)."""

    def initialize(self, pose: np.ndarray, cov: np.ndarray) -> None:
        """Concentrate the belief around ``pose (3,)`` with covariance ``cov (3, 3)``."""

    def step(self, increment: np.ndarray, image: np.ndarray) -> None:
        """Apply the robot-frame motion ``increment (3,)`` since the last image, then observe ``image (W,)``."""

    def estimate(self) -> PoseEstimate:
        """The current pose estimate and its covariance."""

    def particles(self, max_count: int) -> np.ndarray:
        """At most ``max_count`` representative poses ``(K, 3)`` (samples, or the most probable cells)."""

    def metrics(self) -> dict[str, float]:
        """Per-step figures worth recording (may be empty)."""
