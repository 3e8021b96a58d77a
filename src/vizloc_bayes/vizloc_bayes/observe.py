"""The per-beacon observation of the normalised cube in one compiled pass (beyond the paper).

:meth:`vizloc_msgs_py.sensor.grid_cache.GridCache.log_likelihood` (the reference) gives every cell
``log p(image | cell)``: a baseline of the cell's beacon count, then per colour the image holds, a
correction on the cells that see that colour, which depends only on the pixels of that colour's beacons
in the cell's ideal image. Where a colour has three or more beacons (the SPL field's 20 beacons in six
colours), the cache computes that correction cell by cell, a gather over every beacon of the colour for
every cell that sees it: most of a 7.8M-cell step. Yet those pixels take few distinct combinations
(2,000-18,000 per colour on the SPL field against 2-3.5 million cells that see the colour), so here
(:class:`ColourCodes`):

- each cell keeps, per colour, the number of its combination (a sentinel where it sees none of the
  colour), and its beacon count;
- per image the correction of every combination is computed once, by the reference's own expressions
  (:func:`tables`), and a cell's log-likelihood is its baseline plus one look-up per colour received,
  added in the reference's order (colours ascending), in float32: equal to it bit for bit
  (:func:`log_likelihoods`, the numpy form);
- :func:`observe`, compiled (:mod:`vizloc_msgs_py.jit`), does that and the normalised update's first
  half in the same pass over the cube: the clamp of ``log p``, the sum into the (heading-rolled) cube and
  each slice's maximum, as :meth:`vizloc_bayes.grid.BayesGrid.update` does in numpy (the same numbers).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vizloc_msgs_py import jit
from vizloc_msgs_py.errors import ImageError
from vizloc_msgs_py.sensor.beacons import BeaconLikelihood
from vizloc_msgs_py.sensor.eq4 import image_beacons
from vizloc_msgs_py.sensor.grid_cache import GridCache

__all__ = [
    "ColourCodes",
    "Tables",
    "codes_of",
    "log_likelihoods",
    "normalise",
    "observe",
    "observe_boxes",
    "tables",
    "warm_up",
]


@dataclass(frozen=True)
class ColourCodes:
    """Per cell and colour, which combination of that colour's beacon pixels its ideal image holds.

    colours : (C,) int, the colour ids the map's beacons have, ascending
    combos : per colour ``(K, M_c) uint8``, the pixels of its K beacons (map order) in each of its M_c
        combinations (``width`` = unseen)
    codes : (C, N) uint16 or int32, cell ``n``'s combination of colour ``c`` (``M_c``: it sees none)
    n_ideal : (N,) uint8, how many beacons each cell sees; n_beacons, width: the map's and the image's
    """

    colours: NDArray[np.int64]
    combos: tuple[NDArray[np.uint8], ...]
    codes: NDArray[np.integer]
    n_ideal: NDArray[np.uint8]
    n_beacons: int
    width: int

    @property
    def size(self) -> int:
        """The number of cells ``N``."""
        return int(self.n_ideal.shape[0])

    @classmethod
    def from_cache(cls, cache: GridCache) -> ColourCodes:
        """The combinations of the cells of ``cache``, from the pixels it keeps per colour."""
        colours = np.array(sorted(cache.by_colour), dtype=np.int64)
        base = cache.width + 1
        combos, inverses = [], []
        for colour in colours:
            group = cache.by_colour[int(colour)]
            key = np.zeros(len(group.cells), dtype=np.int64)
            for row in group.pixels[::-1]:  # at most 9 beacons a colour: base^K fits in int64
                key = key * base + row
            unique, inverse = np.unique(key, return_inverse=True)
            combo = np.empty((group.pixels.shape[0], len(unique)), dtype=np.uint8)
            rest = unique.copy()
            for k in range(group.pixels.shape[0]):
                combo[k] = rest % base
                rest //= base
            combos.append(combo)
            inverses.append(inverse)
        largest = max((c.shape[1] for c in combos), default=0)
        dtype = np.uint16 if largest < np.iinfo(np.uint16).max else np.int32
        codes = np.empty((len(colours), cache.size), dtype=dtype)
        for c, colour in enumerate(colours):
            codes[c].fill(combos[c].shape[1])
            codes[c, cache.by_colour[int(colour)].cells] = inverses[c]
        n_ideal = cache.n_ideal.astype(np.uint8)
        return cls(colours, tuple(combos), codes, n_ideal, cache.n_beacons, cache.width)


#: The codes of each cache, built once per cache (cubes that share a cache share them).
_BUILT: weakref.WeakKeyDictionary[GridCache, ColourCodes] = weakref.WeakKeyDictionary()


def codes_of(cache: GridCache) -> ColourCodes:
    """:meth:`ColourCodes.from_cache` of ``cache``, built on the first call and kept while it lives."""
    codes = _BUILT.get(cache)
    if codes is None:
        if cache.n_beacons > 255:
            raise ValueError(f"the codes count beacons in uint8: at most 255, got {cache.n_beacons}")
        codes = _BUILT[cache] = ColourCodes.from_cache(cache)
    return codes


@dataclass(frozen=True)
class Tables:
    """One image's look-ups: ``baseline : (B + 1,) float32`` by beacon count; per colour received that
    the map has (ascending), its row of ``codes`` (``which : (R,) int64``) and the corrections of its
    combinations, ``corrections : (R, max M_c + 1) float32`` (0 at a colour's sentinel and beyond)."""

    baseline: NDArray[np.float32]
    which: NDArray[np.int64]
    corrections: NDArray[np.float32]


def tables(codes: ColourCodes, real: NDArray[np.uint8], model: BeaconLikelihood) -> Tables:
    """The look-ups of ``real : (W,) uint8`` (the reference's expressions on the combinations)."""
    real = np.asarray(real)
    if real.shape != (codes.width,):
        raise ImageError(f"image must have shape ({codes.width},), got {real.shape}")
    real_px, real_col = image_beacons(real)
    # the reference's baseline, model.baseline of the cells' counts, elementwise: the same per count
    baseline = model.baseline(np.arange(codes.n_beacons + 1).astype(np.float32), len(real_px))
    rows, corrections = [], []
    for colour in np.unique(real_col):
        c = int(np.searchsorted(codes.colours, colour))
        if c == len(codes.colours) or codes.colours[c] != colour:  # a colour the map has not
            continue
        targets = real_px[real_col == colour]
        to_real = model.ideal_table(targets, codes.width)
        combo = codes.combos[c]
        corr = to_real[combo].sum(axis=0, dtype=np.float32)
        for target in targets:
            corr += model.real_table(int(target), codes.width)[combo].max(axis=0)
        rows.append(c)
        corrections.append(corr)
    width = max((len(x) for x in corrections), default=0) + 1
    table = np.zeros((len(corrections), width), dtype=np.float32)
    for r, corr in enumerate(corrections):
        table[r, : len(corr)] = corr
    return Tables(baseline.astype(np.float32), np.array(rows, dtype=np.int64), table)


def log_likelihoods(
    codes: ColourCodes, real: NDArray[np.uint8], model: BeaconLikelihood
) -> NDArray[np.float32]:
    """The per-beacon log-likelihood of every cell for ``real``, ``(N,) float32``, in numpy: the
    baseline of each cell's count, plus per colour received its combination's correction (adding 0.0
    where it sees none of the colour changes nothing: the baseline of a cell that sees a beacon is
    below 0, and with no beacon received there is no colour)."""
    t = tables(codes, real, model)
    out: NDArray[np.float32] = t.baseline[codes.n_ideal]
    for r, c in enumerate(t.which):
        out += t.corrections[r][codes.codes[c]]
    return out


@jit.jit
def _observe(
    n_ideal: NDArray[np.uint8],
    codes: NDArray[np.integer],
    baseline: NDArray[np.float32],
    which: NDArray[np.int64],
    corrections: NDArray[np.float32],
    lo: np.float32,
    hi: np.float32,
    cube: NDArray[np.float32],
    offset: int,
    peaks: NDArray[np.float32],
) -> float:
    """The loop of :func:`observe`, slice by slice (each slice's log-likelihoods in a buffer: the
    baseline, then colour by colour, then the clamped sum; 1.8x faster than cell by cell with every
    colour inside, on random codes of the SPL cube's size); returns the largest unclamped one."""
    nt, per = cube.shape
    best = np.float32(-np.inf)
    buffer = np.empty(per, dtype=np.float32)
    for h in range(nt):
        k = (h - offset) % nt  # physical slice k holds logical heading (k + offset) mod NT
        row = cube[k]
        first = h * per
        for i in range(per):
            buffer[i] = baseline[n_ideal[first + i]]
        for r in range(len(which)):
            table = corrections[r]
            column = codes[which[r]]
            for i in range(per):
                buffer[i] += table[column[first + i]]
        peak = np.float32(-np.inf)
        for i in range(per):
            total = buffer[i]
            best = max(best, total)
            value = row[i] + min(max(total, lo), hi)
            row[i] = value
            peak = max(peak, value)
        peaks[k] = peak
    return float(best)


@jit.jit
def _segment(
    n_ideal: NDArray[np.uint8],
    codes: NDArray[np.integer],
    baseline: NDArray[np.float32],
    which: NDArray[np.int64],
    corrections: NDArray[np.float32],
    lo: np.float32,
    hi: np.float32,
    row: NDArray[np.float32],
    a: int,
    b: int,
    first: int,
    buffer: NDArray[np.float32],
    peak: np.float32,
    best: np.float32,
) -> tuple[np.float32, np.float32]:
    """Cells ``a .. b - 1`` of one slice ``row`` (its log-likelihoods from cell ``first + a`` of the codes)
    as :func:`_observe` sums them: the baseline, then colour by colour, then the clamped sum; returns the
    slice's running maximum and the largest unclamped log-likelihood."""
    n = b - a
    c0 = first + a
    for m in range(n):
        buffer[m] = baseline[n_ideal[c0 + m]]
    for r in range(len(which)):
        table = corrections[r]
        column = codes[which[r]]
        for m in range(n):
            buffer[m] += table[column[c0 + m]]
    for m in range(n):
        total = buffer[m]
        best = max(best, total)
        value = row[a + m] + min(max(total, lo), hi)
        row[a + m] = value
        peak = max(peak, value)
    return peak, best


@jit.jit
def _observe_boxes(
    n_ideal: NDArray[np.uint8],
    codes: NDArray[np.integer],
    baseline: NDArray[np.float32],
    which: NDArray[np.int64],
    corrections: NDArray[np.float32],
    lo: np.float32,
    hi: np.float32,
    cube: NDArray[np.float32],
    ny: int,
    offset: int,
    boxes: NDArray[np.int64],
    inside: bool,
    peaks: NDArray[np.float32],
) -> float:
    """The loop of :func:`observe_boxes` on ``cube : (NT, NX * NY)``, in runs of consecutive cells (a
    window's rows, or all of them at once where the window spans the slice's width; outside, the rest),
    over the cells inside the windows ``boxes`` (or, not ``inside``, outside them); each cell's sum in
    the order of :func:`_observe` (the same bits)."""
    nt, per = cube.shape
    nx = per // ny
    best = np.float32(-np.inf)
    buffer = np.empty(per, dtype=np.float32)
    args = (n_ideal, codes, baseline, which, corrections, lo, hi)
    for h in range(nt):
        k = (h - offset) % nt
        i0, i1, j0, j1 = boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3]
        row = cube[k]
        first = h * per
        if inside:
            if i0 >= i1:
                peaks[k] = -np.inf
                continue
            peak = np.float32(-np.inf)
            if j0 == 0 and j1 == ny:
                peak, best = _segment(*args, row, i0 * ny, i1 * ny, first, buffer, peak, best)
            else:
                for i in range(i0, i1):
                    peak, best = _segment(*args, row, i * ny + j0, i * ny + j1, first, buffer, peak, best)
        else:
            peak = peaks[k]
            if i0 >= i1:
                peak, best = _segment(*args, row, 0, per, first, buffer, peak, best)
            else:
                if i0 > 0:
                    peak, best = _segment(*args, row, 0, i0 * ny, first, buffer, peak, best)
                for i in range(i0, i1):
                    if j0 > 0:
                        peak, best = _segment(*args, row, i * ny, i * ny + j0, first, buffer, peak, best)
                    if j1 < ny:
                        peak, best = _segment(
                            *args, row, i * ny + j1, (i + 1) * ny, first, buffer, peak, best
                        )
                if i1 < nx:
                    peak, best = _segment(*args, row, i1 * ny, per, first, buffer, peak, best)
        peaks[k] = peak
    return float(best)


@jit.jit
def _normalise(cube: NDArray[np.float32], top: np.float32, floor: np.float32) -> None:
    """``cube = clip(cube - top, floor, 0)`` in one pass, ``cube : (NT, M) float32``."""
    nt, per = cube.shape
    zero = np.float32(0.0)
    for k in range(nt):
        row = cube[k]
        for i in range(per):
            row[i] = min(max(row[i] - top, floor), zero)


def normalise(cube: NDArray[np.float32], top: np.float32, floor: np.float32) -> None:
    """``cube -= top`` then ``np.clip(cube, floor, 0)``, in place, in one compiled pass (the same
    numbers; numpy's two passes without numba)."""
    if not jit.AVAILABLE:
        cube -= top
        np.clip(cube, floor, np.float32(0.0), out=cube)
        return
    _normalise(cube.reshape(cube.shape[0], -1), np.float32(top), np.float32(floor))


def warm_up() -> None:
    """Compile (or load from numba's cache) the loops on a tiny cube, so that no step pays for it."""
    if not jit.AVAILABLE:
        return
    cube = np.zeros((2, 1), dtype=np.float32)
    peaks = np.zeros(2, dtype=np.float32)
    codes = np.zeros((1, 2), dtype=np.uint16)
    _observe(
        np.zeros(2, dtype=np.uint8),
        codes,
        np.zeros(1, dtype=np.float32),
        np.zeros(1, dtype=np.int64),
        np.zeros((1, 1), dtype=np.float32),
        np.float32(-1.0),
        np.float32(0.0),
        cube,
        0,
        peaks,
    )
    _normalise(cube, np.float32(0.0), np.float32(-1.0))
    for inside in (True, False):
        _observe_boxes(
            np.zeros(2, dtype=np.uint8),
            codes,
            np.zeros(1, dtype=np.float32),
            np.zeros(1, dtype=np.int64),
            np.zeros((1, 1), dtype=np.float32),
            np.float32(-1.0),
            np.float32(0.0),
            cube,
            1,
            0,
            np.zeros((2, 4), dtype=np.int64),
            inside,
            peaks,
        )


def observe(
    codes: ColourCodes,
    real: NDArray[np.uint8],
    model: BeaconLikelihood,
    cube: NDArray[np.float32],
    offset: int,
    bounds: tuple[np.float32, np.float32],
    peaks: NDArray[np.float32],
) -> float:
    """``cube += clip(log p(real | cell), *bounds)`` in logical cell order, on ``cube : (NT, NX, NY)
    float32`` stored rolled by ``offset`` (physical slice ``k`` holds logical heading ``(k + offset) mod
    NT``), each slice's new maximum into ``peaks : (NT,) float32`` (physical order); returns the largest
    unclamped ``log p``. Compiled (needs :data:`vizloc_msgs_py.jit.AVAILABLE`)."""
    if not jit.AVAILABLE:
        raise RuntimeError("observe is the compiled form: without numba use GridCache.log_likelihood")
    t = tables(codes, real, model)
    nt = cube.shape[0]
    if cube.size != codes.size or peaks.shape != (nt,):
        raise ValueError(f"cube of {cube.size} cells and {peaks.shape} peaks for {codes.size} cells")
    lo, hi = bounds
    return float(
        _observe(
            codes.n_ideal,
            codes.codes,
            t.baseline,
            t.which,
            t.corrections,
            np.float32(lo),
            np.float32(hi),
            cube.reshape(nt, -1),
            int(offset) % nt,
            peaks,
        )
    )


def observe_boxes(
    codes: ColourCodes,
    t: Tables,
    cube: NDArray[np.float32],
    offset: int,
    bounds: tuple[np.float32, np.float32],
    boxes: NDArray[np.int64],
    inside: bool,
    peaks: NDArray[np.float32],
) -> float:
    """:func:`observe` (with the image's :func:`tables` ``t``) on the cells of ``cube : (NT, NX, NY)``
    inside the windows ``boxes : (NT, 4) int64`` (physical slices, ``[i0, i1, j0, j1)``;
    :mod:`vizloc_bayes.window`), each slice's maximum over them into ``peaks`` (-inf for a slice without
    a window); or, not ``inside``, on the other cells, each slice's maximum raised into ``peaks`` (the
    inside pass's), so that both passes are :func:`observe` bit for bit. Returns the largest unclamped
    ``log p`` of the cells visited. Compiled (needs :data:`vizloc_msgs_py.jit.AVAILABLE`)."""
    if not jit.AVAILABLE:
        raise RuntimeError("observe_boxes is the compiled form: without numba use GridCache.log_likelihood")
    nt = cube.shape[0]
    if cube.size != codes.size or peaks.shape != (nt,) or boxes.shape != (nt, 4):
        raise ValueError(
            f"cube of {cube.size} cells, {peaks.shape} peaks, {boxes.shape} boxes for {codes.size} cells"
        )
    lo, hi = bounds
    return float(
        _observe_boxes(
            codes.n_ideal,
            codes.codes,
            t.baseline,
            t.which,
            t.corrections,
            np.float32(lo),
            np.float32(hi),
            cube.reshape(nt, -1),
            int(cube.shape[2]),
            int(offset) % nt,
            boxes,
            bool(inside),
            peaks,
        )
    )
