"""The observation window of a large normalised cube (issue 31, beyond the paper).

On the SPL field (7,776,000 cells) the normalised cube holds its belief on a few heading slices and,
within each, on a small patch once the robot is found (0.1-2 % of the cells above the belief floor after
an image with beacons), yet the observation is a pass over every cell. The window rule
(:attr:`vizloc_bayes.params.BayesParams.window_margin` >= 0, on cubes of at least
:attr:`~vizloc_bayes.params.BayesParams.window_min_cells`):

- the *support* of a heading slice is its cells above ``window_level`` (the belief relative to the
  maximum the last observation left, 1); its *window*, the bounding box in x and y of the support grown
  by ``window_margin`` cells (none for a slice without support) (:func:`support_boxes`);
- the observation adds the clamped ``log p`` to the cells in the windows only; the maximum ``top`` is
  theirs; the cells in the windows are normalised as before (``clip(v - top, floor, 0)``), every other
  cell is held at the belief floor (:func:`normalise_outside`);
- unless the image is poorly explained where the belief is: when ``top`` less the cube's maximum
  before the image is more than ``window_gap`` below the best log-likelihood any cell could have
  (:func:`attainable`, from the image's look-up tables), the rest of the cube is observed too and the
  update is the whole-cube one, bit for bit (a kidnapped or wrongly found robot is looked for
  everywhere, as without the window).

After a windowed observation every cell outside the windows' union (the *region*, in x and y) is at
the floor, so the heading motion (:func:`vizloc_bayes.drive.predict`) moves only the region grown by what
the motion reaches (the distance, the kernel's radius and 2 cells), and the next observation looks for the
support in it: what the cells outside would bring in is the floor's weight (its belief relative to the
maximum before the motion), and the products run over a smaller array (float32 rounding, 1e-6 relative).
Once found on the SPL field the region is a few percent of the field: ``bench_bayes.py --spl spl`` at load
3, two runs each, the best preset's step 42-47 -> 7-8 ms median over the walk from lost and 37-39 ->
6-8 ms tracking. Not the first images of a lost filter: there the support is the whole cube (the window
changes nothing) and a step stays a pass over every cell for the observation (3.7 ns a cell) and the exact
motion of every slice (p99 of the walk 100-120 ms either way); a pass over the 7.8M float32 cells costs
2.3 ms reading (a sum) and 3.5 ms copying here.

Cells outside the windows below ``window_level`` are set to the floor: they are at most ``window_level``
of the maximum (1e-9 in the best preset against the floor's 1e-12), and the filter's estimate, its
particles (the 500 most probable cells) and its covariance do not see them. The numpy forms
(:func:`support_boxes_numpy`, :func:`window_mask`) are the reference of the compiled ones
(:mod:`vizloc_bayes.observe` ``observe_boxes``), bit for bit.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vizloc_bayes.observe import Tables
from vizloc_msgs_py import jit

__all__ = [
    "attainable",
    "normalise_outside",
    "support_boxes",
    "support_boxes_numpy",
    "window_mask",
]


def support_boxes_numpy(
    cube: NDArray[np.float32], level: np.float32, margin: int
) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.float32]]:
    """Per physical slice of ``cube : (NT, NX, NY) float32`` the window ``[i0, i1, j0, j1)`` of its cells
    above ``level`` grown by ``margin`` cells and clipped to the slice (``(0, 0, 0, 0)``: none), with the
    slices' maxima and minima: ``(boxes (NT, 4) int64, peaks (NT,) float32, lows (NT,) float32)``."""
    nt, nx, ny = cube.shape
    boxes = np.zeros((nt, 4), dtype=np.int64)
    above: NDArray[np.bool_] = np.greater(cube, level)
    rows: NDArray[np.bool_] = np.asarray(above.any(axis=2), dtype=bool)
    cols: NDArray[np.bool_] = np.asarray(above.any(axis=1), dtype=bool)
    for k in np.flatnonzero(rows.any(axis=1)):
        i = np.flatnonzero(rows[k])
        j = np.flatnonzero(cols[k])
        boxes[k] = (
            max(0, i[0] - margin),
            min(nx, i[-1] + 1 + margin),
            max(0, j[0] - margin),
            min(ny, j[-1] + 1 + margin),
        )
    flat = cube.reshape(nt, -1)
    return boxes, flat.max(axis=1), flat.min(axis=1)


@jit.jit
def _support_boxes(
    cube: NDArray[np.float32],
    level: np.float32,
    margin: int,
    boxes: NDArray[np.int64],
    peaks: NDArray[np.float32],
    lows: NDArray[np.float32],
) -> None:
    """The loop of :func:`support_boxes`: one pass over the cube ``(NT, NX, NY)``."""
    nt, nx, ny = cube.shape
    for k in range(nt):
        peak = cube[k, 0, 0]
        low = peak
        i0, i1, j0, j1 = nx, -1, ny, -1
        for i in range(nx):
            line = cube[k, i]
            first, last = ny, -1
            for j in range(ny):
                v = line[j]
                peak = max(peak, v)
                low = min(low, v)
                if v > level:
                    if first == ny:
                        first = j
                    last = j
            if last >= 0:
                if i0 == nx:
                    i0 = i
                i1 = i
                j0 = min(j0, first)
                j1 = max(j1, last)
        peaks[k] = peak
        lows[k] = low
        if i1 < 0:
            boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3] = 0, 0, 0, 0
        else:
            boxes[k, 0] = max(0, i0 - margin)
            boxes[k, 1] = min(nx, i1 + 1 + margin)
            boxes[k, 2] = max(0, j0 - margin)
            boxes[k, 3] = min(ny, j1 + 1 + margin)


def support_boxes(
    cube: NDArray[np.float32], level: np.float32, margin: int
) -> tuple[NDArray[np.int64], NDArray[np.float32], NDArray[np.float32]]:
    """:func:`support_boxes_numpy`, in one compiled pass where numba is installed (the same numbers)."""
    if not jit.AVAILABLE:
        return support_boxes_numpy(cube, level, margin)
    nt = cube.shape[0]
    boxes = np.zeros((nt, 4), dtype=np.int64)
    peaks = np.empty(nt, dtype=np.float32)
    lows = np.empty(nt, dtype=np.float32)
    _support_boxes(cube, np.float32(level), int(margin), boxes, peaks, lows)
    return boxes, peaks, lows


def window_mask(boxes: NDArray[np.int64], nx: int, ny: int) -> NDArray[np.bool_]:
    """``(NT, NX, NY) bool``: the cells inside each slice's window ``boxes : (NT, 4)``."""
    mask = np.zeros((len(boxes), nx, ny), dtype=bool)
    for k, (i0, i1, j0, j1) in enumerate(boxes):
        mask[k, i0:i1, j0:j1] = True
    return mask


def attainable(t: Tables, bounds: tuple[np.float32, np.float32]) -> float:
    """An upper bound of the clamped ``log p`` of any cell for the image of ``t``: the best baseline plus
    each received colour's best correction (each at least 0: the colour unseen), clamped to ``bounds``."""
    best = float(t.baseline.max()) + float(np.maximum(t.corrections, 0.0).max(axis=1).sum())
    return float(np.clip(best, float(bounds[0]), float(bounds[1])))


@jit.jit
def _normalise_outside(
    cube: NDArray[np.float32],
    boxes: NDArray[np.int64],
    peaks: NDArray[np.float32],
    lows: NDArray[np.float32],
    top: np.float32,
    floor: np.float32,
) -> None:
    """The loop of :func:`normalise_outside` on ``cube : (NT, NX, NY)``."""
    nt, nx, ny = cube.shape
    zero = np.float32(0.0)
    for k in range(nt):
        i0, i1, j0, j1 = boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3]
        if i0 >= i1:
            if peaks[k] != floor or lows[k] != floor:
                cube[k].fill(floor)
            continue
        for i in range(nx):
            line = cube[k, i]
            if i < i0 or i >= i1:
                line.fill(floor)
                continue
            for j in range(j0):
                line[j] = floor
            for j in range(j0, j1):
                line[j] = min(max(line[j] - top, floor), zero)
            for j in range(j1, ny):
                line[j] = floor


def normalise_outside(
    cube: NDArray[np.float32],
    boxes: NDArray[np.int64],
    peaks: NDArray[np.float32],
    lows: NDArray[np.float32],
    top: np.float32,
    floor: np.float32,
) -> None:
    """In place on ``cube : (NT, NX, NY) float32``: the cells in the windows ``boxes`` to
    ``clip(v - top, floor, 0)``, every other cell to ``floor`` (a slice without a window whose maximum
    ``peaks`` and minimum ``lows`` are both the floor is left as it is: it is at the floor)."""
    if jit.AVAILABLE:
        _normalise_outside(cube, boxes, peaks, lows, np.float32(top), np.float32(floor))
        return
    mask = window_mask(boxes, cube.shape[1], cube.shape[2])
    inside = cube[mask] - np.float32(top)
    cube.fill(floor)
    cube[mask] = np.clip(inside, floor, np.float32(0.0))


def warm_up() -> None:
    """Compile (or load from numba's cache) the loops on a tiny cube."""
    if not jit.AVAILABLE:
        return
    cube = np.zeros((2, 2, 2), dtype=np.float32)
    boxes = np.zeros((2, 4), dtype=np.int64)
    peaks = np.zeros(2, dtype=np.float32)
    lows = np.zeros(2, dtype=np.float32)
    for part in (cube, cube[:, :1, :1]):  # the whole cube and a region of it (a strided view)
        _support_boxes(part, np.float32(-1.0), 1, boxes, peaks, lows)
        _normalise_outside(part, boxes, peaks, lows, np.float32(0.0), np.float32(-1.0))
