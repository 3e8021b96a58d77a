"""The motion update's pieces (vizloc_bayes.motion) on tiny hand-computed arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_bayes.motion import (
    MotionState,
    blur,
    blur_sigmas,
    convolution_matrix,
    convolve_axis,
    gaussian_kernel,
    rotate,
    shift,
    shift_block,
    shift_slices,
    translate,
)

# Four headings of 90 degrees; cells of 0.25 m (binary-exact, so half a cell is exactly 0.5).
DTHETA = math.pi / 2
RES = 0.25


def one_hot(shape: tuple[int, int, int], *cells: tuple[int, int, int], background: float = 0.0) -> np.ndarray:
    cube = np.full(shape, background, dtype=np.float32)
    for cell in cells:
        cube[cell] = 1.0
    return cube


def hot_cells(cube: np.ndarray) -> list[tuple[int, int, int]]:
    return [tuple(int(v) for v in cell) for cell in np.argwhere(cube == 1.0)]


# -- shift_block, shift_slices -----------------------------------------------------------------
def test_shift_block_moves_a_one_hot_block_by_known_cells_and_fills_the_entering_cells() -> None:
    block = one_hot((2, 5, 4), (0, 1, 1), (1, 2, 3))
    shift_block(block, 2, -1, entering=-1.0)
    expected = np.zeros((2, 5, 4), dtype=np.float32)
    expected[0, 3, 0] = 1.0  # (1, 1) + (2, -1)
    # (2, 3) + (2, -1) = (4, 2)
    expected[1, 4, 2] = 1.0
    expected[:, :2, :] = -1.0  # entered from x < 0
    expected[:, :, 3] = -1.0  # entered from y > NY - 1
    np.testing.assert_array_equal(block, expected)


@pytest.mark.parametrize(("sx", "sy"), [(5, 0), (-5, 0), (0, 4), (1, -4), (9, 9)])
def test_shift_block_beyond_the_map_leaves_only_entering_cells(sx: int, sy: int) -> None:
    block = one_hot((1, 5, 4), (0, 2, 2))
    shift_block(block, sx, sy, entering=0.5)
    np.testing.assert_array_equal(block, np.full((1, 5, 4), 0.5, dtype=np.float32))


@pytest.mark.parametrize("contiguous", [True, False])
def test_shift_block_is_the_copy_of_every_source_cell_with_the_rest_entering(contiguous: bool) -> None:
    """Every shift within the block's extent, on random content: each cell holds its source cell's
    old value, or ``entering`` when the source is outside (a contiguous block moves as one flat
    array, a strided one in 3-D)."""
    rng = np.random.default_rng(4)
    nx, ny = 7, 5
    for sx in range(-nx + 1, nx):
        for sy in range(-ny + 1, ny):
            base = rng.random((3, nx, ny + 2)).astype(np.float32)
            block = base[:, :, 1:-1] if not contiguous else np.ascontiguousarray(base[:, :, 1:-1])
            assert block.flags.c_contiguous == contiguous
            old, edges = block.copy(), base[:, :, [0, -1]].copy()
            shift_block(block, sx, sy, entering=-3.0)
            expected = np.full_like(old, -3.0)
            for x in range(nx):
                for y in range(ny):
                    if 0 <= x - sx < nx and 0 <= y - sy < ny:
                        expected[:, x, y] = old[:, x - sx, y - sy]
            np.testing.assert_array_equal(block, expected, err_msg=f"shift ({sx}, {sy})")
            if not contiguous:  # the columns outside the view are left alone
                np.testing.assert_array_equal(base[:, :, [0, -1]], edges)


def test_shift_slices_moves_each_slice_by_its_own_shift() -> None:
    cube = one_hot((4, 6, 6), (0, 2, 2), (1, 2, 2), (2, 2, 2), (3, 2, 2))
    cells = np.array([[1, 0], [1, 0], [0, 0], [0, -2]], dtype=np.int64)  # slices 0-1 share one block copy
    shift_slices(cube, cells, entering=0.0)
    assert hot_cells(cube) == [(0, 3, 2), (1, 3, 2), (2, 2, 2), (3, 2, 0)]
    still = cube.copy()
    shift_slices(cube, np.zeros((4, 2), dtype=np.int64))
    np.testing.assert_array_equal(cube, still)


# -- translate, rotate, shift --------------------------------------------------------------------
def test_translate_turns_the_motion_into_each_slice_heading() -> None:
    cube = one_hot((4, 6, 6), *[(k, 2, 2) for k in range(4)])
    state = MotionState.zeros(4)
    translate(cube, state, RES, 0.0, resolution=RES, dtheta=DTHETA, entering=0.0)  # one cell forward
    # heading 0: +x; 90: +y; 180: -x; 270: -y
    assert hot_cells(cube) == [(0, 3, 2), (1, 2, 3), (2, 1, 2), (3, 2, 1)]
    np.testing.assert_allclose(state.residual_xy, 0.0, atol=1e-12)
    translate(cube, state, 0.0, RES, resolution=RES, dtheta=DTHETA, entering=0.0)  # one cell to the left
    assert hot_cells(cube) == [(0, 3, 3), (1, 1, 3), (2, 1, 1), (3, 3, 1)]


def test_sub_cell_residual_is_carried_over_two_half_cell_moves() -> None:
    cube = one_hot((4, 6, 6), (0, 2, 2), (2, 2, 2))
    state = MotionState.zeros(4)
    translate(cube, state, RES / 2, 0.0, resolution=RES, dtheta=DTHETA, entering=0.0)
    assert hot_cells(cube) == [(0, 2, 2), (2, 2, 2)]  # half a cell rounds to no move (to even) ...
    assert state.residual_xy[0, 0] == 0.5 and state.residual_xy[2, 0] == -0.5  # ... and is kept
    translate(cube, state, RES / 2, 0.0, resolution=RES, dtheta=DTHETA, entering=0.0)
    assert hot_cells(cube) == [(0, 3, 2), (2, 1, 2)]  # the two halves make one cell
    assert state.residual_xy[0, 0] == 0.0 and state.residual_xy[2, 0] == 0.0


def test_rotate_rolls_the_offset_and_keeps_the_fraction() -> None:
    state = MotionState.zeros(4)
    rotate(state, DTHETA / 2, DTHETA)
    assert (state.offset, state.residual_theta) == (0, 0.5)  # round half to even: no roll yet
    rotate(state, DTHETA / 2, DTHETA)
    assert (state.offset, state.residual_theta) == (1, 0.0)
    rotate(state, -2 * DTHETA, DTHETA)
    assert (state.offset, state.residual_theta) == (3, 0.0)  # wraps around the circle
    rotate(state, 9 * DTHETA, DTHETA)
    assert state.offset == 0


def test_translate_uses_the_offset_and_the_heading_residual() -> None:
    cube = one_hot((4, 6, 6), (0, 2, 2))
    state = MotionState(offset=1, residual_xy=np.zeros((4, 2)), residual_theta=0.5)
    # physical slice 0 is logical heading 1 plus half a cell: 135 degrees
    translate(cube, state, math.sqrt(2) * RES, 0.0, resolution=RES, dtheta=DTHETA, entering=0.0)
    assert hot_cells(cube) == [(0, 1, 3)]


def test_shift_translates_then_rotates_and_reset_clears_the_state() -> None:
    cube = one_hot((4, 6, 6), (0, 2, 2))
    state = MotionState.zeros(4)
    shift(cube, state, (RES, 0.0, DTHETA), resolution=RES, dtheta=DTHETA, entering=0.0)
    assert hot_cells(cube) == [(0, 3, 2)]  # moved in its heading before the turn
    assert state.offset == 1
    state.reset()
    assert (state.offset, state.residual_theta, state.residual_xy.any()) == (0, 0.0, False)
    assert state.nt == 4


# -- kernels and convolution ---------------------------------------------------------------------
@pytest.mark.parametrize(
    ("sigma", "max_radius", "radius"), [(0.3, 4, 1), (1.3, 4, 3), (1.5, 4, 3), (10.0, 4, 4)]
)
def test_gaussian_kernel_sums_to_one_symmetric_with_its_radius(
    sigma: float, max_radius: int, radius: int
) -> None:
    kernel = gaussian_kernel(sigma, max_radius)
    assert kernel.shape == (2 * radius + 1,)
    assert kernel.sum() == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(kernel, kernel[::-1])
    assert np.argmax(kernel) == radius
    capped = min(sigma, max_radius / 2)  # sigma capped so that the kernel stays a 2-sigma Gaussian
    assert kernel[radius - 1] / kernel[radius] == pytest.approx(math.exp(-0.5 / capped**2))


def test_convolution_matrix_by_hand() -> None:
    kernel = np.array([0.25, 0.5, 0.25])
    line = convolution_matrix(4, kernel, circular=False)
    expected = np.array(
        [[0.5, 0.25, 0, 0], [0.25, 0.5, 0.25, 0], [0, 0.25, 0.5, 0.25], [0, 0, 0.25, 0.5]], dtype=np.float32
    )
    np.testing.assert_array_equal(line, expected)
    circle = convolution_matrix(4, kernel, circular=True)
    expected[0, 3] = expected[3, 0] = 0.25
    np.testing.assert_array_equal(circle, expected)
    assert line.dtype == circle.dtype == np.float32


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_convolve_axis_equals_np_convolve_on_a_line(axis: int) -> None:
    rng = np.random.default_rng(axis)
    kernel = gaussian_kernel(1.3, 4)
    line = rng.random(9)
    shape = [1, 1, 1]
    shape[axis] = 9
    values = line.reshape(shape).astype(np.float32)
    got = convolve_axis(values, kernel, axis, circular=False).reshape(-1)
    np.testing.assert_allclose(got, np.convolve(line, kernel, mode="same"), rtol=1e-6, atol=1e-7)
    # with a constant outside: the line padded with it
    padded = np.concatenate([np.full(4, 0.25), line, np.full(4, 0.25)])
    got = convolve_axis(values, kernel, axis, circular=False, outside=0.25).reshape(-1)
    np.testing.assert_allclose(got, np.convolve(padded, kernel, mode="same")[4:-4], rtol=1e-6, atol=1e-7)


def test_circular_convolution_wraps() -> None:
    values = one_hot((10, 1, 1), (0, 0, 0))
    got = convolve_axis(values, np.array([0.25, 0.5, 0.25]), 0, circular=True).reshape(-1)
    expected = np.zeros(10, dtype=np.float32)
    expected[[9, 0, 1]] = [0.25, 0.5, 0.25]
    np.testing.assert_array_equal(got, expected)
    # a kernel wider than the circle: its taps wrap more than once and add up per cell
    kernel = np.array([0.1, 0.2, 0.4, 0.2, 0.1])
    got = convolve_axis(one_hot((3, 1, 1), (0, 0, 0)), kernel, 0, circular=True).reshape(-1)
    np.testing.assert_allclose(got, [0.4, 0.2 + 0.1, 0.1 + 0.2], rtol=1e-6)
    assert got.sum() == pytest.approx(1.0)


@pytest.mark.parametrize(("n", "sigma", "circular"), [(48, 1.3, False), (360, 12.0, True), (5, 3.0, True)])
def test_convolve_axis_is_a_convolution(n: int, sigma: float, circular: bool) -> None:
    rng = np.random.default_rng(n)
    values = rng.random((n, 3, 4)).astype(np.float32)
    kernel = gaussian_kernel(sigma, 40)
    for axis in (0, 1, 2):
        lines = np.moveaxis(values, axis, 0).astype(np.float64)
        m, radius = lines.shape[0], len(kernel) // 2
        expected = np.zeros_like(lines)
        for k in range(-radius, radius + 1):
            if circular:
                expected += kernel[radius + k] * np.roll(lines, k, axis=0)
            else:
                shifted = np.full_like(lines, 0.25)  # the outside value
                if abs(k) < m:
                    src = lines[max(0, -k) : m - max(0, k)]
                    shifted[max(0, k) : m - max(0, -k)] = src
                expected += kernel[radius + k] * shifted
        got = convolve_axis(values, kernel, axis, circular=circular, outside=0.25)
        np.testing.assert_allclose(np.moveaxis(got, axis, 0), expected, rtol=1e-5, atol=1e-6)
    assert abs(float(convolve_axis(values, kernel, 0, circular=True).sum() - values.sum())) < 1e-2


# -- the blur --------------------------------------------------------------------------------------
def test_blur_sigmas_by_hand() -> None:
    # 0.5 m = 10 cells of 5 cm, x 0.3 = 3 cells, with a floor of 4: hypot(3, 4) = 5
    sigma_xy, sigma_t = blur_sigmas(
        0.3, 0.4, -math.radians(20.0), resolution=0.05, dtheta=math.radians(1.0),
        motion_blur=0.3, floor_cells=4.0, floor_heading_cells=0.0,
    )  # fmt: skip
    assert sigma_xy == pytest.approx(5.0) and sigma_t == pytest.approx(6.0)  # |-20| x 0.3 degree cells
    # the heading motion model's own fraction of the rotation: 20 x 0.6 = 12 cells, hypot(12, 5) = 13
    sigma_xy, sigma_t = blur_sigmas(
        0.3, 0.4, -math.radians(20.0), resolution=0.05, dtheta=math.radians(1.0),
        motion_blur=0.3, rotation_blur=0.6, floor_cells=4.0, floor_heading_cells=5.0,
    )  # fmt: skip
    assert sigma_xy == pytest.approx(5.0) and sigma_t == pytest.approx(13.0)


def blur_cube(
    cube: np.ndarray,
    sigma_xy: float,
    sigma_t: float,
    *,
    normalised: bool,
    l_min: float = -30.0,
    l_max: float = 30.0,
) -> None:
    blur(
        cube,
        sigma_xy,
        sigma_t,
        max_cells=4,
        max_heading_cells=8,
        normalised=normalised,
        l_min=np.float32(l_min),
        l_max=np.float32(l_max),
        buffer=np.empty_like(cube),
    )


def test_blur_spreads_a_one_hot_belief_symmetrically_and_keeps_its_maximum_at_zero() -> None:
    cube = np.full((8, 9, 9), -30.0, dtype=np.float32)
    cube[0, 4, 4] = 0.0
    blur_cube(cube, 1.0, 1.0, normalised=True)
    assert np.unravel_index(np.argmax(cube), cube.shape) == (0, 4, 4) and cube.max() == 0.0
    np.testing.assert_allclose(cube[:, ::-1, :], cube, atol=1e-5)  # symmetric in x, in y
    np.testing.assert_allclose(cube[:, :, ::-1], cube, atol=1e-5)
    np.testing.assert_allclose(cube[1], cube[7], atol=1e-5)  # and around the heading circle
    assert cube[0, 4, 5] > cube[0, 4, 6] > cube[0, 4, 8] >= -30.0


def test_blur_of_uniform_prior_odds_is_the_prior_and_small_sigmas_do_nothing() -> None:
    cube = np.zeros((8, 5, 4), dtype=np.float32)  # odds 1 everywhere, as outside the map
    blur_cube(cube, 1.5, 2.0, normalised=False)
    np.testing.assert_allclose(cube, 0.0, atol=1e-6)
    rng = np.random.default_rng(0)
    cube = rng.normal(size=(8, 5, 4)).astype(np.float32)
    before = cube.copy()
    blur_cube(cube, 0.19, 0.19, normalised=False)
    np.testing.assert_array_equal(cube, before)


def test_blur_clamps_to_the_bounds() -> None:
    cube = np.full((4, 5, 5), -3.0, dtype=np.float32)
    cube[0, 2, 2] = 3.0
    blur_cube(cube, 1.0, 0.0, normalised=False, l_min=-1.0, l_max=1.0)
    assert cube.min() >= -1.0 and cube.max() == 1.0  # the peak's odds, blurred, still above e
    assert cube[1:, 2, 2] == pytest.approx(-1.0, abs=1e-6)  # unblurred slices: e^-3 raised to the floor
