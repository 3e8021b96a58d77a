"""``python -m vizloc_vision.bench``: the detector's time per frame, single-threaded (OpenCV's and
BLAS's thread pools at one), on MuJoCo-world renders of 320 x 240 and 640 x 480 (a short random
walk on robocup, seed 1000: 20 frames each), the median and p99 over every timed call. Two rows per
size: ``Detector.detect`` (image -> row) and the driver's step with the detections image drawn.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
import threadpoolctl

__all__ = ["bench", "bench_times", "main"]


def _frames(width: int, height: int, count: int, workdir: Path) -> list[tuple[object, object]]:
    from vizloc_sim.tools.mujoco_bags import make_mujoco_bag
    from vizloc_sim.worlds.mujoco_world import MujocoParams
    from vizloc_vision.ros.camera_bag import camera_infos, messages_with_frames

    base = MujocoParams()
    params = dataclasses.replace(base, model=dataclasses.replace(base.model, width=width, height=height))
    bag = workdir / f"bench_{width}x{height}"
    make_mujoco_bag(bag, "robocup", "random_walk", 1000, count, params=params, overwrite=True)
    return [(f.image, f.info) for _, f in messages_with_frames(bag, camera_infos(bag)) if f is not None]


def bench(width: int, height: int, rounds: int = 10, count: int = 20) -> dict[str, tuple[float, float]]:
    """``{row name: (median ms, p99 ms)}`` for one image size."""
    return {
        name: (float(np.median(times)), float(np.percentile(times, 99)))
        for name, times in bench_times(width, height, rounds, count).items()
    }


def bench_times(width: int, height: int, rounds: int = 10, count: int = 20) -> dict[str, list[float]]:
    """``{row name: every timed call's ms}`` for one image size: ``detect`` and ``driver step +
    drawing``, ``rounds`` passes over ``count`` frames of a MuJoCo walk (after one untimed pass)."""
    from vizloc_msgs_py.map_model import load_map
    from vizloc_vision.camera_info import intrinsics_of
    from vizloc_vision.detector import Detector
    from vizloc_vision.driver import DetectorDriver
    from vizloc_vision.images import to_rgb

    field = load_map("robocup")
    with tempfile.TemporaryDirectory(prefix="vizloc_bench_detector_") as tmp:
        frames = _frames(width, height, count, Path(tmp))
    detector = Detector(field)
    rgbs = [to_rgb(i.encoding, i.height, i.width, i.step, i.data) for i, _ in frames]  # type: ignore[attr-defined]
    intrinsics = intrinsics_of(frames[0][1])
    driver = DetectorDriver(Detector(field))
    out: dict[str, list[float]] = {}
    for name, call in (
        ("detect", lambda k: detector.detect(rgbs[k], intrinsics)),
        ("driver step + drawing", lambda k: driver.step(*frames[k])),
    ):
        for k in range(len(frames)):  # warm-up: tables, caches
            call(k)
        times = []
        for _ in range(rounds):
            for k in range(len(frames)):
                started = time.perf_counter()
                call(k)
                times.append(1000.0 * (time.perf_counter() - started))
        out[name] = times
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m vizloc_vision.bench", description=__doc__)
    parser.add_argument("--rounds", type=int, default=10, help="passes over the 20 frames (default 10)")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    with threadpoolctl.threadpool_limits(limits=1):
        for (width, height), goal in (((320, 240), 2.0), ((640, 480), 6.0)):
            for name, (median, p99) in bench(width, height, args.rounds).items():
                print(
                    f"detector {name} {width}x{height}: median {median:.3f} ms, p99 {p99:.3f} ms (goal median <= {goal:g} ms)"
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
