"""Grid Bayes speed: full step (motion + observation) on the default and the large cube.

``run()`` returns (label, value) rows: median ms per step of the fast core on robocup
(58 x 48 x 360) and large (116 x 96 x 360), a straightforward numpy step on robocup
(``distances_to_image`` on the pixel representation of every cell, then the same log-odds
update and a per-slice ``np.roll`` shift) and the ratio, start-up seconds and peak memory.
Inputs: a 30% motion-noise random walk from the simulator, with image noise. Run alone:
``OMP_NUM_THREADS=1 python benchmarks/bench_bayes.py``. The robust preset (normalised mode,
motion blur on every moving step) is timed on the same inputs for both cubes.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from vizloc_bayes.grid import ROBUST, BayesGrid  # noqa: E402
from vizloc_msgs_py.camera import Camera, ideal_pixels  # noqa: E402
from vizloc_msgs_py.distance import distances_to_image  # noqa: E402
from vizloc_msgs_py.map_model import load_map  # noqa: E402
from vizloc_msgs_py.motion import relative_motion  # noqa: E402
from vizloc_msgs_py.noise import ImageNoise  # noqa: E402
from vizloc_sim.simulator import SimParams, simulate  # noqa: E402


def _inputs(field, steps: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    params = SimParams(motion_noise_trans=0.3, motion_noise_rot=0.3, image_noise=ImageNoise(0.2, 4, 0.001))
    run = simulate(field, "random_walk", params, seed, steps)
    out, previous = [], None
    for step in run:
        out.append((np.zeros(3) if previous is None else relative_motion(previous, step.odom), step.image))
        previous = step.odom
    return out


def _time_steps(core, inputs) -> float:
    times = []
    for increment, image in inputs:
        started = time.perf_counter()
        core.step(increment, image)
        times.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(times))


class _NumpyStep:
    """The straightforward numpy version of one step (for the speed ratio only)."""

    def __init__(self, grid: BayesGrid) -> None:
        self.grid = grid
        t, x, y = np.meshgrid(grid.thetas, grid.xs, grid.ys, indexing="ij")
        poses = np.stack([x.ravel(), y.ravel(), t.ravel()], axis=1)
        self.pixels = ideal_pixels(grid.field.beacon_xy, poses, grid.camera)
        self.cube = np.zeros(grid.shape, dtype=np.float32)

    def step(self, increment, image) -> None:
        g = self.grid
        forward, lateral, rotation = increment
        for h, theta in enumerate(g.thetas):
            sx = round((forward * math.cos(theta) - lateral * math.sin(theta)) / g.resolution)
            sy = round((forward * math.sin(theta) + lateral * math.cos(theta)) / g.resolution)
            if sx or sy:
                self.cube[h] = np.roll(self.cube[h], (sx, sy), axis=(0, 1))
        self.cube = np.roll(self.cube, round(rotation / g.dtheta), axis=0)
        d = distances_to_image(self.pixels, g.field.beacon_colour_ids, image).reshape(g.shape)
        p = np.clip(np.exp(-(d**2) / g.params.s**2), g.params.p_obs_min, g.params.p_obs_max)
        self.cube += np.log(p / (1 - p))
        np.clip(self.cube, g.l_min, g.l_max, out=self.cube)


def run(steps: int = 40) -> list[tuple[str, float]]:
    rows: list[tuple[str, float]] = []
    camera = Camera()
    small_field, large_field = load_map("robocup"), load_map("large")
    started = time.perf_counter()
    small = BayesGrid(small_field, camera)
    startup_small = time.perf_counter() - started
    inputs = _inputs(small_field, steps)
    small_ms = _time_steps(small, inputs)
    rows.append(("bayes: step ms, robocup 58x48x360 (1,002,240 cells)", small_ms))
    robust_small = BayesGrid(small_field, camera, ROBUST, observation=small.observation)
    rows.append(("bayes: robust preset step ms (blur on), robocup", _time_steps(robust_small, inputs)))
    del robust_small
    rows.append(("bayes: start-up s, robocup", startup_small))
    rows.append(
        ("bayes: peak RSS MB after robocup", resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)
    )

    reference = _NumpyStep(small)
    ref_ms = _time_steps(reference, inputs[: max(5, steps // 4)])
    rows.append(("bayes: straightforward numpy step ms, robocup", ref_ms))
    rows.append(("bayes: speed-up, straightforward / fast", ref_ms / small_ms))
    del reference

    started = time.perf_counter()
    large = BayesGrid(large_field, camera)
    startup_large = time.perf_counter() - started
    large_inputs = _inputs(large_field, steps)
    large_ms = _time_steps(large, large_inputs)
    rows.append(("bayes: step ms, large 116x96x360 (4,008,960 cells)", large_ms))
    robust_large = BayesGrid(large_field, camera, ROBUST, observation=large.observation)
    robust_large_ms = _time_steps(robust_large, large_inputs)
    rows.append(("bayes: robust preset step ms (blur on), large", robust_large_ms))
    del robust_large
    rows.append(("bayes: large / robocup step time", large_ms / small_ms))
    rows.append(("bayes: start-up s, large", startup_large))
    rows.append(
        (
            "bayes: peak RSS MB after large (whole run)",
            resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        )
    )
    return rows


if __name__ == "__main__":
    for label, value in run():
        print(f"{label:<60} {value:>12.3f}")
