"""The beacon detector core (numpy and OpenCV, no ROS): an RGB image and its intrinsics -> beacons
-> the 80-pixel colour-id row of the cone camera (paper eq. 5) that both localizers read.

One image:

1. **illumination**: the gains that bring the carpet to its colour (:mod:`vizloc_vision.illumination`);
2. **colour classes**: each pixel's colour id through the colour model's table (:mod:`vizloc_vision.classify`);
3. **connected components** of each colour present (``cv2.connectedComponentsWithStats``, 8-connected),
   those at least ``min_blob_height`` rows tall, ``min_blob_width`` columns wide and ``min_blob_area``
   pixels large are candidates;
4. **the beacon model check** of each candidate, which also gives its bearing and range
   (:mod:`vizloc_vision.beacon_model`);
5. **the row**: a beacon at range ``r < L`` and bearing ``|b| <= alpha / 2`` takes the pixel
   :func:`vizloc_msgs_py.pinhole.bearing_to_column` gives, the nearer of two on one pixel winning,
   as :func:`vizloc_msgs_py.camera.ideal_image` does. ``alpha`` is the camera's own horizontal
   field of view along the horizon (:meth:`Detector.row_camera`) and ``L`` the detector's: a row
   made so is what the cone model ``Camera(alpha, L)`` predicts at the true pose, so recording
   that camera with the rows (``camera.*`` in a bag's metadata) keeps the localizers consistent.

Images wider than ``max_work_width`` pixels are first averaged down by an integer factor (what
keeps a 640 x 480 frame within its time); bearings then come from the reduced image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.pinhole import bearing_to_column, pixel_bearing
from vizloc_vision.beacon_model import CameraGeometry, Detection, fit_beacon
from vizloc_vision.camera_info import Intrinsics
from vizloc_vision.classify import Classifier
from vizloc_vision.colours import ColourModel, palette_model
from vizloc_vision.illumination import CarpetGains, floor_band
from vizloc_vision.params import DetectorParams, Mount

__all__ = ["DetectionResult", "Detector", "horizon_row", "row_alpha"]

# Least fraction of a blob (with clipped pixels) that must be of its own colour.
_MIN_OWN = 0.02
# Pixels around a colour's bounding box that its blobs' clipped pixels may reach.
_WILD_MARGIN = 48

#: Input images at most this wide are worked on at full resolution; wider ones are reduced.
MAX_WORK_WIDTH = 400


@dataclass
class DetectionResult:
    """One image's detections: the row ``(W,) uint8``, every candidate (beacons first, nearest first,
    then the refused blobs with their reasons), the gains used, the working scale."""

    row: np.ndarray
    detections: list[Detection] = field(default_factory=list)
    gains: np.ndarray = field(default_factory=lambda: np.ones(3))
    scale: int = 1

    @property
    def beacons(self) -> list[Detection]:
        """The blobs that passed the model check."""
        return [d for d in self.detections if d.is_beacon]


def horizon_row(intrinsics: Intrinsics, mount: Mount) -> float:
    """The image row of the horizon at the principal column (no distortion): ``cy - fy tan(pitch)``."""
    K = intrinsics.K
    return float(K[1, 2] - K[1, 1] * math.tan(mount.pitch))


def row_alpha(intrinsics: Intrinsics, mount: Mount) -> float:
    """The field of view of the row: the bearing span of the image's left and right edges along the
    horizon (undistorted), radians."""
    v = min(max(horizon_row(intrinsics, mount), 0.0), intrinsics.height - 1.0)
    edges = np.array([[-0.5, v], [intrinsics.width - 0.5, v]])
    b = pixel_bearing(edges, intrinsics.K, intrinsics.D, intrinsics.model, mount.pitch, 0.0)
    return float(b[0] - b[1])


def _work_intrinsics(intrinsics: Intrinsics, scale: int) -> Intrinsics:
    if scale == 1:
        return intrinsics
    K = intrinsics.K.copy()
    K[0, 0] /= scale
    K[1, 1] /= scale
    K[0, 2] = (K[0, 2] + 0.5) / scale - 0.5
    K[1, 2] = (K[1, 2] + 0.5) / scale - 0.5
    return Intrinsics(
        intrinsics.width // scale,
        intrinsics.height // scale,
        tuple(float(v) for v in K.ravel()),
        intrinsics.d,
        intrinsics.model,
    )


def _overlap(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Intersection over the smaller of two boxes ``(x, y, w, h)``."""
    w = min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0])
    h = min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1])
    return max(0, w) * max(0, h) / max(1, min(a[2] * a[3], b[2] * b[3]))


def _one_colour_per_blob(candidates: list[Detection], pixels: list[int]) -> list[Detection]:
    """Where the blobs of two colours share their clipped pixels (boxes overlapping by half or more),
    the one with more pixels of its own colour stays."""
    order = sorted(range(len(candidates)), key=lambda k: -pixels[k])
    kept: list[int] = []
    for k in order:
        if not any(
            candidates[j].colour_id != candidates[k].colour_id
            and _overlap(candidates[j].bbox, candidates[k].bbox) >= 0.5
            for j in kept
        ):
            kept.append(k)
    return [candidates[k] for k in sorted(kept)]


class Detector:
    """Beacons of ``field``'s palette in camera images, and the row (see the module docstring)."""

    def __init__(
        self, field_map: FieldMap, params: DetectorParams | None = None, colours: ColourModel | None = None
    ) -> None:
        self.field = field_map
        self.params = DetectorParams() if params is None else params
        self.colours = palette_model(field_map) if colours is None else colours
        self.classifier = Classifier(self.colours, self.params.gate, self.params.min_intensity)
        self.illumination = CarpetGains(
            self.colours.carpet_rgb, self.params.adapt_rate, self.params.min_carpet_fraction
        )
        self.mount = self.params.mount
        self.shapes: dict[int, list[tuple[float, float]]] = {}
        for beacon in field_map.beacons:
            shapes = self.shapes.setdefault(beacon.colour.id, [])
            if (beacon.radius, beacon.height) not in shapes:
                shapes.append((beacon.radius, beacon.height))
        self._geometry: tuple[Intrinsics, Mount, CameraGeometry, int] | None = None
        self._alpha: tuple[tuple[Intrinsics, Mount], float] | None = None

    def reset(self) -> None:
        """Forget the illumination adaptation."""
        self.illumination.reset()

    def row_camera(self, intrinsics: Intrinsics) -> Camera:
        """The cone camera the rows of this camera obey: ``alpha`` the camera's, ``L`` and ``width`` the
        detector's."""
        return Camera(alpha=row_alpha(intrinsics, self.mount), L=self.params.L, width=self.params.width)

    def _camera(self, intrinsics: Intrinsics) -> tuple[CameraGeometry, int]:
        cached = self._geometry
        if cached is not None and cached[0] == intrinsics and cached[1] == self.mount:
            return cached[2], cached[3]
        scale = max(1, intrinsics.width // MAX_WORK_WIDTH + (intrinsics.width % MAX_WORK_WIDTH > 0))
        scale = 1 if intrinsics.width <= MAX_WORK_WIDTH else scale
        work = _work_intrinsics(intrinsics, scale)
        geometry = CameraGeometry(work.width, work.height, work.K, work.D, work.model, self.mount)
        self._geometry = (intrinsics, self.mount, geometry, scale)
        return geometry, scale

    def detect(self, rgb: np.ndarray, intrinsics: Intrinsics, alpha: float | None = None) -> DetectionResult:
        """The detections and the row of one ``(H, W, 3) uint8`` RGB image of the camera ``intrinsics``
        (its size the image's). ``alpha``: the row's field of view (default the camera's own,
        :func:`row_alpha`; a driver keeps the first camera's when the camera_info changes)."""
        params = self.params
        camera, scale = self._camera(intrinsics)
        if scale > 1:
            rgb = cv2.resize(
                rgb[: camera.height * scale, : camera.width * scale],
                (camera.width, camera.height),
                interpolation=cv2.INTER_AREA,
            )
        band = floor_band(camera.height, horizon_row(intrinsics, self.mount) / scale)
        gains = self.illumination.update(rgb, band, self.classifier.is_carpet).copy()
        labels = self.classifier.labels(rgb, gains)
        counts = np.bincount(labels.ravel(), minlength=256)
        counts[0] = 0
        candidates: list[Detection] = []
        wild = self.classifier.wild
        has_wild = counts[wild] > 0
        counts[wild] = 0
        pixels: list[int] = []
        for colour_id in np.flatnonzero(counts >= params.min_blob_area):
            shapes = self.shapes.get(int(colour_id))
            if not shapes:
                continue
            own_full = labels == colour_id
            # the components are found in the bounding box of the colour's pixels (a beacon's few
            # hundred pixels, not the frame: what keeps a frame within its time)
            bx, by, bw, bh = cv2.boundingRect(own_full.view(np.uint8))
            if has_wild:  # clipped pixels may extend the blobs by a margin
                bx, by = max(0, bx - _WILD_MARGIN), max(0, by - _WILD_MARGIN)
                bw = min(camera.width, bx + bw + 2 * _WILD_MARGIN) - bx
                bh = min(camera.height, by + bh + 2 * _WILD_MARGIN) - by
            own = own_full[by : by + bh, bx : bx + bw]
            mask = (own | (labels[by : by + bh, bx : bx + bw] == wild)) if has_wild else own
            n, components, stats, _ = cv2.connectedComponentsWithStats(mask.view(np.uint8), connectivity=8)
            for i in range(1, n):
                x, y, w, h, area = (int(v) for v in stats[i])
                if h < params.min_blob_height or w < params.min_blob_width or area < params.min_blob_area:
                    continue
                sub = components[y : y + h, x : x + w] == i
                if has_wild:  # a blob's colour is its own pixels': most of it, or it is another colour's
                    mine = int(np.count_nonzero(own[y : y + h, x : x + w] & sub))
                    if mine < max(params.min_blob_area, _MIN_OWN * area):
                        continue
                else:
                    mine = area
                candidates.append(
                    fit_beacon(sub, bx + x, by + y, int(colour_id), camera, shapes, params, scale)
                )
                pixels.append(mine)
        if has_wild:
            candidates = _one_colour_per_blob(candidates, pixels)
        if alpha is None:
            if self._alpha is None or self._alpha[0] != (intrinsics, self.mount):
                self._alpha = ((intrinsics, self.mount), row_alpha(intrinsics, self.mount))
            alpha = self._alpha[1]
        row = np.zeros(params.width, dtype=np.uint8)
        beacons = sorted((c for c in candidates if c.is_beacon), key=lambda c: c.range)
        placed: list[Detection] = []
        for beacon in beacons:
            column = int(bearing_to_column(beacon.bearing, alpha, params.width))
            if beacon.range >= params.L:
                reason = f"at {beacon.range:.2f} m, at or beyond the row's scope L {params.L:g} m"
            elif column < 0:
                reason = "outside the row's field of view"
            elif row[column]:
                reason = "hidden: a nearer beacon takes its pixel"
            else:
                row[column] = beacon.colour_id
                reason = ""
            placed.append(
                Detection(
                    beacon.colour_id,
                    beacon.bearing,
                    beacon.range,
                    beacon.bbox,
                    column if not reason else -1,
                    reason,
                )
            )
        refused = [c for c in candidates if not c.is_beacon]
        return DetectionResult(row, placed + refused, gains, scale)
