"""The coarse cube of a lost filter (vizloc_bayes.lost): which cubes use it, the fine cells' values from the
coarse ones, the hand-over to the fine cube, and a walk from lost that it locates."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.vizloc_bayes.test_window import walk
from vizloc_bayes import lost
from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.params import BEST
from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.geometry import wrap_angle
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.sensor.eq4 import image_beacons
from vizloc_sim.simulator import SimParams, simulate

#: The best preset with the coarse cube while lost on every cube, on a small SPL cube (60 x 40 x 90;
#: its coarse cube 30 x 20 x 45).
SMALL = replace(
    BEST, resolution=0.15, angle_resolution_deg=4.0, window_min_cells=0, coarse_factor=2, coarse_min_cells=0
)
CAMERA = Camera(L=6.0)


@pytest.fixture(scope="module")
def spl_grid() -> BayesGrid:
    return BayesGrid(load_map("spl"), CAMERA, SMALL)


def test_the_best_preset_starts_lost_on_the_coarse_cube_of_the_spl_field_only() -> None:
    """The SPL cube (7,776,000 cells) yes; the large map's (4,008,960) and robocup's (1,002,240) no: their
    steps are as before."""
    for cells, applies in ((1_002_240, False), (4_008_960, False), (7_776_000, True)):
        assert lost.applies(BEST, cells) == applies, cells
    assert not lost.applies(replace(BEST, coarse_factor=1), 7_776_000)
    assert not lost.applies(replace(BEST, window_margin=-1), 7_776_000)
    assert BayesGrid(load_map("robocup"), Camera(), replace(BEST, resolution=0.2))._lost is None


def test_the_coarse_cube_has_cells_f_times_as_large_and_a_wider_deviation() -> None:
    """Cells, limits and floors in coarse cells; the deviation: 0.7 px and one degree of a 60-degree,
    80-pixel camera (4/3 px) in quadrature."""
    coarse = lost.coarse_params(replace(BEST, coarse_factor=2), Camera())
    assert (coarse.resolution, coarse.angle_resolution_deg) == (0.1, 2.0)
    assert coarse.coarse_factor == 1 and coarse.window_margin == -1
    assert coarse.blur_max_cells == 5 and coarse.blur_max_heading_cells == 23
    assert coarse.blur_floor_cells == pytest.approx(0.05) and coarse.blur_floor_deg == BEST.blur_floor_deg
    assert coarse.sensor.sigma == pytest.approx(math.hypot(0.7, 4.0 / 3.0))
    assert coarse.estimate_window_cells == 2


@pytest.mark.parametrize(("map_name", "resolution"), [("spl", 0.15), ("robocup", 0.1)])
def test_each_fine_cell_takes_its_coarse_cells_value(map_name: str, resolution: float) -> None:
    """Fine cell (h, i, j), logical order, is coarse cell (h // 2, i // 2, j // 2), on a rolled coarse cube
    and where the fine cells are odd in number (robocup at 10 cm: 29 x 24)."""
    grid = BayesGrid(load_map(map_name), Camera(), replace(SMALL, resolution=resolution))
    phase = grid._lost
    assert phase is not None and phase.active
    coarse = phase.grid
    rng = np.random.default_rng(7)
    coarse.logodds[:] = rng.uniform(-20.0, 0.0, size=coarse.shape).astype(np.float32)
    coarse.motion.offset = 5
    fine = grid.logical_logodds()
    assert fine.shape == grid.shape
    expected = coarse.logical_logodds()
    h, i, j = np.meshgrid(np.arange(grid.nt), np.arange(grid.nx), np.arange(grid.ny), indexing="ij")
    np.testing.assert_array_equal(fine, expected[h // 2, i // 2, j // 2])
    theta = 1.0
    got = grid.belief_slice(theta)
    np.testing.assert_array_equal(
        got, np.repeat(np.repeat(coarse.belief_slice(theta), 2, 0), 2, 1)[: grid.nx, : grid.ny]
    )


def test_the_hand_over_keeps_the_coarse_belief_on_its_union_and_the_floor_elsewhere(
    spl_grid: BayesGrid,
) -> None:
    """settle: inside the union the coarse values (below window_level: the floor), outside it the floor; the
    offset and residuals in fine cells; the region the union's; the estimate within a coarse cell of the
    coarse one."""
    grid = spl_grid
    grid.reset()
    phase = grid._lost
    assert phase is not None and phase.active
    coarse = phase.grid
    floor = grid.log_floor
    coarse.logodds.fill(floor)
    coarse.logodds[10:13, 4:8, 6:9] = np.linspace(-25.0, 0.0, 36, dtype=np.float32).reshape(3, 4, 3)
    coarse.motion.offset = 3
    coarse.motion.residual_xy[:] = np.arange(coarse.nt * 2).reshape(-1, 2) / 100.0
    before = coarse.estimate()
    phase.settle(grid, (4, 8, 6, 9))
    assert not phase.active
    level = np.float32(math.log(grid.params.window_level))
    cube = grid.logodds
    assert grid._region == (8, 16, 12, 18)
    outside = np.ones(grid.shape[1:], dtype=bool)
    outside[8:16, 12:18] = False
    assert np.all(cube[:, outside] == floor)
    part = cube[:, 8:16, 12:18]
    source = coarse.logodds[:, 4:8, 6:9]
    k, i, j = np.meshgrid(np.arange(grid.nt), np.arange(8), np.arange(6), indexing="ij")
    expected = source[k // 2, i // 2, j // 2]
    np.testing.assert_array_equal(part, np.where(expected < level, floor, expected))
    assert grid.motion.offset == 6 and grid.motion.residual_theta == -0.5
    np.testing.assert_array_equal(grid.motion.residual_xy[7], 2 * coarse.motion.residual_xy[3])
    after = grid.estimate()
    assert np.hypot(*(after.pose[:2] - before.pose[:2])) < coarse.resolution
    assert abs(float(wrap_angle(after.pose[2] - before.pose[2]))) <= coarse.dtheta


def test_reset_and_initialize_switch_the_coarse_cube_on_and_off(spl_grid: BayesGrid) -> None:
    grid = spl_grid
    phase = grid._lost
    assert phase is not None
    grid.initialize(np.array([4.0, 3.0, 0.5]), np.diag([0.01, 0.01, 0.01]))
    assert not phase.active and "coarse" not in grid.metrics()
    grid.reset()
    assert phase.active and grid.metrics()["coarse"] == 1.0
    assert np.all(grid.logodds == grid.log_floor)  # what the hand-over leaves outside its region


@pytest.mark.parametrize("seed", [0, 5])
def test_a_walk_from_lost_is_located_on_the_coarse_cube_then_tracked_on_the_fine_one(
    spl_grid: BayesGrid, seed: int
) -> None:
    """The walk of 30 images from lost: the first images on the coarse cube, then the fine one, and the last
    five estimates within 25 cm and 15 degrees of the truth, as without the coarse cube (on this cube of
    15 cm cells, the coarse one's of 30 cm, seeds 2, 3 and 7 of 0-7 stay coarse for 20 images or more)."""
    grid = spl_grid
    grid.reset()
    field = grid.field
    plain = BayesGrid(field, CAMERA, replace(SMALL, coarse_factor=1), observation=grid.observation)
    phase = grid._lost
    assert phase is not None
    sim = walk(field, CAMERA, seed, 30)
    truth = [s.truth for s in simulate(field, "random_walk", _sim_params(), seed, 30)]
    coarse_images = 0
    for n, (increment, image) in enumerate(sim):
        coarse_images += phase.active
        grid.step(increment, image)
        plain.step(increment, image)
        if n >= 25:
            for core in (grid, plain):
                pose = core.estimate().pose
                assert np.hypot(*(pose[:2] - truth[n][:2])) < 0.25, (n, core is grid)
                assert abs(float(wrap_angle(pose[2] - truth[n][2]))) < math.radians(15.0), (n, core is grid)
    assert 1 <= coarse_images < 20
    assert not phase.active


def _sim_params() -> SimParams:
    """The simulator of :func:`tests.vizloc_bayes.test_window.walk`."""
    from vizloc_msgs_py.noise import ImageNoise

    return SimParams(
        motion_noise_trans=0.3, motion_noise_rot=0.3, image_noise=ImageNoise(0.2, 4, 0.001), camera=CAMERA
    )


@pytest.mark.parametrize("cell", [(37, 20, 11), (10, 30, 20), (20, 10, 10), (70, 30, 30)])
def test_the_lost_estimate_is_found_in_fine_cells(spl_grid: BayesGrid, cell: tuple[int, int, int]) -> None:
    """A belief flat on the coarse cell of a pose and its neighbours, and the ideal image of that pose (a
    fine cell's centre, seeing 3 or 4 beacons; with 1 or 2 a single image leaves a line of poses): the estimate (in fine cells round the coarse mode)
    within half a fine cell and one fine heading of it, where the coarse cube's own is a coarse cell's
    centre."""
    grid = spl_grid
    grid.reset()
    phase = grid._lost
    assert phase is not None
    coarse = phase.grid
    h, i, j = cell
    pose = (float(grid.xs[i]), float(grid.ys[j]), float(grid.thetas[h]))
    image = ideal_image(grid.field, pose, CAMERA)
    assert len(image_beacons(image)[0]) >= 3
    coarse.logodds.fill(grid.log_floor)
    coarse.logodds[
        (h // 2 - 1) % coarse.nt : h // 2 + 2, i // 2 - 1 : i // 2 + 2, j // 2 - 1 : j // 2 + 2
    ] = 0.0
    coarse.logodds[h // 2, i // 2, j // 2] = 0.5  # the coarse mode: the pose's coarse cell
    coarse._peaks = None
    got = phase._refined(grid, coarse.logodds.copy(), image).pose
    assert np.hypot(got[0] - pose[0], got[1] - pose[1]) < grid.resolution / 2
    assert abs(float(wrap_angle(got[2] - pose[2]))) <= grid.dtheta
