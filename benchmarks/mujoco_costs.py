"""The MuJoCo world's costs and its odometry's drift: ``python benchmarks/mujoco_costs.py``.

The render times are also ``make bench`` rows (``benchmarks/bench_camera.py`` calls
:func:`render_times`); this script needs EGL and takes about a minute: prints the render time per frame at 320 x 240 and 640 x 480, the physics step's cost, the
world's step (one command, ``period`` of physics) and a bag's size per 50 images, then the drift of
the wheel-encoder odometry on 50-step random walks on robocup (the physics' own motion noise):
dead reckoning from the true start against the truth after 50 steps, and the per-step error of the
odometry's increment against the true one.
"""

from __future__ import annotations

import argparse
import itertools
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from vizloc_msgs_py.geometry import compose, relative_motion, wrap_angle
from vizloc_msgs_py.map_model import load_map
from vizloc_sim.tools.mujoco_bags import make_mujoco_bag
from vizloc_sim.worlds.mjcf import WorldModel
from vizloc_sim.worlds.mujoco_world import MujocoParams, MujocoWorld, run


def render_times(width: int, height: int, frames: int) -> list[float]:
    """Wall-clock ms of each of ``frames`` offscreen renders of ``width x height`` on robocup, from the
    centre (one untimed render first)."""
    params = MujocoParams(model=WorldModel(width=width, height=height))
    with MujocoWorld(load_map("robocup"), params) as world:
        world.reset(np.array([1.45, 1.2, 0.3]))
        world.render()
        times = []
        for _ in range(frames):
            t = time.perf_counter()
            world.render()
            times.append(1e3 * (time.perf_counter() - t))
    return times


def render_ms(width: int, height: int, frames: int) -> float:
    """Median wall-clock ms of one offscreen render of ``width x height`` on robocup, from the centre."""
    return statistics.median(render_times(width, height, frames))


def physics_costs(commands: int) -> tuple[float, float]:
    """(median us per ``mj_step``, median ms per world step of one command) driving on robocup."""
    field = load_map("robocup")
    with MujocoWorld(field) as world:
        world.reset(np.array([0.6, 1.2, 0.0]))
        mj = world.mujoco
        times = []
        for _ in range(5):
            t = time.perf_counter()
            mj.mj_step(world.model, world.data, nstep=200)
            times.append((time.perf_counter() - t) / 200)
        step_times = []
        for k in range(commands):
            t = time.perf_counter()
            world.step((0.15, math.radians(30.0 if k % 2 else -30.0)))
            step_times.append(time.perf_counter() - t)
    return 1e6 * statistics.median(times), 1e3 * statistics.median(step_times)


def bag_mb(images: int) -> float:
    """Size in MB (10^6 bytes) of a MuJoCo bag of ``images`` 320 x 240 images."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "bag"
        make_mujoco_bag(out, "robocup", "random_walk", 0, images)
        return sum(f.stat().st_size for f in out.iterdir()) / 1e6


def drift(seeds: list[int], steps: int) -> None:
    """Print the odometry's drift on ``steps``-step random walks, one line per seed and the medians."""
    field = load_map("robocup")
    params = MujocoParams(model=WorldModel(width=32, height=24))  # images unused: tiny renders
    finals, headings, trans_errors, rot_errors = [], [], [], []
    for seed in seeds:
        run_steps = list(run(field, "random_walk", params, seed, steps))
        start = run_steps[0].truth
        last = run_steps[-1]
        dead = compose(start, last.odom)
        final = math.hypot(*(dead[:2] - last.truth[:2]))
        heading = abs(math.degrees(wrap_angle(dead[2] - last.truth[2])))
        travelled = 0.0
        for a, b in itertools.pairwise(run_steps):
            o = relative_motion(a.odom, b.odom)
            t = relative_motion(a.truth, b.truth)
            travelled += math.hypot(t[0], t[1])
            if b.command[0] > 0:
                trans_errors.append(abs(math.hypot(o[0], o[1]) - math.hypot(t[0], t[1])) / b.command[0])
            rot_errors.append(abs(math.degrees(wrap_angle(o[2] - t[2]))))
        finals.append(final)
        headings.append(heading)
        print(
            f"seed {seed}: travelled {travelled:.2f} m, dead reckoning after {steps - 1} moves off by "
            f"{100 * final:.1f} cm and {heading:.2f} deg"
        )
    print(
        f"median over {len(seeds)} walks: final {100 * statistics.median(finals):.1f} cm, "
        f"{statistics.median(headings):.2f} deg; per step: translation error "
        f"{100 * statistics.median(trans_errors):.2f}% of the commanded (p95 "
        f"{100 * float(np.percentile(trans_errors, 95)):.2f}%), rotation error "
        f"{statistics.median(rot_errors):.3f} deg (p95 {float(np.percentile(rot_errors, 95)):.3f})"
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=5, help="random walks for the drift (seeds 0..N-1)")
    parser.add_argument("--frames", type=int, default=20, help="renders timed per size")
    args = parser.parse_args()
    for width, height in ((320, 240), (640, 480)):
        print(f"render {width} x {height}: {render_ms(width, height, args.frames):.1f} ms per frame (median)")
    step_us, command_ms = physics_costs(10)
    print(f"physics: {step_us:.1f} us per mj_step (median), {command_ms:.1f} ms per world step (one command)")
    print(f"bag: {bag_mb(50):.2f} MB per 50 images of 320 x 240 (rgb8, uncompressed MCAP)")
    drift(list(range(args.seeds)), 50)


if __name__ == "__main__":
    main()
