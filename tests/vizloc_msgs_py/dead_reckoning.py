"""A trivial localizer for testing the shared drivers: it integrates the increments it is given."""

from __future__ import annotations

import dataclasses

import numpy as np

from vizloc_msgs_py.geometry import PoseEstimate, compose
from vizloc_msgs_py.params import check_ranges, param


@dataclasses.dataclass(frozen=True)
class DeadReckoningParams:
    start_x: float = param(0.0, "Start x, metres.", -100.0, 100.0)

    def __post_init__(self) -> None:
        check_ranges(self)


class DeadReckoning:
    def __init__(self, field, camera, params: DeadReckoningParams) -> None:
        self.start = np.array([params.start_x, 0.0, 0.0])
        self.reset()

    def reset(self) -> None:
        self.pose = self.start.copy()
        self.images: list[np.ndarray] = []

    def initialize(self, pose, cov) -> None:
        self.pose = np.asarray(pose, dtype=float).copy()

    def step(self, increment, image) -> None:
        self.pose = compose(self.pose, increment)
        self.images.append(np.asarray(image).copy())

    def estimate(self) -> PoseEstimate:
        return PoseEstimate(self.pose.copy(), np.eye(3) * 0.01)

    def particles(self, max_count: int) -> np.ndarray:
        return np.repeat(self.pose[None, :], min(max_count, 3), axis=0)

    def metrics(self) -> dict[str, float]:
        return {"images": float(len(self.images))}
