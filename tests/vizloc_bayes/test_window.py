"""The observation window of a large normalised cube (vizloc_bayes.window): the compiled loops against their
numpy forms bit for bit, the whole-cube fallback, the bound it rests on, and where the best preset applies it."""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np
import pytest

from tests.vizloc_bayes.test_observe import MODEL, cache_of, images_of, same_bits
from vizloc_bayes import drive, observe, window
from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.motion import MotionState
from vizloc_bayes.params import BEST
from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.geometry import relative_motion
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise
from vizloc_msgs_py.sensor.eq4 import image_beacons
from vizloc_sim.simulator import SimParams, simulate

compiled = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed or VIZLOC_NUMBA=0")

#: The best preset with the window on every cube, on a coarse SPL cube (60 x 40 x 90).
COARSE = replace(BEST, resolution=0.15, angle_resolution_deg=4.0, window_min_cells=0)


def walk(field, camera: Camera, seed: int, steps: int) -> list[tuple[np.ndarray, np.ndarray]]:
    sim = SimParams(
        motion_noise_trans=0.3, motion_noise_rot=0.3, image_noise=ImageNoise(0.2, 4, 0.001), camera=camera
    )
    out, previous = [], None
    for step in simulate(field, "random_walk", sim, seed, steps):
        out.append((np.zeros(3) if previous is None else relative_motion(previous, step.odom), step.image))
        previous = step.odom
    return out


@compiled
@pytest.mark.parametrize("margin", [0, 2, 50])
def test_support_boxes_compiled_are_the_numpy_ones(margin: int) -> None:
    rng = np.random.default_rng(margin)
    floor = np.float32(-27.0)
    cube = np.full((12, 9, 7), floor, dtype=np.float32)
    cube[3, 2:4, 5] = -1.0
    cube[4, 8, 0] = 0.0
    cube[7] = rng.uniform(-30.0, 0.0, size=(9, 7)).astype(np.float32)
    cube[9, 0, 0] = floor - 0.5  # below the floor: no support, but not uniform either
    level = np.float32(-20.0)
    expected = window.support_boxes_numpy(cube, level, margin)
    got = window.support_boxes(cube, level, margin)
    for a, b in zip(got, expected, strict=True):
        np.testing.assert_array_equal(a, b)
    boxes = expected[0]
    assert boxes[0].tolist() == [0, 0, 0, 0] and boxes[3].tolist() == [
        max(0, 2 - margin),
        min(9, 4 + margin),
        max(0, 5 - margin),
        min(7, 6 + margin),
    ]
    mask = window.window_mask(boxes, 9, 7)
    assert not (cube[~mask] > level).any()  # every cell above the level is in a window


@pytest.mark.parametrize("numba", [False, True])
def test_normalise_outside_holds_the_rest_at_the_floor(monkeypatch: pytest.MonkeyPatch, numba: bool) -> None:
    if numba and not jit.AVAILABLE:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(jit, "AVAILABLE", numba)
    rng = np.random.default_rng(5)
    floor, top = np.float32(-27.0), np.float32(-3.5)
    cube = rng.uniform(-40.0, 2.0, size=(6, 8, 5)).astype(np.float32)
    cube[2] = floor  # no window, at the floor: kept
    boxes = np.zeros((6, 4), dtype=np.int64)
    boxes[0] = (1, 4, 2, 5)
    boxes[4] = (0, 8, 0, 1)
    peaks, lows = cube.reshape(6, -1).max(axis=1), cube.reshape(6, -1).min(axis=1)
    mask = window.window_mask(boxes, 8, 5)
    expected = np.where(mask, np.clip(cube - top, floor, np.float32(0.0)), floor)
    window.normalise_outside(cube, boxes, peaks, lows, top, floor)
    assert same_bits(cube, expected)


def test_attainable_bounds_every_cells_log_likelihood() -> None:
    rng = np.random.default_rng(3)
    field = load_map("spl")
    camera = Camera(L=6.0)
    cache = cache_of(field, camera, resolution=0.3, step_deg=20.0)
    codes = observe.codes_of(cache)
    bounds = (np.float32(math.log(1e-6)), np.float32(math.log(0.999999)))
    for image in images_of(field, camera, rng, count=8):
        best = float(np.clip(cache.log_likelihood(image, MODEL), *bounds).max())
        assert best <= window.attainable(observe.tables(codes, image, MODEL), bounds) + 1e-5


def test_a_windowed_run_is_the_numpy_one_bit_for_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """Lost then tracking on the SPL field: the compiled window (observe_boxes) against the grid cache's
    log-likelihoods masked in numpy, cube and estimate at every step; the window is used (not the whole
    cube) once the belief has concentrated, and holds every cell outside it at the floor."""
    if not jit.AVAILABLE:
        pytest.skip("numba is not installed")
    field = load_map("spl")
    camera = Camera(L=6.0)
    fast = BayesGrid(field, camera, COARSE)
    monkeypatch.setattr(jit, "AVAILABLE", False)
    slow = BayesGrid(field, camera, COARSE, observation=fast.observation)
    assert fast._window_codes is not None and slow._window_codes is not None and slow._codes is None
    windowed = 0
    for increment, image in walk(field, camera, 3, 14):
        slow.step(increment, image)
        monkeypatch.setattr(jit, "AVAILABLE", True)
        fast.step(increment, image)
        monkeypatch.setattr(jit, "AVAILABLE", False)
        assert fast.observed_whole == slow.observed_whole
        windowed += not fast.observed_whole
        assert same_bits(fast.logodds, slow.logodds)
        a, b = fast.estimate(), slow.estimate()
        np.testing.assert_array_equal(a.pose, b.pose)
        np.testing.assert_array_equal(a.cov, b.cov)
        assert fast.metrics()["best_log_p"] == slow.metrics()["best_log_p"]
    assert windowed >= 5
    assert fast.metrics()["floor_fraction"] > 0.9


def test_a_poorly_explained_image_observes_the_whole_cube() -> None:
    """A belief far from the robot (a kidnap): the fallback observes every cell, the update of the cube
    without the window bit for bit; with no gap allowed it always does."""
    field = load_map("spl")
    camera = Camera(L=6.0)
    inputs = walk(field, camera, 4, 6)
    windowed = BayesGrid(field, camera, COARSE)
    plain = BayesGrid(field, camera, replace(COARSE, window_margin=-1), observation=windowed.observation)
    always = BayesGrid(field, camera, replace(COARSE, window_gap=0.0), observation=windowed.observation)
    wrong = np.array([1.0, 1.0, 0.0])  # not where the walk is: its images do not fit there
    cov = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])
    for grid in (windowed, plain, always):
        grid.initialize(wrong, cov)
    increment, image = max(inputs[1:], key=lambda pair: len(image_beacons(pair[1])[0]))
    assert len(image_beacons(image)[0]) >= 2
    for grid in (windowed, plain, always):
        grid.step(increment, image)
    assert windowed.observed_whole and always.observed_whole
    assert same_bits(windowed.logodds, plain.logodds)
    assert same_bits(always.logodds, plain.logodds)


def test_the_best_preset_windows_only_large_cubes() -> None:
    """The rule's cell count: the SPL cube (7,776,000 cells) and the large map's (4,008,960) yes; robocup's
    (1,002,240) no (its update is the one without the window)."""
    assert BEST.window_margin >= 0
    for name, cells, applies in (
        ("robocup", 1_002_240, False),
        ("large", 4_008_960, True),
        ("spl", 7_776_000, True),
    ):
        assert (cells >= BEST.window_min_cells) == applies, name
    grid = BayesGrid(load_map("robocup"), Camera(), replace(BEST, resolution=0.2, angle_resolution_deg=10.0))
    assert grid._window_codes is None


@pytest.mark.parametrize("turn", [0.0, 0.3, 2.0])
def test_the_motions_scratch_needs_no_zeros_but_skew(turn: float) -> None:
    """drive.predict with its uninitialised buffers full of NaN gives the zeroed buffers' cube bit for bit."""
    rng = np.random.default_rng(int(10 * turn))
    shape = (36, 14, 11)
    logbel = np.full(shape, np.float32(math.log(1e-12)), dtype=np.float32)
    logbel[3:9, 4:9, 2:7] = rng.uniform(-8.0, 0.0, size=(6, 5, 5)).astype(np.float32)
    logbel[20, 6, 5] = 0.0
    results = []
    for poisoned in (False, True):
        scratch = drive.Scratch.for_shape(shape)
        if poisoned:
            for buffer in (scratch.product, scratch.plain, scratch.values, scratch.moved):
                buffer.fill(np.nan)
        else:
            for buffer in (scratch.product, scratch.plain, scratch.values, scratch.moved):
                buffer.fill(0.0)
        cube = logbel.copy()
        drive.predict(
            cube,
            MotionState.zeros(shape[0]),
            (0.13, 0.02, turn),
            resolution=0.05,
            dtheta=math.radians(10.0),
            sigma_xy=0.8,
            sigma_t=0.6,
            max_cells=4,
            max_heading_cells=6,
            belief_floor=1e-12,
            threshold=1e-4,
            scratch=scratch,
        )
        results.append(cube)
    assert not np.isnan(results[1]).any()
    assert same_bits(results[0], results[1])


def test_the_region_motion_is_the_whole_cubes_to_the_floor() -> None:
    """Once the belief is found, the window rule moves only the region round it (every other cell is at the
    floor); the belief after each motion is the one of the motion over the whole cube to within the floor's
    weight (relative to the maximum before the motion: the cells outside the region are the floor, not the
    floor of the moved belief, and bring nothing in) and float32 rounding (the products' shapes differ), and the
    estimate the same to a micrometre."""
    field = load_map("spl")
    camera = Camera(L=6.0)
    region = BayesGrid(field, camera, COARSE)
    whole = BayesGrid(field, camera, COARSE, observation=region.observation)
    regions = 0
    for increment, image in walk(field, camera, 3, 16):
        regions += region._region is not None and region._region != (0, region.nx, 0, region.ny)
        whole.logodds[...] = region.logodds  # the same belief, moved over the whole cube
        whole._peaks = None if region._peaks is None else region._peaks.copy()
        whole._region = None
        whole._estimate = None  # the belief set by hand: what the grid kept of the old one goes
        whole.noise_scale = copy.deepcopy(region.noise_scale)  # the same self-tuning motion noise
        whole.motion = MotionState(
            region.motion.offset, region.motion.residual_xy.copy(), region.motion.residual_theta
        )
        region.predict(increment)
        whole.predict(increment)
        # the maximum before the motion is 1; float32 products over another shape: their rounding
        np.testing.assert_allclose(
            np.exp(region.logodds.astype(np.float64)),
            np.exp(whole.logodds.astype(np.float64)),
            rtol=1e-5,
            atol=2 * COARSE.belief_floor,
        )
        np.testing.assert_allclose(region.estimate().pose, whole.estimate().pose, atol=1e-6)
        region.update(image)
    assert regions >= 5
