"""The estimate's pieces (vizloc_bayes.estimation) on tiny hand-computed arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_bayes.estimation import (
    MAX_TIED,
    cell_variance,
    cells_at_least,
    floored_covariance,
    marginal_floored_covariance,
    mode,
    slice_peaks,
    slice_runs,
    top_indices,
    window_estimate,
)

RES, DTHETA = 0.1, math.radians(90.0)
XS = (np.arange(6) + 0.5) * RES
YS = (np.arange(5) + 0.5) * RES


def cube_of(value: float = -10.0, shape: tuple[int, int, int] = (4, 6, 5)) -> np.ndarray:
    return np.full(shape, value, dtype=np.float32)


def estimate(cube: np.ndarray, cell: tuple[int, int, int], half_xy: int = 2, half_t: int = 1) -> tuple:
    return window_estimate(
        cube, cell, half_xy=half_xy, half_t=half_t, xs=XS, ys=YS, resolution=RES, dtheta=DTHETA
    )


# -- mode ---------------------------------------------------------------------------------------
def test_mode_of_a_single_maximum() -> None:
    cube = cube_of()
    cube[3, 1, 4] = 2.0
    assert mode(cube) == (3, 1, 4)


def test_mode_tie_break_prefers_the_cell_with_more_odds_around_it() -> None:
    cube = cube_of()
    cube[1, 1, 1] = cube[2, 4, 3] = 0.0  # tied at the maximum
    cube[2, 4, 4] = -1.0  # a probable neighbour of the second
    assert mode(cube) == (2, 4, 3)
    cube[1, 1, 1] = 0.0005  # within the tie tolerance (1e-3): still tied, the neighbour decides
    assert mode(cube) == (2, 4, 3)
    cube[1, 1, 1] = 0.01  # no longer tied
    assert mode(cube) == (1, 1, 1)


def test_mode_tie_break_wraps_in_heading_and_cuts_at_the_edges() -> None:
    cube = cube_of()
    cube[0, 0, 0] = cube[1, 3, 2] = 0.0
    cube[3, 0, 0] = -0.5  # the heading neighbour of slice 0 is slice NT - 1
    assert mode(cube) == (0, 0, 0)
    cube[3, 0, 0] = -10.0
    cube[0, 5, 4] = -0.5  # not a neighbour of (0, 0, 0): x and y do not wrap
    cube[1, 3, 3] = -0.6
    assert mode(cube) == (1, 3, 2)


def test_mode_among_equal_scores_is_the_first_in_flat_order() -> None:
    cube = cube_of()
    cube[2, 3, 3] = cube[0, 4, 1] = cube[3, 1, 1] = 0.0
    assert mode(cube) == (0, 4, 1)


def test_mode_scores_at_most_max_tied_cells_evenly_sampled() -> None:
    cube = np.zeros((10, 60, 50), dtype=np.float32)  # 30,000 tied cells
    assert cube.size > MAX_TIED
    k, i, j = mode(cube)
    assert 0 <= k < 10 and 0 < i < 59 and 0 < j < 49  # an inner cell: 27 neighbours in the map


# -- window_estimate ----------------------------------------------------------------------------------
def test_window_mean_of_a_symmetric_blob_is_its_centre() -> None:
    cube = cube_of(-50.0)
    cube[:, 1:4, 1:4] = -1.0  # a 3 x 3 blob around (2, 2), on every heading ...
    cube[:, 2, 2] = 0.0
    cube[1:4:2] -= 1.0  # ... the headings either side of slice 2 equally less probable
    mean, cov = estimate(cube, (2, 2, 2))
    np.testing.assert_allclose(mean, [XS[2], YS[2], 0.0], atol=1e-12)
    assert cov[0, 1] == pytest.approx(0.0, abs=1e-15) and cov[0, 2] == pytest.approx(0.0, abs=1e-15)
    assert cov[0, 0] == pytest.approx(cov[1, 1])


def test_window_covariance_by_hand() -> None:
    cube = cube_of(-200.0)
    cube[1, 2:5, 2] = 0.0  # three equal cells in a row along x, one heading
    mean, cov = estimate(cube, (1, 3, 2))
    np.testing.assert_allclose(mean, [XS[3], YS[2], 0.0], atol=1e-12)
    uniform = cell_variance(RES, DTHETA)
    np.testing.assert_allclose(uniform, [RES**2 / 12, RES**2 / 12, DTHETA**2 / 12])
    # x: 1/3 each at -res, 0, +res: variance 2/3 res^2 (above the cell's: kept); y and heading: one
    # cell, no spread: the variance of the uniform cell
    np.testing.assert_allclose(np.diag(cov), [2 / 3 * RES**2, uniform[1], uniform[2]], rtol=1e-12)


def test_window_variances_are_floored_at_the_cells_not_raised_by_it() -> None:
    cube = cube_of(-200.0)
    cube[1, 3, 2] = 0.0
    cube[1, 4, 2] = -3.0  # a little mass one cell along x: spread below a cell's variance
    _, cov = estimate(cube, (1, 3, 2))
    w = math.exp(-3.0) / (1.0 + math.exp(-3.0))
    spread = w * (1.0 - w) * RES**2
    assert spread < RES**2 / 12
    assert cov[0, 0] == pytest.approx(RES**2 / 12, rel=1e-12)  # floored
    cube[1, 4, 2] = 0.0  # half the mass there: variance res^2 / 4, above the floor
    _, cov = estimate(cube, (1, 3, 2))
    assert cov[0, 0] == pytest.approx(RES**2 / 4, rel=1e-12)
    assert np.all(np.linalg.eigvalsh(cov) > 0.0)


def test_window_covariance_of_a_diagonal_line_keeps_a_cells_spread_across_it() -> None:
    cube = cube_of(-200.0)
    cube[1, 2, 1] = cube[1, 3, 2] = 0.0  # two cells side by side along the diagonal (1, 1)
    _, cov = estimate(cube, (1, 2, 1))
    along, across = np.array([1.0, 1.0, 0.0]) / math.sqrt(2), np.array([1.0, -1.0, 0.0]) / math.sqrt(2)
    # along: the two centres, res / sqrt(2) either side of the mean; across: no spread of the centres,
    # the cell's own (the weighted covariance alone is singular there)
    assert along @ cov @ along == pytest.approx(RES**2 / 2, rel=1e-9)
    assert across @ cov @ across == pytest.approx(RES**2 / 12, rel=1e-9)
    assert np.linalg.eigvalsh(cov).min() > 0.0


def test_floored_covariance_is_the_identity_above_the_floor_and_symmetric() -> None:
    floor = np.array([0.01, 0.04, 0.0025])
    big = np.diag(floor * 3.0) + 0.001 * np.array([[0, 1, 0], [1, 0, 0], [0, 0, 0]])
    for floored in (floored_covariance, marginal_floored_covariance):
        np.testing.assert_allclose(floored(big, floor), big, rtol=1e-12, atol=1e-15)
        tiny = floored(np.zeros((3, 3)), floor)
        np.testing.assert_allclose(tiny, np.diag(floor), rtol=1e-12, atol=1e-15)
    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3)) * 0.05
    out = floored_covariance(a @ a.T, floor)
    np.testing.assert_allclose(out, out.T, atol=1e-15)
    scaled = out / np.outer(np.sqrt(floor), np.sqrt(floor))
    assert np.linalg.eigvalsh(scaled).min() >= 1.0 - 1e-9


def test_marginal_floored_covariance_floors_position_and_heading_and_never_lowers_the_belief() -> None:
    floor = np.array([0.01, 0.04, 0.0025])
    rng = np.random.default_rng(3)
    for _ in range(50):
        a = rng.normal(size=(3, 3)) * 0.05
        cov = a @ a.T
        out = marginal_floored_covariance(cov, floor)
        np.testing.assert_allclose(out, out.T, atol=1e-15)
        assert np.linalg.eigvalsh(out - cov).min() >= -1e-12  # never below the belief's own spread
        position = out[:2, :2] / np.outer(np.sqrt(floor[:2]), np.sqrt(floor[:2]))
        assert np.linalg.eigvalsh(position).min() >= 1.0 - 1e-9 and out[2, 2] >= floor[2] * (1 - 1e-12)
        assert np.linalg.eigvalsh(out).min() > 0.0


def test_marginal_floored_covariance_leaves_a_position_heading_correlation_above_the_floor_alone() -> None:
    """Under bearings a sideways error is a heading error: x and heading each spread 1.5 cells, correlated
    0.9. Both marginals are above a cell's, so nothing is raised (a floor in every direction of (x, y,
    heading) raised the x variance to 1.6 cells' across their narrow diagonal)."""
    floor = np.array([RES**2 / 12, RES**2 / 12, math.radians(1.0) ** 2 / 12])
    sx, st = math.sqrt(1.5 * floor[0]), math.sqrt(1.5 * floor[2])
    cov = np.diag([sx**2, 2.0 * floor[1], st**2])
    cov[0, 2] = cov[2, 0] = 0.9 * sx * st
    np.testing.assert_allclose(marginal_floored_covariance(cov, floor), cov, rtol=1e-12)
    every = floored_covariance(cov, floor)  # the floor in every direction, the noise scale's view
    assert every[0, 0] > 1.6 * floor[0]


def test_marginal_floored_covariance_floors_every_direction_where_the_marginals_leave_none() -> None:
    """Two cells along a diagonal of x and heading, two cells apart in each: each marginal is above a
    cell's, the belief has no spread across the diagonal; it gets the cell's there."""
    floor = np.array([RES**2 / 12, RES**2 / 12, math.radians(1.0) ** 2 / 12])
    d = np.array([RES, 0.0, math.radians(1.0)])  # the centres at -d and +d
    cov = np.outer(d, d)
    cov[1, 1] = 2.0 * floor[1]
    out = marginal_floored_covariance(cov, floor)
    across = np.array([1.0, 0.0, -1.0]) / math.sqrt(2.0)  # in cell units, where d is (1, 0, 1) sqrt(12)
    whitened = out / np.outer(np.sqrt(floor), np.sqrt(floor))
    assert across @ whitened @ across == pytest.approx(1.0, rel=1e-9)
    assert np.linalg.eigvalsh(whitened).min() >= 1.0 - 1e-9


def test_window_heading_is_relative_to_the_mode_slice_and_wraps() -> None:
    cube = cube_of(-200.0)
    cube[0, 2, 2] = cube[3, 2, 2] = 0.0  # slice 0 and its circular neighbour NT - 1, equal
    mean, _ = estimate(cube, (0, 2, 2))
    assert mean[2] == pytest.approx(-DTHETA / 2)
    mean, _ = estimate(cube, (3, 2, 2))
    assert mean[2] == pytest.approx(DTHETA / 2)


def test_window_is_cut_at_the_edges_and_the_heading_half_width_capped() -> None:
    cube = cube_of(0.0)  # uniform
    mean, cov = estimate(cube, (0, 0, 0), half_xy=2, half_t=5)
    np.testing.assert_allclose(mean[:2], [XS[1], YS[1]])  # cells 0, 1, 2 only
    # half_t capped at (NT - 1) // 2 = 1: three headings, variance 2/3 dtheta^2 (not 11 with repeats)
    assert cov[2, 2] == pytest.approx(2 / 3 * DTHETA**2)


# -- top_indices --------------------------------------------------------------------------------------
def test_top_indices_by_hand() -> None:
    values = np.array([3.0, 1.0, 3.0, 2.0], dtype=np.float32)
    np.testing.assert_array_equal(top_indices(values, 3), [0, 2, 3])  # largest first, ties in index order
    assert top_indices(values, 1).tolist() in ([0], [2])  # one of the two largest: no order among them
    np.testing.assert_array_equal(top_indices(values, 4), [0, 2, 3, 1])


def test_top_indices_ties_at_the_threshold_are_spread_evenly() -> None:
    values = np.array([0, 0, 0, 0, 0, 1], dtype=np.float32)
    np.testing.assert_array_equal(top_indices(values, 3), [5, 0, 4])  # then the first and last tied
    flat = np.full(100_000, -13.8, dtype=np.float32)
    flat[[10, 99_000]] = 1.0
    top = top_indices(flat, 5)
    np.testing.assert_array_equal(top[:2], [10, 99_000])
    assert len(set(top.tolist())) == 5 and top[2] < top[3] < top[4] and top[4] - top[2] > 50_000


@pytest.mark.parametrize("seed", range(20))
def test_top_indices_are_the_largest(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 200_000))
    count = int(rng.integers(1, min(n, 3000) + 1))
    values = np.round(rng.normal(size=n) * rng.choice([0.1, 3.0, 100.0])).astype(np.float32)
    if seed % 3 == 0:
        values[:] = -13.8
        values[rng.integers(0, n, 5)] = 1.0
    top = top_indices(values, count)
    assert len(np.unique(top)) == count
    np.testing.assert_array_equal(values[top], np.sort(values)[::-1][:count])


@pytest.mark.parametrize("hot", [[3], [0, 1, 2], [5, 40, 41, 300], list(range(0, 360, 7)), list(range(200))])
def test_cells_at_least_reads_the_slices_that_reach_the_threshold(hot: list[int]) -> None:
    rng = np.random.default_rng(len(hot))
    cube = np.full((360, 6, 5), -20.0, dtype=np.float32)
    cube[hot] = rng.uniform(-3.0, 1.0, (len(hot), 6, 5)).astype(np.float32)
    peaks = slice_peaks(cube)
    np.testing.assert_array_equal(peaks, cube.reshape(360, -1).max(axis=1))
    for threshold in (np.float32(0.5), np.float32(-2.0), np.float32(-20.0), np.float32(5.0)):
        expect = np.flatnonzero(cube.reshape(-1) >= threshold)
        np.testing.assert_array_equal(cells_at_least(cube, peaks, threshold), expect)


def test_top_indices_on_a_floor_cube_spreads_the_ties_as_the_list_of_them_would() -> None:
    """A cube mostly at its floor: the tied cells taken are those of the full list of ties."""
    rng = np.random.default_rng(4)
    values = np.full(200_000, -13.8, dtype=np.float32)
    hot = rng.choice(values.size, 37, replace=False)
    values[hot] = rng.uniform(0.0, 5.0, 37).astype(np.float32)
    got = top_indices(values, 500)
    ties = np.flatnonzero(values == np.float32(-13.8))
    expect_ties = ties[np.linspace(0, len(ties) - 1, 500 - 37).round().astype(np.int64)]
    assert set(got[:37]) == set(hot.tolist())
    np.testing.assert_array_equal(np.sort(got[37:]), expect_ties)


def test_top_indices_of_a_clustered_belief_that_the_sample_misses() -> None:
    """A few hundred probable cells side by side (a stride-64 sample sees a handful of them) above
    a continuum: the threshold is lowered until enough cells are above it, and the result is exact."""
    rng = np.random.default_rng(7)
    values = rng.uniform(-27.0, -9.0, 1_000_000).astype(np.float32)
    values[500_000:500_380] = rng.uniform(-5.0, 0.0, 380).astype(np.float32)
    top = top_indices(values, 500)
    assert len(np.unique(top)) == 500
    np.testing.assert_array_equal(values[top], np.sort(values)[::-1][:500])
    assert set(range(500_000, 500_380)) <= set(top.tolist())


@pytest.mark.parametrize("hot", [[3], [0, 1, 2], [5, 40, 41, 300], list(range(0, 360, 7)), list(range(360))])
@pytest.mark.parametrize("count", [1, 37, 500])
def test_top_indices_with_the_slice_peaks_are_those_without(hot: list[int], count: int) -> None:
    rng = np.random.default_rng(len(hot) + count)
    cube = np.full((360, 12, 10), -27.6, dtype=np.float32)  # the rest at the floor: ties
    cube[hot] = np.round(rng.uniform(-25.0, 0.0, (len(hot), 12, 10)), 1).astype(np.float32)  # more ties
    flat = cube.reshape(-1)
    np.testing.assert_array_equal(top_indices(flat, count, slice_peaks(cube)), top_indices(flat, count))


# -- slice_runs -------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_slice_runs_are_the_runs_of_true_slices(seed: int) -> None:
    """Against the definition, slice by slice: empty, all true, all false, single slices and random ones."""
    rng = np.random.default_rng(seed)
    cases = [np.zeros(0, bool), np.ones(7, bool), np.zeros(7, bool), np.array([True]), np.array([False])]
    cases += [rng.random(n) < share for n in (2, 5, 360) for share in (0.1, 0.5, 0.9)]
    for wanted in cases:
        expected, start = [], None
        for k, value in enumerate([*wanted.tolist(), False]):
            if value and start is None:
                start = k
            elif not value and start is not None:
                expected.append((start, k))
                start = None
        assert slice_runs(wanted) == expected, wanted
