"""Image distance ``d`` between an ideal and a real image (paper eq. 4).

Eq. 4::

    d = ( sum_{i=1..B_ideal} d_i / B_real  +  sum_{j=1..B_real} d_j / B_ideal ) / 2

A *beacon of an image* is one non-zero pixel (one pixel per beacon, as the camera
model draws them); its colour is the pixel value. ``d_i`` is the distance in pixels
from beacon ``i`` of the ideal image to its corresponding beacon in the real image,
``d_j`` the same from the real image to the ideal one. The paper leaves some cases
open; vizloc decides them so:

- corresponding beacons are beacons of the same colour; where a colour appears more
  than once in the other image, the nearest pixel of that colour corresponds;
- a beacon whose colour does not appear in the other image gets the ``penalty``
  distance (default: the image width, 80 pixels);
- both images empty: ``d = 0``; exactly one empty: ``d = penalty`` (eq. 4 would
  divide by zero).

When both images hold the same number of beacons, eq. 4 is the mean of the two
directed mean distances. The result is in pixels.

Three forms, equal to one another:

- :func:`image_distance` on two plain images (the readable reference);
- :func:`distances_to_image` for many ideal images in the pixel representation of
  :mod:`vizloc_msgs_py.camera` against one real image, built on lookup tables so that a
  million poses cost a few dozen array gathers;
- :class:`ObservationModel`, for a fixed set of ideal images (a grid of poses, such as
  the Bayes probability cube) against a stream of real images: built once, it keeps the
  ideal images sparse per beacon colour, so one received image costs a cached dense
  baseline plus a correction on the few cells that see each colour received (about 10
  ms for the million cells of the 5 cm x 5 cm x 1 degree robocup cube).

Beyond the paper: the per-beacon likelihood
-------------------------------------------
Eq. 4 averages over beacons, so an image of three beacons, each one pixel off, scores
as well as an image of one beacon one pixel off, and one missing beacon of three
costs a third of the penalty whatever the rest. :class:`BeaconLikelihood` scores the
same correspondences (nearest beacon of the same colour, both directions, as above) as
a product of per-beacon terms instead, the sensor model of the simulator's noise
(:mod:`vizloc_msgs_py.noise`) with a tolerance for the pose error of a grid cell or a
sample::

    log p(real | ideal) = sum_i log((1 - p_miss)  g(d_i) + p_miss)
                        + sum_j log((1 - p_false) g(d_j) + p_false),   g(d) = exp(-d^2 / (4 sigma^2))

with ``d_i``, ``d_j`` as in eq. 4 (``g = 0`` when the colour is absent from the other
image). A matched pair enters twice, so it weighs ``exp(-d^2 / (2 sigma^2))``: ``sigma``
is the deviation of a beacon's pixel in pixels. An ideal beacon with no counterpart
costs ``p_miss`` (the camera missed it), a received one with none ``p_false`` (a false
positive). A perfect match scores 0, and every beacon that agrees multiplies the
evidence. Whole-image offsets (``P_offset``) need no term of their own: the pixel is
linear in the bearing, so an offset of ``k`` pixels is exactly the image of the robot
turned by ``k alpha / W``, within the filters' heading tolerance. Same three forms:
:func:`image_log_likelihood` (plain), :func:`log_likelihoods_to_image` (pixel
representation) and :meth:`ObservationModel.log_likelihood` (a fixed grid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.errors import ImageError
from vizloc_msgs_py.params import check_ranges, param

__all__ = [
    "DEFAULT_PENALTY",
    "BeaconLikelihood",
    "ColourCells",
    "ObservationModel",
    "distances_to_image",
    "image_beacons",
    "image_distance",
    "image_log_likelihood",
    "log_likelihoods_to_image",
]

#: The distance given to a beacon with no counterpart: the paper's image width.
DEFAULT_PENALTY = 80.0


def image_beacons(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The beacons of an image: ``(pixels : (R,) int64, colours : (R,) uint8)``."""
    image = np.asarray(image)
    if image.ndim != 1:
        raise ImageError(f"image must be one row of pixels, got shape {image.shape}")
    pixels = np.flatnonzero(image)
    return pixels, image[pixels].astype(np.uint8)


def image_distance(ideal: np.ndarray, real: np.ndarray, penalty: float = DEFAULT_PENALTY) -> float:
    """Eq. 4 between two images ``(W,) uint8``, written plainly. Pixels."""
    ideal_px, ideal_col = image_beacons(ideal)
    real_px, real_col = image_beacons(real)
    n_ideal, n_real = len(ideal_px), len(real_px)
    if n_ideal == 0 and n_real == 0:
        return 0.0
    if n_ideal == 0 or n_real == 0:
        return float(penalty)

    def directed(src_px: np.ndarray, src_col: np.ndarray, dst_px: np.ndarray, dst_col: np.ndarray) -> float:
        total = 0.0
        for pixel, colour in zip(src_px, src_col, strict=True):
            same = dst_px[dst_col == colour]
            total += float(np.min(np.abs(same - pixel))) if len(same) else float(penalty)
        return total

    d_ideal = directed(ideal_px, ideal_col, real_px, real_col)
    d_real = directed(real_px, real_col, ideal_px, ideal_col)
    return (d_ideal / n_real + d_real / n_ideal) / 2.0


@dataclass(frozen=True)
class BeaconLikelihood:
    """The per-beacon observation likelihood (see the module docstring)."""

    sigma: float = param(
        1.0, "Per-beacon likelihood: deviation of a beacon's pixel (camera, pose error), pixels.", 1e-3, 1e3
    )
    p_miss: float = param(
        0.01, "Per-beacon likelihood: probability that a beacon in view is not in the image.", 1e-12, 0.5
    )
    p_false: float = param(
        0.002, "Per-beacon likelihood: probability of a received beacon the ideal image lacks.", 1e-12, 0.5
    )

    def __post_init__(self) -> None:
        check_ranges(self)

    def term(self, d: np.ndarray, floor: float) -> np.ndarray:
        """``log((1 - floor) g(d) + floor)`` for distances ``d`` in pixels (inf: no counterpart)."""
        g = np.exp(-np.square(np.asarray(d, dtype=np.float64)) / (4.0 * self.sigma**2))
        return np.log((1.0 - floor) * g + floor)

    def ideal_table(self, targets: np.ndarray, width: int) -> np.ndarray:
        """``(W + 1,) float32``: the term of an ideal beacon at each pixel against the received
        beacons of its colour ``targets``, less ``log p_miss`` (index ``W``, unseen: 0)."""
        table = np.zeros(width + 1, dtype=np.float32)
        if len(targets):
            near = np.min(np.abs(np.arange(width)[:, None] - np.asarray(targets)[None, :]), axis=1)
            table[:width] = self.term(near, self.p_miss) - math.log(self.p_miss)
        return table

    def real_table(self, target: int, width: int) -> np.ndarray:
        """``(W + 1,) float32``: the term of the received beacon at ``target`` if an ideal beacon
        of its colour were at each pixel, less ``log p_false`` (index ``W``, unseen: 0)."""
        table = np.zeros(width + 1, dtype=np.float32)
        table[:width] = self.term(np.abs(np.arange(width) - target), self.p_false) - math.log(self.p_false)
        return table

    def baseline(self, n_ideal: np.ndarray, n_real: int) -> np.ndarray:
        """The log-likelihood when no beacon has a counterpart, float32."""
        return (np.asarray(n_ideal, dtype=np.float32) * np.float32(math.log(self.p_miss))) + np.float32(
            n_real * math.log(self.p_false)
        )


def image_log_likelihood(ideal: np.ndarray, real: np.ndarray, model: BeaconLikelihood) -> float:
    """``log p(real | ideal)`` of the per-beacon likelihood on two plain images, written plainly."""
    ideal_px, ideal_col = image_beacons(ideal)
    real_px, real_col = image_beacons(real)

    def nearest(pixel: int, colour: int, px: np.ndarray, col: np.ndarray) -> float:
        same = px[col == colour]
        return float(np.min(np.abs(same - pixel))) if len(same) else math.inf

    total = 0.0
    for pixel, colour in zip(ideal_px, ideal_col, strict=True):
        total += float(model.term(nearest(pixel, colour, real_px, real_col), model.p_miss))
    for pixel, colour in zip(real_px, real_col, strict=True):
        total += float(model.term(nearest(pixel, colour, ideal_px, ideal_col), model.p_false))
    return total


def _pixel_inputs(
    pixels: np.ndarray, beacon_colour_ids: np.ndarray, real: np.ndarray, width: int | None
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray, np.ndarray]:
    """Checked inputs of the pixel-representation forms: ``(pixels, colours, width, real_px, real_col)``."""
    real = np.asarray(real)
    width = real.shape[0] if width is None else width
    if real.ndim != 1 or real.shape[0] != width:
        raise ImageError(f"real image must have shape ({width},), got {real.shape}")
    real_px, real_col = image_beacons(real)
    return np.asarray(pixels), np.asarray(beacon_colour_ids, dtype=np.uint8), width, real_px, real_col


def log_likelihoods_to_image(
    pixels: np.ndarray,
    beacon_colour_ids: np.ndarray,
    real: np.ndarray,
    model: BeaconLikelihood,
    width: int | None = None,
) -> np.ndarray:
    """The per-beacon log-likelihood of one real image for many ideal images.

    pixels : (P, B) int, the ideal images in pixel representation (-1 = unseen)
    beacon_colour_ids : (B,) uint8; real : (W,) uint8
    returns : (P,) float32, at most 0 (a perfect match)

    Equal to :func:`image_log_likelihood` on the rendered ideal images.
    """
    pixels, colours, width, real_px, real_col = _pixel_inputs(pixels, beacon_colour_ids, real, width)
    out = model.baseline((pixels >= 0).sum(axis=1), len(real_px))
    for colour in np.unique(real_col):
        members = np.flatnonzero(colours == colour)
        if len(members) == 0:
            continue
        targets = real_px[real_col == colour]
        table = model.ideal_table(targets, width)
        for b in members:
            out += table[pixels[:, b]]
        for target in targets:
            table = model.real_table(int(target), width)
            best = table[pixels[:, members[0]]]
            for b in members[1:]:
                np.maximum(best, table[pixels[:, b]], out=best)
            out += best
    return out


def distances_to_image(
    pixels: np.ndarray,
    beacon_colour_ids: np.ndarray,
    real: np.ndarray,
    penalty: float = DEFAULT_PENALTY,
    width: int | None = None,
) -> np.ndarray:
    """Eq. 4 between many ideal images and one real image.

    pixels : (P, B) int, the ideal images in pixel representation (-1 = unseen)
    beacon_colour_ids : (B,) uint8, colour id of each map beacon
    real : (W,) uint8, the received image
    returns : (P,) float32, pixels

    Equal to :func:`image_distance` on the rendered ideal images.
    """
    pixels, colours, width, real_px, real_col = _pixel_inputs(pixels, beacon_colour_ids, real, width)
    n_real = len(real_px)
    seen = pixels >= 0
    n_ideal = seen.sum(axis=1)
    positions = np.arange(width, dtype=np.float32)

    # Ideal -> real: for beacon b, a table over its pixel (index -1 = unseen -> 0).
    sum_ideal = np.zeros(pixels.shape[0], dtype=np.float32)
    for b, colour in enumerate(colours):
        targets = real_px[real_col == colour]
        table = np.zeros(width + 1, dtype=np.float32)
        if len(targets):
            table[:width] = np.min(np.abs(positions[:, None] - targets[None, :]), axis=1)
        else:
            table[:width] = penalty
        sum_ideal += table[pixels[:, b]]

    # Real -> ideal: for real beacon j, the nearest same-coloured visible beacon.
    sum_real = np.zeros(pixels.shape[0], dtype=np.float32)
    for pixel, colour in zip(real_px, real_col, strict=True):
        candidates = np.flatnonzero(colours == colour)
        if len(candidates) == 0:
            sum_real += penalty
            continue
        table = np.empty(width + 1, dtype=np.float32)
        table[:width] = np.abs(positions - pixel)
        table[width] = penalty
        nearest = table[pixels[:, candidates[0]]]
        for b in candidates[1:]:
            np.minimum(nearest, table[pixels[:, b]], out=nearest)
        sum_real += nearest

    with np.errstate(divide="ignore", invalid="ignore"):
        d = (sum_ideal / max(n_real, 1) + sum_real / np.maximum(n_ideal, 1)) / 2.0
    if n_real == 0:
        d = np.where(n_ideal == 0, 0.0, penalty)
    else:
        d = np.where(n_ideal == 0, penalty, d)
    return d.astype(np.float32)


#: Largest per-colour lookup table (codes x (B + 1) entries) the fast path builds.
_MAX_CODES = 1 << 20


@dataclass(frozen=True)
class ColourCells:
    """The cells whose ideal image holds a beacon of one colour.

    cells : (M,) int32, flat indices into the logical cube ``(NT, NX, NY)``
    pixels : (K, M) uint8, pixel of each of the K map beacons of that colour, ``W`` = unseen
    count : (M,) float32, how many of them the cell sees
    inv_n : (M,) float32, ``1 / B_ideal`` of the cell (all colours)
    codes : (M,) int32 or None: ``(sum_k pixels[k] (W + 1)^k) (B + 1) + B_ideal``, one number
        per distinct (pixels, B_ideal), when the table of all codes is small
    """

    colour: int
    cells: np.ndarray
    pixels: np.ndarray
    count: np.ndarray
    inv_n: np.ndarray
    codes: np.ndarray | None


class ObservationModel:
    """Eq. 4 between every cell's ideal image and one received image, fast.

    Built once from the pixel representation of the whole cube; :meth:`distance` returns
    ``d`` for every cell. With ``B_real = n_r`` beacons received and ``B_ideal = n_i`` in a
    cell, eq. 4 reads ``2 d = S_ideal / n_r + S_real / n_i``. If nothing matched,
    ``S_ideal = penalty n_i`` and ``S_real = penalty n_r``: that baseline depends on ``n_r``
    only and is cached per ``n_r``. Each colour present in the received image then
    corrects it on the cells that see that colour; the correction depends only on the
    pixels of that colour's beacons and on ``n_i``, so with one or two beacons per colour
    it is one lookup in a table of all such combinations, built per image.
    """

    def __init__(self, pixels: np.ndarray, beacon_colour_ids: np.ndarray, width: int, penalty: float) -> None:
        """pixels : (N, B) int, the ideal images of the N cells (-1 = unseen)."""
        pixels = np.asarray(pixels)
        colours = np.asarray(beacon_colour_ids, dtype=np.uint8)
        self.width = int(width)
        self.penalty = float(penalty)
        self.size, self.n_beacons = pixels.shape
        seen = pixels >= 0
        n_ideal = seen.sum(axis=1)
        self.n_ideal = n_ideal.astype(np.float32)
        self.inv_n = np.zeros(self.size, dtype=np.float32)
        np.divide(1.0, self.n_ideal, out=self.inv_n, where=n_ideal > 0)
        self.empty = np.flatnonzero(n_ideal == 0).astype(np.int32)
        self._inv_n_values = np.array(
            [0.0] + [1.0 / n for n in range(1, self.n_beacons + 1)], dtype=np.float32
        )
        self._positions = np.arange(self.width + 1, dtype=np.float32)
        self._baselines: dict[int, np.ndarray] = {}
        self._code_pixels: dict[int, np.ndarray] = {}
        self.by_colour: dict[int, ColourCells] = {}
        base = self.width + 1
        for colour in np.unique(colours):
            members = np.flatnonzero(colours == colour)
            cells = np.flatnonzero(seen[:, members].any(axis=1)).astype(np.int32)
            sub = pixels[cells[:, None], members[None, :]]
            coded = np.ascontiguousarray(np.where(sub >= 0, sub, self.width).astype(np.uint8).T)
            k = len(members)
            codes = None
            if base**k * (self.n_beacons + 1) <= _MAX_CODES:
                codes = np.zeros(len(cells), dtype=np.int32)
                for row in coded[::-1]:
                    codes = codes * base + row
                codes = codes * (self.n_beacons + 1) + n_ideal[cells]
                if k not in self._code_pixels:  # pixels of each member for every code, (K, base^K)
                    grid = np.indices((base,) * k).reshape(k, -1)[::-1]
                    self._code_pixels[k] = grid.astype(np.intp)
            self.by_colour[int(colour)] = ColourCells(
                int(colour), cells, coded, (sub >= 0).sum(axis=1).astype(np.float32), self.inv_n[cells], codes
            )

    def _baseline(self, n_r: int) -> np.ndarray:
        """``d`` of every cell when nothing matches, for ``n_r`` received beacons, ``(N,) float32``."""
        cached = self._baselines.get(n_r)
        if cached is not None:
            return cached
        if n_r == 0:  # d = 0 where the cell sees nothing either, else the penalty
            baseline = np.full(self.size, self.penalty, dtype=np.float32)
            baseline[self.empty] = 0.0
        else:
            baseline = self.n_ideal * np.float32(0.5 * self.penalty / n_r)
            baseline += self.inv_n * np.float32(0.5 * self.penalty * n_r)
            baseline[self.empty] = self.penalty
        if len(self._baselines) < 16:
            self._baselines[n_r] = baseline
        return baseline

    def distance(self, real: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """``d`` (eq. 4, pixels) of every cell against ``real : (W,) uint8``; ``(N,) float32``."""
        real = np.asarray(real)
        if real.shape != (self.width,):
            raise ImageError(f"image must have shape ({self.width},), got {real.shape}")
        out = np.empty(self.size, dtype=np.float32) if out is None else out
        real_px, real_col = image_beacons(real)
        n_r = len(real_px)
        np.copyto(out, self._baseline(n_r))
        for colour in np.unique(real_col):
            group = self.by_colour.get(int(colour))
            if group is None:  # a colour the map has not: the baseline penalty stands
                continue
            targets = real_px[real_col == colour].astype(np.float32)
            if group.codes is not None:
                table = self._correction_table(group.pixels.shape[0], targets, n_r)
                out[group.cells] += np.take(table, group.codes)
            else:
                out[group.cells] += self._correction(group, targets, n_r)
        return out

    def log_likelihood(
        self, real: np.ndarray, model: BeaconLikelihood, out: np.ndarray | None = None
    ) -> np.ndarray:
        """The per-beacon log-likelihood of every cell for ``real : (W,) uint8``; ``(N,) float32``.

        Same structure as :meth:`distance`: a baseline (every beacon unmatched) and, per
        colour received, a correction on the cells that see that colour; the correction
        does not depend on ``B_ideal``, so its code table is repeated over that digit.
        """
        real = np.asarray(real)
        if real.shape != (self.width,):
            raise ImageError(f"image must have shape ({self.width},), got {real.shape}")
        out = np.empty(self.size, dtype=np.float32) if out is None else out
        real_px, real_col = image_beacons(real)
        np.copyto(out, model.baseline(self.n_ideal, len(real_px)))
        for colour in np.unique(real_col):
            group = self.by_colour.get(int(colour))
            if group is None:
                continue
            targets = real_px[real_col == colour]
            to_real = model.ideal_table(targets, self.width)
            to_ideal = [model.real_table(int(t), self.width) for t in targets]
            rows = self._code_pixels[group.pixels.shape[0]] if group.codes is not None else group.pixels
            corr = to_real[rows].sum(axis=0, dtype=np.float32)
            for table in to_ideal:
                corr += table[rows].max(axis=0)
            if group.codes is not None:
                out[group.cells] += np.take(np.repeat(corr, self.n_beacons + 1), group.codes)
            else:
                out[group.cells] += corr
        return out

    def _member_tables(self, targets: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """Per-pixel tables ``(W + 1,)``: nearest target (ideal -> real, unseen -> 0), and for
        each target ``|p - t| - penalty`` (real -> ideal, unseen -> 0)."""
        positions = self._positions
        to_real = np.min(np.abs(positions[:, None] - targets[None, :]), axis=1)
        to_real[self.width] = 0.0
        to_ideal = []
        for target in targets:
            table = np.abs(positions - target) - np.float32(self.penalty)
            table[self.width] = 0.0
            to_ideal.append(table)
        return to_real, to_ideal

    def _correction_table(self, k: int, targets: np.ndarray, n_r: int) -> np.ndarray:
        """The correction of ``d`` for every code of a colour with ``k`` beacons."""
        members = self._code_pixels[k]  # (K, C) pixel of each member per code
        to_real, to_ideal = self._member_tables(targets)
        count = (members != self.width).sum(axis=0)
        s_ideal = to_real[members].sum(axis=0) - np.float32(self.penalty) * count
        s_real = np.zeros(members.shape[1], dtype=np.float32)
        for table in to_ideal:
            s_real += table[members].min(axis=0)
        table = (s_ideal * np.float32(0.5 / n_r))[:, None] + (0.5 * s_real)[:, None] * self._inv_n_values[
            None, :
        ]
        return table.astype(np.float32).reshape(-1)

    def _correction(self, group: ColourCells, targets: np.ndarray, n_r: int) -> np.ndarray:
        """The correction of ``d`` on ``group.cells``, column by column (colours seen 3+ times)."""
        to_real, to_ideal = self._member_tables(targets)
        s_ideal = np.take(to_real, group.pixels[0])
        for row in group.pixels[1:]:
            s_ideal += np.take(to_real, row)
        corr = (s_ideal - np.float32(self.penalty) * group.count) * np.float32(0.5 / n_r)
        s_real = np.zeros(len(group.cells), dtype=np.float32)
        for table in to_ideal:
            nearest = np.take(table, group.pixels[0])
            for row in group.pixels[1:]:
                np.minimum(nearest, np.take(table, row), out=nearest)
            s_real += nearest
        corr += s_real * (np.float32(0.5) * group.inv_n)
        return corr
