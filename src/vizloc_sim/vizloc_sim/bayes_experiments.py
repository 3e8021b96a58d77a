"""Grid Bayes against the paper's claims, over many simulated seeds (no ROS).

The paper (section 4): the Bayes filter "locates the robot in 2-4 iterations" and, with
30% motion noise, ``P_offset`` 0.2 and ``P_mutation`` 0.001, "delivers localization errors
smaller than 2.5 cm in x, y and 5 degrees in orientation". Here *iterations* are images
until the estimate stays within 10 cm and 10 degrees of the truth to the end of the run
(:func:`vizloc_sim.evaluation.iterations_to_localize`).

``python -m vizloc_sim.bayes_experiments --seeds 20 --settings paper,robust --conditions noise30``
runs every (setting, condition, seed) over at most ``--workers`` processes (default 2) and
prints per setting and condition: runs localized, median iterations, runs localized within
4 images, median and 90th-percentile final position error, median final heading error,
runs whose final error is under 2.5 cm and 5 degrees, median ms per step (wall clock, with
the other workers running). ``--sweep`` runs the grid of :data:`SWEEP` instead of named
settings. ``--bags`` runs the settings over the reference bags (``bags/*``, needs rclpy for
the bag reader) and scores them against ``/ground_truth`` (on a bag with a kidnap, the
iterations count from the kidnap: metadata ``kidnapped_steps``).

Conditions (:data:`CONDITIONS`): the simulator's ``random_walk`` (and ``kidnap``) with the
paper's combined noise on robocup and its variants; for ``kidnap`` the iterations are
counted from the kidnap (images until the estimate stays right again); ``paper30`` is the
paper's own Fig. 2 run (``scenario = "paper"``, 10 images) under the combined noise.
"""

from __future__ import annotations

import argparse
import itertools
import math
import multiprocessing
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from vizloc_bayes.grid import PRESETS, BayesGrid, BayesParams
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.distance import BeaconLikelihood, ObservationModel
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.evaluation import iterations_to_localize, localize_steps, pose_errors
from vizloc_sim.simulator import SimParams, simulate

__all__ = ["CONDITIONS", "SETTINGS", "SWEEP", "Condition", "RunResult", "evaluate", "main", "run_one"]


@dataclass(frozen=True)
class Condition:
    """A simulated test condition."""

    map_name: str = "robocup"
    scenario: str = "random_walk"
    motion_noise: float = 0.3
    p_offset: float = 0.2
    p_mutation: float = 0.001
    steps: int = 30
    options: dict = field(default_factory=dict)
    #: the image index from which iterations count (the kidnap step), else 0
    start: int = 0

    def sim(self) -> SimParams:
        return SimParams(
            motion_noise_trans=self.motion_noise,
            motion_noise_rot=self.motion_noise,
            image_noise=ImageNoise(p_offset=self.p_offset, p_mutation=self.p_mutation),
        )


CONDITIONS: dict[str, Condition] = {
    "noise30": Condition(),
    "noise10": Condition(motion_noise=0.1),
    "symmetric30": Condition(map_name="robocup_symmetric"),
    "few30": Condition(map_name="robocup_few"),
    "large30": Condition(map_name="large", steps=40),
    "kidnap30": Condition(scenario="kidnap", steps=50, options={"kidnap_step": 25}, start=25),
    # the paper's Fig. 2 run (forward 0.50 m / turn 45 degrees, continued) for 10 images
    "paper30": Condition(scenario="paper", steps=10),
}

PAPER = PRESETS["paper"]
#: Named settings: the two presets and a few single changes from the paper.
SETTINGS: dict[str, BayesParams] = {
    **PRESETS,
    "paper+enter_floor": replace(PAPER, entering_probability=PAPER.p_min),
    "paper+blur0.3": replace(PAPER, motion_blur=0.3),
    "paper+s3+pobs1e-3..0.9": replace(PAPER, s=3.0, p_obs_min=1e-3, p_obs_max=0.9),
    "norm": replace(PAPER, normalised=True),
    "norm+s3+pmin1e-3": replace(PAPER, normalised=True, s=3.0, p_obs_min=1e-3),
    # the robust preset with the per-beacon sensor model of vizloc_msgs_py.distance (the MCL
    # robust preset's); not adopted: no better than eq. 4 on seeds 0-19 and 200-219
    "robust+beacons": replace(
        PRESETS["robust"],
        observation_model="beacons",
        p_obs_min=1e-10,
        beacons=BeaconLikelihood(sigma=2.5, p_miss=0.05, p_false=0.01),
    ),
}
#: Candidates for the robust preset, from the screening sweep (``--sweep``, 8 seeds).
_BASE = replace(
    PAPER,
    normalised=True,
    p_obs_min=1e-3,
    blur_floor_cells=0.3,
    blur_floor_deg=0.5,
    blur_max_heading_cells=30,
)
SETTINGS.update(
    {
        "cand s1.5 blur0.2": replace(_BASE, s=1.5, motion_blur=0.2),
        "cand s1.5 blur0.3": replace(_BASE, s=1.5, motion_blur=0.3),
        "cand s2 blur0.3": replace(_BASE, s=2.0, motion_blur=0.3),
        "cand s2 blur0.3 mem0.9": replace(_BASE, s=2.0, motion_blur=0.3, memory=0.9),
        "cand s2 blur0.3 floor1e-6": replace(_BASE, s=2.0, motion_blur=0.3, belief_floor=1e-6),
        "cand s1 blur0.3": replace(_BASE, s=1.0, motion_blur=0.3),
        "cand s0.7 blur0.3": replace(_BASE, s=0.7, motion_blur=0.3),
        "cand s1 blur0.2": replace(_BASE, s=1.0, motion_blur=0.2),
        "cand s1 blur0.45": replace(_BASE, s=1.0, motion_blur=0.45),
        "cand s1 blur0.3 pmin1e-2": replace(_BASE, s=1.0, motion_blur=0.3, p_obs_min=1e-2),
        "cand s1 blur0.6": replace(_BASE, s=1.0, motion_blur=0.6),
        "cand s1 blur0.8": replace(_BASE, s=1.0, motion_blur=0.8),
        "cand s1.5 blur0.6": replace(_BASE, s=1.5, motion_blur=0.6),
        "cand s1 blur0.45 floors1": replace(
            _BASE, s=1.0, motion_blur=0.45, blur_floor_cells=1.0, blur_floor_deg=2.0
        ),
    }
)


def _sweep() -> dict[str, BayesParams]:
    """The normalised-mode grid searched for the robust preset."""
    grid = {}
    for s, p_obs_min, blur, window in itertools.product(
        (1.5, 2.0, 3.0), (1e-2, 1e-3), (0.2, 0.3, 0.5), (2, 5)
    ):
        name = f"norm s{s:g} pmin{p_obs_min:g} blur{blur:g} win{window}"
        grid[name] = replace(
            PAPER,
            normalised=True,
            s=s,
            p_obs_min=p_obs_min,
            motion_blur=blur,
            blur_floor_cells=0.3,
            blur_floor_deg=0.5,
            blur_max_heading_cells=30,
            estimate_window_cells=window,
            estimate_window_deg=2.0 * window,
        )
    return grid


#: The sweep of ``--sweep``.
SWEEP: dict[str, BayesParams] = _sweep()


@dataclass(frozen=True)
class RunResult:
    """One setting on one seed of one condition."""

    setting: str
    condition: str
    seed: int
    iterations: int | None  # counted from ``Condition.start``
    final_position: float
    final_heading: float
    tail_position: float  # median position error over the last 10 images
    median_ms: float


_MODELS: dict[tuple, ObservationModel] = {}  # per worker process


def _grid(map_name: str, camera: Camera, params: BayesParams) -> BayesGrid:
    """A cube sharing this process's eq. 4 model for the same map and cells."""
    field_map = load_map(map_name)
    key = BayesGrid.observation_key(field_map, camera, params)
    grid = BayesGrid(field_map, camera, params, observation=_MODELS.get(key))
    if key not in _MODELS:
        _MODELS.clear()  # one model at a time: memory
        _MODELS[key] = grid.observation
    return grid


def run_one(task: tuple[str, BayesParams, str, Condition, int]) -> RunResult:
    """Run one setting over one simulated seed of a condition."""
    setting, params, condition_name, condition, seed = task
    sim = condition.sim()
    core = _grid(condition.map_name, sim.camera, params)
    run = simulate(
        load_map(condition.map_name), condition.scenario, sim, seed, condition.steps, **condition.options
    )
    result = localize_steps(core, run)
    position, heading = pose_errors(result.poses, np.array([s.truth for s in run]))
    iterations = iterations_to_localize(position[condition.start :], heading[condition.start :])
    return RunResult(
        setting,
        condition_name,
        seed,
        iterations,
        float(position[-1]),
        float(heading[-1]),
        float(np.median(position[-10:])),
        float(np.median(result.compute_ms)),
    )


def evaluate(
    settings: dict[str, BayesParams], conditions: dict[str, Condition], seeds: range, workers: int = 2
):
    """Every (setting, condition, seed), over at most ``workers`` processes; yields
    ``(condition, setting, [RunResult per seed])`` in that order, as they complete."""
    groups = [(cname, name) for cname in conditions for name in settings]
    tasks = [
        (name, settings[name], cname, conditions[cname], seed) for cname, name in groups for seed in seeds
    ]
    pool = multiprocessing.get_context("fork").Pool(workers) if workers > 1 else None
    try:
        results = (
            pool.imap(run_one, tasks, chunksize=max(1, len(seeds) // workers))
            if pool
            else map(run_one, tasks)
        )
        for cname, name in groups:
            yield cname, name, [next(results) for _ in seeds]
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()


def table_row(results: list[RunResult]) -> dict[str, float]:
    """The summary of one (setting, condition) over its seeds."""
    localized = [r.iterations for r in results if r.iterations is not None]
    final = np.array([r.final_position for r in results])
    head = np.array([r.final_heading for r in results])
    return {
        "runs": len(results),
        "localized": len(localized),
        "iterations": float(np.median(localized)) if localized else float("nan"),
        "within4": sum(1 for i in localized if i <= 4),
        "final_cm": 100 * float(np.median(final)),
        "final_cm_p90": 100 * float(np.percentile(final, 90)),
        "final_deg": math.degrees(float(np.median(head))),
        "claim": int(np.sum((final < 0.025) & (head < math.radians(5.0)))),
        "tail_cm": 100 * float(np.median([r.tail_position for r in results])),
        "ms": float(np.median([r.median_ms for r in results])),
    }


HEADER = (
    f"{'setting':<42} {'condition':<12} {'loc':>5} {'iter':>5} {'<=4':>4} {'fin cm':>6} {'p90':>6} "
    f"{'fin deg':>7} {'claim':>5} {'tail cm':>7} {'ms':>6}"
)


def format_row(setting: str, condition: str, row: dict[str, float]) -> str:
    n = row["runs"]
    return (
        f"{setting:<42} {condition:<12} {row['localized']:>2}/{n:<2} {row['iterations']:>5.1f} "
        f"{row['within4']:>4} {row['final_cm']:>6.1f} {row['final_cm_p90']:>6.1f} {row['final_deg']:>7.1f} "
        f"{row['claim']:>2}/{n:<2} {row['tail_cm']:>7.1f} {row['ms']:>6.1f}"
    )


def bag_results(settings: dict[str, BayesParams], bags_dir: Path) -> list[tuple[str, str, dict]]:
    """Each setting over each reference bag: iterations, final errors, ms (imports the bag reader)."""
    from vizloc_msgs_py import topics  # the bag reader needs rclpy: imported only here
    from vizloc_msgs_py.bagio import bag_metadata, read_messages
    from vizloc_msgs_py.conversions import odometry_to_pose, stamp_to_ns
    from vizloc_msgs_py.offline import load_inputs, localize

    rows = []
    for bag in sorted(p for p in bags_dir.iterdir() if (p / "metadata.yaml").exists()):
        meta = bag_metadata(bag)
        map_name = meta.get("map", "robocup")
        camera = Camera(
            alpha=float(meta.get("camera.alpha", Camera().alpha)), L=float(meta.get("camera.L", Camera().L))
        )
        truth = {
            stamp_to_ns(m.msg.header.stamp): odometry_to_pose(m.msg)
            for m in read_messages(bag, [topics.GROUND_TRUTH])
        }
        odom_stamps, odom_poses, images = load_inputs(bag)
        for name, params in settings.items():
            run = localize(_grid(map_name, camera, params), odom_stamps, odom_poses, images)
            position, heading = pose_errors(run.poses, np.array([truth[s] for s in run.stamps]))
            start = (
                min(int(k) for k in meta["kidnapped_steps"].split(",")) if meta.get("kidnapped_steps") else 0
            )
            rows.append(
                (
                    name,
                    bag.name,
                    {
                        "iterations": iterations_to_localize(position[start:], heading[start:]),
                        "final_cm": 100 * float(position[-1]),
                        "final_deg": math.degrees(float(heading[-1])),
                        "tail_cm": 100 * float(np.median(position[-10:])),
                        "ms": float(np.median(run.compute_ms)),
                    },
                )
            )
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.bayes_experiments", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--settings", default="paper,robust", help="comma-separated names of SETTINGS")
    parser.add_argument("--sweep", action="store_true", help="run the SWEEP grid instead of --settings")
    parser.add_argument("--only", help="with --sweep: only names containing this text")
    parser.add_argument(
        "--conditions", default="noise30", help=f"comma-separated, of {', '.join(CONDITIONS)}"
    )
    parser.add_argument("--bags", type=Path, help="run the settings over the bags in this directory")
    args = parser.parse_args(argv)
    if args.sweep:
        settings = {k: v for k, v in SWEEP.items() if not args.only or args.only in k}
    else:
        names = [n.strip() for n in args.settings.split(",") if n.strip()]
        unknown = [n for n in names if n not in SETTINGS]
        if unknown:
            parser.error(f"unknown setting {unknown[0]!r}; known: {', '.join(SETTINGS)}")
        settings = {n: SETTINGS[n] for n in names}
    if args.bags:
        print(
            f"{'setting':<42} {'bag':<14} {'iter':>5} {'fin cm':>6} {'fin deg':>7} {'tail cm':>7} {'ms':>6}"
        )
        for name, bag, row in bag_results(settings, args.bags):
            it = "never" if row["iterations"] is None else str(row["iterations"])
            print(
                f"{name:<42} {bag:<14} {it:>5} {row['final_cm']:>6.1f} {row['final_deg']:>7.1f} "
                f"{row['tail_cm']:>7.1f} {row['ms']:>6.1f}",
                flush=True,
            )
        return 0
    conditions = {}
    for cname in (n.strip() for n in args.conditions.split(",") if n.strip()):
        if cname not in CONDITIONS:
            parser.error(f"unknown condition {cname!r}; known: {', '.join(CONDITIONS)}")
        conditions[cname] = CONDITIONS[cname]
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(f"{args.seeds} seeds from {args.first_seed}; columns: see the module docstring")
    print(HEADER)
    for cname, name, results in evaluate(settings, conditions, seeds, args.workers):
        print(format_row(name, cname, table_row(results)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
