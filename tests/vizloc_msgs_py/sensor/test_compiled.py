"""The compiled scorer (vizloc_msgs_py.sensor.compiled, through Scorer) against the numpy scorer and
camera model, bit for bit: on spread and concentrated sets of poses on every map, on poses built to put
a beacon on a pixel boundary, on the edge of the view and at the camera's scope, and on two beacons
sharing a pixel at one range; and the switch that turns numba off."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from vizloc_msgs_py import jit
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels_by_beacon
from vizloc_msgs_py.map_model import Beacon, FieldMap, load_map
from vizloc_msgs_py.sensor import compiled
from vizloc_msgs_py.sensor.model import SensorModel
from vizloc_msgs_py.sensor.scorer import Scorer, image_scorer, views

pytestmark = pytest.mark.skipif(not jit.AVAILABLE, reason="numba is not installed or VIZLOC_NUMBA=0")

CAMERA = Camera()
SENSOR = SensorModel(model="beacons", sigma=0.8, p_miss=0.01, p_false=0.002, p_min=1e-9, p_max=1.0)


def numpy_scores(scorer: Scorer, beacon_xy: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """The reference: the numpy camera model, then the numpy scorer."""
    return scorer.score(ideal_pixels_by_beacon(beacon_xy, poses, CAMERA, dtype=np.intp))


def scorer_for(field: FieldMap, truth: tuple[float, float, float]) -> Scorer:
    image = ideal_image(field, truth, CAMERA)
    return image_scorer(SENSOR, field.beacon_colour_ids, image, CAMERA.width)


@pytest.mark.parametrize("name", ["robocup", "robocup_few", "robocup_symmetric", "large"])
def test_scores_of_poses_and_pixels_equal_numpy_bit_for_bit(name: str) -> None:
    field = load_map(name)
    beacon_xy = np.ascontiguousarray(field.beacon_xy)
    rng = np.random.default_rng(3)
    for _ in range(4):
        truth = (rng.uniform(0, field.width), rng.uniform(0, field.height), rng.uniform(-math.pi, math.pi))
        scorer = scorer_for(field, truth)
        spread = np.column_stack(
            [
                rng.uniform(0, field.width, 3000),
                rng.uniform(0, field.height, 3000),
                rng.uniform(-math.pi, math.pi, 3000),
            ]
        )
        concentrated = np.array(truth) + rng.normal(0.0, 0.03, (500, 3))  # the bound leaves beacons out
        for poses in (spread, concentrated, spread[:1]):
            expected = numpy_scores(scorer, beacon_xy, poses)
            assert np.array_equal(scorer.poses(beacon_xy, poses, CAMERA), expected)
            pixels = ideal_pixels_by_beacon(beacon_xy, poses, CAMERA, dtype=np.intp)
            assert np.array_equal(scorer(pixels), expected)
            assert np.array_equal(scorer(pixels[:, ::2]), expected[::2])  # a strided view, as a pool's part
            kept = views(pixels)  # the beacons each pose sees, as a candidate pool keeps them
            count = poses.shape[0]
            assert np.array_equal(scorer.views(kept, 0, count), expected)
            first = count // 3
            assert np.array_equal(
                scorer.views(kept, first, count - 2 * first), expected[first : count - first]
            )


def test_views_keep_each_pose_s_beacons_in_view_and_a_range_must_be_kept() -> None:
    pixels = np.array([[3, -1, -1, 0], [-1, -1, 7, 79], [5, -1, 2, -1]], dtype=np.intp)  # (B = 3, P = 4)
    kept = views(pixels)
    assert kept.offsets.tolist() == [0, 2, 4, 6] and kept.size == 4  # pose 1 sees nothing
    assert kept.poses.tolist() == [0, 3, 2, 3, 0, 2]
    assert kept.pixels.tolist() == [3, 0, 7, 79, 5, 2]
    field = replace(load_map("robocup"), beacons=load_map("robocup").beacons[:3])
    scorer = scorer_for(field, (0.5, 0.5, 0.3))
    assert np.array_equal(scorer.views(kept, 1, 3), scorer.score(pixels)[1:])
    assert scorer.views(kept, 4, 0).shape == (0,)
    with pytest.raises(ValueError, match=r"poses 2 \.\. 5 are not all among the 4 kept"):
        scorer.views(kept, 2, 3)
    eq4 = image_scorer(replace(SENSOR, model="eq4"), field.beacon_colour_ids, np.zeros(80, np.uint8), 80)
    assert scorer.compiled and not eq4.compiled
    with pytest.raises(RuntimeError, match="per-beacon form and numba"):
        eq4.views(kept, 0, 4)


def test_poses_on_pixel_boundaries_the_view_s_edge_and_the_scope() -> None:
    """Headings that put a beacon on each pixel boundary of eq. 5 (the edges of the view included), to
    within a few ulps either side, from random positions; and positions at range L (and an ulp either
    side): the compiled pixels are the numpy camera model's. Without its guard at the boundaries the
    compiled loop differs on some 2 % of these poses (tried)."""
    field = load_map("robocup")
    beacon_xy = np.ascontiguousarray(field.beacon_xy)
    scorer = scorer_for(field, (1.0, 2.0, 0.0))
    half, step = CAMERA.alpha / 2.0, CAMERA.alpha / CAMERA.width
    rng = np.random.default_rng(0)
    poses = []
    for _ in range(60):
        b = int(rng.integers(len(beacon_xy)))
        r, a = rng.uniform(0.3, 0.99 * CAMERA.L), rng.uniform(-math.pi, math.pi)
        x, y = beacon_xy[b, 0] - r * math.cos(a), beacon_xy[b, 1] - r * math.sin(a)
        bearing = math.atan2(beacon_xy[b, 1] - y, beacon_xy[b, 0] - x)
        for k in range(CAMERA.width + 1):
            # the boundary sits 1e-9 pixel (eq. 5's EPS) off the k-th multiple of a pixel's angle
            for e in (0.0, 2e-16, -2e-16, 5e-16, -5e-16):
                poses.append((x, y, bearing - (half - k * step) - (1e-9 * step + e)))
    bx, by = beacon_xy[0]
    for ulps in (-2, -1, 0, 1, 2):  # at the scope: the range is L to an ulp or two
        scope = CAMERA.L
        for _ in range(abs(ulps)):
            scope = float(np.nextafter(scope, math.copysign(math.inf, ulps)))
        poses.append((bx - scope, by, 0.0))
    poses_array = np.array(poses)
    assert np.array_equal(
        scorer.poses(beacon_xy, poses_array, CAMERA), numpy_scores(scorer, beacon_xy, poses_array)
    )
    # The poses at the scope are flagged and scored the numpy way (the guard is reached, not skipped).
    tables = scorer.tables
    assert tables is not None
    _, fragile = compiled.score_poses(
        beacon_xy,
        poses_array[-5:],
        CAMERA.alpha,
        CAMERA.L,
        CAMERA.width,
        tables.ideal,
        tables.real,
        tables.starts,
        tables.members,
        tables.constant,
    )
    assert fragile.all()


def test_poses_with_nan_see_nothing_as_in_the_numpy_form() -> None:
    field = load_map("robocup")
    beacon_xy = np.ascontiguousarray(field.beacon_xy)
    scorer = scorer_for(field, (1.0, 2.0, 0.0))
    poses = np.array([(1.0, 2.0, 0.0), (math.nan, 2.0, 0.0), (1.0, 2.0, math.nan), (1.0, math.inf, 0.0)])
    assert np.array_equal(scorer.poses(beacon_xy, poses, CAMERA), numpy_scores(scorer, beacon_xy, poses))
    pixels = ideal_pixels_by_beacon(beacon_xy, poses, CAMERA, dtype=np.intp)
    assert (pixels[:, 1:] == -1).all() and (pixels[:, 0] >= 0).any()


def test_two_beacons_on_one_pixel() -> None:
    """Occlusion: the nearer beacon of a shared pixel wins, the lower index at equal range (flagged
    and decided by the numpy form)."""
    base = load_map("robocup")
    colours = base.colours
    beacons = (
        Beacon(0, 2.0, 2.0, colours[0]),
        Beacon(1, 3.0, 2.0, colours[1]),  # behind beacon 0, seen from the left on the same line
        Beacon(2, 2.0, 3.0, colours[1]),
        Beacon(3, 2.0, 1.0, colours[0]),  # beacon 2's mirror: the same range from (1, 2) facing +x
    )
    field = replace(base, beacons=beacons)
    beacon_xy = np.ascontiguousarray(field.beacon_xy)
    scorer = scorer_for(field, (1.0, 2.0, 0.0))
    poses = np.array([(1.0, 2.0, 0.0), (0.5, 2.0, 0.05), (1.0, 2.0, math.pi / 4), (1.0, 2.0, -math.pi / 4)])
    poses = np.concatenate([poses, poses + np.array([0.0, 1e-12, 0.0])])
    pixels = ideal_pixels_by_beacon(beacon_xy, poses, CAMERA, dtype=np.intp)
    assert pixels[1, 0] == -1 and pixels[0, 0] >= 0  # the farther beacon is hidden
    assert np.array_equal(scorer.poses(beacon_xy, poses, CAMERA), numpy_scores(scorer, beacon_xy, poses))


def test_the_numpy_form_without_numba(monkeypatch: pytest.MonkeyPatch) -> None:
    field = load_map("robocup")
    beacon_xy = np.ascontiguousarray(field.beacon_xy)
    scorer = scorer_for(field, (1.0, 2.0, 0.5))
    poses = np.array([(1.0, 2.0, 0.5), (4.0, 1.0, -2.0)])
    compiled_scores = scorer.poses(beacon_xy, poses, CAMERA)
    monkeypatch.setattr(jit, "AVAILABLE", False)
    calls = []
    monkeypatch.setattr(compiled, "score_poses", lambda *a: calls.append(a))
    assert np.array_equal(scorer.poses(beacon_xy, poses, CAMERA), compiled_scores)
    assert not calls


def test_vizloc_numba_0_switches_numba_off_without_importing_it() -> None:
    code = "import sys; from vizloc_msgs_py import jit; print(jit.AVAILABLE, 'numba' in sys.modules)"
    for value, expected in (("0", "False False"), ("1", "True True")):
        done = subprocess.run(
            [sys.executable, "-c", code],
            env={**os.environ, "VIZLOC_NUMBA": value},
            capture_output=True,
            text=True,
            check=True,
        )
        assert done.stdout.split()[-2:] == expected.split()


def test_without_a_writable_cache_the_loops_compile_uncached_with_one_warning() -> None:
    # numba's cache locations all refused (a read-only install run by a user without a writable home):
    # the decorator raised at import before; now the loops compile per process and a filter runs
    code = (
        "import numba.core.caching as c; c.CacheImpl._locator_classes = []\n"
        "import numpy as np\n"
        "from vizloc_mcl.condensation import make_condensation\n"
        "from vizloc_msgs_py.camera import Camera, ideal_image\n"
        "from vizloc_msgs_py.map_model import load_map\n"
        "field = load_map('robocup')\n"
        "core = make_condensation(field, Camera())\n"
        "core.step(np.zeros(3), ideal_image(field, np.array([1.0, 2.0, 0.5]), Camera()))\n"
        "print(type(core.estimate().pose).__name__)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == "ndarray"
    assert done.stderr.count("numba finds no writable cache directory") == 1, done.stderr
