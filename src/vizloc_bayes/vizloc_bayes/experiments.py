"""Grid Bayes against the paper's claims, over many simulated seeds (no ROS).

``python -m vizloc_bayes.experiments --seeds 20 --steps 30`` runs, for each setting below,
the simulator's ``random_walk`` on robocup with the paper's "combined noise" (30% motion
noise, ``P_offset`` 0.2, ``P_mutation`` 0.001) and prints per setting: runs localized
(the estimate stays within 10 cm and 10 degrees until the end), median iterations to
localize, median final position / heading error, median ms per step, and the images
after which every cell's ``p(position|obs)`` sat on the floor (``d_min`` beyond the
sensor model's reach: the false-positive effect of mutation).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import replace

import numpy as np

from vizloc_bayes.grid import BayesGrid, BayesParams
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.motion import relative_motion
from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.evaluation import summarize
from vizloc_sim.simulator import SimParams, simulate

__all__ = ["SETTINGS", "evaluate", "main"]

PAPER = BayesParams()
#: Name -> core parameters compared.
SETTINGS: dict[str, BayesParams] = {
    "paper": PAPER,
    "entering floor": replace(PAPER, entering_probability=PAPER.p_min),
    "entering floor + ceiling 1-1e-12": replace(PAPER, entering_probability=PAPER.p_min, p_max=1 - 1e-12),
    "blur 0.3": replace(PAPER, motion_blur=0.3),
    "s 2, p_obs [0.01, 0.9], entering floor": replace(
        PAPER, s=2.0, p_obs_min=0.01, p_obs_max=0.9, entering_probability=PAPER.p_min
    ),
    "s 2, p_obs [0.01, 0.9], entering floor, blur 0.3": replace(
        PAPER, s=2.0, p_obs_min=0.01, p_obs_max=0.9, entering_probability=PAPER.p_min, motion_blur=0.3
    ),
}


def evaluate(
    params: BayesParams, sim: SimParams, seeds: range, steps: int, map_name: str = "robocup"
) -> dict:
    """Run the core over ``seeds`` simulated random walks; per-run summaries and floor events."""
    field = load_map(map_name)
    core = BayesGrid(field, sim.camera, params)
    floor_d = params.s * math.sqrt(-math.log(params.p_obs_min))  # d beyond which p sits at p_obs_min
    rows = []
    for seed in seeds:
        run = simulate(field, "random_walk", sim, seed, steps)
        core.reset()
        estimates, times, floors, previous = [], [], 0, None
        for step in run:
            increment = np.zeros(3) if previous is None else relative_motion(previous, step.odom)
            previous = step.odom
            started = time.perf_counter()
            core.step(increment, step.image)
            times.append(1000.0 * (time.perf_counter() - started))
            estimates.append(core.estimate().pose)
            floors += core.metrics()["d_min"] >= floor_d
        summary = summarize(np.array(estimates), np.array([s.truth for s in run]), np.array(times))
        rows.append((summary, floors))
    return {"rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--motion-noise", type=float, default=0.3)
    parser.add_argument("--p-offset", type=float, default=0.2)
    parser.add_argument("--p-mutation", type=float, default=0.001)
    parser.add_argument("--only", action="append", help="run only these settings (by name)")
    args = parser.parse_args(argv)
    sim = SimParams(
        motion_noise_trans=args.motion_noise,
        motion_noise_rot=args.motion_noise,
        image_noise=ImageNoise(p_offset=args.p_offset, p_mutation=args.p_mutation),
    )
    print(
        f"random_walk on robocup, {args.seeds} seeds x {args.steps} images, motion noise {args.motion_noise:g}, "
        f"P_offset {args.p_offset:g}, P_mutation {args.p_mutation:g}"
    )
    print(
        f"{'setting':<50} {'localized':>9} {'iter':>5} {'pos cm':>7} {'head deg':>8} {'ms':>6} {'floors':>6}"
    )
    for name, params in SETTINGS.items():
        if args.only and name not in args.only:
            continue
        rows = evaluate(params, sim, range(args.seeds), args.steps)["rows"]
        localized = [s.iterations for s, _ in rows if s.iterations is not None]
        print(
            f"{name:<50} {len(localized):>4}/{len(rows):<4} "
            f"{(np.median(localized) if localized else float('nan')):>5.1f} "
            f"{np.median([s.final_position for s, _ in rows]) * 100:>7.1f} "
            f"{math.degrees(np.median([s.final_heading for s, _ in rows])):>8.1f} "
            f"{np.median([s.median_ms for s, _ in rows]):>6.1f} "
            f"{sum(f for _, f in rows):>6d}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
