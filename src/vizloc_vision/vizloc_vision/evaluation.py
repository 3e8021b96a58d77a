"""The detector against ground truth: bearing error, recall and false beacons (no ROS).

For an image taken at a known pose, the beacons *in view* are those whose axis lies within the
camera's horizontal field of view less the cylinder's half width (the whole cylinder across is in
the image), at least ``min_height_px`` tall in the image, and not hidden for more than a quarter
of their width by a nearer beacon. A detection (a blob that passed the model check, in the row or
not) matches the nearest in-view beacon of its colour within ``match_deg`` of its bearing; its
bearing error is the difference with the true bearing from the robot's origin. A detection that
matches no beacon of its colour in front of the camera (in view or not) is a false beacon.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vizloc_msgs_py.map_model import FieldMap
from vizloc_vision.beacon_model import Detection
from vizloc_vision.camera_info import Intrinsics
from vizloc_vision.detector import row_alpha
from vizloc_vision.params import Mount

__all__ = ["DetectionScore", "beacons_in_view", "score_detections"]


@dataclass
class DetectionScore:
    """Counts over images: beacons in view, of them found, false beacons, bearing errors (degrees)."""

    images: int = 0
    in_view: int = 0
    found: int = 0
    false: int = 0
    errors_deg: list[float] = field(default_factory=list)

    def add(self, other: DetectionScore) -> None:
        """Add the counts of ``other`` to these."""
        self.images += other.images
        self.in_view += other.in_view
        self.found += other.found
        self.false += other.false
        self.errors_deg.extend(other.errors_deg)

    @property
    def median_error_deg(self) -> float:
        """The median |bearing error| of the beacons found, degrees (NaN for none)."""
        errors = np.abs(np.asarray(self.errors_deg))
        return float(np.median(errors)) if errors.size else math.nan

    @property
    def p95_error_deg(self) -> float:
        """The 95th percentile of the |bearing error|, degrees (NaN for none)."""
        errors = np.abs(np.asarray(self.errors_deg))
        return float(np.percentile(errors, 95)) if errors.size else math.nan

    @property
    def recall(self) -> float:
        """The fraction of the beacons in view that were found (NaN for none in view)."""
        return self.found / self.in_view if self.in_view else math.nan

    @property
    def false_per_100(self) -> float:
        """False beacons per 100 images."""
        return 100.0 * self.false / max(self.images, 1)

    def line(self) -> str:
        """One line: median |bearing error|, recall, false beacons per 100 images."""
        return (
            f"{self.images} images: {self.in_view} beacons in view, recall {self.recall:.4f}, median |bearing "
            f"error| {self.median_error_deg:.3f} deg (p95 {self.p95_error_deg:.3f}), {self.false} false beacons "
            f"({self.false_per_100:.2f} per 100 images)"
        )


def beacons_in_view(
    field_map: FieldMap, pose: np.ndarray, intrinsics: Intrinsics, mount: Mount, min_height_px: float = 6.0
) -> list[tuple[int, float, float]]:
    """``(beacon index, bearing from the robot's origin (rad), range (m))`` of the beacons in view."""
    x, y, theta = (float(v) for v in pose)
    c, s = math.cos(theta), math.sin(theta)
    cx, cy = x + c * mount.forward - s * mount.left, y + s * mount.forward + c * mount.left
    half_fov = 0.5 * row_alpha(intrinsics, mount)
    fy = float(intrinsics.K[1, 1])
    spans = []
    for b in field_map.beacons:
        dx, dy = b.x - cx, b.y - cy
        d = math.hypot(dx, dy)
        spans.append(
            (
                math.remainder(math.atan2(dy, dx) - theta - mount.yaw, 2 * math.pi),
                math.asin(min(1.0, b.radius / max(d, 1e-9))),
                d,
            )
        )
    out = []
    for i, b in enumerate(field_map.beacons):
        bearing, half, d = spans[i]
        if abs(bearing) + half > half_fov or d <= b.radius:
            continue
        depth = d * math.cos(bearing) - b.radius
        top = math.atan2(b.height - mount.height, depth) - mount.pitch  # elevation of the top, bottom
        bottom = math.atan2(-mount.height, depth) - mount.pitch
        if fy * (math.tan(top) - math.tan(bottom)) < min_height_px:
            continue
        hidden = 0.0
        for j, (bj, hj, dj) in enumerate(spans):
            if j != i and dj < d:
                overlap = min(bearing + half, bj + hj) - max(bearing - half, bj - hj)
                hidden = max(hidden, overlap)
        if hidden > 0.5 * half:
            continue
        dxr, dyr = b.x - x, b.y - y
        out.append((i, math.remainder(math.atan2(dyr, dxr) - theta, 2 * math.pi), math.hypot(dxr, dyr)))
    return out


def score_detections(
    detections: list[Detection],
    field_map: FieldMap,
    pose: np.ndarray,
    intrinsics: Intrinsics,
    mount: Mount,
    *,
    min_height_px: float = 6.0,
    match_deg: float = 3.0,
) -> DetectionScore:
    """Score one image's detections against the beacons in view from the true ``pose (3,)``."""
    score = DetectionScore(images=1)
    visible = beacons_in_view(field_map, pose, intrinsics, mount, min_height_px)
    score.in_view = len(visible)
    beacons = [d for d in detections if d.is_beacon]
    used: set[int] = set()
    limit = math.radians(match_deg)
    for index, bearing, _ in visible:
        colour = field_map.beacons[index].colour.id
        best, best_error = -1, limit
        for k, d in enumerate(beacons):
            error = abs(math.remainder(d.bearing - bearing, 2 * math.pi))
            if k not in used and d.colour_id == colour and error < best_error:
                best, best_error = k, error
        if best >= 0:
            used.add(best)
            score.found += 1
            score.errors_deg.append(
                math.degrees(math.remainder(beacons[best].bearing - bearing, 2 * math.pi))
            )
    x, y, theta = (float(v) for v in pose)
    for k, d in enumerate(beacons):
        if k in used:
            continue
        near = any(
            b.colour.id == d.colour_id
            and abs(math.remainder(math.atan2(b.y - y, b.x - x) - theta - d.bearing, 2 * math.pi)) < limit
            for b in field_map.beacons
        )
        score.false += 0 if near else 1
    return score
