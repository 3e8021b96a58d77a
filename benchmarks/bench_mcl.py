"""Monte Carlo (CONDENSATION) step time: prediction + update + resampling, median ms, one core.

Targets (issue 13): the best preset's step with its estimate (predict, weight, resample, estimate:
the "step+estimate" rows) no slower than a C++ particle filter with a bearing sensor model on this
machine, about 0.24 ms at N = 500, 2.5 ms at N = 5,000 and 27 ms at N = 50,000; the work the node
and ``localize_bag`` do around a step at N = 5,000, ``estimate()`` + ``particles(500)`` +
``metrics()`` (the "estimate+particles+metrics" rows), <= 0.5 ms. Each preset (paper, robust: the
old best, best) and N is timed in two phases: ``spread`` (the step after the first image from a
uniform start, samples all over the field) and ``tracking`` (samples concentrated around the true
pose, as for most of a run); each phase gives the step alone, the step with its estimate, and the
work around the step. The ``paper`` rows also split the step into its parts (prediction, the camera
model ``ideal_pixels``, the eq. 4 ``distances_to_image``, the per-beacon
``log_likelihoods_to_image``, resampling). The image of a timed step is the one taken after its
motion (the samples' own prediction of it), so it fits as a tracking filter's images do.

The ``walk`` rows time every image of :data:`WALKS` 50-image walks at 30 % motion and image noise with a
kidnap half-way (the first image after the reset and the kidnap's images included, where sensor
resetting scores its candidates): the median, p99 and max of the step with its estimate, per preset
at its own N (issue 13: every step of the best preset under about 15 ms at N = 10,000, for the
live soak's p99 image-to-pose <= 25 ms at 10 Hz).
Run as ``python benchmarks/bench_mcl.py`` or through ``make bench`` (``run()``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from vizloc_mcl.condensation import Condensation  # noqa: E402
from vizloc_mcl.params import BEST, PAPER, ROBUST, McParams  # noqa: E402
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels  # noqa: E402
from vizloc_msgs_py.geometry import compose, relative_motion  # noqa: E402
from vizloc_msgs_py.map_model import load_map  # noqa: E402
from vizloc_msgs_py.sensor.beacons import log_likelihoods_to_image  # noqa: E402
from vizloc_msgs_py.sensor.eq4 import distances_to_image  # noqa: E402
from vizloc_sim.experiments.conditions import Condition, Method, method_rng  # noqa: E402
from vizloc_sim.maps import build_map  # noqa: E402
from vizloc_sim.simulator import simulate  # noqa: E402

#: Timed steps per row (the default of :func:`run`).
REPEATS = 25
#: Sample counts N (the default of :func:`run`).
SIZES = (500, 5_000, 50_000)
#: Walks (seeds 0, 1, ...) of the ``walk`` rows (the default of :func:`run`).
WALKS = 5


def _median_ms(fn: Callable[[], object], repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(times))


def _converged(core: Condensation, pose: tuple[float, float, float]) -> None:
    """Concentrate the set around ``pose`` (3 cm, 2 degrees): the tracking phase of a run."""
    core.initialize(np.array(pose), np.diag([0.03**2, 0.03**2, math.radians(2.0) ** 2]))


def walk_times(params: McParams, walks: int, steps: int = 50) -> NDArray[np.float64]:
    """Milliseconds of ``step`` + ``estimate`` at every image of ``walks`` simulated walks (seeds 0, 1, ...)
    of ``steps`` images, 30 % motion and image noise, a kidnap half-way; ``(walks * steps,)``."""
    condition = Condition(
        "walk",
        "",
        (Method("m", "mcl", params),),
        scenario="kidnap",
        steps=steps,
        motion_noise=0.30,
        p_offset=0.2,
        p_mutation=0.001,
    )
    field = build_map(condition.map_spec)
    camera = Camera()
    times = []
    for seed in range(walks):
        run = simulate(field, condition.scenario, condition.sim_params(camera), seed, steps)
        core = Condensation(field, camera, params, method_rng(seed))
        previous = None
        for step in run:
            odom = np.asarray(step.odom)
            increment = np.zeros(3) if previous is None else relative_motion(previous, odom)
            previous = odom
            started = time.perf_counter()
            core.step(increment, step.image)
            core.estimate()
            times.append(time.perf_counter() - started)
    return 1000.0 * np.array(times)


def run(
    sizes: tuple[int, ...] = SIZES, repeats: int = REPEATS, walks: int = WALKS
) -> list[tuple[str, float]]:
    """``(label, median ms)`` rows, for each N in ``sizes``, medians of ``repeats`` timings, and the
    ``walk`` rows over ``walks`` walks (``run(sizes=(200,), repeats=2, walks=1)`` is a quick smoke run)."""

    def timed(fn: Callable[[], object]) -> float:
        return _median_ms(fn, repeats)

    field = load_map("robocup")
    camera = Camera()
    truth = (1.2, 1.0, 0.3)
    image = ideal_image(field, truth, camera)
    increment = np.array([0.1, 0.0, math.radians(10.0)])
    moved = ideal_image(field, tuple(compose(np.array(truth), increment)), camera)  # after the motion
    rows = []
    for name, base in (("paper", PAPER), ("robust", ROBUST), ("best", BEST)):
        for n in sizes:
            for phase in ("spread", "tracking"):
                core = Condensation(field, camera, replace(base, n_samples=n), np.random.default_rng(0))

                step, with_estimate, around = [], [], []
                for _ in range(repeats):
                    if phase == "tracking":  # set up outside the timing, before each step
                        _converged(core, truth)
                    else:
                        core.reset()
                        core.step(np.zeros(3), image)  # after one image: still spread, as early on
                    started = time.perf_counter()
                    core.step(increment, moved)
                    stepped = time.perf_counter()
                    core.estimate()
                    estimated = time.perf_counter()
                    core.particles(500)
                    core.metrics()
                    done = time.perf_counter()
                    step.append(stepped - started)
                    with_estimate.append(estimated - started)
                    around.append(done - stepped)
                label = f"mcl {name} N={n} {phase}"
                rows.append((f"{label} step [ms]", 1000.0 * float(np.median(step))))
                rows.append((f"{label} step+estimate [ms]", 1000.0 * float(np.median(with_estimate))))
                rows.append((f"{label} estimate+particles+metrics [ms]", 1000.0 * float(np.median(around))))
            if name == "paper":
                core = Condensation(field, camera, replace(base, n_samples=n), np.random.default_rng(0))
                core.step(np.zeros(3), image)
                samples = core.samples.copy()
                pixels = ideal_pixels(field.beacon_xy, samples, camera)
                rows.append((f"mcl   predict N={n} [ms]", timed(lambda c=core: c.predict(increment))))
                rows.append(
                    (
                        f"mcl   ideal_pixels N={n} [ms]",
                        timed(lambda s=samples: ideal_pixels(field.beacon_xy, s, camera)),
                    )
                )
                rows.append(
                    (
                        f"mcl   distances_to_image N={n} [ms]",
                        timed(lambda p=pixels: distances_to_image(p, field.beacon_colour_ids, image)),
                    )
                )
                beacons = ROBUST.sensor.beacons
                rows.append(
                    (
                        f"mcl   log_likelihoods_to_image N={n} [ms]",
                        timed(
                            lambda p=pixels, b=beacons: log_likelihoods_to_image(
                                p, field.beacon_colour_ids, image, b
                            )
                        ),
                    )
                )
                rows.append((f"mcl   resample N={n} [ms]", timed(core.resample)))
        if walks > 0:
            ms = walk_times(base, walks)
            label = f"mcl {name} N={base.n_samples} walk step+estimate"
            rows.append((f"{label} median [ms]", float(np.median(ms))))
            rows.append((f"{label} p99 [ms]", float(np.percentile(ms, 99))))
            rows.append((f"{label} max [ms]", float(ms.max())))
    return rows


if __name__ == "__main__":
    for label, value in run():
        print(f"{label:<60} {value:12.3f}")
