"""Grid Bayes localization over the probability cube (paper section 2.1, eq. 1-4).

The cube holds one cell per pose ``(x, y, theta)``: ``NX x NY`` squares of
``resolution`` metres and ``NT`` headings of ``angle_resolution_deg`` (5 cm x 5 cm x 1
degree on ``robocup`` gives 58 x 48 x 360 = 1,002,240 cells). Cell ``(h, i, j)`` is the
pose ``((i + 1/2) res, (j + 1/2) res, h dtheta)``.

Each cell stores its log-odds ``log r_map`` (eq. 2: the odds of "the robot is here").
Every cell starts at probability 0.5 (``log r_map = 0``), which is also the a-priori
probability of eq. 3, so ``log r_apriori = 0``. A step is the motion, then the observation:

- **motion** (:mod:`vizloc_bayes.motion`): each heading slice translates by the odometry
  increment turned into its heading, sub-cell remainders kept; the headings roll by the
  rotation. Cells entering from outside the map take the prior (``entering_probability``).
  An optional blur (``motion_blur``, ``blur_floor_cells``, ``blur_floor_deg`` > 0) then
  convolves the odds with a Gaussian; 0 reproduces the paper.
- **observation** (eq. 1-3): the cell's odds are multiplied by the odds of the image's
  evidence and divided by the prior odds, ``log r_map += log r_obs - log r_apriori`` with
  ``r_obs = p / (1 - p)`` and ``p = p(image | cell)`` of the sensor model ``params.sensor``
  (:class:`vizloc_msgs_py.sensor.model.SensorModel`, evaluated on every cell through a
  :class:`vizloc_msgs_py.sensor.grid_cache.GridCache`; the paper's is ``exp(-d^2)``, ``d``
  the eq. 4 image distance in pixels, clamped to [0.000001, 0.999999]). The cube is then
  clamped to ``[logit cube_p_min, logit cube_p_max]`` (the paper's 0.000001 / 0.999999).

Beyond the paper: the **normalised-posterior mode** (``normalised = true``, Markov
localization proper; the ``robust`` preset). The cube then holds ``log bel``, the log of
the posterior of each cell up to a constant, kept with its maximum at 0:

- observation: ``log bel += log p(image | cell)`` (clamped by the sensor model: Bayes'
  rule with the likelihood itself, not its odds), then the maximum is subtracted and every
  cell is held at least at ``log belief_floor`` (a floor relative to the most probable
  cell, so that no pose is ever excluded: recovery from a kidnap). No saturating clamp: the
  evidence of many images keeps ordering the cells. With ``memory < 1`` the log-belief is
  first multiplied by ``memory`` (old evidence fades).
- motion: the same shift; cells entering from outside take the floor (the robot was not
  off the map); the blur convolves the probabilities ``exp(log bel)`` (not odds).

With ``adaptive_levels > 1`` (the best preset) the heading model's ``translation_blur`` and
``rotation_blur`` are scaled by a factor estimated online from each image's evidence
(:mod:`vizloc_bayes.adapt`): the belief as wide as the motion noise the images confirm.

Estimate (:mod:`vizloc_bayes.estimation`): the most probable cell, refined by the
odds-weighted mean of the cells in a window around it (``estimate_window_cells`` in x and
y, ``estimate_window_deg`` in heading); particles: the ``top_k`` most probable cells.

Speed. The ideal images of all cells are computed once at start-up
(:func:`vizloc_msgs_py.camera.grid_pixels`) into the :class:`GridCache`, which gives the
sensor model for every cell as a cached dense baseline plus a correction on the few cells
that see each colour received. The clamped log-odds of the observation are computed on the cells above
the sensor clamp's floor only (:func:`floored_log_odds_of`). In the normalised mode with the per-beacon
sensor model, where numba is installed, the observation is one compiled pass over the cube from each
cell's colour codes (:mod:`vizloc_bayes.observe`: the cache's log-likelihoods, clamped, summed into the
cube with each slice's maximum, bit for bit the numpy update). Headings are rolled by moving an index offset, not data;
equal translations of consecutive slices are applied as one block copy. On large cubes the best preset
observes and moves only the region round the belief (:mod:`vizloc_bayes.window`), and while lost on the
SPL field's cube carries the belief on a coarse cube (:mod:`vizloc_bayes.lost`).

Presets: :mod:`vizloc_bayes.params`.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vizloc_bayes import adapt, drive, estimation, lost, motion, observe, window
from vizloc_bayes.params import BEST, BayesParams
from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import Camera, grid_pixels
from vizloc_msgs_py.errors import ImageError, ParameterError
from vizloc_msgs_py.geometry import PoseEstimate, wrap_angle
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.sensor.grid_cache import GridCache

__all__ = ["BayesGrid", "floored_log_odds_of", "log_odds_of", "logit"]

#: What :meth:`BayesGrid.observation_key` returns: the map, camera, cells and penalty.
ObservationKey = tuple[str, float, float, bytes, bytes, Camera, float, float, float]

_FLOOR_LANES = 64  # elements of the array the floor's log-odds is computed in (several SIMD widths)


def logit(p: float) -> float:
    """``log(p / (1 - p))``: the log-odds of a probability."""
    return math.log(p) - math.log1p(-p)


def log_odds_of(log_p: NDArray[np.float32]) -> NDArray[np.float32]:
    """``log(p / (1 - p))`` from ``log p : (N,) float32`` (``p < 1``), in place; returns it."""
    tail = np.expm1(log_p)  # p - 1, accurate near p = 1
    np.negative(tail, out=tail)
    np.log(tail, out=tail)
    log_p -= tail
    return log_p


def floored_log_odds_of(log_p: NDArray[np.float32], floor: np.float32) -> NDArray[np.float32]:
    """:func:`log_odds_of` of ``log p : (N,) float32`` clamped from below at ``floor``, in place; returns it.

    The same values bit for bit, but only the cells above the floor go through ``expm1`` and ``log``
    (gathered, computed, put back) and the floor's log-odds is computed once for all the others. A
    clamped likelihood takes few distinct values per image (the paper's ``e^{-d^2}``: 1 to 9 on the
    robocup walk, ``bench_bayes``'s inputs), and most cells sit at the floor: 0.1-0.5 % of the cells
    are above it when the image holds a beacon, 14 % when it holds none (the cells that see nothing
    either). On the robocup cube that is 0.5 ms against 14.5 ms for the whole cube (``timeit``).
    """
    live = np.flatnonzero(log_p > floor)
    values = log_odds_of(log_p[live])
    # the floor's value through the same vectorised loop as the whole-cube form (a lone element
    # could take another code path)
    log_p.fill(log_odds_of(np.full(_FLOOR_LANES, floor, dtype=np.float32))[0])
    log_p[live] = values
    return log_p


def _cells(extent: float, resolution: float) -> int:
    """Number of cells covering ``extent`` (a whole number when it divides, else rounded up)."""
    ratio = extent / resolution
    return max(1, round(ratio) if abs(ratio - round(ratio)) < 1e-6 else math.ceil(ratio))


class BayesGrid:
    """The probability cube of grid Bayes localization; implements the Localizer protocol.

    Storage: ``logodds : (NT, NX, NY) float32`` in *physical* heading order; physical slice
    ``k`` holds logical heading ``(k + offset) mod NT`` (``motion.offset``, a
    :class:`~vizloc_bayes.motion.MotionState`), so a rotation moves the offset, not data.
    :meth:`logical_logodds` gives the cube in logical order. The cube is written by the methods,
    which keep its slices' maxima from an update to the next change, so the estimate, particles,
    metrics and the next motion update need no pass over the cube to find them.
    """

    def __init__(
        self,
        field: FieldMap,
        camera: Camera | None = None,
        params: BayesParams | None = None,
        observation: GridCache | None = None,
    ) -> None:
        """``observation``: the sensor cache of an equal cube (same map, camera, cells and
        penalty) to share instead of building one; see :meth:`observation_key`. Without
        ``params``, the best configuration (:data:`vizloc_bayes.params.BEST`)."""
        self.field = field
        self.camera = Camera() if camera is None else camera
        self._configure(BEST if params is None else params, observation)
        self.logodds = np.zeros(self.shape, dtype=np.float32)
        self.motion = motion.MotionState.zeros(self.nt)
        if self._lost is not None:
            self._lost.start(self)

    def _configure(self, params: BayesParams, observation: GridCache | None) -> None:
        """Everything that follows from ``params`` (and the map and camera), but the belief."""
        field = self.field
        self.params = p = params
        self.resolution = p.resolution
        self.dtheta = math.radians(p.angle_resolution_deg)
        self.nx = _cells(field.width, p.resolution)
        self.ny = _cells(field.height, p.resolution)
        self.nt = round(360.0 / p.angle_resolution_deg)
        self.shape = (self.nt, self.nx, self.ny)
        self.size = self.nt * self.nx * self.ny
        self.xs: NDArray[np.float64] = (np.arange(self.nx, dtype=np.float64) + 0.5) * p.resolution
        self.ys: NDArray[np.float64] = (np.arange(self.ny, dtype=np.float64) + 0.5) * p.resolution
        self.thetas: NDArray[np.float64] = np.asarray(wrap_angle(np.arange(self.nt) * self.dtheta))
        self.l_min = np.float32(logit(p.cube_p_min))
        self.l_max = np.float32(logit(p.cube_p_max))
        self.sensor = p.sensor
        #: The lowest and highest ``log p`` the sensor's clamp leaves (as :meth:`SensorModel.clamp` writes them).
        bounds = p.sensor.clamp(np.array([-np.inf, np.inf], dtype=np.float32))
        self._bounds = (bounds[0], bounds[1])
        self._log_p_floor = bounds[0]
        self.l_enter = float(np.clip(logit(p.entering_probability), self.l_min, self.l_max))
        self.log_floor = np.float32(math.log(p.belief_floor))
        if p.normalised:  # the floor bounds the cube from below; there is no ceiling
            self.l_min, self.l_max = self.log_floor, np.float32(0.0)
            self.l_enter = float(self.log_floor)
        self.log_r_apriori = 0.0  # the prior 0.5: r_apriori = 1
        if observation is None:
            pixels = grid_pixels(field.beacon_xy, self.xs, self.ys, self.thetas, self.camera)
            observation = GridCache(
                pixels.reshape(self.size, -1), field.beacon_colour_ids, self.camera.width, p.sensor.penalty
            )
            del pixels
        elif observation.size != self.size or observation.penalty != p.sensor.penalty:
            raise ParameterError(
                f"observation: built for {observation.size} cells and penalty {observation.penalty:g}, "
                f"the cube has {self.size} and {p.sensor.penalty:g}"
            )
        self.observation = observation
        #: The per-beacon observation's colour codes (:mod:`vizloc_bayes.observe`), for its compiled pass
        #: in the normalised mode; None where it does not apply (eq. 4, the clamped odds, no numba).
        self._codes: observe.ColourCodes | None = None
        if p.normalised and p.sensor.model == "beacons" and jit.AVAILABLE:
            self._codes = observe.codes_of(observation)
            observe.warm_up()
        #: The observation window (:mod:`vizloc_bayes.window`): its colour codes (for the image's tables),
        #: or None where the rule does not apply (off, a smaller cube, not normalised or not per beacon).
        self._window_codes: observe.ColourCodes | None = None
        if (
            p.window_margin >= 0
            and p.normalised
            and p.sensor.model == "beacons"
            and self.size >= p.window_min_cells
        ):
            self._window_codes = observe.codes_of(observation)
            window.warm_up()
        #: Whether the last observation under the window rule went over the whole cube (its fallback).
        self.observed_whole = True
        self._buffer = np.empty(self.size, dtype=np.float32)  # log p of the update, then metrics() scratch
        self._best_log_p = float("nan")
        #: The slices' maxima (:func:`estimation.slice_peaks`) of the cube as it is, kept from the
        #: update to the next change, for the estimate, particles, metrics and the next motion
        #: update (each a pass over the cube otherwise); None when not known.
        self._peaks: NDArray[np.float32] | None = None
        self._blur_buffer: NDArray[np.float32] | None = None
        self._drive: drive.Scratch | None = None
        #: The window rule's region ``(i0, i1, j0, j1)``: every cell of the cube outside it (in x and y, in
        #: every slice) is exactly at the belief floor; None when not known (the whole cube).
        self._region: tuple[int, int, int, int] | None = None
        #: The coarse cube of a lost filter (:mod:`vizloc_bayes.lost`), or None where it does not apply.
        self._lost = lost.LostPhase(self) if lost.applies(p, self.size) else None
        #: The self-tuning motion noise (:mod:`vizloc_bayes.adapt`), or None where it is off.
        self.noise_scale: adapt.NoiseScale | None = None
        if p.motion_model == "heading" and p.adaptive_levels > 1:
            self.noise_scale = adapt.NoiseScale.geometric(
                p.adaptive_levels, p.adaptive_low, p.adaptive_mixing
            )
        #: The estimate of the cube as it is (None: not known), and the last motion's Gaussian view for
        #: the noise scale's update: ``(m_pred, covs of the levels, cov used)``.
        self._estimate: PoseEstimate | None = None
        self._pending: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None = None

    @staticmethod
    def observation_key(field: FieldMap, camera: Camera, params: BayesParams) -> ObservationKey:
        """What the sensor cache depends on: cubes with equal keys can share one."""
        return (
            field.name,
            field.width,
            field.height,
            field.beacon_xy.tobytes(),
            field.beacon_colour_ids.tobytes(),
            camera,
            params.resolution,
            params.angle_resolution_deg,
            params.sensor.penalty,
        )

    def reconfigure(self, params: BayesParams) -> bool:
        """New parameters from the next step on; returns whether the belief is kept.

        With the same cells (``resolution``, ``angle_resolution_deg``) and mode (``normalised``) the
        cube and its motion state are kept (clamped to the new bounds; the sensor cache is rebuilt
        only for a new ``sensor.penalty``): every other parameter simply acts on the next step.
        Otherwise the cube is built anew, position unknown (False).
        """
        old = self.params
        if self._lost is not None and self._lost.active:
            self._lost.settle(self)
        self._peaks = None
        self._region = None
        self._estimate = None
        self._pending = None
        cells = ("resolution", "angle_resolution_deg", "normalised")
        if any(getattr(old, name) != getattr(params, name) for name in cells):
            self._configure(params, None)
            self.logodds = np.zeros(self.shape, dtype=np.float32)
            self.motion = motion.MotionState.zeros(self.nt)
            if self._lost is not None:
                self._lost.start(self)
            return False
        same_cache = old.sensor.penalty == params.sensor.penalty
        self._configure(params, self.observation if same_cache else None)
        np.clip(self.logodds, self.l_min, self.l_max, out=self.logodds)
        return True

    # -- Localizer protocol ---------------------------------------------------------------
    def reset(self) -> None:
        """Position unknown: every cell back to probability 0.5."""
        self.logodds.fill(0.0)
        self.motion.reset()
        self._best_log_p = float("nan")
        self._peaks = None
        self._region = None
        self._estimate = None
        self._pending = None
        if self.noise_scale is not None:
            self.noise_scale.reset()
        if self._lost is not None:
            self._lost.start(self)

    def initialize(self, pose: NDArray[np.float64], cov: NDArray[np.float64]) -> None:
        """Concentrate the cube around ``pose (3,)``: log-odds ``l_max - m^2 / 2`` (``m`` the
        Mahalanobis distance under ``cov (3, 3)`` plus the cell variance), clamped."""
        self.reset()
        if self._lost is not None:
            self._lost.active = False
        pose = np.asarray(pose, dtype=np.float64).reshape(3)
        cov = np.asarray(cov, dtype=np.float64).reshape(3, 3)
        cov = cov + np.diag(estimation.cell_variance(self.resolution, self.dtheta))
        info = np.linalg.inv(cov)
        dx = (self.xs - pose[0])[None, :, None]
        dy = (self.ys - pose[1])[None, None, :]
        dt = np.asarray(wrap_angle(self.thetas - pose[2]))[:, None, None]
        m2 = (
            info[0, 0] * dx * dx
            + info[1, 1] * dy * dy
            + info[2, 2] * dt * dt
            + 2 * info[0, 1] * dx * dy
            + 2 * info[0, 2] * dx * dt
            + 2 * info[1, 2] * dy * dt
        )
        self.logodds[:] = np.clip(self.l_max - 0.5 * m2, self.l_min, self.l_max)
        self._peaks = None
        self._region = None
        self._estimate = None
        self._pending = None

    def step(self, increment: NDArray[np.float64], image: NDArray[np.uint8]) -> None:
        """Motion ``increment (forward, lateral, rotation)`` then the observation ``image (W,) uint8``."""
        self.predict(increment)
        self.update(image)

    def estimate(self) -> PoseEstimate:
        """The mode refined by the odds-weighted window around it (:mod:`vizloc_bayes.estimation`); kept
        until the cube changes."""
        if self._lost is not None and self._lost.active:
            return self._lost.estimate()
        if self._estimate is None:
            self._estimate = self._window_estimate()
        return self._estimate

    def _window_estimate(self) -> PoseEstimate:
        """:meth:`estimate`, computed."""
        p = self.params
        k, i, j = estimation.mode(self.logodds, self._slice_peaks())
        half_t = round(p.estimate_window_deg / p.angle_resolution_deg)
        mean, cov = estimation.window_estimate(
            self.logodds,
            (k, i, j),
            half_xy=p.estimate_window_cells,
            half_t=half_t,
            xs=self.xs,
            ys=self.ys,
            resolution=self.resolution,
            dtheta=self.dtheta,
        )
        h = (k + self.motion.offset) % self.nt
        theta = float(wrap_angle(h * self.dtheta + mean[2]))
        return PoseEstimate(np.array([mean[0], mean[1], theta]), cov)

    def particles(self, max_count: int) -> NDArray[np.float64]:
        """The ``min(max_count, top_k)`` most probable cells as poses ``(K, 3)``, most probable first."""
        if self._lost is not None and self._lost.active:
            return self._lost.particles(max_count)
        count = min(int(max_count), self.params.top_k, self.size)
        if count <= 0:
            return np.zeros((0, 3))
        top = estimation.top_indices(self.logodds.reshape(-1), count, self._slice_peaks())
        k, i, j = np.unravel_index(top, self.shape)
        h = (k + self.motion.offset) % self.nt
        return np.stack([self.xs[i], self.ys[j], self.thetas[h]], axis=1)

    def metrics(self) -> dict[str, float]:
        """``max_probability`` of the cube (normalised mode: the posterior probability of the
        most probable cell, the cube summing to 1), ``mode_cells`` (cells within 1e-3 of the
        maximum), ``floor_fraction`` (cells at the floor: p_min, or the belief floor) and
        ``best_log_p`` (the largest unclamped log-likelihood of the last image over all cells).

        Only the slices with a cell above the floor are read cell by cell: every cell of the others
        is at the floor (``l_min``: the cube's clamp, or the belief floor), so they count whole,
        each cell ``exp(l_min - max)`` in the normalised sum.
        """
        if self._lost is not None and self._lost.active:
            return self._lost.metrics()
        peaks = self._slice_peaks()
        top32 = peaks.max()
        top = float(top32)
        cube = self.logodds.reshape(self.nt, -1)
        per = cube.shape[1]
        band = self.l_min + np.float32(1e-3)  # "at the floor": within 1e-3 of it
        floor_cells = per * int(np.count_nonzero(peaks <= band))
        for a, b in estimation.slice_runs(peaks > band):
            floor_cells += int(np.count_nonzero(cube[a:b] <= band))
        if self.params.normalised:
            max_probability = 1.0 / self._belief_total(peaks, top32)
        else:
            max_probability = 1.0 / (1.0 + math.exp(-top))
        return {
            "max_probability": max_probability,
            "mode_cells": float(len(estimation.cells_at_least(self.logodds, peaks, np.float32(top - 1e-3)))),
            "floor_fraction": floor_cells / self.size,
            "best_log_p": self._best_log_p,
        }

    def _slice_peaks(self) -> NDArray[np.float32]:
        """The cube's :func:`estimation.slice_peaks` (``(NT,) float32``, physical order), kept until
        the cube changes (see ``_peaks``)."""
        if self._peaks is None:
            self._peaks = estimation.slice_peaks(self.logodds)
        return self._peaks

    def _belief_total(self, peaks: NDArray[np.float32], top: np.float32) -> float:
        """Normalised mode: ``sum exp(cube - top)`` over the cells, ``peaks`` the slices' maxima.

        A cell at the floor adds ``exp(l_min - top)``, so those are counted, not exponentiated: in a
        slice above the floor, the cells off the floor are gathered for ``exp`` when they are at most
        half of them (after the first images most cells are at the floor); else the slices go whole, in
        the update's scratch (free between images). A slice whose peak is at or below the floor counts
        as all at it, as the metrics' docstring says.
        """
        cube = self.logodds.reshape(self.nt, -1)
        per = cube.shape[1]
        at_floor = math.exp(float(self.l_min) - float(top))
        above = peaks > self.l_min
        total = per * int(np.count_nonzero(~above)) * at_floor
        for a, b in estimation.slice_runs(above):
            block = cube[a:b].reshape(-1)
            live = block != self.l_min
            count = int(np.count_nonzero(live))
            if 2 * count <= block.size:
                values = block[live]
                values -= top
                total += (block.size - count) * at_floor
                total += float(np.exp(values, out=values).sum(dtype=np.float64))
            else:
                scaled = self._buffer[: block.size]
                np.subtract(block, top, out=scaled)
                total += float(np.exp(scaled, out=scaled).sum(dtype=np.float64))
        return total

    # -- the two updates ------------------------------------------------------------------
    def predict(self, increment: NDArray[np.float64]) -> None:
        """Motion update: shift each heading slice by ``increment`` rotated into its heading,
        then roll the headings by the rotation (sub-cell remainders kept), then the blur."""
        forward, lateral, rotation = (float(v) for v in np.asarray(increment, dtype=np.float64).reshape(3))
        if forward == 0.0 and lateral == 0.0 and rotation == 0.0:
            return
        if self._lost is not None and self._lost.active:
            self._lost.predict(np.array([forward, lateral, rotation]))
            return
        p = self.params
        heading = p.motion_model == "heading"
        scale = 1.0
        if self.noise_scale is not None:
            scale = adapt.blur_scale(
                self.noise_scale.value(),
                p.adaptive_margin,
                p.adaptive_knee,
                self.noise_scale.upper(adapt.KNEE_QUANTILE) if p.adaptive_knee > 0.0 else None,
            )
            self._pending = self._motion_view((forward, lateral, rotation), scale)
        peaks, self._peaks = self._peaks, None  # what the motion is given, and then no longer true
        self._estimate = None
        sigma_xy, sigma_t = self._sigmas((forward, lateral, rotation), scale)
        if heading:  # the heading motion model (vizloc_bayes.drive): moves and spreads in one
            cube, scratch = self.logodds, self._drive
            region, self._region = self._region, None
            if region is not None:  # the window rule: only the region, grown by what the motion reaches
                reach = math.ceil(math.hypot(forward, lateral) / self.resolution) + p.blur_max_cells + 2
                i0, i1, j0, j1 = region
                region = (
                    max(0, i0 - reach),
                    min(self.nx, i1 + reach),
                    max(0, j0 - reach),
                    min(self.ny, j1 + reach),
                )
                if region == (0, self.nx, 0, self.ny):
                    region = None
                else:
                    cube = cube[:, region[0] : region[1], region[2] : region[3]]
                    scratch = drive.Scratch.for_shape(cube.shape)
            if scratch is None:
                scratch = self._drive = drive.Scratch.for_shape(self.shape)
            drive.predict(
                cube,
                self.motion,
                (forward, lateral, rotation),
                resolution=self.resolution,
                dtheta=self.dtheta,
                sigma_xy=sigma_xy,
                sigma_t=sigma_t,
                max_cells=p.blur_max_cells,
                max_heading_cells=p.blur_max_heading_cells,
                belief_floor=p.belief_floor,
                threshold=p.motion_threshold,
                scratch=scratch,
                peaks=peaks,
            )
            self._region = region
            return
        motion.shift(
            self.logodds,
            self.motion,
            (forward, lateral, rotation),
            resolution=self.resolution,
            dtheta=self.dtheta,
            entering=self.l_enter,
        )
        if p.motion_blur > 0.0 or p.blur_floor_cells > 0.0 or p.blur_floor_deg > 0.0:
            self.blur(sigma_xy, sigma_t)

    def _sigmas(self, increment: tuple[float, float, float], scale: float) -> tuple[float, float]:
        """The motion's blur sigmas ``(sigma_xy, sigma_t)`` in cells (:func:`motion.blur_sigmas`), the
        heading model's fractions times ``scale``."""
        p = self.params
        heading = p.motion_model == "heading"
        forward, lateral, rotation = increment
        return motion.blur_sigmas(
            forward,
            lateral,
            rotation,
            resolution=self.resolution,
            dtheta=self.dtheta,
            motion_blur=scale * p.translation_blur if heading else p.motion_blur,
            rotation_blur=scale * p.rotation_blur if heading else None,
            floor_cells=p.blur_floor_cells,
            floor_heading_cells=p.blur_floor_deg / p.angle_resolution_deg,
        )

    def _motion_view(
        self, increment: tuple[float, float, float], scale: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The Gaussian view of one motion for the noise scale (:mod:`vizloc_bayes.adapt`): the estimate
        moved by ``increment``, and its covariance spread by each level's noise and by ``scale``'s."""
        assert self.noise_scale is not None
        before = self.estimate()
        m_pred, carried = adapt.predicted(before.pose, self._view_cov(before), increment)
        travel = math.atan2(increment[1], increment[0])

        def cov(level: float) -> NDArray[np.float64]:
            sigma_xy, sigma_t = self._sigmas(increment, level)
            q = adapt.motion_covariance(
                float(before.pose[2]), travel, sigma_xy * self.resolution, sigma_t * self.dtheta
            )
            return carried + q

        covs = np.stack([cov(float(level)) for level in self.noise_scale.levels])
        return m_pred, covs, cov(scale)

    def _adapt(self) -> None:
        """After an observation: the noise scale's posterior weighed by the image's evidence
        (:mod:`vizloc_bayes.adapt`), where the last motion's Gaussian view holds."""
        pending, self._pending = self._pending, None
        if self.noise_scale is None or pending is None:
            return
        m_pred, covs, used = pending
        after = self.estimate()
        after_cov = self._view_cov(after)
        if adapt.usable(m_pred, used, after.pose, after_cov):
            self.noise_scale.update(adapt.log_evidence(covs, used, m_pred, after.pose, after_cov))

    def _view_cov(self, estimate: PoseEstimate) -> NDArray[np.float64]:
        """The estimate's covariance as the noise scale's Gaussian view reads it: floored in every
        direction of (x, y, heading) at a cell's spread (:func:`estimation.floored_covariance`); the
        published one floors its position and heading only, and the view inverts it (a direction left
        narrow there would weigh the noise levels with information no cell resolves)."""
        return estimation.floored_covariance(
            estimate.cov, estimation.cell_variance(self.resolution, self.dtheta)
        )

    def update(self, image: NDArray[np.uint8]) -> None:
        """Observation update (eq. 1-3) with the received ``image (W,) uint8``."""
        image = np.asarray(image)
        if image.dtype != np.uint8:
            raise ImageError(f"image must be uint8 colour ids, got {image.dtype}")
        if self._lost is not None and self._lost.active:
            self._lost.update(self, image)
            return
        self._estimate = None
        self._observe(image)
        self._adapt()

    def _observe(self, image: NDArray[np.uint8]) -> None:
        """:meth:`update` on a checked image."""
        self._peaks = None
        region, self._region = self._region, None
        if self.params.normalised:  # log bel = memory log bel + log p, then the maximum to 0 and the floor
            if self.params.memory < 1.0:
                self.logodds *= np.float32(self.params.memory)
            if self._window_codes is not None:
                self._update_window(image, self._window_codes, region if self.params.memory == 1.0 else None)
                return
            if self._codes is not None:  # the same sum and slice maxima in one compiled pass
                peaks = np.empty(self.nt, dtype=np.float32)
                self._best_log_p = observe.observe(
                    self._codes,
                    image,
                    self.sensor.beacons,
                    self.logodds,
                    self.motion.offset,
                    self._bounds,
                    peaks,
                )
            else:
                log_p = self.sensor.grid_log_likelihoods(self.observation, image, out=self._buffer)
                self._best_log_p = float(log_p.max())
                self.sensor.clamp(log_p)
                self._add_logical(log_p)
                peaks = estimation.slice_peaks(self.logodds)  # the cube's maximum is theirs
            top = peaks.max()
            # the floor by clip with the (harmless) ceiling 0: numpy's two-sided clip is vectorised, a
            # maximum with a scalar here is 3x slower; compiled, the subtraction and the clip are one pass
            observe.normalise(self.logodds, top, self.log_floor)
            # the same subtraction and clip, both monotonic, take each slice's maximum to its new one
            peaks -= top
            self._peaks = np.clip(peaks, self.log_floor, np.float32(0.0), out=peaks)
            return
        log_p = self.sensor.grid_log_likelihoods(self.observation, image, out=self._buffer)
        self._best_log_p = float(log_p.max())
        self.sensor.clamp(log_p)
        increment = floored_log_odds_of(log_p, self._log_p_floor)
        if self.log_r_apriori != 0.0:
            increment -= np.float32(self.log_r_apriori)
        self._add_logical(increment)
        np.clip(self.logodds, self.l_min, self.l_max, out=self.logodds)

    def _update_window(
        self, image: NDArray[np.uint8], codes: observe.ColourCodes, region: tuple[int, int, int, int] | None
    ) -> None:
        """The normalised observation under the window rule (:mod:`vizloc_bayes.window`): compiled where
        numba is installed (:func:`vizloc_bayes.observe.observe_boxes`), else from the grid cache's
        log-likelihoods of every cell, masked (the reference: the same bits). ``region``: where the cells
        off the floor are (``self._region``; None: anywhere); after a windowed update, the windows' union."""
        p = self.params
        cube = self.logodds
        i0, i1, j0, j1 = (0, self.nx, 0, self.ny) if region is None else region
        part = cube[:, i0:i1, j0:j1]
        local, before, lows = window.support_boxes(
            part, np.float32(math.log(p.window_level)), p.window_margin
        )
        boxes = local.copy()
        held = boxes[:, 0] < boxes[:, 1]
        boxes[held] += np.array([i0, i0, j0, j0])
        # the slices' maxima over the cube: the cells outside the region are at the floor
        before_all = before if region is None else np.maximum(before, self.log_floor)
        t = observe.tables(codes, image, self.sensor.beacons)
        wanted = window.attainable(t, self._bounds) - p.window_gap
        top_before = float(before_all.max())
        if self._codes is not None:
            peaks = np.empty(self.nt, dtype=np.float32)
            best = observe.observe_boxes(codes, t, cube, self.motion.offset, self._bounds, boxes, True, peaks)
            whole = not float(peaks.max()) - top_before >= wanted
            if whole:
                rest = observe.observe_boxes(
                    codes, t, cube, self.motion.offset, self._bounds, boxes, False, peaks
                )
                best = max(best, rest)
        else:
            log_p = self.sensor.grid_log_likelihoods(self.observation, image, out=self._buffer)
            raw = np.roll(log_p.reshape(self.shape), -self.motion.offset, axis=0)  # physical order
            clamped = self.sensor.clamp(raw.copy())
            mask = window.window_mask(boxes, self.nx, self.ny)
            cube[mask] += clamped[mask]
            inside = np.where(mask, cube, np.float32(-np.inf)).reshape(self.nt, -1)
            peaks = inside.max(axis=1)
            best = float(raw[mask].max()) if mask.any() else -math.inf
            whole = not float(peaks.max()) - top_before >= wanted
            if whole:
                cube[~mask] += clamped[~mask]
                peaks = estimation.slice_peaks(cube)
                best = float(raw.max())
        self._best_log_p = best
        top = peaks.max()
        if whole:
            observe.normalise(cube, top, self.log_floor)
        else:
            window.normalise_outside(part, local, before, lows, top, self.log_floor)
            if held.any():
                self._region = (
                    int(boxes[held, 0].min()),
                    int(boxes[held, 1].max()),
                    int(boxes[held, 2].min()),
                    int(boxes[held, 3].max()),
                )
        peaks -= top
        self._peaks = np.clip(peaks, self.log_floor, np.float32(0.0), out=peaks)
        self.observed_whole = whole

    def _add_logical(self, values: NDArray[np.float32]) -> None:
        """Add ``values : (N,)`` in logical cell order to the (physically rolled) cube."""
        cube = self.logodds.reshape(self.nt, -1)
        rows = values.reshape(self.nt, -1)
        o = self.motion.offset  # physical k holds logical (k + o) mod NT
        cube[: self.nt - o] += rows[o:]
        if o:
            cube[self.nt - o :] += rows[:o]

    def blur(self, sigma_xy: float, sigma_t: float) -> None:
        """Convolve the belief with a Gaussian of sigma ``sigma_xy`` cells in x and y and
        ``sigma_t`` cells in heading (:func:`vizloc_bayes.motion.blur`)."""
        self._peaks = None
        self._region = None
        self._estimate = None
        self._pending = None
        if self._blur_buffer is None:
            self._blur_buffer = np.empty_like(self.logodds)
        p = self.params
        motion.blur(
            self.logodds,
            sigma_xy,
            sigma_t,
            max_cells=p.blur_max_cells,
            max_heading_cells=p.blur_max_heading_cells,
            normalised=p.normalised,
            l_min=self.l_min,
            l_max=self.l_max,
            buffer=self._blur_buffer,
        )

    # -- views ----------------------------------------------------------------------------
    def logical_logodds(self) -> NDArray[np.float32]:
        """A copy of the cube in logical heading order, ``(NT, NX, NY) float32``."""
        if self._lost is not None and self._lost.active:
            return self._lost.logical()
        return np.roll(self.logodds, self.motion.offset, axis=0)

    def belief_slice(self, theta: float) -> NDArray[np.float64]:
        """Probabilities ``(NX, NY) float64`` of the slice at the heading nearest ``theta``."""
        if self._lost is not None and self._lost.active:
            return self._lost.belief_slice(theta)
        h = round(float(wrap_angle(theta)) / self.dtheta) % self.nt
        k = (h - self.motion.offset) % self.nt
        slice_: NDArray[np.float64] = 1.0 / (1.0 + np.exp(-self.logodds[k].astype(np.float64)))
        return slice_
