"""The camera front end's speed: the beacon detector's time per frame and the MuJoCo world's render.

- ``detector, W x H``: ``Detector.detect`` (image -> 80-pixel row) on MuJoCo renders of a random walk
  on robocup (seed 1000), single-threaded (``cv2.setNumThreads(1)``, BLAS at one thread), the median
  and p99 over every timed call (:func:`vizloc_vision.bench.bench_times`); issue 30's goals: median
  <= 2 ms at 320 x 240 and <= 6 ms at 640 x 480.
- ``detector driver step + drawing, W x H``: the detector driver's step with the detections image drawn
  (what ``beacon_detector`` and ``detect_bag`` do per image); shown, no goal.
- ``MuJoCo render, W x H``: one offscreen EGL render of the world's camera, from the field's centre
  (``benchmarks/mujoco_costs.py``'s :func:`render_times`); reported, no goal.
- ``MuJoCo stream, 320 x 240 at 30 Hz, per frame``: the wall time the streamed world
  (:func:`vizloc_sim.worlds.mujoco_world.stream`, what ``sim_node camera_rate:=30`` runs) takes per
  camera frame, its physics and odometry ticks and its render (without multisampling, the stream's
  default): at most 33.3 ms keeps real time.
- ``camera chain compute per frame, detector + best grid`` / ``+ best MCL``: the detector driver's step
  (no drawing, as ``beacon_detector`` with no viewer) and one best localizer's step on its row, on
  the streamed frames of a random walk at 30 Hz (the odometry's increments between frames): the work
  of the chain image -> row -> pose without the middleware, a floor under its live latency. Issue 30's
  goal is on the live figure (p99 <= 33 ms with both localizers running), measured by ``make soak``'s
  ``--world mujoco`` and by ``make demo-camera``, not here.

No row has an in-run reference, so none is held to ``benchmarks/baseline.json`` (``checked`` false).
Where the MuJoCo world cannot render (no EGL, no ``mujoco``) the module prints why and gives no rows.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import cv2
import threadpoolctl

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchrows import Goal, Row, timed

#: Issue 30's goals on the detector's median per frame, by image size.
GOALS = {(320, 240): 2.0, (640, 480): 6.0}

_IMAGE = "sensor_msgs/msg/Image"

#: Why no row is held to the baseline.
UNCHECKED = "no in-run reference: not held to the baseline"


def run(
    sizes: tuple[tuple[int, int], ...] = ((320, 240), (640, 480)),
    rounds: int = 10,
    count: int = 20,
    frames: int = 20,
    stream_steps: int = 3,
) -> list[Row]:
    """The rows for each image size: ``rounds`` passes over ``count`` frames for the detector,
    ``frames`` timed renders; then the stream's and the chain's over ``stream_steps`` random-walk
    steps streamed at 30 Hz."""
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
            rows.extend(chain_rows(stream_steps))
    except NoRendererError as error:
        print(f"bench_camera: no rows, the MuJoCo world cannot render here: {error}", flush=True)
        return []
    return rows


def chain_rows(steps: int, seed: int = 1000) -> list[Row]:
    """The streamed world's wall time per frame, and the chain's compute per frame with each best
    localizer, over ``steps`` random-walk steps on robocup streamed at 30 Hz from ``seed``."""
    import numpy as np

    from vizloc_bayes.grid import BayesGrid
    from vizloc_bayes.params import BEST as BAYES_BEST
    from vizloc_mcl.condensation import make_condensation
    from vizloc_mcl.params import BEST as MCL_BEST
    from vizloc_msgs_py.geometry import relative_motion
    from vizloc_msgs_py.map_model import load_map
    from vizloc_msgs_py.ros import messages
    from vizloc_sim.tools.mujoco_bags import CAMERA_IMAGE_RAW, CAMERA_INFO, mujoco_step_messages
    from vizloc_sim.worlds.base import WorldStep
    from vizloc_sim.worlds.mujoco_world import MujocoParams, StreamParams, stream
    from vizloc_vision.detector import Detector
    from vizloc_vision.driver import DetectorDriver

    field = load_map("robocup")
    params = MujocoParams()
    frames: list[WorldStep] = []
    per_frame: list[float] = []
    started = time.perf_counter()
    for event in stream(field, "random_walk", params, seed, steps, stream_params=StreamParams(30.0)):
        if isinstance(event, WorldStep):
            now = time.perf_counter()
            if frames:  # the first frame's time includes building the world
                per_frame.append(1e3 * (now - started))
            started = now
            frames.append(event)
    inputs = []
    for frame in frames:  # the bytes beacon_detector receives, and the camera_info it pairs them with
        published = dict(mujoco_step_messages(frame, params))
        inputs.append((messages.serialize(published[CAMERA_IMAGE_RAW]), published[CAMERA_INFO]))
    driver = DetectorDriver(Detector(field), draw=False)
    rows_of = [driver.step(messages.deserialize(data, _IMAGE), info) for data, info in inputs]  # warm-up
    camera = driver.row_camera
    assert camera is not None and all(out is not None for out in rows_of)
    note = f"{len(per_frame)} frames of {steps} streamed random-walk steps, seed {seed}; {UNCHECKED}"
    rows = [_unchecked(timed("MuJoCo stream, 320 x 240 at 30 Hz, per frame", per_frame, note=note))]
    cores = {
        "best grid": lambda: BayesGrid(field, camera, BAYES_BEST),
        "best MCL": lambda: make_condensation(field, camera, MCL_BEST),
    }
    for name, make in cores.items():
        core = make()
        times = []
        previous = None
        for frame, (data, info) in zip(frames, inputs, strict=True):
            increment = np.zeros(3) if previous is None else relative_motion(previous, frame.odom)
            previous = frame.odom
            t = time.perf_counter()
            out = driver.step(messages.deserialize(data, _IMAGE), info)
            assert out is not None
            core.step(increment, out.row)
            core.estimate()
            times.append(1e3 * (time.perf_counter() - t))
        label = f"camera chain compute per frame, detector + {name}"
        rows.append(_unchecked(timed(label, times[1:], note=f"decode, detect, step, estimate; {note}")))
    return rows


def _unchecked(row: Row) -> Row:
    return replace(row, checked=False)


if __name__ == "__main__":
    for row in run():
        print(f"{row.label:<50} {row.median:>10.3f} {row.unit} p99 {row.p99:.3f}")
