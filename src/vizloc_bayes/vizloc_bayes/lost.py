"""The coarse cube of a lost filter on a large field (issue 31, beyond the paper).

A filter that starts lost (or is reset) holds its belief over most of the cube for its first images: on
the SPL field (180 x 120 x 360 = 7,776,000 cells) the observation window (:mod:`vizloc_bayes.window`)
then covers every cell, and the heading motion moves and spreads hundreds of slices over the whole
field (``bench_bayes.py --spl spl``: 57 and 86 ms of motion, 48 and 64 ms of observation, on the second
and third image of the walk from lost). While it is lost the belief is carried by a coarse cube instead
(:class:`LostPhase`, :attr:`vizloc_bayes.params.BayesParams.coarse_factor` ``f`` > 1):

- the coarse cube is a grid of its own (:class:`vizloc_bayes.grid.BayesGrid`) with cells ``f`` times as
  large in x, y and heading (``f^3`` fewer: 90 x 60 x 180 for ``f`` = 2), the same preset, its kernel
  limits and floors in its cells (:func:`coarse_params`), no window, and the per-beacon deviation
  widened by the pixels a heading cell of it spans beyond a fine one (:func:`coarse_sigma`; a cell's
  ideal image is its centre's, ``f - 1`` fine heading cells from the ends of the cell);
- a fine cell's belief is its coarse cell's (cell ``(k, i, j)`` of the fine cube, stored with the
  offset ``f`` times the coarse one, lies in coarse cell ``(k // f, i // f, j // f)``): particles and
  metrics are the coarse cube's, :meth:`LostPhase.belief_slice` and :meth:`LostPhase.fine` give the
  fine cube's values;
- the estimate is the fine one where the belief is (:meth:`LostPhase._refined`): round the coarse mode,
  each fine cell's belief is its coarse cell's before the image plus its own (fine) log-likelihood of
  the image, and the fine estimate's window is taken round the best of them (the coarse cube's own
  estimate is 10-12 cm off on 10 cm cells, outside the 10 cm of "within");
- once the coarse belief is concentrated, that is once a fine windowed step would visit at most
  :data:`SETTLE_WORK` of the cube (:func:`work`: the slices holding cells above :data:`SETTLE_LEVEL`
  of the maximum times the area of the union of their boxes), the fine cube takes the coarse belief
  from before the image on the cells the image leaves above that level (the others at the floor, as the
  window rule holds the cells it leaves out; the floor elsewhere) and observes the image itself
  (:meth:`LostPhase.settle`, then the fine update under the window rule), and the filter goes on fine.
  The level is the motion's ``motion_threshold`` (1e-4), not ``window_level`` (1e-9): on the SPL walks
  the belief above 1e-9 spans most of the field for 5-7 images, above 1e-4 for 2-3, and the coarse
  cube's estimates are 10-12 cm off (its cells are 10 cm): handing over at 1e-9, seeds 1000-1011 at
  10 % motion noise (the preset's fixed motion noise, before the self-tuning one) held 0.959 of their
  images inside after against 0.980 without the coarse cube (RMSE 4.9 against 4.3 cm), at 1e-4 0.980
  (4.5 cm).

Cubes below :attr:`~vizloc_bayes.params.BayesParams.coarse_min_cells` (robocup's 1M) never use it: their
estimates are as before, bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vizloc_bayes import estimation, observe, window
from vizloc_bayes.params import BayesParams
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.geometry import PoseEstimate, wrap_angle

#: The fine grid a lost phase serves (:class:`vizloc_bayes.grid.BayesGrid`, which builds it): named, not
#: imported, so that the grid's piece does not import the grid back (no import circle, even for types).
FineGrid = Any

__all__ = ["SETTLE_WORK", "LostPhase", "applies", "coarse_params", "coarse_sigma", "work"]

#: The coarse cube hands over to the fine one once a fine step would visit at most this fraction of it.
SETTLE_WORK = 0.02
#: The cells the hand-over keeps (and counts in its work): above this belief relative to the maximum (at
#: least ``window_level``).
SETTLE_LEVEL = 1e-4


def applies(params: BayesParams, cells: int) -> bool:
    """Whether a cube of ``cells`` cells under ``params`` starts lost on the coarse cube."""
    return (
        params.coarse_factor > 1
        and cells >= params.coarse_min_cells
        and params.window_margin >= 0
        and params.normalised
        and params.sensor.model == "beacons"
        and params.motion_model == "heading"
        and params.memory == 1.0
    )


def coarse_sigma(params: BayesParams, camera: Camera) -> float:
    """The per-beacon pixel deviation of the coarse cube: the fine one and the pixels of ``f - 1`` fine
    heading cells (``width / alpha`` pixels a radian) in quadrature."""
    pixels = (
        (params.coarse_factor - 1) * math.radians(params.angle_resolution_deg) * camera.width / camera.alpha
    )
    return math.hypot(params.sensor.sigma, pixels)


def coarse_params(params: BayesParams, camera: Camera) -> BayesParams:
    """``params`` for the coarse cube: cells ``f`` times as large, the limits and floors in its cells, no
    window, no coarse cube of its own, the deviation of :func:`coarse_sigma`."""
    f = params.coarse_factor
    return replace(
        params,
        resolution=params.resolution * f,
        angle_resolution_deg=params.angle_resolution_deg * f,
        sensor=replace(params.sensor, sigma=coarse_sigma(params, camera)),
        blur_floor_cells=params.blur_floor_cells / f,
        blur_max_cells=max(1, math.ceil(params.blur_max_cells / f)),
        blur_max_heading_cells=max(1, math.ceil(params.blur_max_heading_cells / f)),
        estimate_window_cells=max(1, math.ceil(params.estimate_window_cells / f)),
        window_margin=-1,
        coarse_factor=1,
    )


def work(cube: NDArray[np.float32], level: np.float32) -> tuple[float, tuple[int, int, int, int] | None]:
    """The fraction of ``cube : (NT, NX, NY)`` a windowed step would visit (the slices with a cell above
    ``level`` times the area of the union of their boxes), and that union ``(i0, i1, j0, j1)`` (None: no
    cell above ``level``)."""
    boxes, _, _ = window.support_boxes(cube, level, 0)
    held = boxes[:, 0] < boxes[:, 1]
    if not held.any():
        return 0.0, None
    union = (
        int(boxes[held, 0].min()),
        int(boxes[held, 1].max()),
        int(boxes[held, 2].min()),
        int(boxes[held, 3].max()),
    )
    nt, nx, ny = cube.shape
    area = (union[1] - union[0]) * (union[3] - union[2])
    return float(np.count_nonzero(held)) * area / (nt * nx * ny), union


class LostPhase:
    """The coarse cube of a lost fine grid (see the module docstring); ``active`` while it carries the
    belief."""

    def __init__(self, fine: FineGrid) -> None:
        self.factor = fine.params.coarse_factor
        self.grid = type(fine)(fine.field, fine.camera, coarse_params(fine.params, fine.camera))
        if self.grid.nt * self.factor != fine.nt:
            raise ValueError(f"coarse_factor: {self.factor} does not divide the {fine.nt} headings")
        self.shape = fine.shape
        self.active = False
        #: The estimate of the last coarse image, in fine cells (:meth:`_refined`); None: the coarse one.
        self._estimate: PoseEstimate | None = None

    def start(self, fine: FineGrid) -> None:
        """Position unknown: the coarse cube uniform, carrying the belief; ``fine``'s cube at its floor
        (what :meth:`settle` leaves outside the region it writes)."""
        self.grid.reset()
        self._estimate = None
        fine.logodds.fill(fine.log_floor)
        self.active = True

    def predict(self, increment: NDArray[np.float64]) -> None:
        """The motion, on the coarse cube."""
        self.grid.predict(increment)
        self._estimate = None

    def update(self, fine: FineGrid, image: NDArray[np.uint8]) -> None:
        """The observation on the coarse cube; once that leaves it concentrated, the fine cube takes the
        coarse belief from before the image on the cells it keeps (:meth:`settle`) and observes the image
        itself, under the window rule."""
        prior = self.grid.logodds.copy()
        self.grid.update(image)
        level = np.float32(math.log(max(SETTLE_LEVEL, fine.params.window_level)))
        share, union = work(self.grid.logodds, level)
        if share <= SETTLE_WORK and union is not None:
            kept = self.grid.logodds > level
            self.settle(fine, union, np.where(kept, prior, fine.log_floor))
            fine.update(image)
            return
        self._estimate = self._refined(fine, prior, image)

    def _refined(self, fine: FineGrid, prior: NDArray[np.float32], image: NDArray[np.uint8]) -> PoseEstimate:
        """The estimate in fine cells round the coarse mode: the fine cells of the coarse mode's cell and
        its neighbours (the estimate's window further), each the coarse ``prior`` (before ``image``) of its
        coarse cell plus its own clamped log-likelihood of ``image``; the fine estimate's window round the
        best of the mode cell's own fine cells (:func:`vizloc_bayes.estimation.window_estimate`)."""
        coarse, f = self.grid, self.factor
        p = fine.params
        codes = fine._window_codes
        if codes is None:
            return coarse.estimate()
        nt, nx, ny = self.shape
        kc, ic, jc = estimation.mode(coarse.logodds, coarse._slice_peaks())
        hc = (kc + coarse.motion.offset) % coarse.nt
        half_xy, half_t = p.estimate_window_cells, round(p.estimate_window_deg / p.angle_resolution_deg)
        # fine headings (logical) and cells: the mode's cell, then twice the window on each side
        hs = (f * hc + np.arange(-2 * half_t, f + 2 * half_t)) % nt
        i0, i1 = max(0, f * ic - 2 * half_xy), min(nx, f * ic + f + 2 * half_xy)
        j0, j1 = max(0, f * jc - 2 * half_xy), min(ny, f * jc + f + 2 * half_xy)
        ii, jj = np.arange(i0, i1), np.arange(j0, j1)
        kk = (hs // f - coarse.motion.offset) % coarse.nt  # the coarse physical slice of each
        local = prior[kk[:, None, None], (ii // f)[None, :, None], (jj // f)[None, None, :]].astype(
            np.float32
        )
        cells = (hs[:, None, None] * (nx * ny) + ii[None, :, None] * ny + jj[None, None, :]).reshape(-1)
        t = observe.tables(codes, image, fine.sensor.beacons)
        log_p = t.baseline[codes.n_ideal[cells]]
        for r, c in enumerate(t.which):
            log_p += t.corrections[r][codes.codes[c, cells]]
        local += np.clip(log_p, *fine._bounds).reshape(local.shape)
        # the best fine cell of the coarse mode's cell, and the window round it
        a, b = 2 * half_t, 2 * half_t + f
        ci, cj = f * ic - i0, f * jc - j0
        inner = local[a:b, ci : ci + f, cj : cj + f]
        dk, di, dj = np.unravel_index(int(np.argmax(inner)), inner.shape)
        k, i, j = a + int(dk), ci + int(di), cj + int(dj)
        i_lo, j_lo = max(0, i - half_xy), max(0, j - half_xy)
        window = local[k - half_t : k + half_t + 1, i_lo : i + half_xy + 1, j_lo : j + half_xy + 1]
        mean, cov = estimation.window_estimate(
            window,
            (half_t, i - i_lo, j - j_lo),
            half_xy=half_xy,
            half_t=half_t,
            xs=fine.xs[i0 + i_lo : i0 + i + half_xy + 1],
            ys=fine.ys[j0 + j_lo : j0 + j + half_xy + 1],
            resolution=fine.resolution,
            dtheta=fine.dtheta,
        )
        theta = float(wrap_angle(int(hs[k]) * fine.dtheta + mean[2]))
        return PoseEstimate(np.array([mean[0], mean[1], theta]), cov)

    def _expand(self, part: NDArray[np.float32], out: NDArray[np.float32]) -> None:
        """``out : (NT, n, m)``, fine cells of every fine slice, from the coarse cells ``part`` they lie in
        (``out``'s cell ``(k, i, j)`` in ``part``'s ``(k // f, i // f, j // f)``)."""
        f = self.factor
        for a in range(f):
            for b in range(f):
                for c in range(f):
                    target = out[a::f, b::f, c::f]
                    target[...] = part[:, : target.shape[1], : target.shape[2]]

    def fine(self) -> NDArray[np.float32]:
        """The fine cube's values, ``(NT, NX, NY) float32`` in the fine grid's physical order (its offset
        ``f`` times the coarse one)."""
        out = np.empty(self.shape, dtype=np.float32)
        self._expand(self.grid.logodds, out)
        return out

    def settle(
        self,
        fine: FineGrid,
        union: tuple[int, int, int, int] | None = None,
        values: NDArray[np.float32] | None = None,
    ) -> None:
        """Hand the belief over to ``fine``: its cube the coarse ``values`` (default the coarse cube) on
        ``union`` (coarse cells; all when None) with the cells below ``window_level`` at the floor, the
        floor elsewhere; its motion state (offset, residuals) in its cells; its region the union's."""
        f = self.factor
        coarse = self.grid
        nt, nx, ny = self.shape
        if union is None:
            union = (0, coarse.nx, 0, coarse.ny)
        i0, i1 = union[0] * f, min(nx, union[1] * f)
        j0, j1 = union[2] * f, min(ny, union[3] * f)
        part = fine.logodds[:, i0:i1, j0:j1]  # the rest is at the floor (start)
        chosen = coarse.logodds if values is None else values
        self._expand(chosen[:, union[0] : union[1], union[2] : union[3]], part)
        low = part < np.float32(math.log(fine.params.window_level))
        part[low] = fine.log_floor
        state, source = fine.motion, coarse.motion
        state.offset = (source.offset * f) % nt
        # fine heading h lies in coarse heading h // f: the cell's centre is (f - 1) / 2 fine cells after
        # the coarse centre, which the residual carries
        state.residual_theta = source.residual_theta * f - (f - 1) / 2
        state.residual_xy[:] = np.repeat(source.residual_xy * f, f, axis=0)[:nt]
        fine._peaks = None
        fine._region = None if (i0, i1, j0, j1) == (0, nx, 0, ny) else (i0, i1, j0, j1)
        fine._best_log_p = coarse._best_log_p
        self.active = False

    def estimate(self) -> PoseEstimate:
        """The estimate in fine cells after an image (:meth:`_refined`), else the coarse cube's."""
        return self.grid.estimate() if self._estimate is None else self._estimate

    def particles(self, max_count: int) -> NDArray[np.float64]:
        """The coarse cube's most probable cells."""
        return self.grid.particles(max_count)

    def metrics(self) -> dict[str, float]:
        """The coarse cube's metrics, with ``coarse`` 1."""
        return {**self.grid.metrics(), "coarse": 1.0}

    def logical(self) -> NDArray[np.float32]:
        """The fine cube's values in logical heading order, ``(NT, NX, NY) float32``."""
        return np.roll(self.fine(), self.grid.motion.offset * self.factor, axis=0)

    def belief_slice(self, theta: float) -> NDArray[np.float64]:
        """The fine probabilities ``(NX, NY) float64`` of the slice nearest ``theta``: its coarse cell's."""
        f = self.factor
        nx, ny = self.shape[1:]
        coarse = self.grid.belief_slice(theta)
        return np.repeat(np.repeat(coarse, f, axis=0), f, axis=1)[:nx, :ny]
