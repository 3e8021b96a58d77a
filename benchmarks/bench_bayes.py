"""Grid Bayes speed: full step (motion + observation) on the default and the large cube.

``run()`` returns (label, value) rows: median ms per step of the fast core on robocup
(58 x 48 x 360) and large (116 x 96 x 360), a straightforward numpy step on robocup
(``distances_to_image`` on the pixel representation of every cell, then the same log-odds
update and a per-slice ``np.roll`` shift) and the ratio, start-up seconds and peak memory.
Inputs: a 30% motion-noise random walk from the simulator, with image noise. Run alone:
``OMP_NUM_THREADS=1 python benchmarks/bench_bayes.py``. The step rows are the paper preset's; the
robust preset (normalised mode, isotropic motion blur) and the best (the default: the heading motion
model, :mod:`vizloc_bayes.drive`) are timed on the same inputs for both cubes, with the goals of
issue 13 as ratios: best / paper on each cube (at most 1.5), and the best on a cube against the best
on the first (at most 4.5 for the 4M-cell cube). The best preset's cost follows the heading slices that
hold belief (its ``motion_threshold``), so each cube also gets the median count of those slices, and the
best step of a tracking filter (started at the walk's first true pose) with its count and ratio: the
comparison without the images a lost filter spends spread over most headings (on a sparse map the
belief still spreads over more slices than on robocup). The "every slice moved" rows time the best
preset with ``motion_threshold`` 0, each slice moved exactly as a dense step does, on the same inputs:
what the scaling of the step is without the saving that follows the held slices (a sparse map's
belief holds many more slices, so that saving shrinks on the 4M cube and the ratio of the two cubes
grows).
``run(steps=3, maps=("robocup",), reference=False)`` is the few-second form a test calls.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import resource  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from vizloc_bayes.estimation import slice_peaks  # noqa: E402
from vizloc_bayes.grid import BayesGrid  # noqa: E402
from vizloc_bayes.params import BEST, PAPER, ROBUST  # noqa: E402
from vizloc_msgs_py.camera import Camera, ideal_pixels  # noqa: E402
from vizloc_msgs_py.geometry import relative_motion  # noqa: E402
from vizloc_msgs_py.localizer import Localizer  # noqa: E402
from vizloc_msgs_py.map_model import FieldMap, load_map  # noqa: E402
from vizloc_msgs_py.noise import ImageNoise  # noqa: E402
from vizloc_msgs_py.sensor.eq4 import distances_to_image  # noqa: E402
from vizloc_sim.simulator import SimParams, simulate  # noqa: E402

Inputs = list[tuple[np.ndarray, np.ndarray]]

#: The tracking filter's start: the first true pose with these deviations (5 cm, 5 degrees).
TRACKING_COV = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])


def _inputs(field: FieldMap, steps: int, seed: int = 0) -> tuple[Inputs, np.ndarray]:
    """The walk's ``(increment, image)`` per step, and its first true pose."""
    params = SimParams(motion_noise_trans=0.3, motion_noise_rot=0.3, image_noise=ImageNoise(0.2, 4, 0.001))
    run = simulate(field, "random_walk", params, seed, steps)
    out, previous = [], None
    for step in run:
        out.append((np.zeros(3) if previous is None else relative_motion(previous, step.odom), step.image))
        previous = step.odom
    return out, run[0].truth


def _time_steps(core: Localizer | _NumpyStep, inputs: Inputs) -> float:
    return _timed(core, inputs)[0]


def _timed(core: Localizer | _NumpyStep, inputs: Inputs) -> tuple[float, float]:
    """Median ms per step, and (a grid's) median count of heading slices whose peak is within the
    best preset's ``motion_threshold`` of the cube's (0 for another core)."""
    times, held = [], []
    log_threshold = np.float32(math.log(BEST.motion_threshold))
    for increment, image in inputs:
        started = time.perf_counter()
        core.step(increment, image)
        times.append(time.perf_counter() - started)
        if isinstance(core, BayesGrid):
            peaks = slice_peaks(core.logodds)
            held.append(int(np.count_nonzero(peaks >= peaks.max() + log_threshold)))
    return 1000.0 * float(np.median(times)), float(np.median(held)) if held else 0.0


class _NumpyStep:
    """The straightforward numpy version of one step (for the speed ratio only)."""

    def __init__(self, grid: BayesGrid) -> None:
        self.grid = grid
        t, x, y = np.meshgrid(grid.thetas, grid.xs, grid.ys, indexing="ij")
        poses = np.stack([x.ravel(), y.ravel(), t.ravel()], axis=1)
        self.pixels = ideal_pixels(grid.field.beacon_xy, poses, grid.camera)
        self.cube = np.zeros(grid.shape, dtype=np.float32)

    def step(self, increment: np.ndarray, image: np.ndarray) -> None:
        g = self.grid
        sensor = g.params.sensor
        forward, lateral, rotation = increment
        for h, theta in enumerate(g.thetas):
            sx = round((forward * math.cos(theta) - lateral * math.sin(theta)) / g.resolution)
            sy = round((forward * math.sin(theta) + lateral * math.cos(theta)) / g.resolution)
            if sx or sy:
                self.cube[h] = np.roll(self.cube[h], (sx, sy), axis=(0, 1))
        self.cube = np.roll(self.cube, round(rotation / g.dtheta), axis=0)
        d = distances_to_image(self.pixels, g.field.beacon_colour_ids, image).reshape(g.shape)
        p = np.clip(np.exp(-(d**2) / sensor.scale), sensor.p_min, sensor.p_max)
        self.cube += np.log(p / (1 - p))
        np.clip(self.cube, g.l_min, g.l_max, out=self.cube)


def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def run(
    steps: int = 40, maps: Sequence[str] = ("robocup", "large"), reference: bool = True
) -> list[tuple[str, float]]:
    """The benchmark rows over ``steps`` simulated steps per cube of ``maps``.

    ``reference``: also time the straightforward numpy step (on ``robocup`` only, slow).
    """
    rows: list[tuple[str, float]] = []
    camera = Camera()
    first: dict[str, float] | None = None  # the first map's step times, by the kind of step
    for position, name in enumerate(maps):
        field = load_map(name)
        started = time.perf_counter()
        grid = BayesGrid(field, camera, PAPER)
        startup = time.perf_counter() - started
        inputs, start = _inputs(field, steps)
        step_ms = _time_steps(grid, inputs)
        label = f"{name} {grid.nx}x{grid.ny}x{grid.nt} ({grid.size:,} cells)"
        rows.append((f"bayes: step ms, {label}", step_ms))
        robust = BayesGrid(field, camera, ROBUST, observation=grid.observation)
        rows.append((f"bayes: robust preset step ms (blur on), {name}", _time_steps(robust, inputs)))
        del robust
        best = BayesGrid(field, camera, BEST)  # its own cache: the per-beacon sensor model
        best_ms, held = _timed(best, inputs)
        best.initialize(start, TRACKING_COV)
        tracking_ms, tracking_held = _timed(best, inputs)
        best_observation = best.observation
        del best
        rows.append((f"bayes: best preset step ms (heading model), {name}", best_ms))
        rows.append((f"bayes: best / paper step time, {name}", best_ms / step_ms))
        rows.append((f"bayes: best preset slices holding belief (median of 360), {name}", held))
        rows.append((f"bayes: best preset step ms, tracking from the true pose, {name}", tracking_ms))
        rows.append((f"bayes: best preset slices holding belief, tracking, {name}", tracking_held))
        dense = BayesGrid(field, camera, replace(BEST, motion_threshold=0.0), observation=best_observation)
        dense_ms = _time_steps(dense, inputs)
        del dense, best_observation
        rows.append((f"bayes: best, every slice moved (motion_threshold 0), {name}", dense_ms))
        times = {"": step_ms, "best ": best_ms, "best tracking ": tracking_ms, "best every slice ": dense_ms}
        if first is None:
            first = times
        else:
            for kind, ms in times.items():
                rows.append((f"bayes: {kind}{name} / {kind}{maps[0]} step time", ms / first[kind]))
        rows.append((f"bayes: start-up s, {name}", startup))
        whole = " (whole run)" if position == len(maps) - 1 and position > 0 else ""
        rows.append((f"bayes: peak RSS MB after {name}{whole}", _peak_rss_mb()))
        if reference and name == "robocup":
            straightforward = _NumpyStep(grid)
            ref_ms = _time_steps(straightforward, inputs[: max(5, steps // 4)])
            rows.append(("bayes: straightforward numpy step ms, robocup", ref_ms))
            rows.append(("bayes: speed-up, straightforward / fast", ref_ms / step_ms))
            del straightforward
        del grid
    return rows


if __name__ == "__main__":
    for label, value in run():
        print(f"{label:<60} {value:>12.3f}")
