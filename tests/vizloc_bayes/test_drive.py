"""The heading motion model of the cube (vizloc_bayes.drive) and its use by BayesGrid."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from vizloc_bayes import drive
from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.motion import MotionState
from vizloc_bayes.params import BEST, PAPER, ROBUST
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.map_model import load_map


def test_direction_classes_pick_the_nearest_grid_direction() -> None:
    angles = np.array([0.0, math.pi / 4, math.pi / 2, 3 * math.pi / 4, math.pi, -math.pi / 4, 0.6])
    index, cos_off = drive.direction_classes(angles)
    assert index.tolist() == [0, 1, 2, 3, 0, 3, 1]
    np.testing.assert_allclose(cos_off[:6], 1.0, atol=1e-12)
    assert cos_off[6] == pytest.approx(math.cos(0.6 - math.pi / 4))


def test_runs_are_the_runs_of_equal_labels() -> None:
    assert drive.runs(np.array([0, 0, 2, 2, 2, 1])) == [(0, 2, 0), (2, 5, 2), (5, 6, 1)]


def centroid_and_spread(plane: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean (x, y) in cells and the 2x2 covariance of a probability plane (NX, NY)."""
    w = plane / plane.sum()
    i, j = np.meshgrid(np.arange(plane.shape[0]), np.arange(plane.shape[1]), indexing="ij")
    mean = np.array([(w * i).sum(), (w * j).sum()])
    di, dj = i - mean[0], j - mean[1]
    cov = np.array([[(w * di * di).sum(), (w * di * dj).sum()], [(w * di * dj).sum(), (w * dj * dj).sum()]])
    return mean, cov


@pytest.mark.parametrize("heading", [0.0, math.pi / 2, math.pi / 4, 3 * math.pi / 4, 0.3, 2.0])
def test_translate_moves_each_slice_along_its_heading_and_spreads_it_only_along_it(heading: float) -> None:
    shape = (1, 40, 40)
    values = np.zeros(shape, dtype=np.float32)
    values[0, 20, 20] = 1.0
    distance, sigma = 4.3, 1.5
    move = np.array([[distance * math.cos(heading), distance * math.sin(heading)]])
    out = np.zeros(shape, dtype=np.float32)
    drive.translate(
        values,
        np.array([heading]),
        move,
        0.0,
        sigma=sigma,
        max_radius=8,
        out=out,
        scratch=drive.Scratch.for_shape(shape),
    )
    assert out.sum() == pytest.approx(1.0, abs=1e-4)  # nothing reaches the edges
    mean, cov = centroid_and_spread(out[0])
    np.testing.assert_allclose(mean, [20 + move[0, 0], 20 + move[0, 1]], atol=1e-3)
    along = np.array([math.cos(heading), math.sin(heading)])
    across = np.array([-along[1], along[0]])
    # along the heading: sigma (and the interpolation's share); across: the interpolation only,
    # plus at most tan(22.5 deg) of sigma for a heading off the grid directions
    assert along @ cov @ along == pytest.approx(sigma**2, rel=0.15)
    assert across @ cov @ across < (0.42 * sigma) ** 2 + 0.5


def test_predict_without_motion_leaves_the_cube_as_it_is() -> None:
    field = load_map("robocup")
    grid = BayesGrid(field, Camera(), BEST)
    grid.initialize(np.array([1.5, 1.2, 0.4]), np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2]))
    before = grid.logodds.copy()
    grid.predict(np.zeros(3))
    np.testing.assert_array_equal(grid.logodds, before)


@pytest.mark.parametrize("theta", [0.0, 1.2, -2.5])
def test_the_heading_model_moves_the_belief_with_the_robot(theta: float) -> None:
    """A concentrated belief, driven 0.3 m and turned 20 degrees: its estimate follows the pose."""
    field = load_map("robocup")
    grid = BayesGrid(field, Camera(), BEST)
    start = np.array([1.5, 1.2, theta])
    grid.initialize(start, np.diag([0.03**2, 0.03**2, math.radians(3.0) ** 2]))
    increment = np.array([0.3, 0.0, math.radians(20.0)])
    grid.predict(increment)
    pose = grid.estimate().pose
    expect = [start[0] + 0.3 * math.cos(theta), start[1] + 0.3 * math.sin(theta)]
    np.testing.assert_allclose(pose[:2], expect, atol=0.04)
    turned = math.remainder(pose[2] - (theta + math.radians(20.0)), 2 * math.pi)
    assert abs(turned) < math.radians(3.0)


def test_the_heading_model_spreads_less_sideways_than_the_isotropic_blur() -> None:
    field = load_map("robocup")
    start = np.array([1.5, 1.2, 0.0])  # heading along x: sideways is y
    spreads = {}
    for name, params in (
        ("heading", BEST),
        ("isotropic", replace(BEST, motion_model="isotropic", motion_blur=0.3)),
    ):
        grid = BayesGrid(field, Camera(), params)
        grid.initialize(start, np.diag([0.02**2, 0.02**2, math.radians(2.0) ** 2]))
        for _ in range(3):
            grid.predict(np.array([0.2, 0.0, 0.0]))
        cov = grid.estimate().cov
        spreads[name] = (cov[0, 0], cov[1, 1])
    assert spreads["heading"][1] < 0.7 * spreads["isotropic"][1]  # sideways
    assert spreads["heading"][0] > 0.5 * spreads["isotropic"][0]  # along: a spread still


def test_the_heading_model_needs_the_normalised_mode() -> None:
    with pytest.raises(ParameterError, match="motion_model"):
        replace(PAPER, motion_model="heading")
    with pytest.raises(ParameterError, match="motion_model"):
        replace(ROBUST, motion_model="sideways")


def test_predict_keeps_the_motion_state_consistent() -> None:
    state = MotionState.zeros(360)
    shape = (360, 20, 16)
    logbel = np.full(shape, -20.0, dtype=np.float32)
    logbel[0, 10, 8] = 0.0
    drive.predict(
        logbel,
        state,
        (0.0, 0.0, math.radians(7.4)),
        resolution=0.05,
        dtheta=math.radians(1.0),
        sigma_xy=0.0,
        sigma_t=0.5,
        max_cells=4,
        max_heading_cells=10,
        belief_floor=1e-9,
        threshold=0.0,
        scratch=drive.Scratch.for_shape(shape),
    )
    assert state.offset == 7  # 7 whole heading cells, the rest spread into the neighbours
    assert state.residual_theta == 0.0
    # the rest (0.4 cell) and the noise spread round physical slice 0: the mass is kept, its mean at 0.4
    mass = np.exp(logbel.astype(np.float64)).reshape(360, -1).sum(axis=1)
    assert mass.sum() == pytest.approx(1.0, abs=1e-3)
    lags = np.remainder(np.arange(360) + 180, 360) - 180
    assert float((lags * mass).sum() / mass.sum()) == pytest.approx(0.4, abs=0.02)
