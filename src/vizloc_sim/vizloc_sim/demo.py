"""``make demo``: the main job, in its present form.

What runs today, on the default map (robocup.yaml):

1. the paper's Fig. 2 scenario through the simulator, printing what the cone camera
   sees at each pose (the 80-pixel image as a row of colour letters);
2. one random walk with the paper's realistic noise (10% motion noise, P_offset 0.2,
   P_mutation 0.001), given to both localizers offline on identical data, and the
   comparison: iterations to localize (10 cm, 10 degrees), final error, ms per step.

The live ROS 2 pipeline (sim_node, bayes_node, mcl_node and record as separate
processes over DDS, then evaluate) is the full form of this demo, still to come
(issue 6); this module says so when it runs.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from vizloc_msgs_py import Camera, ImageNoise, load_map
from vizloc_msgs_py.offline import localize
from vizloc_sim.evaluation import summarize
from vizloc_sim.simulator import SimParams, simulate


def image_row(image: np.ndarray, letters: dict[int, str]) -> str:
    """An image as text: '.' for no beacon, the colour's initial otherwise."""
    return "".join(letters.get(int(v), "?") if v else "." for v in image)


def localizers(field, camera, seed: int):
    """The localizer cores that exist, by name."""
    cores = {}
    try:
        from vizloc_bayes.grid import BayesGrid, BayesParams

        cores["bayes"] = lambda: BayesGrid(field, camera, BayesParams())
    except ImportError as error:
        print(f"(bayes localizer not available: {error})")
    try:
        from vizloc_mcl.condensation import PAPER, Condensation

        cores["mcl"] = lambda: Condensation(field, camera, PAPER, np.random.default_rng(seed))
    except ImportError as error:
        print(f"(mcl localizer not available: {error})")
    return cores


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--map", default="robocup", help="map name or path (default robocup)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--steps", type=int, default=30, help="random-walk length (default 30)")
    args = parser.parse_args(argv)

    field = load_map(args.map)
    camera = Camera()
    letters = {c.id: c.name[0].upper() for c in field.colours}
    print(f"vizloc demo on {field.name}: {field.width} m x {field.height} m, {len(field.beacons)} beacons")
    print("NOTE: the live ROS 2 pipeline form of this demo comes with issue 6; this runs the offline form.\n")

    print("1. The paper's Fig. 2 run: what the cone camera sees (alpha 60 deg, L 2.5 m)")
    for step in simulate(field, "paper", SimParams(camera=camera), seed=args.seed):
        x, y, theta = step.truth
        print(
            f"  step {step.index:2d}  ({x:4.2f}, {y:4.2f}, {math.degrees(theta):6.1f} deg)  |{image_row(step.image, letters)}|"
        )

    noise = ImageNoise(p_offset=0.2, p_mutation=0.001)
    params = SimParams(motion_noise_trans=0.10, motion_noise_rot=0.10, camera=camera, image_noise=noise)
    steps = simulate(field, "random_walk", params, seed=args.seed, steps=args.steps)
    stamps = [s.stamp_ns for s in steps]
    odom = np.array([s.odom for s in steps])
    images = [(s.stamp_ns, s.image) for s in steps]
    truth = np.array([s.truth for s in steps])
    print(
        f"\n2. Random walk, {len(steps)} images, 10% motion noise, P_offset 0.2, P_mutation 0.001, seed {args.seed}"
    )
    print(f"  {'method':<8}{'iterations':>12}{'final cm':>10}{'final deg':>11}{'ms/step':>10}{'total s':>9}")
    cores = localizers(field, camera, args.seed)
    for name, make in cores.items():
        started = time.perf_counter()
        run = localize(make(), stamps, odom, images)
        total = time.perf_counter() - started
        summary = summarize(run.poses, truth, run.compute_ms)
        iterations = "never" if summary.iterations is None else str(summary.iterations)
        print(
            f"  {name:<8}{iterations:>12}{100 * summary.final_position:>10.1f}"
            f"{math.degrees(summary.final_heading):>11.1f}{summary.median_ms:>10.1f}{total:>9.1f}"
        )
    if not cores:
        print("  no localizer is available yet")
    return 0


if __name__ == "__main__":
    sys.exit(main())
