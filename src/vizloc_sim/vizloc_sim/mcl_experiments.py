"""Re-runnable experiments for the paper's Monte Carlo claims (section 4), offline and ROS-free.

Each *condition* is a map, a simulator configuration (:mod:`vizloc_sim.simulator`), a
scenario and a localizer configuration; each is run over ``--seeds`` seeds (the seed
drives both the simulator and the filter's rng). Per run:

- ``iterations``: the first step (1-based, counting the first image as 1) from which the
  estimate stays within 10 cm and 10 degrees of the truth until the end; ``None``
  (counted as "not localized") when the last estimate is outside;
- ``first_within``: the first step within both tolerances (may leave them again);
- ``final_err`` (m), ``final_dtheta`` (deg), ``final_dcos`` = ``|cos theta_est - cos theta|``,
  ``final_std_cos`` (the paper's Fig. 4 spread) at the last step;
- ``ms``: median wall-clock milliseconds of ``core.step``;
- ``within_after``: the fraction of the steps from ``first_within`` on that are within both
  tolerances (how well the filter tracks once it has found the robot).

The summary also counts the runs whose final error meets the paper's MCL claim, ``<= 10 cm``
and ``|cos theta_est - cos theta| <= 0.12`` (``claim``), and those meeting the robust goal,
localized in ``<= 8`` iterations with a final error ``<= 5 cm`` (``goal``), and those ending
within the paper's Bayes accuracy, 2.5 cm and 5 degrees (``2.5cm``).

For the kidnap scenario the counts start at the kidnap step (iterations to *recover*).
Run ``python -m vizloc_sim.mcl_experiments --help``; ``--workers`` is at most 2.
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from multiprocessing import Pool

import numpy as np

from vizloc_mcl.condensation import PAPER, ROBUST, Condensation, McParams
from vizloc_msgs_py.camera import Camera, wrap_angle
from vizloc_msgs_py.distance import BeaconLikelihood
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.motion import relative_motion
from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.evaluation import (
    HEADING_TOLERANCE,
    POSITION_TOLERANCE,
    first_within,
    iterations_to_localize,
    localize_steps,
    pose_errors,
)

__all__ = [
    "Condition",
    "RunResult",
    "conditions",
    "main",
    "oracle_bound",
    "run_condition",
    "run_one",
]

POS_TOL = POSITION_TOLERANCE
ANG_TOL = HEADING_TOLERANCE


@dataclass(frozen=True)
class Condition:
    """One experimental condition (run over many seeds)."""

    label: str
    params: McParams
    map_name: str = "robocup"
    scenario: str = "random_walk"
    steps: int = 50
    motion_noise: float = 0.0
    p_offset: float = 0.0
    p_mutation: float = 0.0
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class RunResult:
    """What one seed of a condition produced."""

    iterations: int | None
    first_within: int | None
    final_err: float
    final_dtheta: float
    final_dcos: float
    final_std_cos: float
    ms: float
    within_after: float = float("nan")


def run_one(condition: Condition, seed: int) -> RunResult:
    """Simulate ``condition`` with ``seed`` and run the localizer over it (the offline driver)."""
    from vizloc_sim.simulator import SimParams, simulate

    field_map = load_map(condition.map_name)
    camera = Camera()
    sim = SimParams(
        motion_noise_trans=condition.motion_noise,
        motion_noise_rot=condition.motion_noise,
        camera=camera,
        image_noise=ImageNoise(p_offset=condition.p_offset, p_mutation=condition.p_mutation),
    )
    steps = simulate(field_map, condition.scenario, sim, seed, condition.steps, **condition.options)
    core = Condensation(field_map, camera, condition.params, np.random.default_rng(10_000 + seed))
    run = localize_steps(core, steps)
    pos_err, ang_err = pose_errors(run.poses, np.array([s.truth for s in steps]))
    kidnaps = [s.index for s in steps if s.kidnapped]
    start = kidnaps[-1] if kidnaps else 0
    return _errors_result(pos_err, ang_err, run.compute_ms, start=start, core=core, truth=steps[-1].truth)


def _errors_result(
    pos_err: np.ndarray, ang_err: np.ndarray, times: np.ndarray, *, start: int, core, truth
) -> RunResult:
    pose = core.estimate().pose
    first = first_within(pos_err[start:], ang_err[start:])
    if first is None:
        within_after = 0.0
    else:
        ok = (pos_err <= POS_TOL) & (ang_err <= ANG_TOL)
        within_after = float(ok[start + first - 1 :].mean())
    return RunResult(
        iterations=iterations_to_localize(pos_err[start:], ang_err[start:]),
        first_within=first,
        final_err=float(pos_err[-1]),
        final_dtheta=math.degrees(ang_err[-1]),
        final_dcos=abs(math.cos(pose[2]) - math.cos(truth[2])),
        final_std_cos=core.metrics()["std_cos"],
        ms=float(np.median(times)),
        within_after=within_after,
    )


def run_bag(path: str, params: McParams, seed: int) -> RunResult:
    """Run the localizer (rng seeded by ``seed``) over a reference bag and score it against /ground_truth.

    For a kidnap bag (a ground-truth jump above 0.5 m) the counts start at the jump.
    """
    from vizloc_msgs_py import conversions
    from vizloc_msgs_py.bagio import bag_metadata, read_messages
    from vizloc_msgs_py.offline import load_inputs, localize

    field_map = load_map(bag_metadata(path).get("map", "robocup"))
    truth = {
        conversions.stamp_to_ns(m.msg.header.stamp): conversions.odometry_to_pose(m.msg)
        for m in read_messages(path, ["/ground_truth"])
    }
    odom_stamps, odom_poses, images = load_inputs(path)
    core = Condensation(field_map, Camera(), params, np.random.default_rng(10_000 + seed))
    run = localize(core, odom_stamps, odom_poses, images)
    true = np.array([truth[stamp] for stamp in run.stamps])
    pos_err, ang_err = pose_errors(run.poses, true)
    jumps = np.flatnonzero(np.hypot(*np.diff(true[:, :2], axis=0).T) > 0.5)
    start = int(jumps[0]) + 1 if jumps.size else 0
    return _errors_result(pos_err, ang_err, run.compute_ms, start=start, core=core, truth=true[-1])


def exact_log_likelihood(
    ideal: np.ndarray, real: np.ndarray, noise: ImageNoise, n_colours: int
) -> np.ndarray:
    """``log p(real | ideal)`` under the simulator's own image noise (:mod:`vizloc_msgs_py.noise`).

    ideal : (P, W) uint8 noise-free images; real : (W,) uint8; returns (P,) float64. The
    offset is a mixture over every shift (none with ``1 - P_offset``, each of the ``2 *
    max_offset`` others equally likely); then each pixel independently keeps its value with
    ``1 - P_mutation`` or flips (a beacon to empty, empty to one of ``n_colours`` colours).
    """
    ideal = np.asarray(ideal)
    real = np.asarray(real)
    width = real.shape[0]
    keep, flip = math.log1p(-noise.p_mutation), math.log(max(noise.p_mutation, 1e-300))
    to_colour = flip - math.log(n_colours)
    total = np.full(ideal.shape[0], -np.inf)
    m = noise.max_offset
    for shift in range(-m, m + 1):
        prior = 1.0 - noise.p_offset if shift == 0 else noise.p_offset / (2 * m)
        if prior <= 0.0:
            continue
        shifted = np.zeros_like(ideal)
        if shift >= 0:
            shifted[:, shift:] = ideal[:, : width - shift]
        else:
            shifted[:, :shift] = ideal[:, -shift:]
        per_pixel = np.where(shifted == real, keep, np.where(real == 0, flip, to_colour))
        per_pixel[(shifted != real) & (shifted != 0) & (real != 0)] = -np.inf  # a colour never changes
        total = np.logaddexp(total, math.log(prior) + per_pixel.sum(axis=1))
    return total


def oracle_bound(motion_noise: float, seeds: int = 20, draws: int = 20_000, steps: int = 50) -> dict:
    """How well any filter could track at ``motion_noise`` (random walk, P_offset 0.2, P_mutation 0.001).

    The oracle knows the *previous true pose*, the simulator's true actuation-noise model
    (translation along the heading, rotation, each with its deviation, the field's edge
    stopping the robot) and its true image noise: it draws ``draws`` poses from the motion
    model, weights them by the exact likelihood of the image (:func:`exact_log_likelihood`)
    and takes the weighted mean (circular heading). Given the previous pose, older images say
    nothing more about the current one, so a real filter, which never knows the previous pose,
    cannot do better on average. The first image (no motion before it) is not scored.

    Returns, over the motion steps: the fraction outside 10 cm / 10 degrees (``outside``; split
    into ``by_position`` / ``by_heading``, and by the number of beacons in the image in
    ``outside_by_beacons``: ``{beacons: (steps, fraction)}``), the same for the motion alone
    (``outside_motion_only``), the median position error (m); over the runs: ``stay_from``,
    ``{k: fraction of runs inside on every image from image k on}`` for k = 5 and 9 (localized
    in at most 4 or 8 iterations), and ``final_within_2_5cm_5deg``, the fraction of runs whose
    last estimate is within 2.5 cm and 5 degrees.
    """
    from vizloc_mcl.condensation import weighted_pose_stats
    from vizloc_msgs_py.camera import ideal_pixels, render_images
    from vizloc_sim.simulator import SimParams, simulate

    field_map = load_map("robocup")
    camera = Camera()
    image_noise = ImageNoise(p_offset=0.2, p_mutation=0.001)
    sim = SimParams(
        motion_noise_trans=motion_noise, motion_noise_rot=motion_noise, camera=camera, image_noise=image_noise
    )
    margin = sim.field_margin
    lo, hi = np.array([margin, margin]), np.array([field_map.width - margin, field_map.height - margin])
    n_colours = len(field_map.colour_ids)
    rng = np.random.default_rng(1)
    rows, motion_rows, beacons, runs = [], [], [], []
    for seed in range(seeds):
        run = []
        for prev, cur in itertools.pairwise(simulate(field_map, "random_walk", sim, seed, steps)):
            forward, _, rotation = relative_motion(prev.odom, cur.odom)
            if forward == 0.0 and rotation == 0.0:
                cand = np.repeat(prev.truth[None, :], 2, axis=0)  # standing still: the pose is known
            else:
                s_f = math.hypot(motion_noise * forward, sim.noise_floor_trans)
                s_r = math.hypot(motion_noise * rotation, sim.noise_floor_rot)
                f = forward + s_f * rng.standard_normal(draws)
                r = rotation + s_r * rng.standard_normal(draws)
                x0, y0, th0 = prev.truth
                xy = np.clip(np.column_stack([x0 + f * np.cos(th0), y0 + f * np.sin(th0)]), lo, hi)
                cand = np.column_stack([xy, wrap_angle(th0 + r)])
            ideal = render_images(
                ideal_pixels(field_map.beacon_xy, cand, camera), field_map.beacon_colour_ids
            )
            log_w = exact_log_likelihood(ideal, cur.image, image_noise, n_colours)
            beacons.append(int(np.count_nonzero(cur.image)))
            for weights, out in ((np.exp(log_w - log_w.max()), rows), (np.ones(len(cand)), motion_rows)):
                mean, _ = weighted_pose_stats(cand, weights)
                out.append(
                    (
                        math.hypot(mean[0] - cur.truth[0], mean[1] - cur.truth[1]),
                        abs(float(wrap_angle(mean[2] - cur.truth[2]))),
                    )
                )
            run.append(rows[-1])
        runs.append(np.array(run))
    err, motion, beacons = np.array(rows), np.array(motion_rows), np.array(beacons)
    pos_out, ang_out = err[:, 0] > POS_TOL, err[:, 1] > ANG_TOL
    out = pos_out | ang_out

    def inside(run: np.ndarray) -> np.ndarray:  # index k: image k + 2
        return (run[:, 0] <= POS_TOL) & (run[:, 1] <= ANG_TOL)

    return {
        "steps": float(len(err)),
        "outside": float(np.mean(out)),
        "by_position": float(np.mean(pos_out & ~ang_out)),
        "by_heading": float(np.mean(ang_out & ~pos_out)),
        "outside_by_beacons": {
            int(k): (int(np.sum(beacons == k)), float(np.mean(out[beacons == k]))) for k in np.unique(beacons)
        },
        "outside_motion_only": float(np.mean((motion[:, 0] > POS_TOL) | (motion[:, 1] > ANG_TOL))),
        "median_err": float(np.median(err[:, 0])),
        "stay_from": {k: float(np.mean([inside(r)[k - 2 :].all() for r in runs])) for k in (5, 9)},
        "final_within_2_5cm_5deg": float(
            np.mean([r[-1, 0] < 0.025 and r[-1, 1] < math.radians(5.0) for r in runs])
        ),
    }


def _job(args: tuple[Condition, int]) -> tuple[str, RunResult]:
    condition, seed = args
    if condition.scenario.startswith("bag:"):
        return condition.label, run_bag(condition.scenario[4:], condition.params, seed)
    return condition.label, run_one(condition, seed)


def _summary(label: str, results: list[RunResult]) -> str:
    its = [r.iterations for r in results if r.iterations is not None]
    err = np.array([r.final_err for r in results])
    dth = np.array([r.final_dtheta for r in results])
    dcos = np.array([r.final_dcos for r in results])
    ms = np.array([r.ms for r in results])
    it_text = f"{np.median(its):5.1f} [{min(its)}-{max(its)}]" if its else "    -"
    firsts = [r.first_within for r in results if r.first_within is not None]
    first_text = f"{np.median(firsts):5.1f}" if firsts else "    -"
    claim = sum(1 for r in results if r.final_err <= POS_TOL and r.final_dcos <= 0.12)
    goal = sum(1 for r in results if r.iterations is not None and r.iterations <= 8 and r.final_err <= 0.05)
    fine = sum(1 for r in results if r.final_err < 0.025 and r.final_dtheta < 5.0)
    return (
        f"{label:<42} {len(its):>2}/{len(results):<2} {it_text:<16} {first_text:>6} "
        f"{np.median([r.within_after for r in results]):5.2f} "
        f"{np.median(err) * 100:6.1f} {np.percentile(err, 90) * 100:6.1f} {np.median(dth):6.1f} "
        f"{np.median(dcos):6.3f} {np.median([r.final_std_cos for r in results]):6.3f} "
        f"{claim:>3}/{len(results):<2} {goal:>3}/{len(results):<2} {fine:>3}/{len(results):<2} "
        f"{np.median(ms):6.2f}"
    )


HEADER = (
    f"{'condition':<42} {'loc':>5} {'iters med [min-max]':<16} {'first':>6} {'in':>5} {'err50':>6} "
    f"{'err90':>6} {'dth50':>6} {'dcos50':>6} {'sdcos':>6} {'claim':>6} {'goal':>6} {'2.5cm':>6} {'ms':>6}\n"
    f"{'':<42} {'':>5} {'(localized runs)':<16} {'':>6} {'':>5} {'cm':>6} {'cm':>6} {'deg':>6}"
)


def conditions(group: str) -> list[Condition]:
    """The named group of conditions (see ``--help``)."""
    noisy = {"p_offset": 0.2, "p_mutation": 0.001}
    groups: dict[str, list[Condition]] = {
        "presets": [
            Condition("paper  noise-free", PAPER),
            Condition("robust noise-free", ROBUST),
            Condition("paper  10% motion, Poff .2, Pmut .001", PAPER, motion_noise=0.10, **noisy),
            Condition("robust 10% motion, Poff .2, Pmut .001", ROBUST, motion_noise=0.10, **noisy),
            Condition("paper  30% motion, Poff .2, Pmut .001", PAPER, motion_noise=0.30, **noisy),
            Condition("robust 30% motion, Poff .2, Pmut .001", ROBUST, motion_noise=0.30, **noisy),
        ],
        "random_movement": [
            Condition(
                f"paper rm={rm:.2f} 10% motion+img noise",
                replace(PAPER, random_movement=rm),
                motion_noise=0.10,
                **noisy,
            )
            for rm in (0.05, 0.10, 0.15, 0.25, 0.40)
        ],
        "samples": [
            Condition(
                f"paper N={n} 10% motion+img noise", replace(PAPER, n_samples=n), motion_noise=0.10, **noisy
            )
            for n in (100, 250, 500, 1000, 2000, 5000)
        ],
        "beacons": [
            Condition("paper 12 beacons (robocup)", PAPER, motion_noise=0.10, **noisy),
            Condition(
                "paper 6 beacons (robocup_few)", PAPER, map_name="robocup_few", motion_noise=0.10, **noisy
            ),
            Condition(
                "robust 6 beacons (robocup_few)", ROBUST, map_name="robocup_few", motion_noise=0.10, **noisy
            ),
        ],
        "large": [
            Condition("paper robocup 2.90x2.40", PAPER, motion_noise=0.10, **noisy),
            Condition("paper large 5.80x4.80", PAPER, map_name="large", motion_noise=0.10, **noisy),
            Condition("robust robocup 2.90x2.40", ROBUST, motion_noise=0.10, **noisy),
            Condition("robust large 5.80x4.80", ROBUST, map_name="large", motion_noise=0.10, **noisy),
        ],
        "sensor": [
            Condition(
                f"paper scale={scale:g} 10% motion+img noise",
                replace(PAPER, sensor_scale=scale),
                motion_noise=0.10,
                **noisy,
            )
            for scale in (4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0)
        ],
        "noise_free": [
            Condition("paper  10% motion, noise-free images", PAPER, motion_noise=0.10),
            Condition("robust 10% motion, noise-free images", ROBUST, motion_noise=0.10),
        ],
        "kidnap": [
            Condition("paper  kidnap (no injection)", PAPER, scenario="kidnap", steps=60, motion_noise=0.10),
            Condition("robust kidnap (injection)", ROBUST, scenario="kidnap", steps=60, motion_noise=0.10),
        ],
        "resampling": [
            Condition(f"robust resampling={s}", replace(ROBUST, resampling=s), motion_noise=0.30, **noisy)
            for s in ("multinomial", "systematic", "stratified", "residual")
        ]
        + [
            Condition(
                "robust ess_threshold=0 (always)",
                replace(ROBUST, ess_threshold=0.0),
                motion_noise=0.30,
                **noisy,
            ),
            Condition(
                "robust KLD on",
                replace(ROBUST, kld=True, kld_min=500, kld_max=5000),
                motion_noise=0.30,
                **noisy,
            ),
        ],
        "sensor_model": [
            Condition("robust (per-beacon sensor model)", ROBUST, motion_noise=0.30, **noisy),
            Condition(
                "robust with eq. 4, exp(-d^2/4) in [0.01, 1]",
                replace(ROBUST, observation_model="eq4", sensor_scale=4.0, omega_min=0.01),
                motion_noise=0.30,
                **noisy,
            ),
            Condition(
                "robust with eq. 4, isotropic noise (previous)",
                replace(
                    ROBUST,
                    observation_model="eq4",
                    sensor_scale=4.0,
                    omega_min=0.01,
                    lateral_ratio=1.0,
                    min_sigma_xy=0.01,
                    min_sigma_theta=0.03,
                ),
                motion_noise=0.30,
                **noisy,
            ),
        ],
        "optimal": [
            Condition(
                "near-optimal: 50k samples, the simulator's noise models",
                replace(
                    ROBUST,
                    n_samples=50_000,
                    lateral_ratio=0.0,
                    min_sigma_xy=0.005,
                    min_sigma_theta=math.radians(0.5),
                    beacons=BeaconLikelihood(sigma=0.7, p_miss=0.001, p_false=0.0002),
                ),
                motion_noise=0.30,
                **noisy,
            )
        ],
    }
    groups["bags"] = [
        Condition(f"{name} {bag}", params, scenario=f"bag:bags/{bag}")
        for bag in ("fig2", "walk_noise10", "walk_noise30", "kidnap", "few_beacons", "symmetric", "large")
        for name, params in (("paper ", PAPER), ("robust", ROBUST))
    ]
    if group == "all":
        return [c for g in groups.values() for c in g]
    if group not in groups:
        raise SystemExit(f"error: unknown group {group!r}; one of {', '.join(groups)}, all")
    return groups[group]


def run_condition(
    conds: Iterable[Condition], seeds: int, workers: int = 2, first_seed: int = 0
) -> dict[str, list[RunResult]]:
    """Every condition over seeds ``first_seed .. first_seed + seeds - 1``; results by label, in seed order."""
    conds = list(conds)
    jobs = [(c, s) for c in conds for s in range(first_seed, first_seed + seeds)]
    out: dict[str, list[RunResult]] = {c.label: [] for c in conds}
    if workers <= 1:
        results = map(_job, jobs)
        for label, result in results:
            out[label].append(result)
        return out
    with Pool(min(workers, 2)) as pool:
        for label, result in pool.imap(_job, jobs, chunksize=2):
            out[label].append(result)
    return out


def main(argv: list[str] | None = None) -> int:
    """Command line: print one summary row per condition."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.mcl_experiments", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "groups",
        nargs="*",
        default=["presets"],
        help="presets, random_movement, samples, beacons, large, sensor (eq. 4 scales), noise_free, kidnap, "
        "resampling, sensor_model (per-beacon vs eq. 4), optimal (slow: 50,000 samples), bags (the reference bags in bags/, run from the "
        "repository root; the seed drives the filter only), all (default presets)",
    )
    parser.add_argument("--seeds", type=int, default=20, help="seeds per condition (default 20)")
    parser.add_argument(
        "--first-seed", type=int, default=0, help="first seed (default 0; e.g. 200 for held-out seeds)"
    )
    parser.add_argument("--workers", type=int, default=2, help="worker processes, at most 2 (default 2)")
    parser.add_argument(
        "--oracle",
        action="store_true",
        help="instead: the oracle bound (knows the previous true pose) at 10%% and 30%% motion noise",
    )
    args = parser.parse_args(argv)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if args.oracle:
        for noise, steps in ((0.10, 50), (0.30, 50), (0.30, 30)):
            b = oracle_bound(noise, args.seeds, steps=steps)
            print(
                f"oracle {noise:.0%} motion, Poff .2, Pmut .001, {args.seeds} runs x {steps} images: "
                f"{b['steps']:.0f} motion steps, outside 10 cm/10 deg {b['outside']:.3f} (position "
                f"{b['by_position']:.3f}, heading {b['by_heading']:.3f}; motion alone "
                f"{b['outside_motion_only']:.3f}), median error {b['median_err'] * 100:.1f} cm; runs "
                f"inside from image 5 on {b['stay_from'][5]:.2f}, from image 9 on {b['stay_from'][9]:.2f}; "
                f"runs ending within 2.5 cm and 5 deg {b['final_within_2_5cm_5deg']:.2f}"
            )
            by = ", ".join(f"{k}: {v:.3f} of {n}" for k, (n, v) in b["outside_by_beacons"].items())
            print(f"  outside by beacons in the image: {by}", flush=True)
        return 0
    conds = [c for g in args.groups for c in conditions(g)]
    started = time.time()
    results = run_condition(conds, args.seeds, args.workers, args.first_seed)
    print(HEADER)
    for c in conds:
        print(_summary(c.label, results[c.label]))
    print(f"({args.seeds} seeds per condition, {time.time() - started:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
