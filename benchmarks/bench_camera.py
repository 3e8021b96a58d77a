"""The camera front end's speed: the beacon detector's time per frame and the MuJoCo world's render.

- ``detector, W x H``: ``Detector.detect`` (image -> 80-pixel row) on MuJoCo renders of a random walk
  on robocup (seed 1000), single-threaded (``cv2.setNumThreads(1)``, BLAS at one thread), the median
  and p99 over every timed call (:func:`vizloc_vision.bench.bench_times`); issue 30's goals: median
  <= 2 ms at 320 x 240 and <= 6 ms at 640 x 480.
- ``detector driver step + drawing, W x H``: the detector driver's step with the detections image drawn
  (what ``beacon_detector`` and ``detect_bag`` do per image); shown, no goal.
- ``MuJoCo render, W x H``: one offscreen EGL render of the world's camera, from the field's centre
  (``benchmarks/mujoco_costs.py``'s :func:`render_times`); reported, no goal.

No row has an in-run reference, so none is held to ``benchmarks/baseline.json`` (``checked`` false).
Where the MuJoCo world cannot render (no EGL, no ``mujoco``) the module prints why and gives no rows.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

import cv2
import threadpoolctl

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchrows import Goal, Row, timed

#: Issue 30's goals on the detector's median per frame, by image size.
GOALS = {(320, 240): 2.0, (640, 480): 6.0}

#: Why no row is held to the baseline.
UNCHECKED = "no in-run reference: not held to the baseline"


def run(
    sizes: tuple[tuple[int, int], ...] = ((320, 240), (640, 480)),
    rounds: int = 10,
    count: int = 20,
    frames: int = 20,
) -> list[Row]:
    """The rows for each image size: ``rounds`` passes over ``count`` frames for the detector,
    ``frames`` timed renders."""
    from mujoco_costs import render_times

    from vizloc_sim.worlds.errors import NoRendererError
    from vizloc_vision.bench import bench_times

    rows: list[Row] = []
    cv2.setNumThreads(1)
    try:
        with threadpoolctl.threadpool_limits(limits=1):
            for width, height in sizes:
                size = f"{width} x {height}"
                times = bench_times(width, height, rounds, count)
                goal = GOALS.get((width, height))
                goals = () if goal is None else (Goal("median", goal, "issue 30"),)
                note = f"{len(times['detect'])} calls, {count} frames x {rounds}; {UNCHECKED}"
                rows.append(_unchecked(timed(f"detector, {size}", times["detect"], goals=goals, note=note)))
                rows.append(
                    _unchecked(
                        timed(
                            f"detector driver step + drawing, {size}",
                            times["driver step + drawing"],
                            note=note,
                        )
                    )
                )
                renders = render_times(width, height, frames)
                note = f"{frames} renders from the field's centre; {UNCHECKED}"
                rows.append(_unchecked(timed(f"MuJoCo render, {size}", renders, note=note)))
    except NoRendererError as error:
        print(f"bench_camera: no rows, the MuJoCo world cannot render here: {error}", flush=True)
        return []
    return rows


def _unchecked(row: Row) -> Row:
    return replace(row, checked=False)


if __name__ == "__main__":
    for row in run():
        print(f"{row.label:<50} {row.median:>10.3f} {row.unit} p99 {row.p99:.3f}")
