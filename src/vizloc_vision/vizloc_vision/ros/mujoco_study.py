"""``python -m vizloc_vision.ros.mujoco_study``: the detector on MuJoCo-world bags, scored against
their ground truth (:mod:`vizloc_vision.evaluation`), per lighting condition: the default light,
x0.5, x1.5, a warm tint, and orange balls on the floor. Needs ``vizloc_sim`` and MuJoCo's EGL
rendering. Seeds 0-19 are the reporting seeds; tune on seeds from 1000 on.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from vizloc_msgs_py.errors import VizlocError
from vizloc_vision.evaluation import DetectionScore
from vizloc_vision.ros.score_bag import score_bag

__all__ = ["CONDITIONS", "main", "parse_seeds", "run_condition"]

#: name -> (light scale, tint (r, g, b), orange balls on the floor)
CONDITIONS: dict[str, tuple[float, tuple[float, float, float], int]] = {
    "default": (1.0, (1.0, 1.0, 1.0), 0),
    "light x0.5": (0.5, (1.0, 1.0, 1.0), 0),
    "light x1.5": (1.5, (1.0, 1.0, 1.0), 0),
    "warm tint": (1.0, (1.2, 1.0, 0.7), 0),
    "orange balls": (1.0, (1.0, 1.0, 1.0), 3),
}


def run_condition(
    name: str,
    seeds: list[int],
    steps: int,
    workdir: Path,
    map_ref: str = "robocup",
    colours: str | None = None,
) -> DetectionScore:
    """Make one bag per seed under condition ``name`` and score the detector on them."""
    from vizloc_msgs_py.map_model import load_map
    from vizloc_sim.tools.mujoco_bags import make_mujoco_bag
    from vizloc_sim.worlds.mjcf import Ball
    from vizloc_sim.worlds.mujoco_world import MujocoParams

    light, tint, n_balls = CONDITIONS[name]
    base = MujocoParams()
    model = dataclasses.replace(base.model, light=light, tint_r=tint[0], tint_g=tint[1], tint_b=tint[2])
    params = dataclasses.replace(base, model=model)
    field = load_map(map_ref)
    total = DetectionScore()
    for seed in seeds:
        rng = np.random.default_rng(seed + 7919)
        balls = tuple(
            Ball(float(rng.uniform(0.3, field.width - 0.3)), float(rng.uniform(0.3, field.height - 0.3)))
            for _ in range(n_balls)
        )
        bag = workdir / f"{name.replace(' ', '_')}_{seed}"
        make_mujoco_bag(bag, map_ref, "random_walk", seed, steps, params=params, balls=balls, overwrite=True)
        total.add(score_bag(bag, colours))
    return total


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``0-19`` or ``0,3,5`` (ValueError for anything else)."""
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m vizloc_vision.ros.mujoco_study", description=__doc__)
    parser.add_argument("--seeds", default="0-19", help="seeds, e.g. 0-19 or 1000-1004 (default 0-19)")
    parser.add_argument("--steps", type=int, default=50, help="images per bag (default 50)")
    parser.add_argument("--conditions", default=",".join(CONDITIONS), help="comma-separated conditions")
    parser.add_argument("--colours", help="colour file (default: the map's palette)")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    seeds = parse_seeds(args.seeds)
    with tempfile.TemporaryDirectory(prefix="vizloc_mujoco_study_") as tmp:
        try:
            for name in args.conditions.split(","):
                score = run_condition(name, seeds, args.steps, Path(tmp), colours=args.colours)
                print(f"{name} (seeds {args.seeds}): {score.line()}", flush=True)
        except (VizlocError, KeyError) as error:
            print(f"error: {error}", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
