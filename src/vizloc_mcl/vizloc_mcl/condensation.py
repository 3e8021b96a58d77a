"""Monte Carlo localization: the CONDENSATION loop of the paper (section 2.2), numpy only.

A population of ``N`` samples ``phi : (N, 3)`` (poses ``(x, y, theta)``) with weights
``omega : (N,)`` summing to 1 starts uniform over the field in ``(x, y, theta)`` (the
paper's "probability 0.5 for all samples": all equal). Each image runs three steps:

1. **prediction**: every sample moves by the odometry increment ``a = (forward, lateral,
   rotation)`` rotated into its own heading, plus Gaussian noise on each component,
   ``sigma_xy = max(random_movement * |(forward, lateral)|, min_sigma_xy)`` and
   ``sigma_theta = max(random_movement * |rotation|, min_sigma_theta)``: the paper's
   "random movement" (best at 15 %), with floors so that samples never stall. Samples
   that leave the field are put back on its border.
2. **observation update**: ``omega_i = p(v | phi_i)``, the sensor model
   (:class:`vizloc_msgs_py.sensor.model.SensorModel`, parameters ``sensor.*``) of the sample's
   ideal image (:func:`vizloc_msgs_py.camera.ideal_pixels`) against the real one, clamped to
   ``[sensor.p_min, sensor.p_max]``; the paper's is ``exp(-d_i^2 / 256)`` with ``d_i`` the eq. 4
   distance in pixels, clamped to [0.30, 0.95]. The weights are
   multiplied by it and normalised.
3. **resampling**: ``N`` new samples drawn with replacement in proportion to the weights
   (:mod:`vizloc_mcl.resampling`; the paper's is ``multinomial``), weights reset to ``1/N``.

Beyond the paper, each switched by a parameter (the ``PAPER`` preset has all off):

- *selective resampling*: resample only when the effective sample size
  ``ESS = 1 / sum(omega^2)`` falls below ``ess_threshold * N`` (0: every step);
- *augmented MCL* (Thrun, Burgard, Fox, Probabilistic Robotics, table 8.3): slow and fast
  running averages of the mean observation likelihood; at each resampling a fraction
  ``max(0, 1 - w_fast / w_slow)`` (at most ``injection_max``) of the new samples is drawn
  uniformly over the field, so a kidnapped robot is found again. A step that injects
  always resamples;
- *KLD-adaptive sample size* (Fox 2003): the new set is drawn until its size reaches the
  Kullback-Leibler bound ``(k - 1) / (2 eps) * (1 - 2/(9(k-1)) + sqrt(2/(9(k-1))) z)^3`` for the
  ``k`` histogram bins it occupies, within ``[kld_min, kld_max]``. Bins are taken over the
  parents (the weighted set before prediction of the next step).
- *sensor resetting* (``injection_candidates > 0``): the injected samples are drawn from
  ``injection_candidates`` uniform candidates each, in proportion to their clamped likelihood
  for the current image, instead of uniformly;
- *anisotropic prediction* (``lateral_ratio``): the lateral noise deviation is that fraction
  of the forward one (the simulated robot drives along its heading: lateral errors come from
  the heading);
- *per-beacon sensor model* (``sensor.model = beacons``): ``omega_i`` is the
  likelihood of :mod:`vizloc_msgs_py.sensor.beacons` (parameters ``sensor.sigma``,
  ``sensor.p_miss``, ``sensor.p_false``) instead of ``exp(-d^2 / scale)``: a product
  over beacons, so every beacon that agrees adds evidence and one false positive costs
  ``sensor.p_false`` instead of sending eq. 4 to its penalty. Still clamped to
  ``[sensor.p_min, sensor.p_max]``.

**Estimate** (:meth:`Condensation.estimate`): the weighted mean of the *main cluster*, so a
multimodal set does not report a pose between its modes. The main cluster is found by a
coarse weighted ``(x, y)`` histogram (``cluster_cell`` metres, smoothed over 3 x 3 cells):
from the centre of its mode, two mean-shift steps over the samples within
``cluster_radius``; among those, the mode of a 16-bin heading histogram (smoothed over
3 bins, circular) and the samples within ``cluster_heading_window`` of it. Heading is a
circular mean ``atan2(sum w sin theta, sum w cos theta)``, correct across +-pi; the
``(3, 3)`` covariance uses heading deviations wrapped into ``(-pi, pi]``.

**Metrics** (paper Fig. 4 and 5), over the whole set: ``std_x``, ``std_y``, ``std_cos``
(standard deviation of ``cos theta``), ``likely`` (samples with ``p(phi | v_t) > 0.8`` for
the last image, before resampling), ``n_samples``, ``ess`` (before resampling),
``cluster_mass`` (weight in the main cluster), ``injected`` (uniform samples added).
"""

from __future__ import annotations

import math

import numpy as np

from vizloc_mcl.estimation import circular_mean, weighted_pose_stats
from vizloc_mcl.params import McParams
from vizloc_mcl.resampling import resample_indices
from vizloc_msgs_py.camera import Camera, ideal_pixels_by_beacon
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.geometry import PoseEstimate, wrap_angle, wrap_near
from vizloc_msgs_py.map_model import FieldMap

__all__ = [
    "Condensation",
    "kld_bound",
    "make_condensation",
]

_HEADING_BINS = 16
_TWO_PI = 2.0 * math.pi
#: Samples the main-cluster search looks at (evenly strided); the mask covers them all.
_SEARCH_SAMPLES = 4096


def _standard_normals(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` independent standard normals ``(n,) float32`` by Box-Muller on float32 uniforms.

    About twice as fast as ``rng.standard_normal`` for the prediction noise, where float32 is
    plenty (24-bit uniforms: the tails end near 5.8 sigma).
    """
    h = (n + 1) // 2
    radius = rng.random(h, dtype=np.float32)
    np.subtract(np.float32(1.0), radius, out=radius)  # (0, 1]: the log is finite
    np.log(radius, out=radius)
    radius *= np.float32(-2.0)
    np.sqrt(radius, out=radius)
    angle = rng.random(h, dtype=np.float32)
    angle *= np.float32(_TWO_PI)
    out = np.empty(2 * h, dtype=np.float32)
    np.cos(angle, out=out[:h])
    out[:h] *= radius
    np.sin(angle, out=out[h:])
    out[h:] *= radius
    return out[:n]


def _within(x: np.ndarray, y: np.ndarray, cx: float, cy: float, radius2: float) -> np.ndarray:
    """``(x - cx)^2 + (y - cy)^2 <= radius2`` for ``x, y : (N,)``, bool ``(N,)``."""
    dx = x - cx
    dx *= dx
    dy = y - cy
    dy *= dy
    dx += dy
    return dx <= radius2


def make_condensation(field: FieldMap, camera: Camera, params: McParams) -> Condensation:
    """A :class:`Condensation` whose rng is seeded from ``params.seed`` (for the node and tools)."""
    return Condensation(field, camera, params, np.random.default_rng(params.seed))


def kld_bound(k: np.ndarray, epsilon: float, z: float) -> np.ndarray:
    """Fox's sample-size bound for ``k`` occupied bins (``(...)`` float; 1 where ``k <= 1``)."""
    k = np.asarray(k, dtype=np.float64)
    km1 = np.maximum(k - 1.0, 1.0)
    a = 2.0 / (9.0 * km1)
    n = km1 / (2.0 * epsilon) * (1.0 - a + np.sqrt(a) * z) ** 3
    return np.where(k <= 1.0, 1.0, np.ceil(n))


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
        self._samples = np.empty((0, 3))
        self._weights = np.empty(0)
        self._version = 0
        self._cluster: tuple[int, np.ndarray] | None = None
        self.reset()

    @property
    def samples(self) -> np.ndarray:
        """The sample poses ``phi : (N, 3)``."""
        return self._samples

    @samples.setter
    def samples(self, value: np.ndarray) -> None:
        self._samples = value
        self._version += 1

    @property
    def weights(self) -> np.ndarray:
        """The sample weights ``omega : (N,)``, summing to 1."""
        return self._weights

    @weights.setter
    def weights(self, value: np.ndarray) -> None:
        self._weights = value
        self._version += 1

    # -- the Localizer protocol ------------------------------------------------------------

    def reset(self) -> None:
        """Position unknown: ``N`` samples uniform over the field and all headings, equal weights."""
        self.samples = self._uniform(self._initial_count())
        self._reset_state()

    def initialize(self, pose: np.ndarray, cov: np.ndarray) -> None:
        """Concentrate the samples around ``pose : (3,)`` with covariance ``cov : (3, 3)``."""
        pose = np.asarray(pose, dtype=np.float64).reshape(3)
        cov = np.asarray(cov, dtype=np.float64)
        if cov.shape != (3, 3) or not np.all(np.isfinite(cov)) or not np.all(np.isfinite(pose)):
            raise ParameterError(
                f"initial pose: need a finite pose (3,) and covariance (3, 3), got {cov.shape}"
            )
        cov = 0.5 * (cov + cov.T)
        eigval, eigvec = np.linalg.eigh(cov)
        if eigval.min() < -1e-9 * max(1.0, float(eigval.max())):
            raise ParameterError("initial pose: covariance is not positive semi-definite")
        root = eigvec * np.sqrt(np.clip(eigval, 0.0, None))
        n = self._initial_count()
        samples = pose + self.rng.standard_normal((n, 3)) @ root.T
        samples[:, 2] = wrap_angle(samples[:, 2])
        self._clip_to_field(samples)
        self.samples = samples
        self._reset_state()

    def step(self, increment: np.ndarray, image: np.ndarray) -> None:
        """One CONDENSATION iteration: predict by ``increment : (3,)``, update by ``image : (W,)``, resample."""
        self.predict(increment)
        self.update(image)
        if self._needs_resampling():
            self.resample()

    def estimate(self) -> PoseEstimate:
        """Weighted mean and covariance of the main cluster (see the module docstring)."""
        mask = self._main_cluster()
        pose, cov = weighted_pose_stats(self.samples, self.weights * mask)  # no (N, 3) copy
        return PoseEstimate(pose=pose, cov=cov)

    def particles(self, max_count: int) -> np.ndarray:
        """At most ``max_count`` samples ``(K, 3)``, evenly strided (no randomness used)."""
        n = self.samples.shape[0]
        if max_count <= 0:
            return np.empty((0, 3))
        if n <= max_count:
            return self.samples.copy()
        return self.samples[np.linspace(0, n - 1, max_count).astype(np.int64)]

    def metrics(self) -> dict[str, float]:
        """Per-step metrics (paper Fig. 4 and 5); see the module docstring."""
        w = self.weights
        values = self.samples.copy()
        values[:, 2] = np.cos(values[:, 2].astype(np.float32))  # a metric: float32 is plenty
        first = w @ values  # (3,) weighted means of x, y, cos theta
        values *= values
        second = w @ values
        std_x, std_y, std_cos = np.sqrt(np.maximum(second - first * first, 0.0))
        mask = self._main_cluster()
        return {
            "std_x": float(std_x),
            "std_y": float(std_y),
            "std_cos": float(std_cos),
            "likely": float(self._likely),
            "n_samples": float(self.samples.shape[0]),
            "ess": float(self._ess),
            "cluster_mass": float(w[mask].sum()),
            "injected": float(self._injected),
        }

    # -- the three phases ------------------------------------------------------------------

    def predict(self, increment: np.ndarray) -> None:
        """Move every sample by ``increment = (forward, lateral, rotation)`` in its own frame, plus noise.

        With noise, the noise draws and the heading's cos/sin are float32 (a relative error of
        1e-7 of a motion that is blurred by a deviation of at least ``min_sigma_xy``); the poses
        stay float64. Without noise the motion is exact (float64).
        """
        p = self.params
        forward, lateral, rotation = (float(v) for v in np.asarray(increment, dtype=np.float64).reshape(3))
        sigma_xy = max(p.random_movement * math.hypot(forward, lateral), p.min_sigma_xy)
        sigma_theta = max(p.random_movement * abs(rotation), p.min_sigma_theta)
        s = self.samples
        self._version += 1  # moved in place
        n = s.shape[0]
        theta = s[:, 2]
        if sigma_xy > 0.0 or sigma_theta > 0.0:
            theta32 = theta.astype(np.float32)
            c, si = np.cos(theta32), np.sin(theta32)
            noise = _standard_normals(self.rng, 3 * n).reshape(3, n)
            df, dl, dr = noise
            df *= sigma_xy
            df += forward
            dl *= sigma_xy * p.lateral_ratio
            dl += lateral
            dr *= sigma_theta
            dr += rotation
            move = c * df
            move -= si * dl
            s[:, 0] += move
            np.multiply(si, df, out=move)
            move += c * dl
            s[:, 1] += move
            s[:, 2] = wrap_near(theta + dr)  # the heading itself stays float64
        else:
            c, si = np.cos(theta), np.sin(theta)
            s[:, 0] += c * forward - si * lateral
            s[:, 1] += si * forward + c * lateral
            s[:, 2] = wrap_angle(theta + rotation)
        self._clip_to_field(s)

    def likelihood(self, image: np.ndarray) -> np.ndarray:
        """Unclamped ``p(v | phi_i)`` of every sample under the sensor model, ``(N,) float64``."""
        return self._likelihood_of(self.samples, image)

    def _likelihood_of(self, poses: np.ndarray, image: np.ndarray) -> np.ndarray:
        # Beacon-major intp pixels, passed as the (N, B) transposed view: each beacon's column
        # is contiguous and already an index array for the per-beacon lookups of eq. 4.
        pixels = ideal_pixels_by_beacon(self._beacon_xy, poses, self.camera, dtype=np.intp).T
        log_p = self.sensor.log_likelihoods(pixels, self._colour_ids, image, self.camera.width)
        return np.exp(log_p, out=log_p)

    def update(self, image: np.ndarray) -> None:
        """Weight every sample by the clamped observation likelihood of ``image : (W,) uint8``."""
        p = self.params
        self._image = image
        raw = self.likelihood(image)
        self._likely = int(np.count_nonzero(raw > p.likely_threshold))
        omega = np.clip(raw, p.sensor.p_min, p.sensor.p_max, out=raw)
        w_avg = float(self.weights @ omega)  # mean likelihood under the prior weights
        if p.injection:
            if self._w_slow is None:
                self._w_slow = self._w_fast = w_avg
            else:
                self._w_slow += p.alpha_slow * (w_avg - self._w_slow)
                self._w_fast += p.alpha_fast * (w_avg - self._w_fast)
        weights = self.weights * omega
        total = weights.sum()
        if total > 0.0 and math.isfinite(total):
            weights /= total
        else:  # every likelihood vanished (only with sensor.p_min = 0): no information
            weights = np.full_like(weights, 1.0 / weights.shape[0])
        self.weights = weights
        self._ess = 1.0 / float(weights @ weights)

    def resample(self) -> None:
        """Draw the new set (size ``N`` or by KLD), with injected uniform samples; weights ``1/n``."""
        p = self.params
        if p.kld:
            candidates = self._kld_candidates()
            n_out = candidates.shape[0]
        else:
            n_out = p.n_samples
        n_random = self._injection_count(n_out)
        if p.kld:
            parents = candidates[: n_out - n_random]
        else:
            parents = resample_indices(p.resampling, self.weights, n_out - n_random, self.rng)
        new = np.take(self.samples, parents, axis=0)
        if n_random:
            new = np.concatenate([new, self._injected_samples(n_random)])
        self.samples = new
        self.weights = np.full(new.shape[0], 1.0 / new.shape[0])
        self._injected = n_random

    # -- helpers ---------------------------------------------------------------------------

    def _initial_count(self) -> int:
        p = self.params
        return p.kld_max if p.kld else p.n_samples

    def _reset_state(self) -> None:
        n = self.samples.shape[0]
        self.weights = np.full(n, 1.0 / n)
        self._w_slow: float | None = None
        self._w_fast: float | None = None
        self._likely = 0
        self._ess = float(n)
        self._injected = 0

    def _injected_samples(self, n: int) -> np.ndarray:
        """``n`` new samples ``(n, 3)``: uniform, or by sensor resetting (see ``injection_candidates``)."""
        k = self.params.injection_candidates
        image = getattr(self, "_image", None)
        if k <= 0 or image is None:
            return self._uniform(n)
        # At most one set's worth of candidates: an injecting step costs at most one more update.
        candidates = self._uniform(max(n, min(n * k, self.samples.shape[0])))
        p = self.params
        raw = self._likelihood_of(candidates, image)
        omega = np.clip(raw, p.sensor.p_min, p.sensor.p_max, out=raw)
        return np.take(candidates, resample_indices("systematic", omega, n, self.rng), axis=0)

    def _uniform(self, n: int) -> np.ndarray:
        """``n`` poses uniform over the field and headings, ``(n, 3)``."""
        u = self.rng.random((n, 3))
        u[:, 0] *= self.field.width
        u[:, 1] *= self.field.height
        u[:, 2] = wrap_angle(u[:, 2] * (2.0 * math.pi) - math.pi)
        return u

    def _clip_to_field(self, samples: np.ndarray) -> None:
        np.clip(samples[:, 0], 0.0, self.field.width, out=samples[:, 0])
        np.clip(samples[:, 1], 0.0, self.field.height, out=samples[:, 1])

    def _needs_resampling(self) -> bool:
        p = self.params
        if p.ess_threshold <= 0.0 or p.kld:
            return True
        return self._ess < p.ess_threshold * self.samples.shape[0] or self._injection_probability() > 0.0

    def _injection_probability(self) -> float:
        p = self.params
        if not p.injection or self._w_slow is None or self._w_slow <= 0.0:
            return 0.0
        return min(max(0.0, 1.0 - self._w_fast / self._w_slow), p.injection_max)

    def _injection_count(self, n_out: int) -> int:
        prob = self._injection_probability()
        return int(self.rng.binomial(n_out, prob)) if prob > 0.0 else 0

    def _kld_candidates(self) -> np.ndarray:
        """KLD sampling: ``kld_max`` parents in random order, cut at Fox's bound; ``(n,) int64``."""
        p = self.params
        parents = resample_indices(p.resampling, self.weights, p.kld_max, self.rng)
        parents = self.rng.permutation(parents)
        s = self.samples[parents]
        ix = np.floor(s[:, 0] / p.kld_bin_xy).astype(np.int64)
        iy = np.floor(s[:, 1] / p.kld_bin_xy).astype(np.int64)
        it = np.floor((s[:, 2] + math.pi) / p.kld_bin_theta).astype(np.int64)
        keys = (ix * 100_003 + iy) * 100_003 + it
        _, first = np.unique(keys, return_index=True)
        is_new = np.zeros(keys.shape[0], dtype=np.int64)
        is_new[first] = 1
        k = np.cumsum(is_new)
        n = np.arange(1, keys.shape[0] + 1)
        enough = (n >= kld_bound(k, p.kld_epsilon, p.kld_z)) & (n >= p.kld_min)
        count = int(np.argmax(enough)) + 1 if enough.any() else p.kld_max
        return parents[:count]

    def _main_cluster(self) -> np.ndarray:
        """Boolean mask ``(N,)`` of the samples in the main cluster (cached until the set changes)."""
        if self._cluster is None or self._cluster[0] != self._version:
            self._cluster = (self._version, self._find_main_cluster())
        return self._cluster[1]

    def _find_main_cluster(self) -> np.ndarray:
        """The mask of the main cluster: its centre and heading are searched on at most
        ``_SEARCH_SAMPLES`` evenly strided samples (the mode of a weighted histogram needs no
        more), the mask then tests every sample against them."""
        p = self.params
        s_all, w_all = self.samples, self.weights
        stride = max(1, -(-s_all.shape[0] // _SEARCH_SAMPLES))
        s, w = s_all[::stride], w_all[::stride]
        x, y = s[:, 0], s[:, 1]
        cell = p.cluster_cell
        nx = max(1, math.ceil(self.field.width / cell))
        ny = max(1, math.ceil(self.field.height / cell))
        ix = (x * (1.0 / cell)).astype(np.int64)
        np.clip(ix, 0, nx - 1, out=ix)
        iy = (y * (1.0 / cell)).astype(np.int64)
        np.clip(iy, 0, ny - 1, out=iy)
        ix *= ny
        ix += iy
        mass = np.bincount(ix, weights=w, minlength=nx * ny).reshape(nx, ny)
        padded = np.pad(mass, 1)
        smooth = sum(padded[i : i + nx, j : j + ny] for i in range(3) for j in range(3))
        mx, my = np.unravel_index(int(np.argmax(smooth)), smooth.shape)
        cx, cy = (mx + 0.5) * cell, (my + 0.5) * cell
        radius2 = p.cluster_radius**2
        near = np.ones(s.shape[0], dtype=bool)
        tested: tuple[float, float] | None = None  # the centre that selected ``near``
        for _ in range(2):  # mean shift towards the cluster's centre of mass
            candidate = _within(x, y, cx, cy, radius2)
            wn = w[candidate]
            total = float(wn.sum())
            if total <= 0.0:
                break
            near, tested = candidate, (cx, cy)
            cx = float(wn @ x[candidate]) / total
            cy = float(wn @ y[candidate]) / total
        # Heading mode among the near samples (circular histogram, smoothed over 3 bins).
        theta = s[near, 2]
        w_near = w[near]
        bins = ((theta + math.pi) * (_HEADING_BINS / _TWO_PI)).astype(np.int64)
        np.clip(bins, 0, _HEADING_BINS - 1, out=bins)
        hist = np.bincount(bins, weights=w_near, minlength=_HEADING_BINS)
        smooth_h = hist + np.roll(hist, 1) + np.roll(hist, -1)
        mode = -math.pi + (int(np.argmax(smooth_h)) + 0.5) * _TWO_PI / _HEADING_BINS
        window = np.abs(wrap_near(theta - mode)) <= p.cluster_heading_window
        centre = circular_mean(theta[window], w_near[window])
        # The mask over all samples: within the radius of the centre that selected ``near``,
        # and within the heading window.
        if stride > 1:
            near = (
                _within(s_all[:, 0], s_all[:, 1], *tested, radius2)
                if tested is not None
                else np.ones(s_all.shape[0], dtype=bool)
            )
        mask = near & (np.abs(wrap_near(s_all[:, 2] - centre)) <= p.cluster_heading_window)
        if float(w_all @ mask) <= 0.0:
            return near
        return mask
