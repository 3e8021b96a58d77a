"""Errors and iterations to localize on synthetic runs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_sim.evaluation import first_within, iterations_to_localize, pose_errors, summarize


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


def test_iterations_counts_images_until_error_stays_inside():
    position = np.array([1.0, 0.05, 0.5, 0.05, 0.04, 0.02])
    heading = np.zeros(6)
    assert iterations_to_localize(position, heading) == 4  # inside from the 4th image on
    assert iterations_to_localize(np.full(3, 0.01), np.zeros(3)) == 1
    assert iterations_to_localize(np.array([0.01, 0.2]), np.zeros(2)) is None
    assert iterations_to_localize(np.array([0.01, 0.01]), np.array([0.0, math.radians(11)])) is None
    assert iterations_to_localize(position, heading, position_tolerance=0.6) == 2


def test_first_within_is_the_first_image_inside_even_if_it_leaves_again():
    position = np.array([0.5, 0.05, 0.2, 0.05])
    assert first_within(position, np.zeros(4)) == 2
    assert first_within(position, np.full(4, math.radians(11.0))) is None  # the heading counts too
    assert first_within(np.zeros(0), np.zeros(0)) is None


def test_summary():
    truth = np.zeros((4, 3))
    estimates = np.array([[1.0, 0, 0], [0.3, 0, 0], [0.0, 0.08, 0], [0.0, 0.06, 0]])
    summary = summarize(estimates, truth, np.array([1.0, 2.0, 3.0, 4.0]))
    assert summary.iterations == 3
    assert summary.final_position == pytest.approx(0.06)
    assert summary.max_position == pytest.approx(1.0)
    assert summary.median_ms == pytest.approx(2.5)
