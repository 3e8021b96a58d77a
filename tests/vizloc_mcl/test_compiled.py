"""The particle filter's compiled loops (vizloc_msgs_py.jit) against the numpy forms: the prediction
and systematic resampling bit for bit, the estimate of a set to rounding, whole filter runs (the best,
robust and paper presets, a kidnap included) sample for sample, and the warm-up that compiles them."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import replace
from typing import TypeVar

import numpy as np
import pytest

from vizloc_mcl import condensation, estimation, motion, resampling
from vizloc_mcl.condensation import Condensation, warm_up
from vizloc_mcl.params import BEST, PAPER, ROBUST, McParams
from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.geometry import relative_motion
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise
from vizloc_msgs_py.sensor import compiled
from vizloc_sim.simulator import SimParams, simulate

pytestmark = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed or VIZLOC_NUMBA=0")

T = TypeVar("T")

FIELD = load_map("robocup")
CAMERA = Camera()


def both(monkeypatch: pytest.MonkeyPatch, run: Callable[[], T]) -> tuple[T, T]:
    """``run()`` with the compiled loops, then with numpy only."""
    with_numba = run()
    monkeypatch.setattr(jit, "AVAILABLE", False)
    with_numpy = run()
    monkeypatch.setattr(jit, "AVAILABLE", True)
    return with_numba, with_numpy


def predicted(seed: int) -> tuple[np.ndarray, float]:
    """Random samples, increment and deviations of ``seed`` through :func:`motion.predict`, and the
    rng's next draw (the same draws used, too)."""
    r = np.random.default_rng(1000 + seed)
    n = int(r.integers(1, 2000))
    increment = (float(r.normal(0, 0.2)), float(r.normal(0, 0.05)), float(r.normal(0, 0.5)))
    sigma_xy, sigma_theta = float(abs(r.normal(0, 0.05))), float(abs(r.normal(0, 0.1)))
    spread = math.pi if seed % 6 else 12.0  # headings beyond three turns: the general wrap
    rng = np.random.default_rng(seed)
    samples = np.column_stack(
        [rng.uniform(-0.5, 6.5, n), rng.uniform(-0.5, 4.5, n), rng.uniform(-spread, spread, n)]
    )
    motion.predict(
        samples,
        increment,
        sigma_xy=sigma_xy,
        sigma_theta=sigma_theta,
        lateral_ratio=float(r.uniform(0.0, 1.0)),
        rng=rng,
        bounds=None if seed % 4 == 0 else (6.0, 4.0),
    )
    return samples, float(rng.random())


def predicted_groups(seed: int) -> tuple[np.ndarray, float]:
    """As :func:`predicted`, through :func:`motion.predict_groups` with 1-4 groups of their own deviations
    (empty ones among them)."""
    r = np.random.default_rng(2000 + seed)
    n = int(r.integers(1, 2000))
    ends = [*np.sort(r.integers(0, n + 1, int(r.integers(0, 4)))).tolist(), n]
    groups = [(end, float(abs(r.normal(0, 0.05))), float(abs(r.normal(0, 0.1)))) for end in ends]
    increment = (float(r.normal(0, 0.2)), float(r.normal(0, 0.05)), float(r.normal(0, 0.5)))
    rng = np.random.default_rng(seed)
    samples = np.column_stack([rng.uniform(0, 6, n), rng.uniform(0, 4, n), rng.uniform(-3, 3, n)])
    motion.predict_groups(
        samples, increment, groups, lateral_ratio=float(r.uniform(0, 1)), rng=rng, bounds=(6.0, 4.0)
    )
    return samples, float(rng.random())


@pytest.mark.parametrize(("prediction", "seeds"), [(predicted, 60), (predicted_groups, 40)])
def test_prediction_is_the_numpy_one_bit_for_bit(monkeypatch: pytest.MonkeyPatch, prediction, seeds) -> None:
    """One group (:func:`motion.predict`) and several (:func:`motion.predict_groups`)."""
    for seed in range(seeds):
        (a, after_a), (b, after_b) = both(monkeypatch, functools.partial(prediction, seed))
        assert np.array_equal(a, b)
        assert after_a == after_b


def test_the_compiled_ladder_is_the_numpy_one() -> None:
    """The levels stepped and the parents ordered by them: the counting sort against numpy's stable one."""
    rng = np.random.default_rng(5)
    for top in (1, 2):
        params = replace(BEST, adaptive_lowest=0.02 if top == 2 else 0.0)
        core = Condensation(load_map("robocup"), Camera(), replace(params, n_samples=900), rng)
        for _ in range(20):
            ends = [*np.sort(rng.integers(0, 901, top)).tolist(), 900]
            parents = rng.integers(0, 900, 900).astype(np.intp)
            u = rng.random(900)
            compiled, counts = condensation._climbed(parents, np.array(ends), u, 0.15, 0.02)
            level = np.searchsorted(np.array(ends), parents, side="right")
            expected = core._arranged(parents, level + condensation._steps(level, u, top, core.params))
            assert np.array_equal(compiled, expected) and counts.tolist() == core._counts


def test_one_group_is_the_plain_prediction() -> None:
    for seed in range(5):
        rng_a, rng_b = np.random.default_rng(seed), np.random.default_rng(seed)
        a = np.column_stack([rng_a.uniform(0, 6, 300), rng_a.uniform(0, 4, 300), rng_a.uniform(-3, 3, 300)])
        b = np.column_stack([rng_b.uniform(0, 6, 300), rng_b.uniform(0, 4, 300), rng_b.uniform(-3, 3, 300)])
        increment = (0.1, 0.01, 0.2)
        motion.predict(a, increment, sigma_xy=0.02, sigma_theta=0.03, lateral_ratio=0.2, rng=rng_a)
        motion.predict_groups(b, increment, [(300, 0.02, 0.03)], lateral_ratio=0.2, rng=rng_b)
        assert np.array_equal(a, b)


def test_a_nan_increment_gives_the_numpy_samples(monkeypatch: pytest.MonkeyPatch) -> None:
    """NaN odometry (which the driver refuses before it reaches a core) moves the samples to NaN in
    both forms alike: the clip keeps a NaN, as ``numpy.clip`` does."""

    def moved() -> np.ndarray:
        rng = np.random.default_rng(0)
        samples = np.column_stack([rng.uniform(0, 6, 50), rng.uniform(0, 4, 50), rng.uniform(-3, 3, 50)])
        motion.predict(
            samples,
            (math.nan, 0.0, 0.1),
            sigma_xy=0.01,
            sigma_theta=0.01,
            lateral_ratio=0.2,
            rng=rng,
            bounds=(6.0, 4.0),
        )
        return samples

    a, b = both(monkeypatch, moved)
    assert np.isnan(a[:, :2]).all()
    assert np.array_equal(a, b, equal_nan=True)


def test_one_draw_of_2h_uniforms_is_two_draws_of_h() -> None:
    """The prediction draws its ``2 h`` float32 uniforms at once: the stream of two draws of ``h`` (the
    numpy form's before), with the generator left in the same state, odd ``h`` included."""
    for h in (1, 2, 7, 750, 751):
        for skip in (0, 3):
            one, two = np.random.default_rng(h), np.random.default_rng(h)
            one.random(skip, dtype=np.float32)
            two.random(skip, dtype=np.float32)
            both_halves = one.random(2 * h, dtype=np.float32)
            first, second = two.random(h, dtype=np.float32), two.random(h, dtype=np.float32)
            assert np.array_equal(both_halves, np.concatenate([first, second]))
            assert one.random() == two.random()


def resampled(weights: np.ndarray, n: int, seed: int) -> np.ndarray:
    """:func:`resampling.systematic` with a fresh rng of ``seed``."""
    return resampling.systematic(weights, n, np.random.default_rng(seed))


def test_systematic_resampling_is_the_numpy_one(monkeypatch: pytest.MonkeyPatch) -> None:
    for seed in range(100):
        r = np.random.default_rng(seed)
        m, n = int(r.integers(1, 3000)), int(r.integers(1, 3000))
        weights = r.random(m) ** 8
        if seed % 5 == 0:
            weights[r.random(m) < 0.5] = 0.0
            weights[0] = 1e-300
        a, b = both(monkeypatch, functools.partial(resampled, weights, n, seed))
        assert np.array_equal(a, b)


def test_systematic_resampling_on_ties_is_the_numpy_one() -> None:
    """Offsets that put a stratum exactly on a cumulative weight (dyadic weights): the index after it,
    as numpy's ``searchsorted(side="right")`` gives."""
    for weights in (np.ones(4), np.array([0.5, 0.0, 0.25, 0.25]), np.array([0.0, 0.0, 1.0]), np.ones(1)):
        for n in (1, 2, 4, 8):
            for offset in (0.0, 0.5, 0.25):
                expected = resampling._pick(
                    resampling._cumulative(weights), (np.arange(n, dtype=np.float64) + offset) / n
                )
                assert np.array_equal(resampling._systematic(weights, n, offset), expected)


def test_the_estimate_is_the_numpy_one_to_rounding(monkeypatch: pytest.MonkeyPatch) -> None:
    """Concentrated sets (the compiled pass), partly concentrated ones (its second pass over the
    window) and spread ones (the numpy search either way)."""
    kinds = set()
    for seed in range(90):
        r = np.random.default_rng(seed)
        n = int(r.integers(1, 4000))
        centre = np.array([r.uniform(0, 6), r.uniform(0, 4), r.uniform(-math.pi, math.pi)])
        samples = centre + r.normal(0.0, (0.02, 0.1, 0.6)[seed % 3], (n, 3)) * [1.0, 1.0, 3.0]
        samples[:, 2] = np.pi - np.mod(np.pi - samples[:, 2], 2 * np.pi)
        weights = r.random(n)
        if seed % 6 == 3:  # a few far samples with a little weight: the window is not the whole set
            weights[: max(1, n // 200)] *= 1e-3
            samples[: max(1, n // 200), :2] += 2.0
        estimate = functools.partial(
            estimation.cluster_estimate,
            samples,
            weights,
            width=6.0,
            height=4.0,
            cell=0.25,
            radius=0.5,
            heading_window=0.5,
        )
        (mask_a, mean_a, cov_a), (mask_b, mean_b, cov_b) = both(monkeypatch, estimate)
        assert np.array_equal(mask_a, mask_b)
        np.testing.assert_allclose(mean_a, mean_b, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(cov_a, cov_b, rtol=1e-9, atol=1e-15)
        kinds.add((bool(mask_a.all()), float(weights @ mask_a) / float(weights.sum()) >= 0.99))
    assert kinds >= {(True, True), (False, True), (False, False)}


def walk(params: McParams, seed: int, steps: int = 30) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """A simulated kidnap walk (30 % motion noise, image noise) through a filter: the samples, weights
    and estimate after every image."""
    sim = SimParams(
        motion_noise_trans=0.3,
        motion_noise_rot=0.3,
        image_noise=ImageNoise(p_offset=0.2, p_mutation=0.001),
    )
    run = simulate(FIELD, "kidnap", sim, seed, steps)
    core = Condensation(FIELD, CAMERA, params, np.random.default_rng(seed))
    out, previous = [], None
    for step in run:
        odom = np.asarray(step.odom)
        core.step(np.zeros(3) if previous is None else relative_motion(previous, odom), step.image)
        previous = odom
        out.append((core.samples.copy(), core.weights.copy(), core.estimate().pose))
    return out


@pytest.mark.parametrize(
    "params",
    [
        replace(BEST, kld_min=300, kld_max=900),
        replace(BEST, n_samples=400, kld=False),
        replace(ROBUST, n_samples=300),
        PAPER,
    ],
    ids=["best", "best-fixed-n", "robust", "paper"],
)
def test_a_filter_run_is_the_numpy_one_sample_for_sample(
    monkeypatch: pytest.MonkeyPatch, params: McParams
) -> None:
    for seed in (0, 1):
        with_numba, with_numpy = both(monkeypatch, functools.partial(walk, params, seed))
        for (samples_a, weights_a, pose_a), (samples_b, weights_b, pose_b) in zip(
            with_numba, with_numpy, strict=True
        ):
            assert np.array_equal(samples_a, samples_b)
            assert np.array_equal(weights_a, weights_b)
            np.testing.assert_allclose(pose_a, pose_b, rtol=0.0, atol=1e-12)


def test_warm_up_compiles_what_a_step_runs() -> None:
    kernels = {
        "score_poses": compiled._score_poses,
        "score_views": compiled._score_views,
        "move": motion._move,
        "climbed": condensation._climbed,
        "systematic": resampling._systematic,
        "concentrated": estimation._concentrated,
    }
    warm_up()
    before = {name: len(k.signatures) for name, k in kernels.items()}
    assert all(before.values())
    for _ in walk(BEST, 3, steps=12):
        pass
    assert {name: len(k.signatures) for name, k in kernels.items()} == before  # nothing compiled in a run
