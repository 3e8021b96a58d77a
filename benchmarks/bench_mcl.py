"""Monte Carlo (CONDENSATION) step time: prediction + update + resampling, median ms, one core.

Targets (issue 5): <= 2 ms median at N = 5,000 and <= 20 ms at N = 50,000. The rows also
split the step into its parts (prediction, the camera model ``ideal_pixels``, the eq. 4
``distances_to_image``, resampling, the estimate) so the dominant cost is visible.
Run as ``python benchmarks/bench_mcl.py`` or through ``make bench`` (``run()``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import math  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402

import numpy as np  # noqa: E402

from vizloc_mcl.condensation import PAPER, ROBUST, Condensation  # noqa: E402
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels  # noqa: E402
from vizloc_msgs_py.distance import distances_to_image  # noqa: E402
from vizloc_msgs_py.map_model import load_map  # noqa: E402

REPEATS = 25


def _median_ms(fn, repeats: int = REPEATS) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return 1000.0 * float(np.median(times))


def _fresh_estimate(core: Condensation) -> None:
    core.weights = core.weights  # invalidate the cached main cluster, as after a real step
    core.estimate()
    core.metrics()


def run() -> list[tuple[str, float]]:
    """``(label, median ms)`` rows."""
    field = load_map("robocup")
    camera = Camera()
    image = ideal_image(field, (1.2, 1.0, 0.3), camera)
    increment = np.array([0.1, 0.0, math.radians(10.0)])
    rows = []
    for name, base in (("paper", PAPER), ("robust", ROBUST)):
        for n in (5_000, 50_000):
            core = Condensation(field, camera, replace(base, n_samples=n), np.random.default_rng(0))
            core.step(increment, image)  # warm-up
            rows.append(
                (
                    f"mcl {name} step (predict+update+resample) N={n} [ms]",
                    _median_ms(lambda c=core: c.step(increment, image)),
                )
            )
            if name == "paper":
                samples = core.samples.copy()
                pixels = ideal_pixels(field.beacon_xy, samples, camera)
                rows.append((f"mcl   predict N={n} [ms]", _median_ms(lambda c=core: c.predict(np.zeros(3)))))
                rows.append(
                    (
                        f"mcl   ideal_pixels N={n} [ms]",
                        _median_ms(lambda s=samples: ideal_pixels(field.beacon_xy, s, camera)),
                    )
                )
                rows.append(
                    (
                        f"mcl   distances_to_image N={n} [ms]",
                        _median_ms(lambda p=pixels: distances_to_image(p, field.beacon_colour_ids, image)),
                    )
                )
                rows.append((f"mcl   resample N={n} [ms]", _median_ms(core.resample)))
                rows.append(
                    (
                        f"mcl   estimate+metrics N={n} [ms]",
                        _median_ms(lambda c=core: (c.estimate(), c.metrics())),
                    )
                )
    return rows


if __name__ == "__main__":
    for label, value in run():
        print(f"{label:<60} {value:12.3f}")
