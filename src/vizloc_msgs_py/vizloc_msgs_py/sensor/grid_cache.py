"""Both sensor models for a fixed grid of poses (the Bayes probability cube), fast.

:class:`GridCache` is built once from the ideal images of every cell (the pixel
representation of :mod:`vizloc_msgs_py.camera`). It keeps them sparse per beacon colour,
so one received image costs a cached dense baseline (no beacon matched) plus a correction
on the few cells that see each colour received: about 10 ms for eq. 4 on the million
cells of the 5 cm x 5 cm x 1 degree robocup cube. Equal to
:func:`vizloc_msgs_py.sensor.eq4.distances_to_image` and
:func:`vizloc_msgs_py.sensor.beacons.log_likelihoods_to_image` on the same ideal images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vizloc_msgs_py.errors import ImageError
from vizloc_msgs_py.sensor.beacons import BeaconLikelihood
from vizloc_msgs_py.sensor.eq4 import image_beacons

__all__ = ["ColourCells", "GridCache"]


#: Largest per-colour lookup table (codes x (B + 1) entries) the fast path builds.
_MAX_CODES = 1 << 20


@dataclass(frozen=True)
class ColourCells:
    """The cells whose ideal image holds a beacon of one colour.

    cells : (M,) intp, flat indices into the logical cube ``(NT, NX, NY)`` (intp: numpy indexes
        with intp, and an int32 index is converted on every use, twice the cost of the scatter-add)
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


class GridCache:
    """The ideal images of a fixed grid of poses against one received image: eq. 4 and the per-beacon likelihood.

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
        self._beacon_baselines: dict[tuple[BeaconLikelihood, int], np.ndarray] = {}
        self._code_pixels: dict[int, np.ndarray] = {}
        self.by_colour: dict[int, ColourCells] = {}
        base = self.width + 1
        for colour in np.unique(colours):
            members = np.flatnonzero(colours == colour)
            cells = np.flatnonzero(seen[:, members].any(axis=1))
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

    def _beacon_baseline(self, model: BeaconLikelihood, n_real: int) -> np.ndarray:
        """:meth:`BeaconLikelihood.baseline` of every cell, cached per model and ``n_real`` like
        :meth:`_baseline` (the same values; it costs two passes over the cells otherwise)."""
        key = (model, n_real)
        cached = self._beacon_baselines.get(key)
        if cached is not None:
            return cached
        baseline = model.baseline(self.n_ideal, n_real)
        if len(self._beacon_baselines) < 8:
            self._beacon_baselines[key] = baseline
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
                # numpy.add.at: one pass over the indices (gather, add, scatter take twice as long)
                np.add.at(out, group.cells, np.take(table, group.codes))
            else:
                np.add.at(out, group.cells, self._correction(group, targets, n_r))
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
        np.copyto(out, self._beacon_baseline(model, len(real_px)))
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
                np.add.at(out, group.cells, np.take(np.repeat(corr, self.n_beacons + 1), group.codes))
            else:
                np.add.at(out, group.cells, corr)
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
        out: np.ndarray = table.astype(np.float32).reshape(-1)
        return out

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
        result: np.ndarray = corr
        return result
