"""The metrics, one definition each, on synthetic runs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_sim.evaluation.metrics import (
    NEES_CONSISTENT,
    first_within,
    inside,
    inside_after,
    nees,
    pose_errors,
    rmse_after,
    run_metrics,
    stays_within_from,
)


def test_offset_trajectory_gives_the_known_error():
    rng = np.random.default_rng(0)
    truth = np.column_stack([rng.uniform(0, 3, 20), rng.uniform(0, 2, 20), rng.uniform(-np.pi, np.pi, 20)])
    estimates = truth + np.array([0.03, -0.04, math.radians(5.0)])
    position, heading = pose_errors(estimates, truth)
    np.testing.assert_allclose(position, 0.05)
    np.testing.assert_allclose(heading, math.radians(5.0), atol=1e-12)


def test_heading_error_across_the_seam():
    _, heading = pose_errors(np.array([[0, 0, math.pi - 0.01]]), np.array([[0, 0, -math.pi + 0.01]]))
    assert heading[0] == pytest.approx(0.02)


def test_inside_needs_both_tolerances():
    ok = inside(np.array([0.05, 0.05, 0.2]), np.radians([5.0, 11.0, 1.0]))
    assert ok.tolist() == [True, False, False]
    assert inside(np.array([0.2]), np.zeros(1), position_tolerance=0.3).tolist() == [True]


def test_first_within_inside_after_and_stays_within_from():
    ok = np.array([False, True, False, True, True, True])
    assert first_within(ok) == 2  # images count from 1
    assert inside_after(ok) == pytest.approx(4 / 5)  # images 2..6, one outside
    assert stays_within_from(ok) == 4
    assert stays_within_from(np.ones(3, bool)) == 1
    assert stays_within_from(np.array([True, False])) is None
    never = np.zeros(4, bool)
    assert first_within(never) is None and math.isnan(inside_after(never))
    assert first_within(np.zeros(0, bool)) is None


def test_rmse_after_is_over_the_images_from_first_within():
    position = np.array([1.0, 0.03, 0.04, 0.2])
    ok = position <= 0.1
    assert rmse_after(ok, position) == pytest.approx(math.sqrt((0.03**2 + 0.04**2 + 0.2**2) / 3))
    assert math.isnan(rmse_after(np.zeros(4, bool), position))


def test_nees_of_a_known_error_and_covariance():
    estimates = np.array([[0.1, 0.0, 0.1]])
    truth = np.zeros((1, 3))
    cov = np.diag([0.01, 0.04, 0.01])[None]
    position, heading = nees(estimates, cov, truth)
    assert position[0] == pytest.approx(1.0) and heading[0] == pytest.approx(1.0)
    correlated = np.array([[[0.02, 0.01, 0.0], [0.01, 0.02, 0.0], [0.0, 0.0, 0.0]]])
    e = np.array([0.1, -0.1])
    expected = e @ np.linalg.inv(correlated[0, :2, :2]) @ e
    position, heading = nees(np.array([[0.1, -0.1, 0.0]]), correlated, truth)
    assert position[0] == pytest.approx(expected) and heading[0] == np.inf  # zero heading variance


def test_an_honest_gaussian_filter_has_the_chi_square_median():
    rng = np.random.default_rng(1)
    n = 20_000
    sigma = np.array([0.05, 0.02, 0.03])
    truth = np.zeros((n, 3))
    estimates = rng.normal(0.0, sigma, (n, 3))
    covs = np.broadcast_to(np.diag(sigma**2), (n, 3, 3))
    position, heading = nees(estimates, covs, truth)
    assert np.median(position) == pytest.approx(NEES_CONSISTENT, rel=0.05)
    assert np.median(heading) == pytest.approx(0.455, rel=0.05)


def test_run_metrics_on_a_known_run():
    truth = np.zeros((5, 3))
    estimates = np.array([[1.0, 0, 0], [0.02, 0, 0], [0.3, 0, 0], [0.0, 0.06, 0], [0.01, 0.01, 0.01]])
    covs = np.broadcast_to(np.eye(3) * 0.01, (5, 3, 3))
    m = run_metrics(estimates, covs, truth, np.array([1.0, 2.0, 3.0, 4.0, 5.0]))
    assert (m.images, m.start, m.first_within, m.stays_within_from, m.recovery) == (5, 0, 2, 4, None)
    assert m.inside_after == pytest.approx(3 / 4)
    assert m.rmse_after == pytest.approx(math.sqrt((0.02**2 + 0.3**2 + 0.06**2 + 2 * 0.01**2) / 4))
    assert m.final_position == pytest.approx(math.hypot(0.01, 0.01)) and m.final_fine
    assert m.nees_median == pytest.approx(np.median([0.04, 9.0, 0.36, 0.02]))
    assert m.median_ms == 3.0 and m.max_position == 1.0


def test_a_kidnapped_run_is_scored_from_the_kidnap():
    truth = np.zeros((6, 3))
    estimates = np.array([[0.0, 0, 0]] * 3 + [[2.0, 0, 0], [1.0, 0, 0], [0.05, 0, 0]])
    m = run_metrics(estimates, np.broadcast_to(np.eye(3), (6, 3, 3)), truth, kidnaps=(3,))
    assert m.start == 3 and m.first_within == 3 and m.recovery == 3 and m.stays_within_from == 3
    assert not run_metrics(estimates, np.broadcast_to(np.eye(3), (6, 3, 3)), truth).final_fine
