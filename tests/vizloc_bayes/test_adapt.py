"""The self-tuning motion noise of the grid (vizloc_bayes.adapt): the Gaussian evidence against its closed
form, the level of the true noise recovered from synthetic steps, the posterior's bookkeeping, and the grid
with it on against the fixed noise."""

from __future__ import annotations

import math
from dataclasses import asdict, replace

import numpy as np
import pytest

from vizloc_bayes import adapt
from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.params import BEST, CAMERA
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.geometry import relative_motion
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.simulator import SimParams, simulate


def _gaussian_log_pdf(x: np.ndarray, cov: np.ndarray) -> float:
    _, logdet = np.linalg.slogdet(2 * math.pi * cov)
    return float(-0.5 * logdet - 0.5 * x @ np.linalg.solve(cov, x))


def test_the_log_evidence_is_the_gaussian_marginal_likelihood_up_to_a_constant() -> None:
    """With a full-rank likelihood N(z; x, R), log p(z | level) = log N(z; m_pred, B_l + R) + const: the
    differences between levels agree with the closed form to 1e-9."""
    rng = np.random.default_rng(0)
    r = np.diag([0.02, 0.03, 0.05]) ** 2
    b_used = np.diag([0.04, 0.04, 0.1]) ** 2
    covs = np.stack([b_used * f for f in (0.25, 1.0, 4.0)])
    m_pred = np.array([1.0, 0.5, 0.2])
    z = m_pred + rng.normal(size=3) * 0.05
    info = np.linalg.inv(b_used) + np.linalg.inv(r)  # the posterior the cube reached with b_used
    p_post = np.linalg.inv(info)
    m_post = m_pred + p_post @ np.linalg.solve(r, z - m_pred)
    got = adapt.log_evidence(covs, b_used, m_pred, m_post, p_post)
    want = np.array([_gaussian_log_pdf(z - m_pred, b + r) for b in covs])
    np.testing.assert_allclose(got - got[1], want - want[1], atol=1e-9)


def test_the_level_of_the_true_noise_collects_the_most_evidence() -> None:
    """Synthetic steps: the truth drawn from N(m_pred, B_true), a likelihood that sees only x and heading
    (0.5 cm, 0.5 degree; rank 2, as a one-row image sees little along its view); over 400 steps the posterior's scale is
    within one level of the true one, for a true scale at the top, the middle and the bottom."""
    rng = np.random.default_rng(1)
    unit = np.diag([0.05, 0.05, math.radians(5.0)]) ** 2
    sd = np.array([0.005, 1.0, math.radians(0.5)])  # y unseen (its deviation unused)
    j = np.diag([1 / sd[0] ** 2, 0.0, 1 / sd[2] ** 2])
    for true_index in (0, 4, 7):
        scale = adapt.NoiseScale.geometric(8, 0.05, 0.02)
        true_level = scale.levels[true_index]
        for _ in range(400):
            used_level = scale.value()
            b_used = unit * used_level**2
            covs = np.stack([unit * s**2 for s in scale.levels])
            x = rng.multivariate_normal(np.zeros(3), unit * true_level**2)
            z = x + rng.normal(size=3) * sd
            info = np.linalg.inv(b_used) + j
            p_post = np.linalg.inv(info)
            m_post = p_post @ (j @ z)
            scale.update(adapt.log_evidence(covs, b_used, np.zeros(3), m_post, p_post))
        ratio = scale.levels[0] / scale.levels[1]
        assert abs(math.log(scale.value() / true_level)) <= math.log(ratio), (true_index, scale.value())


def test_the_scale_starts_on_the_top_level_and_forgets_towards_uniform() -> None:
    scale = adapt.NoiseScale.geometric(5, 0.1, 0.1)
    np.testing.assert_allclose(scale.levels, np.geomspace(1.0, 0.1, 5))
    assert scale.value() == pytest.approx(1.0)
    scale.update(np.zeros(5))  # no evidence: only the forgetting
    np.testing.assert_allclose(scale.weights, [0.92, 0.02, 0.02, 0.02, 0.02])
    scale.update(np.array([0.0, 0.0, 0.0, 0.0, 50.0]))
    assert scale.value() == pytest.approx(0.1, rel=1e-6)
    scale.reset()
    assert scale.value() == 1.0


def test_predicted_moves_the_pose_in_its_frame_and_carries_the_heading_error() -> None:
    mean, cov = adapt.predicted(np.array([1.0, 2.0, math.pi / 2]), np.diag([0.0, 0.0, 0.01]), (0.5, 0.0, 0.3))
    np.testing.assert_allclose(mean, [1.0, 2.5, math.pi / 2 + 0.3], atol=1e-12)
    # a heading error d turns the 0.5 m forward step sideways: x moves by -0.5 d
    np.testing.assert_allclose(cov[0, 0], 0.25 * 0.01)
    np.testing.assert_allclose(cov[1, 1], 0.0, atol=1e-18)
    np.testing.assert_allclose(cov[2, 2], 0.01)


def test_the_motion_noise_lies_along_the_direction_of_travel() -> None:
    q = adapt.motion_covariance(math.pi / 4, 0.0, 0.1, 0.02)
    vals, vecs = np.linalg.eigh(q[:2, :2])
    np.testing.assert_allclose(vals, [0.0, 0.01], atol=1e-15)
    np.testing.assert_allclose(abs(vecs[:, 1] @ [math.sqrt(0.5), math.sqrt(0.5)]), 1.0)
    assert q[2, 2] == pytest.approx(0.02**2)


def test_an_outlying_or_wide_estimate_is_not_used() -> None:
    b = np.diag([0.02, 0.02, 0.05]) ** 2
    p = np.diag([0.01, 0.01, 0.02]) ** 2
    assert adapt.usable(np.zeros(3), b, np.array([0.01, 0.0, 0.0]), p)
    assert not adapt.usable(np.zeros(3), b, np.array([0.5, 0.0, 0.0]), p)  # a jump to another mode
    assert not adapt.usable(np.zeros(3), b, np.zeros(3), np.diag([0.3, 0.3, 0.1]) ** 2)  # not found yet


def _run(params, noise: float, seed: int, steps: int = 30) -> tuple[BayesGrid, list[float]]:
    field, camera = load_map("robocup"), Camera()
    sim = SimParams(
        motion_noise_trans=noise, motion_noise_rot=noise, image_noise=ImageNoise(0.2, 4, 0.001), camera=camera
    )
    grid = BayesGrid(field, camera, replace(params, resolution=0.1, angle_resolution_deg=3.0))
    previous, values = None, []
    for step in simulate(field, "random_walk", sim, seed, steps):
        grid.step(np.zeros(3) if previous is None else relative_motion(previous, step.odom), step.image)
        previous = step.odom
        values.append(grid.noise_scale.value() if grid.noise_scale is not None else 1.0)
    return grid, values


def test_the_grid_lowers_its_noise_where_the_motion_is_exact_and_keeps_it_where_it_is_not() -> None:
    """A coarse robocup cube (10 cm, 3 degrees), 30 images: the median scale over the last 15 is below 0.3
    with 3 % actuation noise and above it with 30 % (seeds 0-3: 0.05-0.23 against 0.41-0.56; at 30 %
    the estimate stays near 0.5 because the preset's rotation_blur is twice the simulator's noise)."""
    params = replace(BEST, adaptive_levels=8, adaptive_low=0.02)
    for seed in range(4):
        low = float(np.median(_run(params, 0.03, seed)[1][15:]))
        high = float(np.median(_run(params, 0.3, seed)[1][15:]))
        assert low < 0.3 < high, (seed, low, high)


def test_the_blur_s_margin_shrinks_below_the_knee_to_none_at_zero() -> None:
    assert adapt.blur_scale(0.2, 2.5) == pytest.approx(0.5) and adapt.blur_scale(0.6, 2.5) == 1.0
    assert adapt.blur_scale(0.03, 2.5) == pytest.approx(0.075)  # no knee: the margin at every scale
    assert adapt.blur_scale(0.3, 2.5, knee=0.15) == pytest.approx(0.75)  # above the knee: as without
    assert adapt.blur_scale(0.15, 2.5, knee=0.15) == pytest.approx(0.375)  # continuous at it
    assert adapt.blur_scale(0.03, 2.5, knee=0.15) == pytest.approx(0.03 * 1.06)  # a fifth: 1 + 1.5 / 25
    assert adapt.blur_scale(1e-6, 2.5, knee=0.15) == pytest.approx(1e-6, rel=1e-4)
    scales = np.linspace(0.0, 1.0, 201)
    assert np.all(np.diff([adapt.blur_scale(s, 2.5, knee=0.15) for s in scales]) >= 0.0)  # monotone


def test_the_knee_reads_the_posterior_s_upper_quantile_so_a_spread_posterior_keeps_the_margin() -> None:
    scale = adapt.NoiseScale.geometric(10, 0.01, 0.02)
    assert scale.upper(0.75) == 1.0  # all the weight on the top level
    scale.log_w = np.log(np.r_[np.full(8, 1e-12), 0.5, 0.5])  # sure of a low noise
    assert scale.upper(0.75) == pytest.approx(scale.levels[8])
    scale.log_w = np.log(np.r_[0.3, np.full(7, 1e-12), 0.35, 0.35])  # a low mean, but open
    assert scale.value() < 0.1 and scale.upper(0.75) == 1.0
    low = scale.value()
    assert adapt.blur_scale(low, 2.5, 0.25, upper=1.0) == pytest.approx(2.5 * low)  # the full margin
    assert adapt.blur_scale(low, 2.5, 0.25) < 1.1 * low  # by the mean alone, nearly none


def test_with_the_blur_held_at_the_preset_the_cube_is_the_fixed_noise_one_bit_for_bit() -> None:
    """Levels down to 0.5 and a margin of 10: the blur's scale is always 1, so the self-tuning rule (its
    views, evidence and cached estimates) leaves the cube exactly as the fixed noise does."""
    fixed, _ = _run(replace(BEST, adaptive_levels=1), 0.1, 5, steps=8)
    held, values = _run(
        replace(BEST, adaptive_levels=4, adaptive_low=0.5, adaptive_margin=10.0), 0.1, 5, steps=8
    )
    assert fixed.noise_scale is None and held.noise_scale is not None and min(values) < 1.0
    np.testing.assert_array_equal(fixed.logodds, held.logodds)


def test_the_camera_preset_is_the_best_one_without_the_slack() -> None:
    best, camera = asdict(BEST), asdict(CAMERA)
    assert {k for k in best if best[k] != camera[k]} == {"adaptive_margin"}
    assert CAMERA.adaptive_margin == 1.0 < BEST.adaptive_margin
