"""The estimate of a sample set (vizloc_mcl.estimation): circular mean across +-pi, weighted
mean and covariance by hand, and the main cluster of multimodal sets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_mcl.estimation import (
    OUTSIDE_SLACK,
    circular_mean,
    cluster_estimate,
    main_cluster,
    main_cluster_reference,
    weighted_pose_stats,
)
from vizloc_msgs_py.geometry import wrap_angle

CLUSTER = {"width": 3.0, "height": 2.0, "cell": 0.25, "radius": 0.35, "heading_window": math.radians(45.0)}


def blob(rng: np.random.Generator, n: int, pose: tuple[float, float, float], sd: float = 0.02) -> np.ndarray:
    """``n`` poses ``(n, 3)`` around ``pose``, ``sd`` metres and 2.5 ``sd`` radians."""
    return np.column_stack(
        [
            pose[0] + sd * rng.standard_normal(n),
            pose[1] + sd * rng.standard_normal(n),
            wrap_angle(pose[2] + 2.5 * sd * rng.standard_normal(n)),
        ]
    )


def test_circular_mean_by_hand() -> None:
    assert circular_mean(np.array([0.0, math.pi / 2])) == pytest.approx(math.pi / 4)
    assert circular_mean(np.array([0.3, 2.0]), np.array([1.0, 0.0])) == pytest.approx(0.3)
    assert circular_mean(np.array([-3.0, 3.0])) == pytest.approx(math.pi)  # not 0


def test_circular_mean_across_the_seam() -> None:
    theta = np.radians([179.0, -179.0, 178.0, -178.0])
    mean = circular_mean(theta)
    assert abs(abs(mean) - math.pi) < 1e-9  # 180 degrees, not 0
    weighted = circular_mean(np.radians([170.0, -170.0]), np.array([3.0, 1.0]))
    assert math.degrees(weighted) == pytest.approx(175.0, abs=0.6)


def test_circular_spread_across_the_seam() -> None:
    rng = np.random.default_rng(1)
    sigma = math.radians(5.0)
    theta = wrap_angle(math.pi + sigma * rng.standard_normal(20000))
    samples = np.column_stack([np.full(20000, 1.0), np.full(20000, 2.0), theta])
    mean, cov = weighted_pose_stats(samples, np.ones(20000))
    assert abs(wrap_angle(mean[2] - math.pi)) < math.radians(0.2)
    assert math.sqrt(cov[2, 2]) == pytest.approx(sigma, rel=0.03)  # naive variance would be ~pi^2
    assert cov[0, 0] == pytest.approx(0.0, abs=1e-12)


def test_weighted_pose_stats_by_hand() -> None:
    samples = np.array([[0.0, 1.0, 0.1], [2.0, 1.0, 0.1]])
    mean, cov = weighted_pose_stats(samples, np.array([1.0, 3.0]))  # any positive scale
    np.testing.assert_allclose(mean, [1.5, 1.0, 0.1], atol=1e-7)  # heading via float32 sin/cos
    # var x = 0.25 * 1.5^2 + 0.75 * 0.5^2 = 0.75; nothing else varies
    np.testing.assert_allclose(cov, np.diag([0.75, 0.0, 0.0]), atol=1e-12)


def test_main_cluster_picks_the_heavier_mode() -> None:
    # mode a: 300 samples of weight 3 (mass 900); mode b: 700 samples of weight 1 (mass 700)
    rng = np.random.default_rng(2)
    a = blob(rng, 300, (0.6, 0.5, math.pi))
    b = blob(rng, 700, (2.3, 1.5, 0.0))
    samples = np.vstack([a, b])
    weights = np.concatenate([np.full(300, 3.0), np.full(700, 1.0)]) / 1600.0
    mask = main_cluster(samples, weights, **CLUSTER)
    assert mask.shape == (1000,) and mask.dtype == bool
    np.testing.assert_array_equal(mask, np.arange(1000) < 300)
    pose, _ = weighted_pose_stats(samples, weights * mask)
    np.testing.assert_allclose(pose[:2], a[:, :2].mean(axis=0), atol=1e-12)
    assert abs(wrap_angle(pose[2] - circular_mean(a[:, 2]))) < 1e-6
    # the same set with mode b the heavier (mass 2100 against 300; any positive scale): mode b
    mask_b = main_cluster(samples, np.where(mask, 1.0, 3.0), **CLUSTER)
    np.testing.assert_array_equal(mask_b, ~mask)


def test_main_cluster_splits_by_heading() -> None:
    # one place, two headings across the seam: 600 at pi - 0.05 / -pi + 0.05, 400 at 0
    rng = np.random.default_rng(3)
    seam = blob(rng, 600, (1.5, 1.0, math.pi), sd=0.02)
    other = blob(rng, 400, (1.5, 1.0, 0.0), sd=0.02)
    samples = np.vstack([seam, other])
    mask = main_cluster(samples, np.full(1000, 1e-3), **CLUSTER)
    np.testing.assert_array_equal(mask, np.arange(1000) < 600)
    pose, _ = weighted_pose_stats(samples, mask.astype(np.float64))
    assert abs(wrap_angle(pose[2] - math.pi)) < math.radians(1.0)


def test_main_cluster_on_a_large_set_searches_a_stride() -> None:
    # 20000 samples (the search looks at every 5th); the mask still covers every sample
    rng = np.random.default_rng(4)
    samples = np.vstack([blob(rng, 12000, (1.0, 1.2, 0.5)), blob(rng, 8000, (2.4, 0.4, -2.0))])
    mask = main_cluster(samples, np.full(20000, 1.0 / 20000), **CLUSTER)
    np.testing.assert_array_equal(mask, np.arange(20000) < 12000)


def test_main_cluster_without_weight_is_everything() -> None:
    rng = np.random.default_rng(5)
    samples = blob(rng, 100, (1.0, 1.0, 0.0), sd=0.5)
    assert main_cluster(samples, np.zeros(100), **CLUSTER).all()


def seeded_set(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Samples ``(n, 3)`` and weights ``(n,)``: tracking blobs (the fast path), wider ones, two modes,
    headings across the seam, some zero weights."""
    rng = np.random.default_rng(seed)
    n = int(rng.choice([50, 500, 5000, 9000]))
    sd = float(rng.choice([0.005, 0.02, 0.04, 0.1]))
    pose = (float(rng.uniform(0.3, 2.7)), float(rng.uniform(0.3, 1.7)), float(rng.choice([0.3, math.pi])))
    samples = blob(rng, n, pose, sd)
    if seed % 3 == 2:  # a second mode
        samples[: n // 4] = blob(rng, n // 4, (2.5, 0.4, -1.0), sd)
    weights = rng.random(n)
    if seed % 4 == 1:
        weights[rng.random(n) < 0.3] = 0.0
    return samples, weights


def window_around_the_mean(samples: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The samples within the radius and heading window of the weighted mean, by hand."""
    w = weights / weights.sum()
    x, y = float(w @ samples[:, 0]), float(w @ samples[:, 1])
    theta = math.atan2(float(w @ np.sin(samples[:, 2])), float(w @ np.cos(samples[:, 2])))
    near = np.hypot(samples[:, 0] - x, samples[:, 1] - y) <= CLUSTER["radius"]
    return near & (np.abs(wrap_angle(samples[:, 2] - theta)) <= CLUSTER["heading_window"])


@pytest.mark.parametrize("seed", range(12))
def test_main_cluster_is_the_window_of_a_concentrated_set_else_the_full_search(seed: int) -> None:
    samples, weights = seeded_set(seed)
    mask = main_cluster(samples, weights, **CLUSTER)
    window = window_around_the_mean(samples, weights)
    if float(weights @ window) >= (1.0 - OUTSIDE_SLACK) * float(weights.sum()):
        np.testing.assert_array_equal(mask, window)
    else:
        np.testing.assert_array_equal(mask, main_cluster_reference(samples, weights, **CLUSTER))


@pytest.mark.parametrize("seed", range(12))
def test_cluster_estimate_is_its_cluster_and_the_statistics_of_its_samples(seed: int) -> None:
    samples, weights = seeded_set(seed)
    mask, mean, cov = cluster_estimate(samples, weights, **CLUSTER)
    np.testing.assert_array_equal(mask, main_cluster(samples, weights, **CLUSTER))
    want_mean, want_cov = weighted_pose_stats(samples, weights * mask)
    np.testing.assert_allclose(mean, want_mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cov, want_cov, rtol=1e-9, atol=1e-18)
    # the search's cluster, where it differs (a concentrated set's edge), gives the same pose to 1 mm
    searched, _ = weighted_pose_stats(samples, weights * main_cluster_reference(samples, weights, **CLUSTER))
    assert math.hypot(*(mean[:2] - searched[:2])) < 1e-3
    assert abs(wrap_angle(mean[2] - searched[2])) < math.radians(0.05)


def test_a_concentrated_set_is_one_cluster_without_its_stray_samples() -> None:
    """A tracking blob with 0.5 % of its weight on strays far away: the cluster is the blob (the
    window around the mean), as the search finds it, and the estimate is the blob's."""
    rng = np.random.default_rng(6)
    samples = blob(rng, 5000, (1.5, 1.0, 0.4), 0.05)
    samples[:25] = blob(rng, 25, (2.7, 0.2, -2.0), 0.01)
    weights = np.ones(5000)
    mask = main_cluster(samples, weights, **CLUSTER)
    np.testing.assert_array_equal(mask, np.arange(5000) >= 25)
    np.testing.assert_array_equal(mask, main_cluster_reference(samples, weights, **CLUSTER))
    _, mean, _ = cluster_estimate(samples, weights, **CLUSTER)
    np.testing.assert_allclose(mean[:2], samples[25:, :2].mean(axis=0), atol=1e-12)
    # with 2 % on the strays the set is not concentrated: the search decides, and finds the blob too
    weights[:25] = 4.1
    assert float(weights[:25].sum()) / float(weights.sum()) > OUTSIDE_SLACK
    np.testing.assert_array_equal(main_cluster(samples, weights, **CLUSTER), np.arange(5000) >= 25)


def test_cluster_estimate_of_a_tracking_set_across_the_seam() -> None:
    """The fast path (one cluster) with headings on both sides of +-pi: the mean heading near pi and
    the heading variance of the blob, not of headings a turn apart."""
    rng = np.random.default_rng(3)
    samples = blob(rng, 5000, (1.5, 1.0, math.pi), 0.01)
    assert (samples[:, 2] < 0).any() and (samples[:, 2] > 0).any()
    mask, mean, cov = cluster_estimate(samples, np.ones(5000), **CLUSTER)
    assert mask.all()
    assert abs(float(wrap_angle(mean[2] - math.pi))) < 0.002
    assert 0.5 * 0.025**2 < cov[2, 2] < 1.5 * 0.025**2
    want_mean, want_cov = weighted_pose_stats(samples, np.ones(5000))
    np.testing.assert_allclose(mean, want_mean, rtol=0, atol=1e-12)
    np.testing.assert_allclose(cov, want_cov, rtol=1e-9, atol=1e-18)


def test_the_fast_path_is_taken_for_a_tracking_set() -> None:
    rng = np.random.default_rng(0)
    samples = blob(rng, 5000, (1.5, 1.0, math.pi), 0.01)
    assert main_cluster(samples, np.ones(5000), **CLUSTER).all()
