"""The grid Bayes core composed: odds arithmetic, the motion shift, the fast path against the reference.

The pieces have their own tests (test_motion.py, test_estimation.py); here the cube as a whole.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from tests.vizloc_bayes.reference import ReferenceGrid
from vizloc_bayes.grid import BayesGrid, floored_log_odds_of, log_odds_of, logit
from vizloc_bayes.params import BEST, PAPER, PAPER_SENSOR, ROBUST, BayesParams, preset
from vizloc_msgs_py.camera import Camera, grid_pixels, ideal_image, ideal_pixels
from vizloc_msgs_py.errors import ImageError, ParameterError
from vizloc_msgs_py.geometry import compose, relative_motion
from vizloc_msgs_py.map_model import FieldMap, load_map, map_from_dict
from vizloc_msgs_py.noise import ImageNoise, apply_noise

PALETTE = {f"c{k}": {"id": k, "rgb": [10 * k, 0, 0]} for k in range(1, 7)}


def random_map(
    rng: np.random.Generator, n_beacons: int, n_colours: int, size: tuple[float, float] = (1.0, 0.8)
) -> FieldMap:
    """Beacons on the border and inside; colours reused so that some appear 1, 2 or 3+ times."""
    beacons = []
    for k in range(n_beacons):
        beacons.append(
            {
                "id": k + 1,
                "position": [float(rng.uniform(0, size[0])), float(rng.uniform(0, size[1]))],
                "colour": f"c{1 + k % n_colours}",
            }
        )
    return map_from_dict({"name": "random", "size": list(size), "colours": PALETTE, "beacons": beacons})


def tiny_map() -> FieldMap:
    """0.2 m x 0.1 m, one beacon on the right edge, at the height of the cell centres."""
    return map_from_dict(
        {
            "name": "tiny",
            "size": [0.2, 0.1],
            "colours": {"red": {"id": 7, "rgb": [255, 0, 0]}},
            "beacons": [{"id": 1, "position": [0.2, 0.05], "colour": "red"}],
        }
    )


def image_with(pixels: dict[int, int], width: int = 80) -> np.ndarray:
    image = np.zeros(width, dtype=np.uint8)
    for pixel, colour in pixels.items():
        image[pixel] = colour
    return image


#: The image noise of the walks below: P_offset 0.2 (up to 4 pixels), P_mutation 0.001.
WALK_NOISE = ImageNoise(0.2, 4, 0.001)


def noisy_image(
    field: FieldMap,
    pose: np.ndarray,
    rng: np.random.Generator,
    noise: ImageNoise = WALK_NOISE,
    camera: Camera | None = None,
) -> np.ndarray:
    """The image ``pose`` sees on ``field`` through ``camera`` (default: the default one), with ``noise``
    drawn from ``rng``."""
    return apply_noise(ideal_image(field, tuple(pose), camera or Camera()), noise, field.colour_ids, rng)


# -- camera fast path ---------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(5))
def test_grid_pixels_equals_ideal_pixels(seed: int) -> None:
    rng = np.random.default_rng(seed)
    field = random_map(rng, int(rng.integers(1, 16)), int(rng.integers(1, 7)))
    camera = Camera(alpha=math.radians(rng.uniform(20, 120)), L=float(rng.uniform(0.3, 1.5)))
    xs, ys = rng.uniform(0, 1.0, 7), rng.uniform(0, 0.8, 5)
    thetas = rng.uniform(-4, 4, 11)
    thetas[:3] = [0.0, math.pi, -math.pi / 2]
    grid = grid_pixels(field.beacon_xy, xs, ys, thetas, camera)
    t, x, y = np.meshgrid(thetas, xs, ys, indexing="ij")
    plain = ideal_pixels(field.beacon_xy, np.stack([x.ravel(), y.ravel(), t.ravel()], axis=1), camera)
    assert grid.shape == (11, 7, 5, len(field.beacons))
    assert np.array_equal(grid.reshape(-1, len(field.beacons)), plain)
    assert (grid >= 0).any()


def test_bad_image_is_refused() -> None:
    grid = BayesGrid(tiny_map(), params=BayesParams(resolution=0.1, angle_resolution_deg=90))
    with pytest.raises(ImageError, match="shape"):
        grid.update(np.zeros(79, dtype=np.uint8))
    with pytest.raises(ImageError, match="uint8"):
        grid.update(np.zeros(80, dtype=np.int64))


# -- odds arithmetic by hand -------------------------------------------------------------------
def test_odds_arithmetic_on_a_tiny_cube() -> None:
    # 2 x 1 cells (centres (0.05, 0.05), (0.15, 0.05)) x 4 headings (0, 90, 180, 270 degrees).
    # Heading 0 sees the beacon dead ahead: pixel floor(80 * 30/60) = 40. The others see nothing.
    grid = BayesGrid(tiny_map(), params=BayesParams(resolution=0.1, angle_resolution_deg=90))
    assert grid.shape == (4, 2, 1)
    floor, ceiling = logit(1e-6), logit(0.999999)
    assert ceiling == pytest.approx(13.815510, abs=1e-5)

    grid.update(image_with({41: 7}))  # d = 1 at heading 0: p = e^-1; elsewhere d = 80: p clamps to 1e-6
    r_obs = math.exp(-1) / (1 - math.exp(-1))
    cube = grid.logical_logodds()
    np.testing.assert_allclose(cube[0], math.log(r_obs), rtol=1e-5)
    np.testing.assert_allclose(cube[1:], floor, rtol=1e-5)

    grid.update(image_with({40: 7}))  # d = 0: p clamps to 0.999999; elsewhere once more 1e-6
    cube = grid.logical_logodds()
    np.testing.assert_allclose(cube[0], math.log(r_obs) + ceiling, rtol=1e-5)
    np.testing.assert_allclose(cube[1:], floor, rtol=1e-5)  # clamped, not 2 * floor

    grid.update(np.zeros(80, dtype=np.uint8))  # empty image: d = 0 where nothing is seen
    cube = grid.logical_logodds()
    np.testing.assert_allclose(cube[0], math.log(r_obs) + ceiling + floor, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(cube[1:], 0.0, atol=1e-5)  # floor + ceiling

    wide_sensor = replace(PAPER_SENSOR, scale=2.0**2)  # the paper's s = 2 pixels: exp(-d^2 / s^2)
    wide = BayesGrid(
        tiny_map(), params=BayesParams(resolution=0.1, angle_resolution_deg=90, sensor=wide_sensor)
    )
    wide.update(image_with({41: 7}))
    p = math.exp(-1 / 4)
    np.testing.assert_allclose(wide.logical_logodds()[0], math.log(p / (1 - p)), rtol=1e-5)


# -- motion ------------------------------------------------------------------------------
def hot_grid(h: int, i: int, j: int, **kw: Any) -> BayesGrid:
    grid = BayesGrid(load_map("robocup"), params=BayesParams(**kw))
    grid.logodds.fill(-5.0)
    grid.logodds[h, i, j] = 5.0
    return grid


def hot_cell(grid: BayesGrid) -> tuple[int, int, int]:
    cube = grid.logical_logodds()
    h, i, j = np.unravel_index(int(np.argmax(cube)), cube.shape)
    assert cube[h, i, j] == 5.0 and np.count_nonzero(cube == 5.0) == 1
    return int(h), int(i), int(j)


@pytest.mark.parametrize("heading_deg", [0, 90, 180, 270, 30, 135, 225, 333])
def test_shift_moves_a_hot_cell_where_the_motion_says(heading_deg: int) -> None:
    start = (20, 24)
    grid = hot_grid(heading_deg, *start)
    theta = math.radians(heading_deg)
    forward, lateral = 0.10, 0.05  # 2 cells forward, 1 to the left
    grid.predict((forward, lateral, 0.0))
    expected_x = start[0] + (forward * math.cos(theta) - lateral * math.sin(theta)) / 0.05
    expected_y = start[1] + (forward * math.sin(theta) + lateral * math.cos(theta)) / 0.05
    assert hot_cell(grid) == (heading_deg, round(expected_x), round(expected_y))


@pytest.mark.parametrize("heading_deg", [0, 60, 200])
def test_sub_cell_steps_are_not_lost(heading_deg: int) -> None:
    grid = hot_grid(heading_deg, 10, 10)
    theta = math.radians(heading_deg)
    step = 0.3 * 0.05  # 0.3 cell per step: a plain rounding shift would never move
    for n in range(1, 21):
        grid.predict((step, 0.0, 0.0))
        _, i, j = hot_cell(grid)
        assert abs(i - (10 + 0.3 * n * math.cos(theta))) <= 0.5 + 1e-9
        assert abs(j - (10 + 0.3 * n * math.sin(theta))) <= 0.5 + 1e-9
    assert (i, j) != (10, 10)


def test_rotation_rolls_headings_with_remainder_then_translation_uses_the_new_heading() -> None:
    grid = hot_grid(10, 20, 20)
    for n in range(1, 9):
        grid.predict((0.0, 0.0, math.radians(2.5)))  # 2.5 cells of heading per step
        h, i, j = hot_cell(grid)
        assert abs(h - (10 + 2.5 * n)) <= 0.5 and (i, j) == (20, 20)
    assert h == 30
    grid.predict((0.0, 0.0, math.radians(60.0)))
    grid.predict((0.25, 0.0, 0.0))  # heading 90 degrees: +5 cells in y
    assert hot_cell(grid) == (90, 20, 25)
    grid.predict((-0.25, 0.0, math.radians(-450.0)))  # back down, then -450 = -90 degrees
    assert hot_cell(grid) == (0, 20, 20)


def test_cells_entering_from_outside_take_the_prior() -> None:
    grid = BayesGrid(load_map("robocup"), params=PAPER)
    grid.logodds.fill(-7.0)
    grid.predict((0.10, 0.0, 0.0))  # heading 0: +2 cells in x
    cube = grid.logical_logodds()
    np.testing.assert_array_equal(cube[0, :2, :], 0.0)
    np.testing.assert_array_equal(cube[0, 2:, :], -7.0)
    np.testing.assert_array_equal(cube[180, -2:, :], 0.0)  # heading 180 moves -x
    np.testing.assert_array_equal(cube[90, :, :2], 0.0)
    floor = BayesGrid(load_map("robocup"), params=BayesParams(entering_probability=1e-6))
    floor.logodds.fill(-7.0)
    floor.predict((0.10, 0.0, 0.0))
    np.testing.assert_allclose(floor.logical_logodds()[0, :2], logit(1e-6))


# -- fast == reference ------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(3))
def test_fast_path_equals_reference_on_random_runs(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    field = random_map(rng, int(rng.integers(3, 10)), int(rng.integers(1, 5)), size=(0.8, 0.6))
    camera = Camera(L=1.0)
    s = float(rng.choice([1.0, 3.0]))
    params = BayesParams(
        resolution=0.1,
        angle_resolution_deg=15.0,
        sensor=replace(PAPER_SENSOR, scale=s**2, penalty=float(rng.choice([80.0, 25.0]))),
    )
    fast = BayesGrid(field, camera, params)
    slow = ReferenceGrid(field, camera, params)
    assert fast.shape == slow.logodds.shape
    pose = np.array([0.4, 0.3, 0.0])
    spread = 0.0
    for _ in range(6):
        increment = np.array([rng.uniform(-0.15, 0.25), rng.uniform(-0.05, 0.05), rng.uniform(-1.0, 1.0)])
        pose = compose(pose, increment)
        image = noisy_image(field, pose, rng, ImageNoise(0.3, 3, 0.005), camera)
        fast.step(increment, image)
        slow.predict(increment)
        slow.update(image)
        np.testing.assert_allclose(fast.logical_logodds(), slow.logodds, rtol=1e-4, atol=2e-4)
        spread = max(spread, float(np.ptp(slow.logodds)))
    assert spread > 1.0  # the run did something


# -- localization ---------------------------------------------------------------------------
@pytest.mark.parametrize("p_max", [0.999999, 1.0 - 1e-12])
def test_fig2_run_noise_free_true_cell_most_probable_within_4_images(p_max: float) -> None:
    """The paper's Fig. 2: observe, forward 10 cells, turn 45 degrees until a new beacon shows.

    The start pose and motions are exact cell multiples, so the true cell is a cell of the
    cube. With the paper's ceiling (0.999999) one perfect image saturates a cell, so the true
    cell is *a* most probable cell, tied with a few; with a higher ceiling, with fewer.
    """
    field, camera = load_map("robocup"), Camera()
    grid = BayesGrid(field, camera, BayesParams(cube_p_max=p_max))
    pose = np.array([1.225, 1.175, math.pi])  # cell (24, 23), heading 180: facing beacon L
    commands = [(0.0, 0.0), (0.50, 0.0), (0.0, math.radians(45.0)), (0.0, math.radians(45.0))]
    ties = []
    for forward, turn in commands:
        new = compose(pose, (forward, 0.0, turn))
        grid.step(relative_motion(pose, new), ideal_image(field, tuple(new), camera))
        pose = new
        cube = grid.logical_logodds()
        truth = (round(math.degrees(pose[2])) % 360, int(pose[0] / 0.05), int(pose[1] / 0.05))
        ties.append(int(np.count_nonzero(cube >= cube[truth])) if cube[truth] >= cube.max() else None)
    assert ties[-1] is not None, "the true cell is not the most probable after 4 images"
    assert ties[-1] <= (20 if p_max < 0.9999999 else 5), ties
    # The estimate is (within its window refinement) one of the tied cells: all fit every image.
    estimate = grid.estimate()
    cube = grid.logical_logodds()
    h, i, j = np.nonzero(cube >= cube.max() - 1e-3)
    near = np.hypot(grid.xs[i] - estimate.pose[0], grid.ys[j] - estimate.pose[1]) <= 0.075
    turn = np.abs(np.remainder(grid.thetas[h] - estimate.pose[2] + math.pi, 2 * math.pi) - math.pi)
    assert np.any(near & (turn <= math.radians(3.0)))


# -- estimate, particles, reset, views ----------------------------------------------------------
def test_initialize_estimate_particles_reset() -> None:
    grid = BayesGrid(load_map("robocup"), params=PAPER)
    pose = np.array([1.02, 0.73, math.radians(-100.0)])
    grid.initialize(pose, np.diag([0.05**2, 0.05**2, math.radians(5) ** 2]))
    estimate = grid.estimate()
    assert math.hypot(*(estimate.pose[:2] - pose[:2])) < 0.03
    assert abs(math.remainder(estimate.pose[2] - pose[2], 2 * math.pi)) < math.radians(1.0)
    assert np.all(np.linalg.eigvalsh(estimate.cov) > 0)
    particles = grid.particles(300)
    assert particles.shape == (300, 3)
    assert np.all(np.hypot(particles[:, 0] - pose[0], particles[:, 1] - pose[1]) < 0.15)
    assert len(grid.particles(10**9)) == grid.params.top_k
    slice_ = grid.belief_slice(pose[2])
    assert slice_.shape == (grid.nx, grid.ny) and 0.0 < slice_.min() <= slice_.max() < 1.0
    assert np.unravel_index(np.argmax(slice_), slice_.shape) == (int(pose[0] / 0.05), int(pose[1] / 0.05))
    metrics = grid.metrics()
    assert metrics["max_probability"] > 0.99 and metrics["floor_fraction"] > 0.9
    grid.reset()
    assert not grid.logodds.any()
    assert grid.metrics()["mode_cells"] == grid.size


@pytest.mark.parametrize("preset_name", ["paper", "best", "best with memory"])
def test_the_kept_slice_maxima_are_the_cubes_after_every_change(preset_name: str) -> None:
    """The slices' maxima the grid keeps from an update (for the estimate, particles, metrics and
    the next motion update) are always the cube's own: after a step, a step without motion, a
    motion update alone, a blur, a reset, an initialisation and new parameters; and the estimate,
    particles and metrics read from them equal those of maxima taken afresh."""
    from vizloc_bayes.estimation import slice_peaks

    field = load_map("robocup")
    params = {"paper": PAPER, "best": BEST, "best with memory": replace(BEST, memory=0.9)}[preset_name]
    grid = BayesGrid(field, Camera(), params)
    rng = np.random.default_rng(11)
    pose = np.array([1.0, 2.0, 0.3])

    def kept_are_the_cubes() -> None:
        np.testing.assert_array_equal(grid._slice_peaks(), slice_peaks(grid.logodds))

    def outputs() -> list[np.ndarray]:
        estimate = grid.estimate()
        metrics = np.array(list(grid.metrics().values()))
        return [estimate.pose, estimate.cov, grid.particles(300), metrics]

    for n in range(10):
        increment = np.array([0.1, 0.0, rng.uniform(-0.5, 0.5)])
        pose = compose(pose, increment)
        image = noisy_image(field, pose, rng)
        grid.step(increment, image)
        if params.normalised:
            assert grid._peaks is not None  # kept by the update
        kept_are_the_cubes()
        kept = outputs()
        grid._peaks = None  # taken afresh
        for got, fresh in zip(kept, outputs(), strict=True):
            np.testing.assert_array_equal(got, fresh)
        if n == 3:
            grid.step(np.zeros(3), image)  # no motion
            kept_are_the_cubes()
        if n == 5:
            grid.predict(increment)  # a motion update alone
            kept_are_the_cubes()
        if n == 6:
            grid.blur(1.0, 1.0)
            kept_are_the_cubes()
    for change in (
        grid.reset,
        lambda: grid.initialize(pose, np.diag([0.01, 0.01, 0.01])),
        lambda: grid.reconfigure(replace(params, cube_p_min=1e-3)),
    ):
        grid.step(np.array([0.1, 0.0, 0.2]), image)
        change()
        kept_are_the_cubes()


@pytest.mark.parametrize("preset_name", ["paper", "best"])
def test_metrics_read_only_the_live_slices_and_equal_the_whole_cube_sums(preset_name: str) -> None:
    """On a noisy walk (slices at the floor and above it, at varying shares), ``floor_fraction``
    and ``max_probability`` equal their whole-cube formulas. The best preset's walk has cubes with
    most cells above the floor and cubes with most at it: both ways of summing the belief."""
    field = load_map("robocup")
    params = PAPER if preset_name == "paper" else BEST
    grid = BayesGrid(field, Camera(), params)
    rng = np.random.default_rng(7)
    pose, dead_seen, live_shares = np.array([1.0, 2.0, 0.3]), set(), []
    for _ in range(12):
        increment = np.array([0.1, 0.0, rng.uniform(-0.5, 0.5)])
        pose = compose(pose, increment)
        image = noisy_image(field, pose, rng)
        grid.step(increment, image)
        cube = grid.logodds
        peaks = cube.reshape(grid.nt, -1).max(axis=1)
        dead_seen.add(bool((peaks <= grid.l_min).any()))
        live_shares.append(np.count_nonzero(cube > grid.l_min) / grid.size)
        metrics = grid.metrics()
        band = grid.l_min + np.float32(1e-3)
        assert metrics["floor_fraction"] == np.count_nonzero(cube <= band) / grid.size
        top = cube.max()
        whole = (
            1.0 / float(np.exp((cube - top).astype(np.float64)).sum())
            if params.normalised
            else 1.0 / (1.0 + math.exp(-float(top)))
        )
        assert metrics["max_probability"] == pytest.approx(whole, rel=1e-5)
    assert dead_seen == {True, False} or preset_name == "paper"  # the best preset's walk has both
    assert min(live_shares) < 0.5 < max(live_shares) or preset_name == "paper"


def test_max_probability_counts_the_cells_below_the_floor_after_a_motion_update_alone() -> None:
    """A motion update floors the cells relative to its new maximum, below the cube's floor: each such
    cell adds its own ``exp``, not the floor's (relative 1e-9; counting them at the floor is off by more)."""
    field = load_map("robocup")
    grid = BayesGrid(field, Camera(), BEST)
    rng = np.random.default_rng(3)
    pose, below = np.array([1.0, 2.0, 0.3]), 0
    for _ in range(8):
        image = noisy_image(field, pose, rng)
        grid.update(image)
        increment = np.array([0.1, 0.0, 0.2])
        pose = compose(pose, increment)
        grid.predict(increment)
        cube = grid.logodds
        below += int(np.count_nonzero(cube < grid.l_min))
        whole = 1.0 / float(np.exp(cube - cube.max()).sum(dtype=np.float64))  # float32 exp, as the metric's
        assert grid.metrics()["max_probability"] == pytest.approx(whole, rel=1e-9)
    assert below > 0


def test_core_imports_without_ros() -> None:
    code = (
        "import sys; import vizloc_bayes.grid, vizloc_bayes.motion, vizloc_bayes.estimation; "
        "bad = [m for m in sys.modules if m.startswith(('rclpy', 'geometry_msgs', 'sensor_msgs', 'nav_msgs'))]; "
        "assert not bad, bad"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


# -- beyond the paper: the normalised-posterior mode and the blur -----------------------------
def test_normalised_arithmetic_on_a_tiny_cube() -> None:
    # Heading 0 sees the beacon at pixel 40; the others see nothing (d = penalty = 80).
    params = BayesParams(resolution=0.1, angle_resolution_deg=90, normalised=True, belief_floor=1e-12)
    grid = BayesGrid(tiny_map(), params=params)
    log_p_min, floor = math.log(1e-6), math.log(1e-12)
    grid.update(image_with({41: 7}))  # d = 1: log p = -1; elsewhere log p clamps to log 1e-6
    cube = grid.logical_logodds()
    np.testing.assert_allclose(cube[0], 0.0, atol=1e-6)  # the maximum is moved to 0
    np.testing.assert_allclose(cube[1:], log_p_min + 1.0, rtol=1e-5)
    grid.update(image_with({41: 7}))
    np.testing.assert_allclose(grid.logical_logodds()[1:], 2 * (log_p_min + 1.0), rtol=1e-5)  # no clamp
    grid.update(image_with({41: 7}))
    np.testing.assert_allclose(grid.logical_logodds()[1:], floor, rtol=1e-5)  # 3 x -12.8 < the floor
    metrics = grid.metrics()
    assert metrics["max_probability"] == pytest.approx(0.5, rel=1e-4)  # two tied cells, the rest ~0
    assert metrics["floor_fraction"] == pytest.approx(6 / 8)

    faded = BayesGrid(tiny_map(), params=replace(params, memory=0.5))
    faded.update(image_with({41: 7}))
    faded.update(image_with({41: 7}))  # 0.5 x (-12.8) - 12.8
    np.testing.assert_allclose(faded.logical_logodds()[1:], 1.5 * (log_p_min + 1.0), rtol=1e-5)


@pytest.mark.parametrize(
    ("kw", "sensor_kw"),
    [
        ({"normalised": True, "motion_blur": 0.4, "blur_floor_cells": 0.5}, {"scale": 3.0**2, "p_min": 1e-3}),
        (
            {"normalised": True, "memory": 0.8, "blur_floor_deg": 20.0, "blur_max_heading_cells": 30},
            {"scale": 4.0},
        ),
        ({"motion_blur": 0.3, "blur_floor_deg": 10.0}, {}),  # the paper's odds with a blur
        ({"normalised": True}, {"model": "beacons", "p_min": 1e-10, "sigma": 2.0}),
        ({"cube_p_min": 1e-3, "cube_p_max": 0.999}, {"model": "beacons", "sigma": 1.0, "p_miss": 0.05}),
        # the robust preset as it is, on cells the reference can afford
        (
            {
                k: getattr(ROBUST, k)
                for k in ("normalised", "motion_blur", "blur_floor_cells", "blur_floor_deg")
            },
            {"scale": ROBUST.sensor.scale, "p_min": ROBUST.sensor.p_min},
        ),
    ],
)
def test_fast_path_equals_reference_with_normalised_mode_and_blur(
    kw: dict[str, Any], sensor_kw: dict[str, Any]
) -> None:
    rng = np.random.default_rng(7)
    field = random_map(rng, 8, 4, size=(0.8, 0.6))
    camera = Camera(L=1.0)
    sensor = replace(PAPER_SENSOR, penalty=25.0, **sensor_kw)
    params = BayesParams(resolution=0.1, angle_resolution_deg=15.0, sensor=sensor, **kw)
    fast, slow = BayesGrid(field, camera, params), ReferenceGrid(field, camera, params)
    pose = np.array([0.4, 0.3, 0.0])
    spread = 0.0
    for _ in range(5):
        increment = np.array([rng.uniform(0.0, 0.3), rng.uniform(-0.05, 0.05), rng.uniform(-1.0, 1.0)])
        pose = compose(pose, increment)
        image = noisy_image(field, pose, rng, ImageNoise(0.3, 3, 0.005), camera)
        fast.step(increment, image)
        slow.predict(increment)
        slow.update(image)
        # float32 odds span 1e-6..1e6 in the paper's mode: a blurred cell next to saturated ones
        # carries their rounding (measured up to 1e-3 in log-odds)
        atol = 5e-4 if params.normalised else 2e-3
        np.testing.assert_allclose(fast.logical_logodds(), slow.logodds, rtol=1e-4, atol=atol)
        spread = max(spread, float(np.ptp(slow.logodds)))
    assert spread > 1.0


def test_both_presets_recover_from_a_wrong_initial_pose_on_noise_free_images() -> None:
    """Belief concentrated on a wrong pose; noise-free images from the true one. Robust: the
    belief floor keeps the true cell alive and each image costs the wrong one at most
    log sensor.p_min (measured: 5 images). Paper: the clamps do the same (2 images); on the noisy
    kidnap bag the paper preset does not recover (test_bags)."""
    field, camera = load_map("robocup"), Camera()
    truth = np.array([0.725, 1.525, 0.3])
    wrong = (np.array([2.2, 0.6, 2.5]), np.diag([0.05**2, 0.05**2, math.radians(3) ** 2]))
    recovered = {}
    for name in ("robust", "paper"):
        grid = BayesGrid(field, camera, preset(name))
        grid.initialize(*wrong)
        pose = truth.copy()
        recovered[name] = None
        for n in range(1, 13):
            new = compose(pose, (0.05, 0.0, math.radians(10.0)))
            grid.step(relative_motion(pose, new), ideal_image(field, tuple(new), camera))
            pose = new
            estimate = grid.estimate().pose
            if math.hypot(*(estimate[:2] - pose[:2])) < 0.10 and recovered[name] is None:
                recovered[name] = n
    assert all(n is not None and n <= 8 for n in recovered.values()), recovered


def test_observation_cache_is_shared_between_equal_cubes_and_refused_otherwise() -> None:
    field = tiny_map()
    params = BayesParams(resolution=0.1, angle_resolution_deg=90)
    first = BayesGrid(field, params=params)
    key = BayesGrid.observation_key(field, first.camera, params)
    robust = replace(ROBUST, resolution=0.1, angle_resolution_deg=90)
    assert BayesGrid.observation_key(field, first.camera, robust) == key  # same cells and penalty
    shared = BayesGrid(field, params=robust, observation=first.observation)
    assert shared.observation is first.observation
    other = replace(params, sensor=replace(params.sensor, penalty=25.0))
    assert BayesGrid.observation_key(field, first.camera, other) != key
    with pytest.raises(ParameterError, match="observation: built for 8 cells and penalty 80"):
        BayesGrid(field, params=other, observation=first.observation)


def test_log_odds_of_equals_logit() -> None:
    p = np.array([1e-6, 0.1, 0.5, 0.9, 0.999999], dtype=np.float32)
    got = log_odds_of(np.log(p))
    np.testing.assert_allclose(got, [logit(float(v)) for v in p], rtol=1e-5)
    assert got.dtype == np.float32


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype == np.float32 and np.array_equal(a.view(np.int32), b.view(np.int32))


@pytest.mark.parametrize("size", [0, 1, 7, 16, 17, 63, 64, 65, 1000, 4099])
def test_floored_log_odds_of_is_log_odds_of_bit_for_bit_on_clamped_values(size: int) -> None:
    """Random likelihoods clamped as the sensor model clamps them, mostly at the floor, some above, some
    at the ceiling: every length around the SIMD widths."""
    rng = np.random.default_rng(size)
    sensor = PAPER_SENSOR
    log_p = (-rng.exponential(4.0, size) * rng.integers(0, 2, size)).astype(np.float32)
    log_p[rng.random(size) < 0.7] = -100.0
    sensor.clamp(log_p)
    floor = sensor.clamp(np.full(1, -np.inf, dtype=np.float32))[0]
    assert np.count_nonzero(log_p == floor) >= 0.5 * size
    expected = log_odds_of(log_p.copy())
    got = floored_log_odds_of(log_p, floor)
    assert same_bits(got, expected)
    assert got is log_p


def test_floored_log_odds_of_is_log_odds_of_bit_for_bit_on_the_papers_images() -> None:
    """The paper's likelihood of every cell of a 10 cm x 10 cm x 5 degree robocup cube, for noisy
    images along a walk (beacons seen, and none)."""
    field = load_map("robocup")
    params = replace(PAPER, resolution=0.1, angle_resolution_deg=5.0)
    grid = BayesGrid(field, params=params)
    rng = np.random.default_rng(3)
    noise = ImageNoise(p_offset=0.2, max_offset=4, p_mutation=0.001)
    floor = grid._log_p_floor
    assert floor == np.float32(math.log(PAPER_SENSOR.p_min))
    images = [np.zeros(80, dtype=np.uint8)]
    for _ in range(12):
        pose = (rng.uniform(0.2, 2.7), rng.uniform(0.2, 2.2), rng.uniform(-math.pi, math.pi))
        images.append(apply_noise(ideal_image(field, pose, grid.camera), noise, field.colour_ids, rng))
    for image in images:
        log_p = PAPER_SENSOR.clamp(PAPER_SENSOR.grid_log_likelihoods(grid.observation, image))
        assert same_bits(floored_log_odds_of(log_p.copy(), floor), log_odds_of(log_p.copy()))


def test_rolled_cube_reports_logical_headings() -> None:
    """After a rotation the data stay in place and the offset moves: the estimate, the particles
    and the belief slice still name the logical heading."""
    grid = hot_grid(10, 20, 24, estimate_window_cells=0, estimate_window_deg=0.0)
    grid.predict((0.0, 0.0, math.radians(30.0)))
    assert grid.motion.offset == 30 and grid.logodds[10, 20, 24] == 5.0  # physical slice 10 = logical 40
    estimate = grid.estimate()
    np.testing.assert_allclose(estimate.pose, [grid.xs[20], grid.ys[24], math.radians(40.0)], atol=1e-12)
    np.testing.assert_allclose(grid.particles(1)[0], estimate.pose, atol=1e-12)
    assert np.argmax(grid.belief_slice(math.radians(40.0))) == 20 * grid.ny + 24
    assert grid.belief_slice(math.radians(10.0)).max() < 0.01


def test_the_default_grid_is_the_best_preset() -> None:
    assert BayesGrid(load_map("robocup")).params == BEST


def test_reconfigure_keeps_the_belief_unless_the_cells_change() -> None:
    field = load_map("robocup")
    grid = BayesGrid(field, params=BEST)
    grid.initialize(np.array([1.5, 1.2, 0.4]), np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2]))
    before = grid.estimate().pose
    assert grid.reconfigure(replace(BEST, translation_blur=0.5, estimate_window_cells=3))
    assert grid.params.translation_blur == 0.5
    np.testing.assert_allclose(grid.estimate().pose, before, atol=0.03)
    assert not grid.reconfigure(replace(BEST, angle_resolution_deg=2.0))
    assert grid.shape == (180, grid.nx, grid.ny) and grid.logodds.shape == grid.shape
    assert float(np.ptp(grid.logodds)) == 0.0  # position unknown


def test_the_spl_field_at_the_papers_resolution_is_a_cube_of_7_776_000_cells() -> None:
    """180 x 120 x 360 (the cube's shape from the map and the cells, without its sensor cache: a stand-in
    of that size; one of another size is refused)."""
    from types import SimpleNamespace

    field = load_map("spl")
    cells = SimpleNamespace(size=7_776_000, penalty=PAPER.sensor.penalty)
    grid = BayesGrid(field, Camera(L=6.0), PAPER, observation=cells)  # type: ignore[arg-type]
    assert grid.shape == (360, 180, 120)
    assert grid.size == 7_776_000
    with pytest.raises(ParameterError, match="the cube has 7776000"):
        BayesGrid(field, Camera(L=6.0), PAPER, observation=SimpleNamespace(size=7_776_001, penalty=80.0))  # type: ignore[arg-type]
