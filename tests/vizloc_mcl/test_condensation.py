"""The CONDENSATION loop composed from its pieces: estimate, prediction, update, resampling,
convergence, kidnap recovery (augmented MCL, the kidnap test), the start by sensor resetting, the
candidate pool, reconfigure, determinism (each piece has its own test file too)."""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from vizloc_mcl.condensation import Condensation
from vizloc_mcl.estimation import cluster_estimate
from vizloc_mcl.kld import kld_bound
from vizloc_mcl.motion import as_increment, clip_to_field, predict, sigmas
from vizloc_mcl.params import BEST, PAPER, ROBUST, McParams, preset
from vizloc_mcl.recovery import (
    Averages,
    candidate_count,
    injection_count,
    injection_probability,
    kidnap_probability,
    mean_likelihood,
    sensor_resetting,
    uniform_poses,
    update_averages,
)
from vizloc_mcl.resampling import systematic
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.geometry import compose, wrap_angle
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.sensor.beacons import log_likelihoods_to_image
from vizloc_msgs_py.sensor.model import SensorModel

FIELD = load_map("robocup")
CAMERA = Camera()


def make(params: McParams = PAPER, seed: int = 0) -> Condensation:
    return Condensation(FIELD, CAMERA, params, np.random.default_rng(seed))


def sweep_commands(n: int) -> list[np.ndarray]:
    """A noise-free run: first image, 12 turns of 30 degrees in place, then forward 0.15 m / turn 30."""
    out = [np.zeros(3)]
    for k in range(1, n):
        out.append(
            np.array([0.0, 0.0, math.radians(30.0)]) if k <= 12 or k % 2 else np.array([0.15, 0.0, 0.0])
        )
    return out


def run_noise_free(
    core: Condensation, start: tuple[float, float, float], n: int
) -> list[tuple[float, float]]:
    """Errors (metres, radians) after each step; the robot moves exactly as commanded."""
    truth = np.array(start)
    errors = []
    for increment in sweep_commands(n):
        truth = compose(truth, increment)
        core.step(increment, ideal_image(FIELD, tuple(truth), CAMERA))
        pose = core.estimate().pose
        errors.append((math.hypot(*(pose[:2] - truth[:2])), abs(float(wrap_angle(pose[2] - truth[2])))))
    return errors


# -- estimate ---------------------------------------------------------------------------------


def test_estimate_takes_the_main_cluster() -> None:
    core = make()
    rng = np.random.default_rng(2)
    a = np.column_stack(
        [
            0.5 + 0.02 * rng.standard_normal(700),
            0.5 + 0.02 * rng.standard_normal(700),
            wrap_angle(math.pi + 0.05 * rng.standard_normal(700)),
        ]
    )
    b = np.column_stack(
        [
            2.4 + 0.02 * rng.standard_normal(300),
            1.9 + 0.02 * rng.standard_normal(300),
            0.05 * rng.standard_normal(300),
        ]
    )
    core.samples = np.vstack([a, b])
    core.weights = np.full(1000, 1e-3)
    estimate = core.estimate()
    assert np.hypot(*(estimate.pose[:2] - 0.5)) < 0.01  # the plain mean would be ~(1.07, 0.92)
    assert abs(wrap_angle(estimate.pose[2] - math.pi)) < math.radians(1.0)
    assert estimate.cov.shape == (3, 3) and np.all(np.linalg.eigvalsh(estimate.cov) >= -1e-12)
    metrics = core.metrics()
    assert metrics["cluster_mass"] == pytest.approx(0.7, abs=1e-9)
    assert metrics["std_x"] > 0.5  # the spread is over the whole set (paper Fig. 4)
    assert_spread_metrics(core)


def assert_spread_metrics(core: Condensation) -> None:
    """The metrics' spreads are the weighted standard deviations of the whole set, by hand (``cos theta``
    taken in float32 by the filter: within 2e-5 of the float64 one)."""
    metrics, w = core.metrics(), core.weights / core.weights.sum()
    for key, values, tolerance in (
        ("std_x", core.samples[:, 0], 1e-9),
        ("std_y", core.samples[:, 1], 1e-9),
        ("std_cos", np.cos(core.samples[:, 2]), 2e-5),
    ):
        mean = float(w @ values)
        assert metrics[key] == pytest.approx(math.sqrt(float(w @ (values - mean) ** 2)), abs=tolerance)


def test_spread_metrics_of_a_tracking_set_are_the_whole_sets() -> None:
    """A tracking set is one cluster: the spreads come from the estimate's covariance, and are
    still the whole set's."""
    core = make()
    rng = np.random.default_rng(3)
    core.samples = np.column_stack(
        [
            1.2 + 0.03 * rng.standard_normal(1000),
            0.8 + 0.05 * rng.standard_normal(1000),
            0.02 * rng.standard_normal(1000),
        ]
    )
    core.weights = rng.random(1000) / 500.0
    core.weights = core.weights / core.weights.sum()
    assert core.metrics()["cluster_mass"] == 1.0
    assert_spread_metrics(core)


# -- prediction -------------------------------------------------------------------------------


def test_zero_noise_prediction_moves_by_the_rotated_increment() -> None:
    core = make(replace(PAPER, random_movement=0.0, min_sigma_xy=0.0, min_sigma_theta=0.0))
    core.samples = np.array([[1.0, 1.0, 0.0], [1.0, 1.0, math.pi / 2], [2.0, 1.5, -3.0], [1.5, 1.2, math.pi]])
    increment = np.array([0.2, 0.05, 0.4])
    expected = compose(core.samples.copy(), increment)
    core.predict(increment)
    np.testing.assert_allclose(core.samples, expected, atol=1e-12)
    np.testing.assert_allclose(core.samples[1, :2], [1.0 - 0.05, 1.2], atol=1e-12)


def test_prediction_noise_is_the_random_movement_fraction() -> None:
    core = make(replace(PAPER, n_samples=20000, random_movement=0.15, min_sigma_xy=0.0, min_sigma_theta=0.0))
    core.samples = np.tile([1.0, 1.0, 0.0], (20000, 1))
    core.predict(np.array([0.5, 0.0, 0.0]))
    assert np.mean(core.samples[:, 0]) == pytest.approx(1.5, abs=0.003)
    assert np.std(core.samples[:, 0]) == pytest.approx(0.075, rel=0.03)  # 15 % of 0.5 m
    assert np.std(core.samples[:, 2]) == 0.0  # no rotation, no floor: heading untouched


def test_samples_stay_on_the_field() -> None:
    core = make()
    core.predict(np.array([5.0, 0.0, 0.0]))
    assert core.samples[:, 0].min() >= 0.0 and core.samples[:, 0].max() <= FIELD.width
    assert core.samples[:, 1].min() >= 0.0 and core.samples[:, 1].max() <= FIELD.height


# -- update and resampling --------------------------------------------------------------------


def test_update_weights_follow_the_clamped_model() -> None:
    core = make()
    truth = (1.2, 1.0, 0.3)
    core.samples[0] = truth
    core.update(ideal_image(FIELD, truth, CAMERA))
    omega = core.weights * (1.0 / core.weights.max())
    assert core.weights.sum() == pytest.approx(1.0)
    assert core.weights[0] == pytest.approx(core.weights.max())  # d = 0 -> 0.95, the top clamp
    assert omega.min() >= 0.30 / 0.95 - 1e-9  # the bottom clamp
    assert 1.0 <= core.metrics()["ess"] <= PAPER.n_samples
    assert core.metrics()["likely"] >= 1


def test_initialize_concentrates_around_the_pose() -> None:
    core = make(replace(PAPER, n_samples=5000))
    cov = np.diag([0.05**2, 0.02**2, math.radians(3.0) ** 2])
    core.initialize(np.array([1.0, 1.5, math.pi - 0.01]), cov)
    estimate = core.estimate()
    assert np.hypot(estimate.pose[0] - 1.0, estimate.pose[1] - 1.5) < 0.01
    np.testing.assert_allclose(np.sqrt(np.diag(estimate.cov)), np.sqrt(np.diag(cov)), rtol=0.1)
    with pytest.raises(ParameterError):
        core.initialize(np.zeros(3), -np.eye(3))


def test_the_best_preset_adapts_its_set_and_at_fixed_n_holds_it_at_n() -> None:
    field, camera = load_map("robocup"), Camera()
    image = ideal_image(field, (1.2, 1.0, 0.3), camera)
    assert BEST.kld and (BEST.kld_min, BEST.kld_max) == (10_000, 30_000)
    small = replace(BEST, kld_min=300, kld_max=900, start_candidates=2000, injection_budget=2000)
    adaptive = Condensation(field, camera, small, np.random.default_rng(0))
    adaptive.step(np.zeros(3), image)
    assert 300 <= adaptive.samples.shape[0] <= 900
    fixed = small.at_fixed_n(400)
    assert not fixed.kld and fixed.n_samples == 400
    assert replace(fixed, kld=True, n_samples=small.n_samples) == small  # nothing else changed
    core = Condensation(field, camera, fixed, np.random.default_rng(0))
    for _ in range(3):
        core.step(np.array([0.05, 0.0, 0.0]), image)
        assert core.samples.shape[0] == 400


def test_kld_shrinks_a_concentrated_set() -> None:
    params = replace(PAPER, kld=True, kld_min=100, kld_max=5000)
    core = make(params)
    assert core.samples.shape[0] == 5000  # position unknown: the most samples
    core.resample()
    spread = core.samples.shape[0]
    core.initialize(np.array([1.0, 1.0, 0.0]), np.diag([1e-4, 1e-4, 1e-4]))
    core.resample()
    assert core.samples.shape[0] < spread
    assert 100 <= core.samples.shape[0] <= 5000
    assert kld_bound(np.array([1, 2, 100]), 0.05, 2.326)[2] > kld_bound(np.array([1, 2, 100]), 0.05, 2.326)[1]


def test_parameters_are_checked() -> None:
    with pytest.raises(ParameterError, match="resampling"):
        McParams(resampling="bogus")
    with pytest.raises(ParameterError, match="p_min"):
        McParams(sensor=SensorModel(p_min=0.9, p_max=0.5))
    with pytest.raises(ParameterError, match="n_samples"):
        McParams(n_samples=0)
    with pytest.raises(ParameterError, match="alpha_fast"):
        McParams(alpha_slow=0.1, alpha_fast=0.05)
    with pytest.raises(ParameterError, match="model: must be one of eq4, beacons"):
        McParams(sensor=SensorModel(model="gauss"))
    with pytest.raises(ParameterError, match="kld_min"):
        McParams(kld_min=600, kld_max=500)
    assert preset("paper") == PAPER and preset("robust") == ROBUST and preset("best") == BEST
    with pytest.raises(ParameterError, match="preset"):
        preset("fast")


# -- behaviour --------------------------------------------------------------------------------


@pytest.mark.parametrize(("params", "tolerance"), [(PAPER, 0.30), (ROBUST, 0.05)], ids=["paper", "robust"])
def test_converges_from_uniform_on_noise_free_images(params: McParams, tolerance: float) -> None:
    # 40 noise-free steps from a uniform start. Worst final error over seeds 0-9: paper 0.15 m
    # (seed 9; the paper's flat clamped likelihood converges slowly), robust 0.011 m; heading < 5 deg.
    for seed in (0, 1, 2, 3):
        errors = run_noise_free(make(params, seed), (1.2, 1.0, 0.3), 40)
        assert errors[0][0] > 0.1  # not localized by luck at the first image
        assert errors[-1][0] < tolerance and errors[-1][1] < math.radians(10.0), (seed, errors[-1])


def kidnap_errors(params: McParams, seed: int) -> list[float]:
    """Localized at (1.2, 1.0), then carried to (2.2, 1.8) at step 25 without odometry; 70 steps."""
    return kidnap_run(params, seed, 70)[0]


def test_kidnap_recovery_needs_injection() -> None:
    # Tried seeds 0-5; worst seen: with injection 0.047 m over steps 55-69, the paper preset (no
    # injection) never closer than 1.19 m after the kidnap, robust without injection 1.28 m.
    for seed in (0, 1, 2):
        with_injection = kidnap_errors(ROBUST, seed)
        paper = kidnap_errors(PAPER, seed)
        without = kidnap_errors(replace(ROBUST, alpha_slow=0.0, alpha_fast=0.0), seed)
        assert max(with_injection[:25]) < 0.10 and max(paper[:25]) < 0.10  # tracking before the kidnap
        assert max(with_injection[55:]) < 0.10, (seed, with_injection[55:])
        assert min(paper[30:]) > 0.8, seed  # the documented failure without injection
        assert min(without[30:]) > 0.3, seed


def test_same_seed_same_estimates() -> None:
    a = run_noise_free(make(ROBUST, 7), (1.0, 1.5, -2.0), 12)
    b = run_noise_free(make(ROBUST, 7), (1.0, 1.5, -2.0), 12)
    c = run_noise_free(make(ROBUST, 8), (1.0, 1.5, -2.0), 12)
    assert a == b
    assert a != c


def test_core_imports_without_ros() -> None:
    code = (
        "import sys, vizloc_mcl.condensation, vizloc_mcl.motion, vizloc_mcl.recovery, vizloc_mcl.kld,"
        " vizloc_mcl.estimation, vizloc_mcl.resampling, vizloc_mcl.params;"
        "bad = [m for m in sys.modules if m.startswith(('rclpy', 'geometry_msgs', 'sensor_msgs'))];"
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_lateral_ratio_scales_the_lateral_noise_only() -> None:
    params = replace(PAPER, n_samples=20000, lateral_ratio=0.2, min_sigma_xy=0.0, min_sigma_theta=0.0)
    core = make(params)
    core.samples = np.tile([1.0, 1.0, math.pi / 2], (20000, 1))  # facing +y: lateral is -x
    core.predict(np.array([0.5, 0.0, 0.0]))
    assert np.std(core.samples[:, 1]) == pytest.approx(0.075, rel=0.03)  # forward: 15 % of 0.5 m
    assert np.std(core.samples[:, 0]) == pytest.approx(0.2 * 0.075, rel=0.03)  # lateral: 0.2 of that


def test_sensor_resetting_injects_samples_that_fit_the_image() -> None:
    # Same injection count both ways; with candidates the injected samples explain the image far
    # better than uniform ones (mean raw likelihood ratio over seeds 0-4: 56x to 1e7; asserted 2x).
    truth = (1.2, 1.0, 0.3)
    image = ideal_image(FIELD, truth, CAMERA)
    for seed in (0, 1, 2):
        fits = []
        for candidates in (0, 10):
            core = make(replace(ROBUST, injection_candidates=candidates), seed)
            core.update(image)
            injected = core.injected_samples(500)
            assert injected.shape == (500, 3)
            assert np.all((injected[:, 0] >= 0) & (injected[:, 0] <= FIELD.width))
            fits.append(float(core.likelihood(image, injected).mean()))
        assert fits[1] > 2.0 * fits[0], (seed, fits)


def test_beacons_sensor_model_weights_by_the_per_beacon_likelihood() -> None:
    """omega is exp of the shared per-beacon log-likelihood; one false positive costs p_false."""
    core = make(replace(PAPER, sensor=replace(PAPER.sensor, model="beacons", sigma=1.5)), seed=3)
    beacons = core.sensor.beacons
    assert (beacons.sigma, beacons.p_miss, beacons.p_false) == (1.5, 0.01, 0.002)
    truth = (1.0, 1.2, 0.2)
    image = ideal_image(FIELD, truth, CAMERA)
    assert np.count_nonzero(image) >= 2
    expected = np.exp(
        log_likelihoods_to_image(
            ideal_pixels(FIELD.beacon_xy, core.samples, CAMERA),
            FIELD.beacon_colour_ids,
            image,
            beacons,
        ).astype(np.float64)
    )
    np.testing.assert_allclose(core.likelihood(image), expected, rtol=1e-4)  # float32 sums there
    core.samples = np.array([truth])
    noisy = image.copy()
    noisy[np.flatnonzero(noisy == 0)[0]] = FIELD.colour_ids[0]  # a false positive
    assert core.likelihood(image)[0] == pytest.approx(1.0)
    assert core.likelihood(noisy)[0] == pytest.approx(beacons.p_false, rel=1e-3)
    wrong = np.array([[truth[0], truth[1], truth[2] + math.radians(3.0)]])  # every beacon 4 px off
    core.samples = wrong
    assert core.likelihood(noisy)[0] < 0.1 * beacons.p_false  # the true pose still wins


def test_a_step_is_the_pieces_in_order() -> None:
    """The loop is its pieces, called in this order on one rng: two robust steps, the second after a
    kidnap (an image from elsewhere), so it resamples with injection by sensor resetting."""
    p = replace(ROBUST, n_samples=3000)
    n, width, height = p.n_samples, FIELD.width, FIELD.height
    core = make(p, seed=5)
    core.initialize(np.array([1.2, 1.0, 0.3]), np.diag([0.02**2, 0.02**2, math.radians(2.0) ** 2]))
    rng = copy.deepcopy(core.rng)
    samples, weights = core.samples.copy(), core.weights.copy()
    averages: Averages | None = None

    def clamped(image: np.ndarray, poses: np.ndarray) -> np.ndarray:
        return np.clip(core.likelihood(image, poses), p.sensor.p_min, p.sensor.p_max)

    steps = [
        (np.array([0.1, 0.0, 0.2]), ideal_image(FIELD, (1.2, 1.0, 0.3), CAMERA)),
        (np.array([0.1, 0.0, 0.0]), ideal_image(FIELD, (2.2, 1.8, -2.0), CAMERA)),
    ]
    injected = []
    for increment, image in steps:
        core.step(increment, image)
        a = as_increment(increment)
        sigma_xy, sigma_theta = sigmas(a, p.random_movement, p.min_sigma_xy, p.min_sigma_theta)
        predict(
            samples,
            a,
            sigma_xy=sigma_xy,
            sigma_theta=sigma_theta,
            lateral_ratio=p.lateral_ratio,
            rng=rng,
        )
        clip_to_field(samples, width, height)
        omega = clamped(image, samples)
        averages = update_averages(averages, mean_likelihood(weights, omega), p.alpha_slow, p.alpha_fast)
        weights = weights * omega
        weights /= weights.sum()
        probability = injection_probability(averages, p.injection_max)
        if 1.0 / float(weights @ weights) < p.ess_threshold * n or probability > 0.0:
            n_random = injection_count(n, probability, rng)
            new = samples[systematic(weights, n - n_random, rng)]
            if n_random:
                candidates = uniform_poses(
                    candidate_count(n_random, p.injection_candidates, n), width, height, rng
                )
                new = np.vstack(
                    [new, sensor_resetting(candidates, clamped(image, candidates), n_random, rng)]
                )
            samples, weights = new, np.full(n, 1.0 / n)
            injected.append(n_random)
        np.testing.assert_array_equal(core.samples, samples)
        np.testing.assert_array_equal(core.weights, weights)
    assert injected and injected[-1] > 0 and core.metrics()["injected"] == injected[-1]
    _, pose, cov = cluster_estimate(
        samples,
        weights,
        width=width,
        height=height,
        cell=p.cluster_cell,
        radius=p.cluster_radius,
        heading_window=p.cluster_heading_window,
    )
    estimate = core.estimate()
    np.testing.assert_array_equal(estimate.pose, pose)
    np.testing.assert_array_equal(estimate.cov, cov)


# -- the kidnap test and the candidate pool -----------------------------------------------------

#: BEST at a size for tests: 2000 samples, a pool of 20,000 candidates.
SMALL_BEST = replace(BEST, n_samples=2000, kld=False, start_candidates=20_000, injection_budget=20_000)


def kidnap_run(params: McParams, seed: int, steps: int = 40) -> tuple[list[float], list[dict[str, float]]]:
    """The position error and the core's metrics after each of ``steps`` steps: localized at (1.2, 1.0),
    then carried to (2.2, 1.8) at step 25 without odometry."""
    core = make(params, seed)
    core.initialize(np.array([1.2, 1.0, 0.3]), np.diag([0.02**2, 0.02**2, math.radians(2.0) ** 2]))
    truth = np.array([1.2, 1.0, 0.3])
    errors, metrics = [], []
    for k, increment in enumerate(sweep_commands(steps)):
        if k == 25:
            truth = np.array([2.2, 1.8, -2.0])
            increment = np.zeros(3)
        else:
            truth = compose(truth, increment)
            truth[:2] = np.clip(truth[:2], 0.3, [FIELD.width - 0.3, FIELD.height - 0.3])
        core.step(increment, ideal_image(FIELD, tuple(truth), CAMERA))
        errors.append(float(np.hypot(*(core.estimate().pose[:2] - truth[:2]))))
        metrics.append(core.metrics())
    return errors, metrics


#: The kidnap test alone (the best preset of issue 13, at 2,000 samples): without the self-tuning
#: noise (it keeps the set narrow on these exact motions, so the drawn samples spread slower) and the
#: injection jitter (the spacing of 20,000 candidates is itself the 10 cm tolerance). The whole
#: preset's recovery is measured where its goal is: ``make paper``'s kidnap condition.
SMALL_KIDNAP = replace(
    SMALL_BEST,
    adaptive_low=0.0,
    kidnap_density=0.0,
    injection_jitter=0.0,
    sensor=replace(SMALL_BEST.sensor, sigma=0.8),
)


def test_the_kidnap_test_replaces_the_set_at_the_kidnap_s_first_image() -> None:
    """Seeds 0-5: before the kidnap the posterior stays below 0.001 and nothing is injected; at its
    first image it is 0.18-0.99 and that fraction of the set is drawn anew; within 10 cm 0-5 images
    later on seeds 0-4 (seed 5: 21). Augmented MCL (ROBUST) needs 2-14 images (1 of 6 within 5)."""
    recovered = 0
    for seed in range(6):
        errors, metrics = kidnap_run(SMALL_KIDNAP, seed)
        assert max(errors[:25]) < 0.05 and max(m["kidnap"] for m in metrics[:25]) < 0.001, seed
        assert all(m["injected"] == 0 for m in metrics[:25])
        q, injected = metrics[25]["kidnap"], metrics[25]["injected"]
        assert q > SMALL_KIDNAP.kidnap_threshold and injected == pytest.approx(q * 2000, abs=150), seed
        recovered += min(errors[25:31]) < 0.10
    assert recovered >= 5
    robust = [min(kidnap_run(ROBUST, seed)[0][25:31]) < 0.10 for seed in range(6)]
    assert sum(robust) <= 2


def test_the_kidnap_posterior_is_the_set_against_the_pool_s_first_candidates() -> None:
    core = make(SMALL_BEST, seed=3)
    core.initialize(np.array([1.2, 1.0, 0.3]), np.diag([0.03**2, 0.03**2, math.radians(3.0) ** 2]))
    pool = core._pool_of(0)[0]
    image = ideal_image(FIELD, (2.0, 0.6, 2.5), CAMERA)  # taken elsewhere
    prior = core.weights.copy()
    core.predict(np.array([0.05, 0.0, 0.0]))
    p = SMALL_BEST.sensor
    w_avg = prior @ np.clip(core.likelihood(image), p.p_min, p.p_max)
    fit = np.clip(core.likelihood(image, pool[: SMALL_BEST.kidnap_candidates]), p.p_min, p.p_max)
    core.update(image)
    expected = kidnap_probability(float(w_avg), float(fit.mean()), SMALL_BEST.kidnap_prior)
    assert core.metrics()["kidnap"] == pytest.approx(expected, rel=1e-12) and expected > 0.95
    assert make(PAPER).params.kidnap_test is False and ROBUST.kidnap_test is False


def test_the_kidnap_test_with_a_pool_draws_nothing_while_it_does_not_inject() -> None:
    """The test scores the pool's candidates: until it injects, the run is the run without it."""
    with_test = _tracking(SMALL_BEST, seed=4)
    without = _tracking(replace(SMALL_BEST, kidnap_prior=0.0), seed=4)
    for k in range(1, 6):
        image = ideal_image(FIELD, (1.3 + 0.05 * k, 1.03, 0.4), CAMERA)
        with_test.step(np.array([0.05, 0.0, 0.0]), image)
        without.step(np.array([0.05, 0.0, 0.0]), image)
        assert with_test.metrics()["injected"] == 0 and with_test.metrics()["kidnap"] > 0.0
    np.testing.assert_array_equal(with_test.samples, without.samples)


def test_the_candidate_pool_is_drawn_once_and_grown_or_dropped_by_reconfigure() -> None:
    params = replace(ROBUST, n_samples=500, start_candidates=5000, candidate_pool=True)
    core = make(params)
    poses, pixels = core._pool_of(0)
    assert poses.shape == (5000, 3) and pixels.shape == (len(FIELD.beacons), 5000)
    np.testing.assert_array_equal(pixels, ideal_pixels(FIELD.beacon_xy, poses, CAMERA).T)
    image = ideal_image(FIELD, (1.2, 1.0, 0.3), CAMERA)
    candidates, fit = core._candidates(image, 1000, 3000)
    np.testing.assert_array_equal(candidates, poses[1000:4000])
    np.testing.assert_array_equal(fit, core.likelihood(image, poses[1000:4000]))
    members = {tuple(r) for r in poses}
    for truth in ((1.2, 1.0, 0.3), (2.0, 0.6, 2.5)):  # a start, a reset, another start: the same pool
        core.reset()
        core.step(np.zeros(3), ideal_image(FIELD, truth, CAMERA))
        assert all(tuple(r) in members for r in core.samples)
    assert core.reconfigure(replace(params, start_candidates=8000))
    grown = core._pool_of(0)[0]
    assert grown.shape == (8000, 3)
    np.testing.assert_array_equal(grown[:5000], poses)
    assert core.reconfigure(replace(params, candidate_pool=False)) and core._pool is None


# -- start by sensor resetting ----------------------------------------------------------------


def test_start_by_sensor_resetting_draws_the_set_from_poses_that_fit_the_first_image() -> None:
    truth = (1.2, 1.0, 0.3)
    image = ideal_image(FIELD, truth, CAMERA)
    params = replace(ROBUST, n_samples=2000, start_candidates=100_000)
    core = make(params)
    core.step(np.zeros(3), image)
    assert core.samples.shape == (2000, 3)
    np.testing.assert_allclose(core.weights, 1.0 / 2000)
    fit = core.likelihood(image)  # the drawn samples fit the image; uniform ones rarely do
    uniform = make(params)
    assert np.median(fit) > 0.5 > np.median(uniform.likelihood(image, uniform.samples))
    assert core.metrics()["likely"] > 100
    # the second image is an ordinary update: the set moves and is weighted
    before = core.samples.copy()
    core.step(np.array([0.0, 0.0, 0.1]), ideal_image(FIELD, (1.2, 1.0, 0.4), CAMERA))
    assert not np.array_equal(core.samples, before)


def test_start_by_sensor_resetting_locates_sooner_on_noise_free_images() -> None:
    """Two starts x seeds 0-4 (all 10 pass): within 10 cm / 10 degrees by the fourth image, which
    the uniform start reaches in at most 4 of the 10."""

    def first_within(params: McParams, start: tuple[float, float, float], seed: int) -> int | None:
        errors = run_noise_free(make(params, seed=seed), start, 4)
        return next((i + 1 for i, (p, h) in enumerate(errors) if p < 0.1 and h < math.radians(10.0)), None)

    cases = [(start, seed) for start in ((1.2, 1.0, 0.3), (2.0, 0.8, -2.5)) for seed in range(5)]
    located = [first_within(replace(ROBUST, start_candidates=50_000), *case) for case in cases]
    assert all(f is not None for f in located), located
    assert sum(first_within(ROBUST, *case) is not None for case in cases) <= 4


def test_start_jitter_spreads_the_drawn_copies_by_the_candidates_spacing() -> None:
    """With ``start_jitter`` the drawn set is no longer copies of a few candidates: each sample is
    moved by about ``start_jitter`` times the spacing (field / k^(1/3) per axis), stays on the field,
    headings wrapped; with 0 every sample is one of the candidates."""
    truth = (1.2, 1.0, 0.3)
    image = ideal_image(FIELD, truth, CAMERA)
    params = replace(ROBUST, n_samples=2000, start_candidates=8000, candidate_pool=True)
    plain, jittered = make(params, seed=3), make(replace(params, start_jitter=1.0), seed=3)
    plain.step(np.zeros(3), image)
    jittered.step(np.zeros(3), image)
    pool = plain._pool_of(8000)[0]
    assert np.isin(plain.samples[:, 0], pool[:, 0]).all()  # copies of candidates
    assert len(np.unique(plain.samples[:, 0])) < 1000
    on_border = np.isin(jittered.samples[:, 0], [0.0, FIELD.width])  # moved off the field, put back
    assert not np.isin(jittered.samples[~on_border, 0], pool[:, 0]).any()
    assert len(np.unique(jittered.samples[~on_border, 0])) == np.count_nonzero(~on_border) > 1900
    assert (jittered.samples[:, 0] >= 0).all() and (jittered.samples[:, 0] <= FIELD.width).all()
    assert (jittered.samples[:, 1] >= 0).all() and (jittered.samples[:, 1] <= FIELD.height).all()
    assert (np.abs(jittered.samples[:, 2]) <= math.pi).all()
    # the same parents (the jitter is drawn after them): the moves have the spacing's deviation
    moves = jittered.samples - plain.samples
    moves[:, 2] = wrap_angle(moves[:, 2])
    inside = (np.abs(plain.samples[:, :2] - [1.45, 1.2]) < 1.0).all(axis=1)  # far from the clipped borders
    spacing = np.array([FIELD.width, FIELD.height, 2.0 * math.pi]) / 8000 ** (1.0 / 3.0)
    np.testing.assert_allclose(moves[inside].std(axis=0), spacing, rtol=0.15)
    assert (np.abs(moves[inside].mean(axis=0)) < 0.15 * spacing).all()


def test_start_candidates_zero_is_the_ordinary_first_update() -> None:
    image = ideal_image(FIELD, (1.2, 1.0, 0.3), CAMERA)
    a, b = make(ROBUST, seed=5), make(ROBUST, seed=5)
    a.step(np.zeros(3), image)
    b.predict(np.zeros(3))
    b.update(image)
    if b._needs_resampling():
        b.resample()
    np.testing.assert_array_equal(a.samples, b.samples)


def test_a_reset_starts_by_sensor_resetting_again_initialize_does_not() -> None:
    image = ideal_image(FIELD, (1.2, 1.0, 0.3), CAMERA)
    core = make(replace(ROBUST, n_samples=1000, start_candidates=20_000))
    core.step(np.zeros(3), image)
    core.reset()
    uniform = np.median(core.likelihood(image))
    core.step(np.zeros(3), image)
    assert np.median(core.likelihood(image)) > 1000 * uniform
    core.initialize(np.array([2.0, 2.0, 0.0]), np.diag([1e-4, 1e-4, 1e-4]))
    core.step(np.zeros(3), image)  # an ordinary update: the set stays around (2, 2)
    assert np.hypot(*(core.estimate().pose[:2] - 2.0)) < 0.1


# -- reconfigure --------------------------------------------------------------------------------


def _tracking(params: McParams = ROBUST, seed: int = 0) -> Condensation:
    core = make(params, seed)
    core.initialize(np.array([1.2, 1.0, 0.3]), np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2]))
    core.step(np.array([0.1, 0.0, 0.1]), ideal_image(FIELD, (1.3, 1.03, 0.4), CAMERA))
    return core


def test_reconfigure_keeps_the_set() -> None:
    core = _tracking()
    samples, weights = core.samples.copy(), core.weights.copy()
    sensor = replace(ROBUST.sensor, sigma=2.0)
    new = replace(ROBUST, sensor=sensor, random_movement=0.1, kld=True, alpha_slow=0.05, alpha_fast=0.5)
    assert core.reconfigure(new) is True
    np.testing.assert_array_equal(core.samples, samples)
    np.testing.assert_array_equal(core.weights, weights)
    assert core.params == new and core.sensor == sensor


def test_reconfigure_to_a_new_size_resamples_by_the_weights() -> None:
    core = _tracking(replace(ROBUST, n_samples=1000))
    core.weights = np.where(np.arange(1000) < 500, 2e-3 - 1e-9, 1e-9 * 2 / 1000)  # mass on the first half
    core.weights = core.weights / core.weights.sum()
    old = core.samples.copy()
    assert core.reconfigure(replace(ROBUST, n_samples=3000)) is True
    assert core.samples.shape == (3000, 3) and core.weights.shape == (3000,)
    np.testing.assert_allclose(core.weights, 1.0 / 3000)
    rows = {tuple(r) for r in old[:500]}
    assert sum(tuple(r) in rows for r in core.samples) >= 2990  # drawn from the weighted half
    assert core.reconfigure(replace(ROBUST, n_samples=200)) is True
    assert core.samples.shape == (200, 3)
    core.step(np.array([0.1, 0.0, 0.0]), ideal_image(FIELD, (1.4, 1.05, 0.4), CAMERA))
    assert core.samples.shape == (200, 3)  # the next steps keep the new size


def test_reconfigure_new_parameters_act_on_the_next_step() -> None:
    core = _tracking()
    exact = replace(ROBUST, random_movement=0.0, min_sigma_xy=0.0, min_sigma_theta=0.0)
    assert core.reconfigure(exact)
    before = core.samples.copy()
    core.predict(np.array([0.2, 0.0, 0.3]))
    np.testing.assert_allclose(core.samples, compose(before, np.array([0.2, 0.0, 0.3])), atol=1e-9)


def test_reconfigure_a_new_seed_gives_the_core_its_generator() -> None:
    a, b = _tracking(), _tracking()
    assert a.reconfigure(replace(ROBUST, seed=7))
    b.rng = np.random.default_rng(7)
    b.params = replace(ROBUST, seed=7)
    image = ideal_image(FIELD, (1.4, 1.05, 0.4), CAMERA)
    a.step(np.array([0.1, 0.0, 0.0]), image)
    b.step(np.array([0.1, 0.0, 0.0]), image)
    np.testing.assert_array_equal(a.samples, b.samples)
    same = _tracking()
    state = copy.deepcopy(same.rng.bit_generator.state)
    assert same.reconfigure(replace(ROBUST, random_movement=0.2))  # same seed: the generator goes on
    assert same.rng.bit_generator.state == state


def test_reconfigure_an_unknown_position_stays_unknown_at_the_new_size() -> None:
    core = make(ROBUST)
    assert core.reconfigure(replace(ROBUST, n_samples=700, start_candidates=10_000)) is False
    assert core.samples.shape == (700, 3)
    image = ideal_image(FIELD, (1.2, 1.0, 0.3), CAMERA)
    uniform = np.median(core.likelihood(image))
    core.step(np.zeros(3), image)  # the new start acts on the first image
    assert np.median(core.likelihood(image)) > 1000 * uniform


# -- self-tuning prediction noise -------------------------------------------------------------


def test_self_tuning_noise_moves_the_low_samples_with_the_lower_random_movement() -> None:
    params = replace(
        PAPER, n_samples=20000, random_movement=0.30, adaptive_low=0.10, min_sigma_xy=0.0, min_sigma_theta=0.0
    )
    core = make(params)
    assert core.low_count == 10000  # a fresh set: half and half
    assert make(replace(params, adaptive_low=0.0)).low_count == 0
    core.samples = np.tile([1.0, 1.0, 0.0], (20000, 1))
    core.predict(np.array([0.5, 0.0, 0.0]))
    assert np.std(core.samples[:10000, 0]) == pytest.approx(0.05, rel=0.04)  # 10 % of 0.5 m
    assert np.std(core.samples[10000:, 0]) == pytest.approx(0.15, rel=0.04)  # 30 %


def test_self_tuning_noise_keeps_each_sample_s_noise_through_resampling() -> None:
    core = make(replace(PAPER, n_samples=1000, adaptive_low=0.10, adaptive_switch=0.0))
    core.samples = np.column_stack([np.linspace(0.1, 2.8, 1000), np.full(1000, 1.0), np.zeros(1000)])
    weights = np.zeros(1000)
    weights[100:200] = 1.0  # only low-noise samples (the first 500) have weight
    core.weights = weights / weights.sum()
    core.resample()
    assert core.low_count == 1000 and np.all((core.samples[:, 0] >= 0.37) & (core.samples[:, 0] < 0.65))
    weights = np.r_[np.ones(500), np.zeros(500)]  # the first 500 low again; switching now certain
    core.weights = weights / weights.sum()
    core.params = replace(core.params, adaptive_switch=1.0)
    core.resample()
    assert core.low_count == 0


LADDER = replace(
    PAPER,
    n_samples=3000,
    random_movement=0.30,
    adaptive_low=0.10,
    adaptive_lowest=0.02,
    min_sigma_xy=0.0,
    min_sigma_theta=0.0,
    resampling="systematic",  # equal weights: every parent drawn once
)


def test_a_ladder_of_three_noise_levels_moves_each_third_with_its_own() -> None:
    core = make(LADDER)
    assert core.noise_levels == (0.02, 0.10, 0.30) and core.level_counts == (1000, 1000, 1000)
    assert core.low_count == 2000
    core.samples = np.tile([1.0, 1.0, 0.0], (3000, 1))
    core.predict(np.array([0.5, 0.0, 0.0]))
    spreads = [np.std(core.samples[a : a + 1000, 0]) for a in (0, 1000, 2000)]
    assert spreads == pytest.approx([0.01, 0.05, 0.15], rel=0.1)  # 2, 10 and 30 % of 0.5 m


@pytest.mark.parametrize(
    ("switch", "back", "counts"),
    [(1.0, 0.0, (0, 1000, 2000)), (0.0, 1.0, (2000, 1000, 0)), (0.0, 0.0, (1000, 1000, 1000))],
)
def test_the_ladder_climbs_and_descends_one_level_per_resampling(switch, back, counts) -> None:
    core = make(replace(LADDER, adaptive_switch=switch, adaptive_return=back))
    core.samples = np.column_stack([np.linspace(0.1, 2.8, 3000), np.full(3000, 1.0), np.zeros(3000)])
    core.weights = np.full(3000, 1.0 / 3000)
    levels_before = np.repeat([0, 1, 2], 1000)
    x_level = dict(zip(core.samples[:, 0].tolist(), levels_before.tolist(), strict=True))
    core.resample()
    assert core.level_counts == counts
    # each new sample is its parent's copy, one level up (climbing), down (descending) or on it
    step = 1 if switch else (-1 if back else 0)
    after = np.repeat([0, 1, 2], counts)
    for x, level in zip(core.samples[:, 0].tolist(), after.tolist(), strict=True):
        assert level == min(2, max(0, x_level[x] + step))


def test_injected_samples_join_every_level_of_the_ladder() -> None:
    core = make(replace(LADDER, adaptive_switch=0.0, adaptive_return=0.0))
    core._injection_probability = lambda: 0.3  # a fixed fraction injected, whatever the averages
    core.resample()
    assert sum(core.level_counts) == core.samples.shape[0] == 3000
    assert min(core.level_counts) >= 0.3 * 3000 / 3 * 0.5  # each level got its share


def test_a_lowest_level_must_lie_below_the_low_one() -> None:
    with pytest.raises(ParameterError, match="adaptive_lowest"):
        replace(LADDER, adaptive_lowest=0.10)
    with pytest.raises(ParameterError, match="adaptive_switch"):
        replace(LADDER, adaptive_switch=0.6, adaptive_return=0.6)
    assert make(replace(LADDER, adaptive_low=0.0, adaptive_lowest=0.0)).noise_levels == (0.30,)


def _walk_low_share(motion_noise: float, seed: int, level: int | None = None) -> float:
    """The mean share of low-noise samples (or of those on ``level`` of the ladder) over images 11-25
    of a walk round a circle of 0.34 m with that much motion noise (odometry errs by it), started at
    the true pose; the two levels 0.27 and 0.10 (with ``level``, BEST's ladder)."""
    params = replace(BEST, n_samples=3000, kld=False, kidnap_prior=0.0, start_candidates=0)
    if level is None:
        params = replace(params, adaptive_lowest=0.0, adaptive_switch=0.2)
    core = make(params, seed)
    rng = np.random.default_rng(seed + 100)
    truth = np.array([1.4, 1.2, 0.3])
    core.initialize(truth, np.diag([1e-4, 1e-4, 1e-4]))
    shares = []
    for _ in range(25):
        command = np.array([0.12, 0.0, 0.35])
        truth = compose(truth, command * (1.0 + motion_noise * rng.standard_normal(3)))
        core.step(command, ideal_image(FIELD, tuple(truth), CAMERA))
        count = core.low_count if level is None else core.level_counts[level]
        shares.append(count / core.samples.shape[0])
    return float(np.mean(shares[10:]))


def test_self_tuning_noise_follows_the_motion_noise_it_meets() -> None:
    exact = np.mean([_walk_low_share(0.0, s) for s in range(3)])
    noisy = np.mean([_walk_low_share(0.5, s) for s in range(3)])
    assert exact > 0.6 and noisy < 0.15, (exact, noisy)  # 0.70 and 0.03 (up 0.2, down 0.02)


def test_the_ladder_s_lowest_level_takes_over_on_exact_odometry_and_not_on_noisy() -> None:
    exact = np.mean([_walk_low_share(0.0, s, level=0) for s in range(3)])
    noisy = np.mean([_walk_low_share(0.1, s, level=0) for s in range(3)])
    assert exact > 0.4 and noisy < 0.15, (exact, noisy)


def test_injection_jitter_moves_the_injected_copies_by_their_candidates_spacing() -> None:
    truth = (1.2, 1.0, 0.3)
    image = ideal_image(FIELD, truth, CAMERA)
    params = replace(ROBUST, injection_candidates=10, injection_budget=4000, candidate_pool=True)
    plain, jittered = make(params, seed=4), make(replace(params, injection_jitter=1.0), seed=4)
    for core in (plain, jittered):
        core.update(image)
    copies, moved = plain.injected_samples(400), jittered.injected_samples(400)
    pool = plain._pool_of(4000)[0]
    assert np.isin(copies[:, 0], pool[:, 0]).all()  # without the jitter: copies of candidates
    inside = (np.abs(copies[:, :2] - [1.45, 1.2]) < 1.0).all(axis=1)
    assert not np.isin(moved[inside, 0], pool[:, 0]).any()
    moves = moved - copies  # the same candidates drawn (the jitter comes after the draw)
    moves[:, 2] = wrap_angle(moves[:, 2])
    spacing = np.array([FIELD.width, FIELD.height, 2.0 * math.pi]) / 4000 ** (1.0 / 3.0)
    np.testing.assert_allclose(moves[inside].std(axis=0), spacing, rtol=0.2)
    assert (np.abs(moved[:, 2]) <= math.pi).all() and (moved[:, :2] >= 0).all()


def test_kidnap_density_keeps_the_test_s_candidates_per_square_metre() -> None:
    area = FIELD.width * FIELD.height
    base = replace(SMALL_BEST, kidnap_candidates=500, kidnap_density=0.0, candidate_pool=True)
    assert make(base)._kidnap_count() == 500
    dense = make(replace(base, kidnap_density=999.5 / area))
    assert dense._kidnap_count() == 1000  # the density's, the larger
    assert make(replace(base, kidnap_density=100.0 / area))._kidnap_count() == 500
    dense.initialize(np.array([1.2, 1.0, 0.3]), np.diag([1e-4, 1e-4, 1e-4]))
    dense.step(np.zeros(3), ideal_image(FIELD, (1.2, 1.0, 0.3), CAMERA))
    assert dense._tested is not None and dense._tested[0].shape[0] == 1000  # the test scored them
