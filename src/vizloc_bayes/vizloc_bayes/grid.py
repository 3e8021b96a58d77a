"""Grid Bayes localization over the probability cube (paper section 2.1, eq. 1-4).

The cube holds one cell per pose ``(x, y, theta)``: ``NX x NY`` squares of
``resolution`` metres and ``NT`` headings of ``angle_resolution_deg`` (5 cm x 5 cm x 1
degree on ``robocup`` gives 58 x 48 x 360 = 1,002,240 cells). Cell ``(h, i, j)`` is the
pose ``((i + 1/2) res, (j + 1/2) res, h dtheta)``.

Each cell stores its log-odds ``log r_map`` (eq. 2). Every cell starts at probability
0.5 (``log r_map = 0``), which is also the a-priori probability of eq. 3, so
``log r_apriori = 0``. The two updates are:

- **observation** (eq. 1-3): ``log r_map += log r_obs - log r_apriori`` with
  ``r_obs = p / (1 - p)``, ``p = p(image | cell)`` of the sensor model
  (:class:`vizloc_msgs_py.sensor.model.SensorModel`, parameters ``sensor.*``; the paper's is
  ``exp(-d^2)`` with ``d`` the eq. 4 image distance, pixels, between the cell's ideal image
  and the received one, clamped to [0.000001, 0.999999]). The cube is then clamped to
  ``[logit cube_p_min, logit cube_p_max]`` (the paper's 0.000001 / 0.999999).
- **motion** (paper: "a forward movement of 10 cells causes the corresponding
  displacement of the robot's evidence"): each heading slice translates by the
  odometry increment rotated into that slice's heading, in whole cells; the part
  smaller than a cell is kept per slice and added to the next motion, so slow motion
  is not lost. The heading axis then rolls by the rotation, likewise keeping the
  fraction. Cells entering from outside the map take the prior (log-odds 0; the
  parameter ``entering_probability`` changes that). An
  optional blur (``motion_blur`` > 0) then convolves the odds with a Gaussian whose
  sigma is that fraction of the motion (plus ``blur_floor_cells`` / ``blur_floor_deg``);
  0 reproduces the paper.

Beyond the paper: the **normalised-posterior mode** (``normalised = true``, Markov
localization proper; the ``robust`` preset). The cube then holds ``log bel``, the log of
the posterior of each cell up to a constant, kept with its maximum at 0:

- observation: ``log bel += log p(image | cell)`` (clamped by the sensor model: Bayes'
  rule with the likelihood itself, not its odds), then the maximum
  is subtracted and every cell is held at least at ``log belief_floor`` (a floor relative
  to the most probable cell, so that no pose is ever excluded: recovery from a kidnap).
  No saturating clamp: the evidence of many images keeps ordering the cells. With
  ``memory < 1`` the log-belief is first multiplied by ``memory`` (old evidence fades).
- motion: the same shift; cells entering from outside take the floor (the robot was not
  off the map); the blur convolves the probabilities ``exp(log bel)`` (not odds).

The blur is separable: 1-D Gaussian kernels (radius 2 sigma, at most ``blur_max_cells``
in x and y and ``blur_max_heading_cells`` in the circular heading) applied as one matrix
product per axis with a banded convolution matrix (:func:`convolve_axis`), about 1 ms per
axis of the million-cell cube for x and y and 9 ms for the heading, whatever the width.

Presets (:func:`preset`): ``paper`` (the defaults, ``config/bayes.yaml``) and ``robust``
(:data:`ROBUST`, ``config/bayes_robust.yaml``). Which claims of the paper each meets, over
20 seeds per condition, is in :mod:`vizloc_sim.bayes_experiments` and the issue 4 note.

Speed. The ideal images of all cells are computed once at start-up
(:func:`vizloc_msgs_py.camera.grid_pixels`) and handed to
:class:`vizloc_msgs_py.distance.GridCache`, which keeps them sparse per beacon
colour and gives eq. 4 for every cell as a cached dense baseline plus a correction on
the few cells that see each colour received. Headings are rolled by moving an index
offset, not data; equal translations of consecutive slices are applied as one block copy.

Estimate (:meth:`BayesGrid.estimate`): the most probable cell, refined by the
odds-weighted mean of the cells in a window around it (``estimate_window_cells`` in x
and y, ``estimate_window_deg`` in heading). The odds ``r_map`` are, up to a constant,
the posterior of "the robot is in this cell" under a uniform prior (in the normalised
mode ``exp(log bel)`` is that posterior up to a constant), so they weigh the window's cells; the covariance is their weighted covariance plus the variance of a
uniform cell (``res^2 / 12``, ``dtheta^2 / 12``).
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from vizloc_bayes.params import BayesParams
from vizloc_msgs_py.camera import Camera, grid_pixels
from vizloc_msgs_py.errors import ImageError, ParameterError
from vizloc_msgs_py.geometry import PoseEstimate, wrap_angle
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.sensor.grid_cache import GridCache

__all__ = ["BayesGrid", "convolve_axis", "logit"]


def logit(p: float) -> float:
    """``log(p / (1 - p))``: the log-odds of a probability."""
    return math.log(p) - math.log1p(-p)


def _cells(extent: float, resolution: float) -> int:
    """Number of cells covering ``extent`` (a whole number when it divides, else rounded up)."""
    ratio = extent / resolution
    return max(1, round(ratio) if abs(ratio - round(ratio)) < 1e-6 else math.ceil(ratio))


class BayesGrid:
    """The probability cube of grid Bayes localization; implements the Localizer protocol.

    Storage: ``logodds : (NT, NX, NY) float32`` in *physical* heading order; physical slice
    ``k`` holds logical heading ``(k + offset) mod NT``, so a rotation moves ``offset``, not
    data. :meth:`logical_logodds` gives the cube in logical order.
    """

    def __init__(
        self,
        field: FieldMap,
        camera: Camera | None = None,
        params: BayesParams | None = None,
        observation: GridCache | None = None,
    ) -> None:
        """``observation``: the eq. 4 model of an equal cube (same map, camera, cells and
        penalty) to share instead of building one; see :meth:`observation_key`."""
        self.field = field
        self.camera = Camera() if camera is None else camera
        self.params = BayesParams() if params is None else params
        p = self.params
        self.resolution = p.resolution
        self.dtheta = math.radians(p.angle_resolution_deg)
        self.nx = _cells(field.width, p.resolution)
        self.ny = _cells(field.height, p.resolution)
        self.nt = round(360.0 / p.angle_resolution_deg)
        self.shape = (self.nt, self.nx, self.ny)
        self.size = self.nt * self.nx * self.ny
        self.xs = (np.arange(self.nx) + 0.5) * p.resolution
        self.ys = (np.arange(self.ny) + 0.5) * p.resolution
        self.thetas = np.asarray(wrap_angle(np.arange(self.nt) * self.dtheta))
        self.l_min = np.float32(logit(p.cube_p_min))
        self.l_max = np.float32(logit(p.cube_p_max))
        self.sensor = p.sensor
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
        self.logodds = np.zeros(self.shape, dtype=np.float32)
        self._buffer = np.empty(self.size, dtype=np.float32)
        self._offset = 0
        self._residual_xy = np.zeros((self.nt, 2))
        self._residual_theta = 0.0
        self._best_log_p = float("nan")
        self._blur_buffer: np.ndarray | None = None

    @staticmethod
    def observation_key(field: FieldMap, camera: Camera, params: BayesParams) -> tuple:
        """What the eq. 4 model depends on: cubes with equal keys can share one."""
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

    # -- Localizer protocol ---------------------------------------------------------------
    def reset(self) -> None:
        """Position unknown: every cell back to probability 0.5."""
        self.logodds.fill(0.0)
        self._offset = 0
        self._residual_xy[:] = 0.0
        self._residual_theta = 0.0

    def initialize(self, pose: np.ndarray, cov: np.ndarray) -> None:
        """Concentrate the cube around ``pose (3,)``: log-odds ``l_max - m^2 / 2`` (``m`` the
        Mahalanobis distance under ``cov (3, 3)`` plus the cell variance), clamped."""
        self.reset()
        pose = np.asarray(pose, dtype=np.float64).reshape(3)
        cov = np.asarray(cov, dtype=np.float64).reshape(3, 3)
        cov = cov + np.diag([self.resolution**2 / 12, self.resolution**2 / 12, self.dtheta**2 / 12])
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

    def step(self, increment: np.ndarray, image: np.ndarray) -> None:
        """Motion ``increment (forward, lateral, rotation)`` then the observation ``image (W,) uint8``."""
        self.predict(increment)
        self.update(image)

    def estimate(self) -> PoseEstimate:
        """Mode refined by the odds-weighted window around it (see the module docstring)."""
        k, i, j = self._mode()
        w_xy = self.params.estimate_window_cells
        w_t = round(self.params.estimate_window_deg / self.params.angle_resolution_deg)
        w_t = min(w_t, (self.nt - 1) // 2)
        i0, i1 = max(0, i - w_xy), min(self.nx, i + w_xy + 1)
        j0, j1 = max(0, j - w_xy), min(self.ny, j + w_xy + 1)
        ks = (k + np.arange(-w_t, w_t + 1)) % self.nt
        window = self.logodds[ks, i0:i1, j0:j1].astype(np.float64)
        weights = np.exp(window - window.max())
        weights /= weights.sum()
        dt = np.arange(-w_t, w_t + 1) * self.dtheta
        gx = self.xs[i0:i1][None, :, None]
        gy = self.ys[j0:j1][None, None, :]
        gt = dt[:, None, None]
        mean = np.array([(weights * gx).sum(), (weights * gy).sum(), (weights * gt).sum()])
        devs = [gx - mean[0], gy - mean[1], gt - mean[2]]
        cov = np.empty((3, 3))
        for a in range(3):
            for b in range(a, 3):
                cov[a, b] = cov[b, a] = float((weights * devs[a] * devs[b]).sum())
        cov += np.diag([self.resolution**2 / 12, self.resolution**2 / 12, self.dtheta**2 / 12])
        h = (k + self._offset) % self.nt
        theta = float(wrap_angle(h * self.dtheta + mean[2]))
        return PoseEstimate(np.array([mean[0], mean[1], theta]), cov)

    def _mode(self) -> tuple[int, int, int]:
        """The most probable cell (physical index). The clamps make many cells tie at the
        ceiling; among the tied ones (at most 20,000, evenly sampled) the one whose 3 x 3 x 3
        neighbourhood holds the most odds wins."""
        flat = self.logodds.reshape(-1)
        top = flat.max()
        tied = np.flatnonzero(flat >= top - 1e-3)
        if len(tied) > 20_000:
            tied = tied[np.linspace(0, len(tied) - 1, 20_000).round().astype(np.int64)]
        if len(tied) == 1:
            return tuple(int(v) for v in np.unravel_index(int(tied[0]), self.shape))
        k, i, j = np.unravel_index(tied, self.shape)
        score = np.zeros(len(tied))
        for dk in (-1, 0, 1):
            kk = (k + dk) % self.nt
            for di in (-1, 0, 1):
                ii = i + di
                inside_i = (ii >= 0) & (ii < self.nx)
                for dj in (-1, 0, 1):
                    jj = j + dj
                    inside = inside_i & (jj >= 0) & (jj < self.ny)
                    values = self.logodds[kk, np.clip(ii, 0, self.nx - 1), np.clip(jj, 0, self.ny - 1)]
                    score += np.where(inside, np.exp(values.astype(np.float64) - top), 0.0)
        best = int(np.argmax(score))
        return int(k[best]), int(i[best]), int(j[best])

    def particles(self, max_count: int) -> np.ndarray:
        """The ``min(max_count, top_k)`` most probable cells as poses ``(K, 3)``, most probable first."""
        count = min(int(max_count), self.params.top_k, self.size)
        if count <= 0:
            return np.zeros((0, 3))
        flat = self.logodds.reshape(-1)
        top = _top_indices(flat, count)
        k, i, j = np.unravel_index(top, self.shape)
        h = (k + self._offset) % self.nt
        return np.stack([self.xs[i], self.ys[j], self.thetas[h]], axis=1)

    def metrics(self) -> dict[str, float]:
        """``max_probability`` of the cube (normalised mode: the posterior probability of the
        most probable cell, the cube summing to 1), ``mode_cells`` (cells within 1e-3 of the
        maximum), ``floor_fraction`` (cells at the floor: p_min, or the belief floor) and
        ``best_log_p`` (the largest unclamped log-likelihood of the last image over all cells)."""
        top = float(self.logodds.max())
        if self.params.normalised:
            total = float(np.exp(self.logodds - np.float32(top), dtype=np.float32).sum(dtype=np.float64))
            max_probability = 1.0 / total
        else:
            max_probability = 1.0 / (1.0 + math.exp(-top))
        return {
            "max_probability": max_probability,
            "mode_cells": float(np.count_nonzero(self.logodds >= top - 1e-3)),
            "floor_fraction": float(np.count_nonzero(self.logodds <= self.l_min + 1e-3)) / self.size,
            "best_log_p": self._best_log_p,
        }

    # -- the two updates ------------------------------------------------------------------
    def predict(self, increment: np.ndarray) -> None:
        """Motion update: shift each heading slice by ``increment`` rotated into its heading,
        then roll the headings by the rotation (sub-cell remainders kept)."""
        forward, lateral, rotation = (float(v) for v in np.asarray(increment, dtype=np.float64).reshape(3))
        if forward == 0.0 and lateral == 0.0 and rotation == 0.0:
            return
        heading = ((np.arange(self.nt) + self._offset) % self.nt + self._residual_theta) * self.dtheta
        c, s = np.cos(heading), np.sin(heading)
        move = self._residual_xy + np.stack(
            [c * forward - s * lateral, s * forward + c * lateral], axis=1
        ) / (self.resolution)
        shift = np.rint(move).astype(np.int64)
        self._residual_xy = move - shift
        if shift.any():
            changes = np.flatnonzero(np.any(shift[1:] != shift[:-1], axis=1)) + 1
            bounds = [0, *changes.tolist(), self.nt]
            for a, b in itertools.pairwise(bounds):
                if shift[a, 0] or shift[a, 1]:
                    _shift_block(self.logodds[a:b], int(shift[a, 0]), int(shift[a, 1]), self.l_enter)
        turn = self._residual_theta + rotation / self.dtheta
        whole = round(turn)
        self._residual_theta = turn - whole
        self._offset = (self._offset + whole) % self.nt
        p = self.params
        if p.motion_blur > 0.0 or p.blur_floor_cells > 0.0 or p.blur_floor_deg > 0.0:
            sigma_xy = math.hypot(
                p.motion_blur * math.hypot(forward, lateral) / self.resolution, p.blur_floor_cells
            )
            sigma_t = math.hypot(
                p.motion_blur * abs(rotation) / self.dtheta, p.blur_floor_deg / p.angle_resolution_deg
            )
            self.blur(sigma_xy, sigma_t)

    def update(self, image: np.ndarray) -> None:
        """Observation update (eq. 1-3) with the received ``image (W,) uint8``."""
        image = np.asarray(image)
        if image.dtype != np.uint8:
            raise ImageError(f"image must be uint8 colour ids, got {image.dtype}")
        log_p = self.sensor.grid_log_likelihoods(self.observation, image, out=self._buffer)
        self._best_log_p = float(log_p.max())
        self.sensor.clamp(log_p)
        if self.params.normalised:
            self._update_normalised(log_p)
            return
        increment = _log_odds_of(log_p)
        if self.log_r_apriori != 0.0:
            increment -= np.float32(self.log_r_apriori)
        cube = self.logodds.reshape(self.nt, -1)
        increment = increment.reshape(self.nt, -1)
        o = self._offset  # physical k holds logical (k + o) mod NT
        cube[: self.nt - o] += increment[o:]
        if o:
            cube[self.nt - o :] += increment[:o]
        np.clip(self.logodds, self.l_min, self.l_max, out=self.logodds)

    def _update_normalised(self, log_p: np.ndarray) -> None:
        """``log bel = memory log bel + log p``, then the maximum to 0 and the floor."""
        if self.params.memory < 1.0:
            self.logodds *= np.float32(self.params.memory)
        self._add_logical(log_p)
        self.logodds -= self.logodds.max()
        np.maximum(self.logodds, self.log_floor, out=self.logodds)

    def _add_logical(self, values: np.ndarray) -> None:
        """Add ``values : (N,)`` in logical cell order to the (physically rolled) cube."""
        cube = self.logodds.reshape(self.nt, -1)
        values = values.reshape(self.nt, -1)
        o = self._offset  # physical k holds logical (k + o) mod NT
        cube[: self.nt - o] += values[o:]
        if o:
            cube[self.nt - o :] += values[:o]

    # -- views ----------------------------------------------------------------------------
    def logical_logodds(self) -> np.ndarray:
        """A copy of the cube in logical heading order, ``(NT, NX, NY) float32``."""
        return np.roll(self.logodds, self._offset, axis=0)

    def belief_slice(self, theta: float) -> np.ndarray:
        """Probabilities ``(NX, NY) float64`` of the slice at the heading nearest ``theta``."""
        h = round(float(wrap_angle(theta)) / self.dtheta) % self.nt
        k = (h - self._offset) % self.nt
        return 1.0 / (1.0 + np.exp(-self.logodds[k].astype(np.float64)))

    def blur(self, sigma_xy: float, sigma_t: float) -> None:
        """Convolve the belief with a Gaussian of sigma ``sigma_xy`` cells in x and y and
        ``sigma_t`` cells in heading: the probabilities ``exp(log bel)`` in the normalised
        mode (nothing outside the map), else the odds (the prior odds 1 outside)."""
        p = self.params
        if max(sigma_xy, sigma_t) < 0.2:
            return
        if self._blur_buffer is None:
            self._blur_buffer = np.empty_like(self.logodds)
        values = np.exp(self.logodds, out=self._blur_buffer)
        scratch = self.logodds  # rebuilt from the blurred values below
        outside = 0.0 if p.normalised else 1.0
        passes = ((1, sigma_xy, p.blur_max_cells), (2, sigma_xy, p.blur_max_cells))
        for axis, sigma, radius in (*passes, (0, sigma_t, p.blur_max_heading_cells)):
            if sigma >= 0.2:
                kernel = _gaussian(sigma, radius)
                convolve_axis(values, kernel, axis, circular=axis == 0, outside=outside, out=scratch)
                values, scratch = scratch, values
        np.maximum(values, np.exp(self.l_min), out=values)
        np.log(values, out=self.logodds)
        if p.normalised:
            self.logodds -= self.logodds.max()
        np.clip(self.logodds, self.l_min, self.l_max, out=self.logodds)


def _log_odds_of(log_p: np.ndarray) -> np.ndarray:
    """``log(p / (1 - p))`` from ``log p`` (``p < 1``), in place, float32."""
    tail = np.expm1(log_p)  # p - 1, accurate near p = 1
    np.negative(tail, out=tail)
    np.log(tail, out=tail)
    log_p -= tail
    return log_p


def _top_indices(values: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` largest of ``values : (N,)``, largest first.

    A threshold from a strided sample keeps the exact selection to few candidates. Where
    many values tie at the threshold (a cube mostly at the floor), the tied ones are taken
    evenly spread over the cube.
    """
    n = values.shape[0]
    stride = 64 if n > 4096 else 1
    sample = values[::stride]
    rank = min(len(sample) - 1, 2 * (count // stride) + 4)
    threshold = np.partition(sample, len(sample) - 1 - rank)[len(sample) - 1 - rank]
    above = np.flatnonzero(values > threshold)
    while len(above) >= 4 * count + 4096:  # the sample misjudged: raise the threshold
        threshold = np.partition(values[above], len(above) - count)[len(above) - count]
        above = np.flatnonzero(values > threshold)
        if len(above) < count:
            break
    if len(above) < count:
        ties = np.flatnonzero(values == threshold)
        need = count - len(above)
        picked = (
            ties[np.linspace(0, len(ties) - 1, need).round().astype(np.int64)] if need < len(ties) else ties
        )
        above = np.concatenate([above, picked])
        if len(above) < count:  # values below the threshold are needed too
            rest = np.flatnonzero(values < threshold)
            rest = rest[np.argsort(-values[rest], kind="stable")[: count - len(above)]]
            above = np.concatenate([above, rest])
    elif len(above) > count:
        above = above[np.argpartition(values[above], len(above) - count)[len(above) - count :]]
    return above[np.argsort(-values[above], kind="stable")]


def _shift_block(block: np.ndarray, sx: int, sy: int, entering: float = 0.0) -> None:
    """Move the content of ``block : (K, NX, NY)`` by ``(sx, sy)`` cells in place; the cells
    entering from outside take the log-odds ``entering`` (0 = the prior)."""
    nx, ny = block.shape[1], block.shape[2]
    if abs(sx) >= nx or abs(sy) >= ny:
        block.fill(entering)
        return
    dst_x, src_x = slice(max(0, sx), nx + min(0, sx)), slice(max(0, -sx), nx - max(0, sx))
    dst_y, src_y = slice(max(0, sy), ny + min(0, sy)), slice(max(0, -sy), ny - max(0, sy))
    block[:, dst_x, dst_y] = block[:, src_x, src_y]  # numpy copies when views overlap
    if sx > 0:
        block[:, :sx, :] = entering
    elif sx < 0:
        block[:, nx + sx :, :] = entering
    if sy > 0:
        block[:, :, :sy] = entering
    elif sy < 0:
        block[:, :, ny + sy :] = entering


def _gaussian(sigma: float, max_radius: int) -> np.ndarray:
    """A normalised Gaussian kernel ``(2R + 1,)``, ``R = min(ceil(2 sigma), max_radius)``; sigma
    is first capped at ``max_radius / 2`` so that the kernel stays a (2-sigma) Gaussian."""
    sigma = min(sigma, 0.5 * max_radius)
    radius = min(math.ceil(2.0 * sigma), max_radius)
    taps = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    return taps / taps.sum()


def convolution_matrix(n: int, kernel: np.ndarray, circular: bool) -> np.ndarray:
    """``K : (n, n) float32`` with ``(K v)[i] = sum_k kernel[R + k] v[i - k]``: the
    convolution of a line of ``n`` values with a symmetric ``kernel : (2R + 1,)``, either
    circular or with the values beyond the ends left out."""
    radius = len(kernel) // 2
    lag = np.arange(n)[:, None] - np.arange(n)[None, :]
    if circular:
        lag = (lag + n // 2) % n - n // 2  # the shortest signed lag around the circle
    matrix = np.zeros((n, n), dtype=np.float64)
    if circular and 2 * radius + 1 > n:  # taps that wrap more than once: sum them per lag
        for k in range(-radius, radius + 1):
            matrix[(np.arange(n) + k) % n, np.arange(n)] += kernel[radius + k]
        return matrix.astype(np.float32)
    band = np.abs(lag) <= radius
    matrix[band] = kernel[radius + lag[band]]
    return matrix.astype(np.float32)


def convolve_axis(
    values: np.ndarray,
    kernel: np.ndarray,
    axis: int,
    *,
    circular: bool,
    outside: float = 0.0,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Convolve ``values : (NT, NX, NY) float32`` with a symmetric ``kernel`` along ``axis``.

    Circular along that axis, or with the constant ``outside`` beyond its ends. One matrix
    product with the banded :func:`convolution_matrix` (BLAS: about 1 ms per axis of the
    million-cell cube, whatever the kernel's width). ``out`` must not be ``values``.
    """
    n = values.shape[axis]
    matrix = convolution_matrix(n, kernel, circular)
    out = np.empty_like(values) if out is None else out
    if axis == 0:
        np.matmul(matrix, values.reshape(n, -1), out=out.reshape(n, -1))
    elif axis == values.ndim - 1:
        np.matmul(values.reshape(-1, n), matrix.T, out=out.reshape(-1, n))
    else:
        moved_out = np.moveaxis(out, axis, -2)
        np.matmul(matrix, np.moveaxis(values, axis, -2), out=moved_out)
    if outside and not circular:
        missing = (1.0 - matrix.sum(axis=1, dtype=np.float64)) * outside
        shape = [1] * values.ndim
        shape[axis] = n
        out += missing.astype(values.dtype).reshape(shape)
    return out
