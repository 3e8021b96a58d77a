"""The per-beacon observation from colour codes (vizloc_bayes.observe) against the grid cache, bit for bit:
the numpy form against GridCache.log_likelihood, the compiled pass against the numpy update, whole runs."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from tests.vizloc_bayes.test_grid import random_map
from vizloc_bayes import observe
from vizloc_bayes.estimation import slice_peaks
from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.params import BEST
from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import Camera, grid_pixels, ideal_image
from vizloc_msgs_py.errors import ImageError
from vizloc_msgs_py.geometry import relative_motion
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.sensor.beacons import BeaconLikelihood
from vizloc_msgs_py.sensor.grid_cache import GridCache
from vizloc_sim.simulator import SimParams, simulate

compiled = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed or VIZLOC_NUMBA=0")

MODEL = BeaconLikelihood(sigma=0.7, p_miss=0.05, p_false=0.005)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype == np.float32 and np.array_equal(a.view(np.int32), b.view(np.int32))


def cache_of(field, camera: Camera, resolution: float = 0.1, step_deg: float = 10.0) -> GridCache:
    xs = (np.arange(round(field.width / resolution)) + 0.5) * resolution
    ys = (np.arange(round(field.height / resolution)) + 0.5) * resolution
    thetas = np.radians(np.arange(0.0, 360.0, step_deg))
    pixels = grid_pixels(field.beacon_xy, xs, ys, thetas, camera).reshape(-1, len(field.beacons))
    return GridCache(pixels, field.beacon_colour_ids, camera.width, 80.0)


def images_of(field, camera: Camera, rng: np.random.Generator, count: int = 10) -> list[np.ndarray]:
    """Noisy images from random poses, an empty one and one with a colour the map has not."""
    noise = ImageNoise(p_offset=0.3, max_offset=4, p_mutation=0.01)
    out = [np.zeros(camera.width, dtype=np.uint8)]
    for _ in range(count):
        pose = (rng.uniform(0, field.width), rng.uniform(0, field.height), rng.uniform(-math.pi, math.pi))
        out.append(apply_noise(ideal_image(field, pose, camera), noise, field.colour_ids, rng))
    alien = out[-1].copy()
    alien[3] = 200
    out.append(alien)
    return out


def test_codes_of_a_hand_made_cache() -> None:
    """Three cells, two beacons of colour 5 and one of colour 7: the combinations and the codes."""
    pixels = np.array([[3, -1, 9], [3, -1, -1], [-1, -1, -1]])
    cache = GridCache(pixels, np.array([5, 5, 7], dtype=np.uint8), 10, 80.0)
    codes = observe.ColourCodes.from_cache(cache)
    assert codes.colours.tolist() == [5, 7]
    assert codes.n_ideal.tolist() == [2, 1, 0]
    # colour 5: cells 0 and 1 both hold (3, unseen): one combination; cell 2 sees neither beacon
    np.testing.assert_array_equal(codes.combos[0], [[3], [10]])
    assert codes.codes[0].tolist() == [0, 0, 1]
    np.testing.assert_array_equal(codes.combos[1], [[9]])
    assert codes.codes[1].tolist() == [0, 1, 1]
    assert observe.codes_of(cache) is observe.codes_of(cache)  # built once per cache


@pytest.mark.parametrize("seed", range(4))
def test_log_likelihoods_from_codes_are_the_caches_bit_for_bit(seed: int) -> None:
    """Random maps whose colours have 1, 2 and 3+ beacons (the cache's table and cell-by-cell paths)."""
    rng = np.random.default_rng(seed)
    field = random_map(rng, n_beacons=9 + seed, n_colours=3 + seed % 2)
    camera = Camera(L=1.2)
    cache = cache_of(field, camera)
    codes = observe.ColourCodes.from_cache(cache)
    for image in images_of(field, camera, rng):
        expected = cache.log_likelihood(image, MODEL)
        assert same_bits(observe.log_likelihoods(codes, image, MODEL), expected)


def test_log_likelihoods_on_the_spl_field_with_its_camera_are_the_caches() -> None:
    field = load_map("spl")
    camera = Camera(L=6.0)
    cache = cache_of(field, camera, resolution=0.3, step_deg=15.0)
    codes = observe.ColourCodes.from_cache(cache)
    assert all(combo.shape[0] >= 3 for combo in codes.combos)  # no colour of fewer than three beacons
    for image in images_of(field, camera, np.random.default_rng(5), count=6):
        assert same_bits(observe.log_likelihoods(codes, image, MODEL), cache.log_likelihood(image, MODEL))


def test_a_wrong_sized_image_is_refused() -> None:
    cache = cache_of(load_map("robocup"), Camera())
    with pytest.raises(ImageError, match=r"image must have shape \(80,\), got \(79,\)"):
        observe.log_likelihoods(observe.codes_of(cache), np.zeros(79, dtype=np.uint8), MODEL)


@compiled
@pytest.mark.parametrize("offset", [0, 1, 17, 35])
def test_observe_is_the_numpy_update_bit_for_bit(offset: int) -> None:
    """The clamped sum into a rolled cube and the slice maxima, against the numpy steps of the update."""
    rng = np.random.default_rng(offset)
    field = load_map("robocup")
    camera = Camera()
    cache = cache_of(field, camera)
    codes = observe.codes_of(cache)
    nt = 36
    bounds = (np.float32(math.log(1e-6)), np.float32(math.log(0.999999)))
    for image in images_of(field, camera, rng, count=4):
        cube = np.log(rng.random(cache.size, dtype=np.float32) + 1e-9).reshape(nt, -1, 1)
        log_p = cache.log_likelihood(image, MODEL)
        expected = cube.copy().reshape(nt, -1)
        rows = np.clip(log_p, *bounds).reshape(nt, -1)
        expected[: nt - offset] += rows[offset:]
        expected[nt - offset :] += rows[:offset]
        peaks = np.full(nt, np.nan, dtype=np.float32)
        best = observe.observe(codes, image, MODEL, cube, offset, bounds, peaks)
        assert same_bits(cube.reshape(nt, -1), expected)
        assert same_bits(peaks, slice_peaks(expected.reshape(nt, -1, 1)))
        assert best == float(log_p.max())
    with pytest.raises(ValueError, match="cube of 10 cells"):
        observe.observe(
            codes, image, MODEL, np.zeros((10, 1, 1), np.float32), 0, bounds, np.zeros(10, np.float32)
        )


def test_observe_needs_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    cache = cache_of(load_map("robocup"), Camera())
    monkeypatch.setattr(jit, "AVAILABLE", False)
    with pytest.raises(RuntimeError, match="compiled form"):
        observe.observe(
            observe.codes_of(cache),
            np.zeros(80, np.uint8),
            MODEL,
            np.zeros((36, 29, 24), np.float32),
            0,
            (np.float32(-1), np.float32(0)),
            np.zeros(36, np.float32),
        )


@pytest.mark.parametrize("numba", [True, False])
def test_normalise_is_subtract_then_clip(monkeypatch: pytest.MonkeyPatch, numba: bool) -> None:
    if numba and not jit.AVAILABLE:
        pytest.skip("numba is not installed or VIZLOC_NUMBA=0")
    monkeypatch.setattr(jit, "AVAILABLE", numba)
    rng = np.random.default_rng(2)
    cube = (rng.normal(0.0, 20.0, (7, 5, 3)) - 3.0).astype(np.float32)
    top, floor = np.float32(cube.max()), np.float32(-27.631021)
    expected = np.clip(cube - top, floor, np.float32(0.0))
    observe.normalise(cube, top, floor)
    assert same_bits(cube, expected)


@compiled
@pytest.mark.parametrize("name", ["robocup", "spl"])
def test_a_best_preset_run_is_the_numpy_one_bit_for_bit(monkeypatch: pytest.MonkeyPatch, name: str) -> None:
    """The best preset on a coarse cube over a noisy walk, lost then tracking: the cube and the estimate
    of every step equal to the run without numba (the grid cache and numpy's update)."""
    field = load_map(name)
    camera = Camera(L=6.0) if name == "spl" else Camera()
    params = replace(BEST, resolution=0.15, angle_resolution_deg=4.0)
    sim = SimParams(
        motion_noise_trans=0.3, motion_noise_rot=0.3, image_noise=ImageNoise(0.2, 4, 0.001), camera=camera
    )
    run = simulate(field, "random_walk", sim, 3, 12)
    fast = BayesGrid(field, camera, params)
    monkeypatch.setattr(jit, "AVAILABLE", False)
    slow = BayesGrid(field, camera, params, observation=fast.observation)
    assert fast._codes is not None and slow._codes is None
    previous = None
    for step in run:
        increment = np.zeros(3) if previous is None else relative_motion(previous, step.odom)
        previous = step.odom
        slow.step(increment, step.image)
        monkeypatch.setattr(jit, "AVAILABLE", True)
        fast.step(increment, step.image)
        monkeypatch.setattr(jit, "AVAILABLE", False)
        assert same_bits(fast.logodds, slow.logodds)
        a, b = fast.estimate(), slow.estimate()
        np.testing.assert_array_equal(a.pose, b.pose)
        np.testing.assert_array_equal(a.cov, b.cov)
    assert fast.metrics()["best_log_p"] == slow.metrics()["best_log_p"]


@compiled
def test_warm_up_compiles_what_a_step_runs() -> None:
    """After the cube is built, a step compiles nothing more (no step pays for numba)."""
    field = load_map("robocup")
    grid = BayesGrid(field, Camera(), replace(BEST, resolution=0.2, angle_resolution_deg=10.0))
    loops = (observe._observe, observe._normalise)
    before = [len(loop.signatures) for loop in loops]  # type: ignore[attr-defined]
    assert all(before)
    grid.step(np.array([0.1, 0.0, 0.2]), ideal_image(field, (1.0, 1.0, 0.5), grid.camera))
    assert [len(loop.signatures) for loop in loops] == before  # type: ignore[attr-defined]
