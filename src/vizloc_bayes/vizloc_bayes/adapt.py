"""A self-tuning motion noise for the grid (beyond the paper): a running posterior over its scale.

The heading motion model spreads the belief by ``translation_blur`` times the distance and
``rotation_blur`` times the rotation (:func:`vizloc_bayes.motion.blur_sigmas`), sized for the
hardest condition (30 % actuation noise). A robot whose motion is more exact (10 % noise, a wheeled
robot's encoders) then gets a belief several times too wide: a covariance too cautious for what the
images confirm. Here the scale ``s`` of those two fractions is itself estimated, as the MCL's
self-tuning prediction noise selects a noise level by the images (:mod:`vizloc_mcl`), but with the
one cube: a discrete posterior ``w`` over ``levels`` (:class:`NoiseScale`, geometric from 1 down to
``adaptive_low``), the estimated scale ``s = exp(sum w_l log s_l)``, and ``w`` updated by each
image's evidence for each level (Bayesian model averaging over the noise level):

    w_l  <-  w_l p(image | level l) / sum_m w_m p(image | level m)

``p(image | level l)`` is the marginal likelihood of the image under the belief predicted with that
level. The cube has it only for the level it used; for the others it comes from a Gaussian view of
one step (:func:`log_evidence`): the estimate before the motion ``N(m0, P0)`` moved by the odometry
(:func:`predicted`) and spread by the level's noise (:func:`motion_covariance`) is the prediction
``N(m_pred, B_l)``; the estimate after the image ``N(m1, P1)`` against the prediction the cube used
(``B_used``) gives the image's likelihood in information form, ``J = P1^-1 - B_used^-1`` (its negative
part dropped) and ``h = P1^-1 (m1 - m_pred)``; then, up to a constant of the level,

    log p(image | level l) = -1/2 log det(I + B_l J) + 1/2 h' (B_l^-1 + J)^-1 h

No pass over the cube: a few batched 3 x 3 products per image. The grid blurs with
``min(1, adaptive_margin s)``: the images support a noise about half the preset's at the simulator's
30 % (the preset's ``rotation_blur`` is twice that noise) and the grid tracks worse there with it
(robocup, seeds 1000-1011: RMSE after 6.4 cm against 5.9 at margin 2, 6.1 at 2.5), so the blur keeps
that slack over the noise the images indicate. Below ``adaptive_knee`` the slack shrinks with
the square of the scale (:func:`blur_scale`; the scale there is the posterior's upper quartile,
:data:`KNEE_QUANTILE`), to none at 0: on the MuJoCo robot's wheel odometry (about 1 % drift) the
images indicate a scale near 0.02 (the cone world at 10 %: 0.14, at 30 %: 0.52; medians, seeds
1000-1003), and the full margin there left the covariance over-cautious. Between images the posterior forgets a
little (``mixing`` towards uniform), so the scale follows a change of conditions. Where the view
does not hold (the robot not yet found: a wide estimate, or the mode jumping between hypotheses)
the image is not used (:func:`usable`); the posterior starts on the top level (the preset's own
noise, so locating is as without the rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "KNEE_QUANTILE",
    "NoiseScale",
    "blur_scale",
    "log_evidence",
    "motion_covariance",
    "predicted",
    "usable",
]

#: The margin shrinks below the knee by the posterior's upper quantile of the scale, this one: only
#: where the images make a low noise likely, not where the posterior is merely spread (the large map at
#: 30 %, its blind stretches: by the mean scale, inside after 0.366 -> 0.220 on seeds 1000-1011; by this
#: quantile 0.414).
KNEE_QUANTILE = 0.75
#: Images are used only while the estimate's position deviation (metres, the larger axis) is below this.
MAX_DEVIATION = 0.15
#: ... and the estimate moved from the prediction by at most this Mahalanobis distance (squared).
MAX_JUMP = 25.0


def blur_scale(scale: float, margin: float, knee: float = 0.0, upper: float | None = None) -> float:
    """The blur's scale for an estimated noise ``scale``: ``margin`` times it, at most 1; with ``knee``
    above 0 the margin shrinks below ``knee`` as the square of the ratio, ``1 + (margin - 1) (s / knee)^2``
    with ``s`` the posterior's ``upper`` quantile of the scale (``scale`` without it), to none at 0: a
    robot whose odometry is close to exact gets the blur its images indicate, one a little noisier or
    whose noise the images leave open nearly all the margin."""
    sure = scale if upper is None else upper
    if knee > 0.0 and sure < knee:
        margin = 1.0 + (margin - 1.0) * (sure / knee) ** 2
    return min(1.0, margin * scale)


@dataclass
class NoiseScale:
    """The posterior over the motion noise's scale.

    levels : (M,) float64, the scales (1 = the preset's noise), descending
    log_w : (M,) float64, their log-posterior (normalised)
    mixing : the fraction of the posterior moved to uniform before each image
    """

    levels: NDArray[np.float64]
    log_w: NDArray[np.float64]
    mixing: float

    @classmethod
    def geometric(cls, count: int, low: float, mixing: float) -> NoiseScale:
        """``count`` levels from 1 down to ``low`` in equal ratios, all the weight on 1."""
        levels = np.geomspace(1.0, low, count) if count > 1 else np.ones(1)
        scale = cls(levels, np.zeros(count), mixing)
        scale.reset()
        return scale

    def reset(self) -> None:
        """All the weight on the top level (the preset's noise), in place."""
        self.log_w[:] = -np.inf
        self.log_w[0] = 0.0

    @property
    def weights(self) -> NDArray[np.float64]:
        """``(M,)``: the posterior's probabilities."""
        w: NDArray[np.float64] = np.exp(self.log_w - self.log_w.max())
        return w / w.sum()

    def value(self) -> float:
        """The estimated scale: ``exp(sum w_l log s_l)``, the posterior mean of the log-scale."""
        return float(math.exp(float(self.weights @ np.log(self.levels))))

    def upper(self, q: float) -> float:
        """The posterior's ``q`` quantile of the scale: the lowest level with at most ``1 - q`` of the
        weight above it."""
        above = np.cumsum(self.weights)  # levels descending: the weight on this level and those above
        return float(self.levels[int(np.searchsorted(above, 1.0 - q, side="right"))])

    def update(self, log_likelihoods: NDArray[np.float64]) -> None:
        """Forget ``mixing`` towards uniform, then weigh each level by ``exp(log_likelihoods (M,))``."""
        w = (1.0 - self.mixing) * self.weights + self.mixing / len(self.levels)
        log_w = np.log(w) + log_likelihoods
        self.log_w = log_w - (log_w.max() + math.log(np.exp(log_w - log_w.max()).sum()))


def motion_covariance(heading: float, travel: float, sigma_xy: float, sigma_t: float) -> NDArray[np.float64]:
    """``Q : (3, 3)``: the heading model's noise of one motion in ``(x, y, heading)``, a deviation of
    ``sigma_xy`` metres along the direction of travel ``heading + travel`` (radians) and ``sigma_t``
    radians in heading."""
    c, s = math.cos(heading + travel), math.sin(heading + travel)
    q = np.zeros((3, 3))
    q[:2, :2] = sigma_xy**2 * np.array([[c * c, c * s], [c * s, s * s]])
    q[2, 2] = sigma_t**2
    return q


def predicted(
    mean: NDArray[np.float64], cov: NDArray[np.float64], increment: tuple[float, float, float]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(m_pred (3,), F P F^T (3, 3))``: the pose ``mean (3,)`` moved by ``increment = (forward, lateral,
    rotation)`` in its frame (translation, then rotation, as the heading model moves), and its
    covariance ``cov (3, 3)`` carried through the motion's Jacobian (before the motion's own noise)."""
    forward, lateral, rotation = increment
    c, s = math.cos(mean[2]), math.sin(mean[2])
    dx, dy = c * forward - s * lateral, s * forward + c * lateral
    jacobian = np.array([[1.0, 0.0, -dy], [0.0, 1.0, dx], [0.0, 0.0, 1.0]])
    moved = np.array([mean[0] + dx, mean[1] + dy, mean[2] + rotation])
    return moved, jacobian @ cov @ jacobian.T


def _innovation(m_pred: NDArray[np.float64], m_post: NDArray[np.float64]) -> NDArray[np.float64]:
    """``m_post - m_pred`` with the heading wrapped to ``[-pi, pi)``."""
    delta = np.asarray(m_post, dtype=np.float64) - m_pred
    delta[2] = (delta[2] + math.pi) % (2.0 * math.pi) - math.pi
    return delta


def usable(
    m_pred: NDArray[np.float64],
    b_used: NDArray[np.float64],
    m_post: NDArray[np.float64],
    p_post: NDArray[np.float64],
) -> bool:
    """Whether one step's Gaussian view holds: the estimate after the image within :data:`MAX_DEVIATION`
    and moved from the prediction ``N(m_pred, b_used)`` by at most :data:`MAX_JUMP` (squared
    Mahalanobis distance under ``b_used + p_post``)."""
    if not np.all(np.isfinite(p_post)) or math.sqrt(max(p_post[0, 0], p_post[1, 1])) > MAX_DEVIATION:
        return False
    delta = _innovation(m_pred, m_post)
    return float(delta @ np.linalg.solve(b_used + p_post, delta)) <= MAX_JUMP


def log_evidence(
    covs: NDArray[np.float64],
    b_used: NDArray[np.float64],
    m_pred: NDArray[np.float64],
    m_post: NDArray[np.float64],
    p_post: NDArray[np.float64],
) -> NDArray[np.float64]:
    """``(M,)``: ``log p(image | level l)`` up to one constant, for the predictions ``N(m_pred, covs[l])``
    (``covs : (M, 3, 3)``), from the estimate ``N(m_post, p_post)`` the cube reached with the prediction
    ``b_used`` (see the module docstring)."""
    info_post = np.linalg.inv(p_post)
    j = info_post - np.linalg.inv(b_used)
    j = 0.5 * (j + j.T)
    vals, vecs = np.linalg.eigh(j)
    j = (vecs * np.clip(vals, 0.0, None)) @ vecs.T  # the image's information: its negative part dropped
    h = info_post @ _innovation(m_pred, m_post)
    _, logdet = np.linalg.slogdet(np.eye(3) + covs @ j)  # all the levels in one batched call each
    m = np.linalg.inv(covs) + j
    quad = np.einsum("i,li->l", h, np.linalg.solve(m, np.broadcast_to(h, (len(covs), 3))[..., None])[..., 0])
    out: NDArray[np.float64] = -0.5 * logdet + 0.5 * quad
    return out
