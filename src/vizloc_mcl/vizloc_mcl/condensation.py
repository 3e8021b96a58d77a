"""Monte Carlo localization: the CONDENSATION loop of the paper (section 2.2), numpy only.

A population of ``N`` samples ``phi : (N, 3)`` (poses ``(x, y, theta)``) with weights
``omega : (N,)`` summing to 1 starts uniform over the field in ``(x, y, theta)`` (the
paper's "probability 0.5 for all samples": all equal). Each image runs three steps, each a
piece of its own module:

1. **prediction** (:mod:`vizloc_mcl.motion`): every sample moves by the odometry increment
   ``a = (forward, lateral, rotation)`` rotated into its own heading, plus Gaussian noise of
   deviation ``random_movement`` times the motion (the paper's "random movement", best at
   15 %) with floors ``min_sigma_xy``, ``min_sigma_theta``; the lateral deviation is
   ``lateral_ratio`` of the forward one. Samples that leave the field are put back on its border.
   With ``adaptive_low > 0`` (*self-tuning prediction noise*, beyond the paper) each sample carries
   one of two random movements, ``adaptive_low`` or ``random_movement``, and keeps it through
   resampling (a resampled sample takes the other with probability ``adaptive_switch`` from the low
   noise, ``adaptive_return`` to it; fresh ones either with equal odds): the samples whose noise fits the robot's motion fit the images better
   and multiply, so the set is as wide as the motion noise it meets, not as the largest it allows.
   With ``adaptive_lowest > 0`` too, a third level below ``adaptive_low`` (for odometry close to
   exact, as wheel encoders): the levels form a ladder, a resampled sample steps one level up with
   probability ``adaptive_switch`` and one down with ``adaptive_return`` (fresh ones on each level
   with equal odds). The set is kept ordered by level, the lowest first
   (:attr:`Condensation.level_counts`; :attr:`Condensation.low_count` below the top).
2. **observation update**: ``omega_i *= p(v | phi_i)``, the sensor model ``params.sensor``
   (a :class:`vizloc_msgs_py.sensor.model.SensorModel` value, handed in: the loop does not
   know which form it is) of the sample's ideal image (:func:`vizloc_msgs_py.camera.ideal_pixels`)
   against the real one, clamped to ``[sensor.p_min, sensor.p_max]``, then normalised. The
   paper's is ``exp(-d_i^2 / 256)`` with ``d_i`` the eq. 4 distance in pixels, clamped to
   [0.30, 0.95].
3. **resampling** (:mod:`vizloc_mcl.resampling`; the paper's is ``multinomial``): new samples
   drawn with replacement in proportion to the weights, weights reset to ``1 / n``.

Beyond the paper, each switched by a parameter (the ``PAPER`` preset has all off):

- *selective resampling*: resample only when the effective sample size
  ``ESS = 1 / sum(omega^2)`` falls below ``ess_threshold * N`` (0: every step);
- *augmented MCL* and *sensor resetting* (:mod:`vizloc_mcl.recovery`; Thrun et al.,
  Probabilistic Robotics, table 8.3): a fraction ``max(0, 1 - w_fast / w_slow)`` (at most
  ``injection_max``) of the new samples is injected, uniform over the field or, with
  ``injection_candidates > 0``, drawn from that many uniform candidates each (at most
  ``injection_budget``) by their fit to the image. A step that injects always resamples;
- the *kidnap test* (:func:`vizloc_mcl.recovery.kidnap_probability`): at each image, the mean
  likelihood of the image under the predicted set against its mean over ``kidnap_candidates``
  uniform candidates (at least ``kidnap_density`` per square metre of the field), with a prior ``kidnap_prior``, gives the posterior probability ``q`` that the
  robot was carried away; from ``q >= kidnap_threshold`` on, a fraction ``q`` of the new samples is
  injected by sensor resetting (the larger of this and augmented MCL's fraction), so a kidnap
  replaces the set at its first image;
- the *start by sensor resetting* (:meth:`Condensation.locate`): the first image after a reset
  draws the set from ``start_candidates`` uniform candidates by their fit;
- a *candidate pool* (``candidate_pool``): the uniform candidates of the three above are drawn
  once, with their ideal pixels (and, for each beacon, the candidates that see it); each use scores
  the first ones it needs, so a candidate costs its scoring only, of the beacons it sees (the pool is
  drawn from the rng when the core is built or reconfigured);
- *KLD-adaptive sample size* (:mod:`vizloc_mcl.kld`; Fox 2003): the new set is cut from
  ``kld_max`` parents in random order at Fox's bound, within ``[kld_min, kld_max]``.

**Estimate** (:meth:`Condensation.estimate`): the weighted mean and covariance of the *main
cluster* (:func:`vizloc_mcl.estimation.cluster_estimate`, cached until the set changes), so a
multimodal set does not report a pose between its modes; the heading is a circular mean.

**Compiled loops.** Where numba is installed (:mod:`vizloc_msgs_py.jit`), the per-beacon sensor model
of the samples and the candidates, the prediction's arithmetic, systematic resampling and the
estimate of a concentrated set run as compiled loops, which give the numpy forms' samples and
weights bit for bit (the estimate to rounding) without numpy's fixed cost per call, most of the step
at a few hundred samples. :func:`warm_up` compiles them (or loads numba's cache) before a node's
first image.

**Metrics** (paper Fig. 4 and 5), over the whole set: ``std_x``, ``std_y``, ``std_cos``
(standard deviation of ``cos theta``), ``likely`` (samples with ``p(phi | v_t) > 0.8`` for
the last image, before resampling), ``n_samples``, ``ess`` (before resampling),
``cluster_mass`` (weight in the main cluster), ``injected`` (samples injected), ``kidnap`` (the
kidnap test's posterior for the last image, 0 without the test).
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vizloc_mcl import kld, motion, recovery
from vizloc_mcl.estimation import SampleColumns, cluster_estimate, sample_columns
from vizloc_mcl.params import BEST, McParams
from vizloc_mcl.resampling import resample_indices, systematic
from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import Camera, ideal_pixels_by_beacon
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.geometry import PoseEstimate, wrap_angle
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.sensor.model import SensorModel
from vizloc_msgs_py.sensor.scorer import Scorer, Views, image_scorer, views

__all__ = ["Condensation", "make_condensation", "warm_up"]

#: The main cluster's mask ``(N,)``, the weighted mean pose ``(3,)`` and its covariance ``(3, 3)``.
_Cluster = tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]

#: Poses scored at once: the scorer's gathers stay in cache, and sensor resetting's memory is bounded.
_CHUNK = 8192


def _weighted_std(weights: NDArray[np.float64], values: NDArray[np.floating]) -> float:
    """The standard deviation of ``values : (N,)`` under ``weights : (N,)`` summing to 1."""
    return math.sqrt(max(float(weights @ (values * values)) - float(weights @ values) ** 2, 0.0))


def make_condensation(field: FieldMap, camera: Camera, params: McParams | None = None) -> Condensation:
    """A :class:`Condensation` whose rng is seeded from ``params.seed`` (for the node and tools);
    without ``params``, the best configuration (:data:`vizloc_mcl.params.BEST`). Runs
    :func:`warm_up` first, so a node's first image does not wait for numba."""
    params = BEST if params is None else params
    warm_up()
    return Condensation(field, camera, params, np.random.default_rng(params.seed))


@functools.cache
def warm_up() -> None:
    """Compile the step's compiled loops (:mod:`vizloc_msgs_py.jit`), or load them from numba's cache,
    once per process: a few steps of a throwaway eight-sample filter on the robocup map through each
    of them (the start and the kidnap test score its candidate pool), with an rng of its own; the
    loops' argument types are the same on every map. Compiling takes some 8 s here the first time
    after an install or an edit, loading from the cache some 0.3 s; without numba this returns at
    once."""
    if not jit.AVAILABLE:
        return
    field, camera = load_map("robocup"), Camera()
    params = replace(
        BEST.at_fixed_n(8),
        kidnap_candidates=8,
        start_candidates=16,
        injection_budget=16,
        kidnap_threshold=0.0,
    )
    image = np.zeros(camera.width, dtype=np.uint8)
    core = Condensation(field, camera, params, np.random.default_rng(0))
    core.step(np.zeros(3), image)  # the start by sensor resetting
    for _ in range(2):
        core.step(np.array([0.01, 0.0, 0.01]), image)
        core.estimate()
    core.initialize(core.samples[0], np.diag([1e-6, 1e-6, 1e-6]))  # a concentrated set
    core.estimate()


def _steps(level: NDArray[np.intp], u: NDArray[np.float64], top: int, p: McParams) -> NDArray[np.intp]:
    """The self-tuning noise's ladder: ``+1`` (a level up: ``u < adaptive_switch`` below the top), ``-1``
    (down: ``u < adaptive_return`` on the top, ``u >= 1 - adaptive_return`` between) or 0 per sample."""
    up = (level < top) & (u < p.adaptive_switch)
    down = np.where(level == top, u < p.adaptive_return, (level > 0) & (u >= 1.0 - p.adaptive_return))
    return up.astype(np.intp) - down


@jit.jit
def _climbed(
    parents: NDArray[np.intp], ends: NDArray[np.int64], u: NDArray[np.float64], switch: float, back: float
) -> tuple[NDArray[np.intp], NDArray[np.int64]]:
    """The compiled form of :func:`_steps` and :meth:`Condensation._arranged`: the parents' levels (by
    the set's ``ends``), each stepped on the ladder by its ``u``, and the parents ordered by their new
    level, the lowest first, each level in their order (a counting sort); returns them and the count
    on each level."""
    count = ends.shape[0]
    top = count - 1
    n = parents.shape[0]
    levels = np.empty(n, dtype=np.int64)
    counts = np.zeros(count, dtype=np.int64)
    for i in range(n):
        level = 0
        while parents[i] >= ends[level]:
            level += 1
        if level == top:
            if u[i] < back:
                level -= 1
        elif u[i] < switch:
            level += 1
        elif level > 0 and u[i] >= 1.0 - back:
            level -= 1
        levels[i] = level
        counts[level] += 1
    starts = np.zeros(count, dtype=np.int64)
    for level in range(1, count):
        starts[level] = starts[level - 1] + counts[level - 1]
    out = np.empty(n, dtype=parents.dtype)
    for i in range(n):
        out[starts[levels[i]]] = parents[i]
        starts[levels[i]] += 1
    return out, counts


class Condensation:
    """The CONDENSATION localizer; implements the vizloc Localizer protocol.

    field : the map (beacons, extent); camera : the cone camera of the images;
    params : :class:`McParams`; rng : the only source of randomness.
    """

    def __init__(self, field: FieldMap, camera: Camera, params: McParams, rng: np.random.Generator) -> None:
        self.field = field
        self.camera = camera
        self.params = params
        self.rng = rng
        self.sensor = params.sensor
        self._beacon_xy = np.ascontiguousarray(field.beacon_xy, dtype=np.float64)
        self._colour_ids = field.beacon_colour_ids
        self._samples: NDArray[np.float64] = np.empty((0, 3))
        self._weights: NDArray[np.float64] = np.empty(0)
        self._version = 0
        self._columns: tuple[int, SampleColumns] | None = None  # the set's version and its columns
        self._cluster: tuple[int, _Cluster] | None = None  # the set's version and its cluster estimate
        self._strided: tuple[tuple[int, int], NDArray[np.int64]] | None = None  # particles()' rows
        self._image: NDArray[np.uint8] | None = None  # the last image observed (sensor resetting)
        self._averages: recovery.Averages | None = None
        self._likely = 0
        self._ess = 0.0
        self._injected = 0
        self._kidnap = 0.0  # the kidnap test's posterior for the last image
        self._tested: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None  # its candidates
        self._unknown = True  # position unknown: the next image may start by sensor resetting
        self._scorer: tuple[tuple[SensorModel, bytes], Scorer] | None = None
        self._pool: tuple[NDArray[np.float64], NDArray[np.intp], Views] | None = None  # the candidate pool
        self._counts = [0]  # self-tuning prediction noise: the samples on each level, lowest first
        if params.candidate_pool:
            self._pool_of(self._pool_size())
        self.reset()

    @property
    def samples(self) -> NDArray[np.float64]:
        """The sample poses ``phi : (N, 3)``."""
        return self._samples

    @samples.setter
    def samples(self, value: NDArray[np.float64]) -> None:
        self._samples = value
        self._version += 1

    @property
    def noise_levels(self) -> tuple[float, ...]:
        """The random movements of the self-tuning prediction noise, lowest first (``random_movement``
        alone without it)."""
        p = self.params
        if p.adaptive_low <= 0.0:
            return (p.random_movement,)
        if p.adaptive_lowest <= 0.0:
            return (p.adaptive_low, p.random_movement)
        return (p.adaptive_lowest, p.adaptive_low, p.random_movement)

    @property
    def level_counts(self) -> tuple[int, ...]:
        """Self-tuning prediction noise: how many samples carry each of :attr:`noise_levels`, in the
        set's order (the first ``level_counts[0]`` samples the lowest)."""
        count, n = len(self.noise_levels), self.samples.shape[0]
        if count == 1 or len(self._counts) != count:  # one level, or the levels changed since the last draw
            return (0,) * (count - 1) + (n,)
        return tuple(self._counts)

    @property
    def low_count(self) -> int:
        """Self-tuning prediction noise: how many samples (the first ones) carry a level below
        ``random_movement``."""
        return sum(self.level_counts[:-1])

    @property
    def weights(self) -> NDArray[np.float64]:
        """The sample weights ``omega : (N,)``, summing to 1."""
        return self._weights

    @weights.setter
    def weights(self, value: NDArray[np.float64]) -> None:
        self._weights = value
        self._version += 1

    # -- the Localizer protocol ------------------------------------------------------------

    def reset(self) -> None:
        """Position unknown: ``N`` samples uniform over the field and all headings, equal weights."""
        self.samples = self._uniform(self._initial_count())
        self._reset_state()
        self._unknown = True

    def initialize(self, pose: ArrayLike, cov: ArrayLike) -> None:
        """Concentrate the samples around ``pose : (3,)`` with covariance ``cov : (3, 3)``."""
        mean = np.asarray(pose, dtype=np.float64).reshape(3)
        sigma = np.asarray(cov, dtype=np.float64)
        if sigma.shape != (3, 3) or not np.all(np.isfinite(sigma)) or not np.all(np.isfinite(mean)):
            raise ParameterError(
                f"initial pose: need a finite pose (3,) and covariance (3, 3), got {sigma.shape}"
            )
        sigma = 0.5 * (sigma + sigma.T)
        eigval, eigvec = np.linalg.eigh(sigma)
        if eigval.min() < -1e-9 * max(1.0, float(eigval.max())):
            raise ParameterError("initial pose: covariance is not positive semi-definite")
        root = eigvec * np.sqrt(np.clip(eigval, 0.0, None))
        n = self._initial_count()
        samples = mean + self.rng.standard_normal((n, 3)) @ root.T
        samples[:, 2] = wrap_angle(samples[:, 2])
        motion.clip_to_field(samples, self.field.width, self.field.height)
        self.samples = samples
        self._reset_state()
        self._unknown = False

    def reconfigure(self, params: McParams) -> bool:
        """Take ``params`` from the next image on, keeping the belief where the change allows it.

        Returns True when the set was kept, False when the filter was reset to "position unknown":
        only when it was unknown already (no image since :meth:`reset`), which it then stays, at the
        new size. Otherwise every change keeps the set: a new ``n_samples`` (or, with KLD on, a size
        outside ``[kld_min, kld_max]``) resamples it to the new size by its weights (the scheme of
        ``params.resampling``); a new ``seed`` gives the core ``numpy.random.default_rng(seed)``;
        turning injection on restarts its averages; with ``candidate_pool`` the pool is drawn or grown
        to what the new parameters need (and dropped without it); the sensor model, the motion noise,
        KLD, the injection and kidnap-test settings simply act on the next step.
        """
        old = self.params
        self.params = params
        self.sensor = params.sensor
        if params.seed != old.seed:
            self.rng = np.random.default_rng(params.seed)
        if params.injection and not old.injection:
            self._averages = None
        if params.candidate_pool:
            self._pool_of(self._pool_size())
        else:
            self._pool = None
        if self._unknown:
            self.reset()
            return False
        n = self.samples.shape[0]
        target = min(max(n, params.kld_min), params.kld_max) if params.kld else params.n_samples
        if target != n:
            parents = resample_indices(params.resampling, self.weights, target, self.rng)
            self.samples = np.take(self.samples, self._arranged(parents, self._level_of(parents)), axis=0)
            self.weights = np.full(target, 1.0 / target)
            self._ess = float(target)
        return True

    def step(self, increment: ArrayLike, image: NDArray[np.uint8]) -> None:
        """One CONDENSATION iteration: predict by ``increment : (3,)``, update by ``image : (W,)``, resample.

        The first image of an unknown position (after :meth:`reset`) with ``start_candidates > 0``
        draws the set by sensor resetting instead (:meth:`locate`; a motion of uniform samples
        changes nothing, so there is no prediction).
        """
        if self._unknown and self.params.start_candidates > 0:
            self.locate(image)
            return
        self.predict(increment)
        self.update(image)
        if self._needs_resampling():
            self.resample()

    def estimate(self) -> PoseEstimate:
        """Weighted mean and covariance of the main cluster (see the module docstring)."""
        _, pose, cov = self._cluster_estimate()
        return PoseEstimate(pose=pose.copy(), cov=cov.copy())  # copies: the cached ones stay intact

    def particles(self, max_count: int) -> NDArray[np.float64]:
        """At most ``max_count`` samples ``(K, 3)``, evenly strided (no randomness used)."""
        n = self.samples.shape[0]
        if max_count <= 0:
            return np.empty((0, 3))
        if n <= max_count:
            return self.samples.copy()
        if self._strided is None or self._strided[0] != (n, max_count):
            self._strided = ((n, max_count), np.linspace(0, n - 1, max_count).astype(np.int64))
        return self.samples[self._strided[1]]

    def metrics(self) -> dict[str, float]:
        """Per-step metrics (paper Fig. 4 and 5); see the module docstring."""
        w = self.weights
        x, y, _ = (columns := self._sample_columns()).xyt  # the estimate's: contiguous, float32 cos
        mask, _, cov = self._cluster_estimate()
        if mask.all():  # the estimate's covariance is the whole set's
            std_x, std_y, mass = math.sqrt(cov[0, 0]), math.sqrt(cov[1, 1]), 1.0
        else:
            std_x, std_y, mass = _weighted_std(w, x), _weighted_std(w, y), float(w @ mask)
        std_cos = _weighted_std(w, columns.cos)
        return {
            "std_x": float(std_x),
            "std_y": float(std_y),
            "std_cos": float(std_cos),
            "likely": float(self._likely),
            "n_samples": float(self.samples.shape[0]),
            "ess": float(self._ess),
            "cluster_mass": mass,
            "injected": float(self._injected),
            "kidnap": float(self._kidnap),
        }

    # -- the three phases ------------------------------------------------------------------

    def predict(self, increment: ArrayLike) -> None:
        """Move every sample by ``increment = (forward, lateral, rotation)`` in its own frame, plus noise
        (:func:`vizloc_mcl.motion.predict_groups`: each noise level its own deviations), and keep it on the field."""
        p = self.params
        a = motion.as_increment(increment)
        self._version += 1  # moved in place
        ends = np.cumsum(self.level_counts).tolist()
        groups = [
            (end, *motion.sigmas(a, level, p.min_sigma_xy, p.min_sigma_theta))
            for end, level in zip(ends, self.noise_levels, strict=True)
        ]
        motion.predict_groups(
            self.samples,
            a,
            groups,
            lateral_ratio=p.lateral_ratio,
            rng=self.rng,
            bounds=(self.field.width, self.field.height),
        )

    def likelihood(
        self, image: NDArray[np.uint8], poses: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]:
        """Unclamped ``p(v | phi)`` of ``poses : (P, 3)`` (default: the samples) under the sensor model, ``(P,) float64``
        (``_CHUNK`` poses at a time: bounded memory)."""
        poses = self.samples if poses is None else poses
        scorer = self._scorer_of(image)
        if poses.shape[0] <= _CHUNK:
            log_p = scorer.poses(self._beacon_xy, poses, self.camera)
        else:  # each pose's score is its own: the same numbers as one call, in bounded memory
            log_p = np.empty(poses.shape[0])
            for start in range(0, poses.shape[0], _CHUNK):
                chunk = poses[start : start + _CHUNK]
                log_p[start : start + chunk.shape[0]] = scorer.poses(self._beacon_xy, chunk, self.camera)
        return np.exp(log_p, out=log_p)

    def _score(self, image: NDArray[np.uint8], pixels: NDArray[np.intp]) -> NDArray[np.float64]:
        """``log p(image | pose)`` of beacon-major ``pixels : (B, P)``, ``(P,)``, ``_CHUNK`` poses at a time
        (the same numbers as one call: each pose's sum is its own)."""
        scorer = self._scorer_of(image)
        count = pixels.shape[1]
        if count <= _CHUNK:
            return scorer(pixels)
        out = np.empty(count)
        for start in range(0, count, _CHUNK):
            out[start : start + _CHUNK] = scorer(pixels[:, start : start + _CHUNK])
        return out

    def _scorer_of(self, image: NDArray[np.uint8]) -> Scorer:
        """The sensor's scorer of ``image`` (:mod:`vizloc_msgs_py.sensor.scorer`), kept for the image."""
        key = (self.sensor, np.asarray(image).tobytes())
        if self._scorer is None or self._scorer[0] != key:
            scorer = image_scorer(self.sensor, self._colour_ids, np.asarray(image), self.camera.width)
            self._scorer = (key, scorer)
        return self._scorer[1]

    def update(self, image: NDArray[np.uint8]) -> None:
        """Weight every sample by the clamped observation likelihood of ``image : (W,) uint8`` (and
        update augmented MCL's averages, run the kidnap test)."""
        p = self.params
        self._image = image
        raw = self.likelihood(image)
        self._likely = int(np.count_nonzero(raw > p.likely_threshold))
        omega = self._clamp(raw)
        self._tested = None
        self._kidnap = 0.0
        if p.injection or p.kidnap_test:
            w_avg = recovery.mean_likelihood(self.weights, omega)  # under the prior weights
            if p.injection:
                self._averages = recovery.update_averages(self._averages, w_avg, p.alpha_slow, p.alpha_fast)
            if p.kidnap_test:  # its candidates are the first ones an injection draws from
                candidates, fit = self._candidates(image, 0, self._kidnap_count())
                self._clamp(fit)
                self._tested = (candidates, fit)
                w_uniform = float(fit.sum()) / fit.shape[0]  # fit.mean(), without its wrapper's cost
                self._kidnap = recovery.kidnap_probability(w_avg, w_uniform, p.kidnap_prior)
        weights = self.weights * omega
        total = weights.sum()
        if total > 0.0 and math.isfinite(total):
            weights /= total
        else:  # every likelihood vanished (only with sensor.p_min = 0): no information
            weights = np.full_like(weights, 1.0 / weights.shape[0])
        self.weights = weights
        self._ess = 1.0 / float(weights @ weights)
        self._unknown = False

    def locate(self, image: NDArray[np.uint8]) -> None:
        """Start by sensor resetting: the set is drawn from ``start_candidates`` uniform poses (the
        pool's first, with ``candidate_pool``) in proportion to their clamped likelihood for ``image``
        (systematic draw), weights ``1/n``.

        What the grid does by scoring every cell, on a sample of the poses; the size of the set is
        kept. ``ess`` reports the candidates' effective size scaled to the set's size.
        """
        p = self.params
        n = self.samples.shape[0]
        k = max(p.start_candidates, n)
        self._image = image
        candidates, omega = self._candidates(image, 0, k)
        likely = omega > p.likely_threshold
        self._clamp(omega)
        total = float(omega.sum())
        if not (total > 0.0 and math.isfinite(total)):  # every likelihood vanished: no information
            omega = np.ones(k)
            total = float(k)
        if p.injection:
            self._averages = recovery.update_averages(None, total / k, p.alpha_slow, p.alpha_fast)
        parents = systematic(omega, n, self.rng)
        self.samples = np.take(candidates, parents, axis=0)
        if p.start_jitter > 0.0:
            self._jitter(k)
        self.weights = np.full(n, 1.0 / n)
        # the candidates are uniform: the set's order is independent of the poses
        self._counts = self._even(n)
        self._likely = int(np.count_nonzero(likely[parents]))
        self._ess = total * total / float(omega @ omega) * (n / k)
        self._injected = 0
        self._kidnap = 0.0
        self._tested = None
        self._unknown = False

    def resample(self) -> None:
        """Draw the new set (size ``N`` or by KLD), with injected samples; weights ``1/n``."""
        p = self.params
        if p.kld:
            candidates = self._kld_parents()
            n_out = candidates.shape[0]
        else:
            n_out = p.n_samples
        n_random = recovery.injection_count(n_out, self._injection_probability(), self.rng)
        if p.kld:
            parents = candidates[: n_out - n_random]
        else:
            parents = resample_indices(p.resampling, self.weights, n_out - n_random, self.rng)
        top = len(self.noise_levels) - 1
        if top:  # each keeps its parent's noise, or steps to the next level up or down
            u: NDArray[np.float64] = np.asarray(self.rng.random(parents.shape[0]))
            if jit.AVAILABLE:
                ends = np.cumsum(self.level_counts)
                parents, counts = _climbed(parents, ends, u, p.adaptive_switch, p.adaptive_return)
                self._counts = counts.tolist()
            else:
                level = self._level_of(parents)
                parents = self._arranged(parents, np.add(level, _steps(level, u, top, p)))
        new = np.take(self.samples, parents, axis=0)
        if n_random:
            injected = self.injected_samples(n_random)
            if top:  # each noise with equal odds: the injected ones after the drawn ones of each level
                at, shares = np.cumsum((0, *self._counts)), self._even(n_random)
                inject = np.cumsum((0, *shares))
                pieces = [new[at[k] : at[k + 1]] for k in range(top + 1)]
                added = [injected[inject[k] : inject[k + 1]] for k in range(top + 1)]
                new = np.concatenate([piece for pair in zip(pieces, added, strict=True) for piece in pair])
                self._counts = [a + b for a, b in zip(self._counts, shares, strict=True)]
            else:
                new = np.concatenate([new, injected])
        self.samples = new
        self.weights = np.full(new.shape[0], 1.0 / new.shape[0])
        self._injected = n_random

    def injected_samples(self, n: int) -> NDArray[np.float64]:
        """``n`` samples ``(n, 3)`` to inject: uniform over the field, or by sensor resetting for the
        last image when ``injection_candidates > 0`` (:mod:`vizloc_mcl.recovery`), from the kidnap
        test's candidates and more up to the count. Uses the rng."""
        k = self.params.injection_candidates
        image = self._image
        if k <= 0 or image is None:
            return self._uniform(n)
        budget = self.params.injection_budget or self.samples.shape[0]
        count = recovery.candidate_count(n, k, budget)
        tested = self._tested
        if tested is None:
            candidates, fit = self._candidates(image, 0, count)
            self._clamp(fit)
        else:  # the kidnap test's candidates, and more up to the count
            first = tested[0].shape[0]
            extra, extra_fit = self._candidates(image, first, max(0, count - first))
            candidates = np.concatenate([tested[0], extra])
            fit = np.concatenate([tested[1], self._clamp(extra_fit)])
        drawn = recovery.sensor_resetting(candidates, fit, n, self.rng)
        if self.params.injection_jitter > 0.0:
            self._jittered(drawn, candidates.shape[0], self.params.injection_jitter)
        return drawn

    # -- helpers ---------------------------------------------------------------------------

    def _jitter(self, k: int) -> None:
        """Move each sample by a Gaussian of ``start_jitter`` times the spacing of ``k`` uniform
        candidates per axis (width, height, the circle over ``k ** (1/3)``); kept on the field."""
        self._jittered(self.samples, k, self.params.start_jitter)
        self._version += 1  # moved in place

    def _jittered(self, poses: NDArray[np.float64], k: int, jitter: float) -> None:
        """Move ``poses : (n, 3)`` in place by a Gaussian of ``jitter`` times the spacing of ``k``
        uniform candidates per axis (:meth:`_jitter`); kept on the field."""
        per_axis = k ** (1.0 / 3.0)
        spacing = np.array([self.field.width, self.field.height, 2.0 * math.pi]) / per_axis
        poses += self.rng.standard_normal(poses.shape) * (jitter * spacing)
        poses[:, 2] = wrap_angle(poses[:, 2])
        motion.clip_to_field(poses, self.field.width, self.field.height)

    def _candidates(
        self, image: NDArray[np.uint8], first: int, count: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``count`` uniform candidate poses ``(count, 3)`` and their unclamped likelihood for ``image``
        ``(count,)``: fresh draws, or with ``candidate_pool`` the pool's ``first .. first + count``."""
        if not self.params.candidate_pool:
            poses = self._uniform(count)
            return poses, self.likelihood(image, poses)
        pool_poses, pool_pixels = self._pool_of(first + count)
        scorer = self._scorer_of(image)
        if scorer.compiled:  # only the candidates that see each beacon (the same numbers)
            assert self._pool is not None
            log_p = scorer.views(self._pool[2], first, count)
        else:
            log_p = self._score(image, pool_pixels[:, first : first + count])
        return pool_poses[first : first + count], np.exp(log_p, out=log_p)

    def _pool_of(self, size: int) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """The candidate pool, at least ``size`` poses ``(K, 3)`` and their pixels ``(B, K)`` (grown with
        fresh uniform poses when it is smaller), whose :func:`~vizloc_msgs_py.sensor.scorer.views` are
        kept beside them."""
        pool = self._pool
        have = 0 if pool is None else pool[0].shape[0]
        if pool is None or have < size:
            poses = self._uniform(size - have)
            pixels = ideal_pixels_by_beacon(self._beacon_xy, poses, self.camera, dtype=np.intp)
            if pool is not None:
                poses = np.concatenate([pool[0], poses])
                pixels = np.concatenate([pool[1], pixels], axis=1)
            pool = self._pool = (poses, pixels, views(pixels))
        return pool[0], pool[1]

    def _level_of(self, indices: NDArray[np.intp]) -> NDArray[np.intp]:
        """Self-tuning prediction noise: the level (0 the lowest) of the samples at ``indices``."""
        return np.searchsorted(np.cumsum(self.level_counts), indices, side="right").astype(np.intp)

    def _arranged(self, parents: NDArray[np.intp], levels: NDArray[np.intp]) -> NDArray[np.intp]:
        """Self-tuning prediction noise: ``parents`` ordered by the level of their new samples
        (``levels``), the lowest first, each level in their order, and :attr:`level_counts` set."""
        count = len(self.noise_levels)
        if count == 1:
            self._counts = [parents.shape[0]]
            return parents
        self._counts = np.bincount(levels, minlength=count).tolist()
        return parents[np.argsort(levels, kind="stable")]

    def _even(self, n: int) -> list[int]:
        """``n`` samples shared between the noise levels with equal odds (the rest on the top level)."""
        count = len(self.noise_levels)
        return [n // count] * (count - 1) + [n - (count - 1) * (n // count)]

    def _pool_size(self) -> int:
        """The pool the parameters need: the start's, the kidnap test's and an injection's candidates."""
        p = self.params
        return max(p.start_candidates, self._kidnap_count(), p.injection_budget or self._initial_count())

    def _kidnap_count(self) -> int:
        """The kidnap test's candidates: ``kidnap_candidates``, or ``kidnap_density`` per square metre
        of the field where that is more (the same density of candidates on a larger field)."""
        p = self.params
        return max(p.kidnap_candidates, math.ceil(p.kidnap_density * self.field.width * self.field.height))

    def _clamp(self, likelihoods: NDArray[np.float64]) -> NDArray[np.float64]:
        """``likelihoods : (P,)`` clamped in place to ``[sensor.p_min, sensor.p_max]`` (``numpy.clip``'s
        values, without its wrapper's cost)."""
        np.maximum(likelihoods, self.sensor.p_min, out=likelihoods)
        return np.minimum(likelihoods, self.sensor.p_max, out=likelihoods)

    def _initial_count(self) -> int:
        p = self.params
        return p.kld_max if p.kld else p.n_samples

    def _reset_state(self) -> None:
        n = self.samples.shape[0]
        self._counts = self._even(n)  # a fresh set: its order is independent of the poses
        self.weights = np.full(n, 1.0 / n)
        self._averages = None
        self._likely = 0
        self._ess = float(n)
        self._injected = 0
        self._kidnap = 0.0
        self._tested = None

    def _uniform(self, n: int) -> NDArray[np.float64]:
        return recovery.uniform_poses(n, self.field.width, self.field.height, self.rng)

    def _injection_probability(self) -> float:
        p = self.params
        augmented = recovery.injection_probability(self._averages, p.injection_max) if p.injection else 0.0
        kidnap = self._kidnap if self._kidnap >= p.kidnap_threshold else 0.0
        return max(augmented, kidnap)

    def _needs_resampling(self) -> bool:
        p = self.params
        if p.ess_threshold <= 0.0 or p.kld:
            return True
        return self._ess < p.ess_threshold * self.samples.shape[0] or self._injection_probability() > 0.0

    def _kld_parents(self) -> NDArray[np.intp]:
        """KLD sampling: ``kld_max`` parents in random order, cut at Fox's bound; ``(n,)`` indices."""
        p = self.params
        parents = self.rng.permutation(resample_indices(p.resampling, self.weights, p.kld_max, self.rng))
        count = kld.kld_count(
            self.samples,
            order=parents,
            bin_xy=p.kld_bin_xy,
            bin_theta=p.kld_bin_theta,
            epsilon=p.kld_epsilon,
            z=p.kld_z,
            n_min=p.kld_min,
        )
        return parents[:count]

    def _cluster_estimate(self) -> _Cluster:
        """The main cluster's mask ``(N,)``, weighted mean pose and covariance
        (:func:`~vizloc_mcl.estimation.cluster_estimate`, cached until the set changes)."""
        if self._cluster is None or self._cluster[0] != self._version:
            p = self.params
            found = cluster_estimate(
                self.samples,
                self.weights,
                width=self.field.width,
                height=self.field.height,
                cell=p.cluster_cell,
                radius=p.cluster_radius,
                heading_window=p.cluster_heading_window,
                columns=self._sample_columns(),
            )
            self._cluster = (self._version, found)
        return self._cluster[1]

    def _sample_columns(self) -> SampleColumns:
        """The set's :func:`~vizloc_mcl.estimation.sample_columns` (cached until the set changes)."""
        if self._columns is None or self._columns[0] != self._version:
            self._columns = (self._version, sample_columns(self.samples))
        return self._columns[1]
