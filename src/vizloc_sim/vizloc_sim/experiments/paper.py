"""``make paper``: every claim of the paper's section 4, re-measured over many seeds.

``python -m vizloc_sim.experiments.paper --out DIR [--seeds N] [--workers W] [--executor E]
[--only CONDITION ...] [--camera-bags DIR]`` runs the condition table below (:func:`conditions_by_name`) with the one
runner (:mod:`vizloc_sim.experiments.runner`; its seeding rule in
:mod:`vizloc_sim.experiments.conditions`), judges the claims of
:mod:`vizloc_sim.experiments.claims` and writes ``DIR/report.md`` (the table ``claim | paper's
figure | measured | verdict``, the per-condition numbers, the figures), ``DIR/*.png`` and
``DIR/results.json`` (:mod:`vizloc_sim.experiments.report`).

The conditions: the paper's presets (``vizloc_bayes.params.PAPER``, ``vizloc_mcl.params.PAPER``)
on the worlds of its claims (Bayes on 30-image random walks, MCL on 50-image ones, kidnaps of 60
images carried away half-way), the MCL parameter sweeps, and the presets beyond the paper on the
hardest condition and the kidnap. Maps: the shipped ones by name, and derived ones
(:func:`vizloc_sim.maps.build_map`: ``robocup:beacons=N``, ``robocup:scale=F``).

The camera conditions (:func:`camera_conditions`, :mod:`vizloc_sim.experiments.camera`): MuJoCo
walks through the rendered camera, both best presets on the detector's rows and on the ideal rows
of the same bags' true poses, and the detector scored against the true bearings under each lighting
condition of its goals. Where this machine cannot render offscreen (no EGL) they are left out, the
report says why in one line, and their claims are ``not run`` with that reason.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from vizloc_bayes.params import BEST as BAYES_BEST
from vizloc_bayes.params import CAMERA as BAYES_CAMERA
from vizloc_bayes.params import PAPER as BAYES_PAPER
from vizloc_bayes.params import ROBUST as BAYES_ROBUST
from vizloc_bayes.params import BayesParams
from vizloc_mcl.params import BEST as MCL_BEST
from vizloc_mcl.params import CAMERA as MCL_CAMERA
from vizloc_mcl.params import PAPER as MCL_PAPER
from vizloc_mcl.params import ROBUST as MCL_ROBUST
from vizloc_mcl.params import McParams
from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments.camera import LIGHTING, renderer_unavailable
from vizloc_sim.experiments.claims import (
    BEACON_COUNTS,
    CAMERA,
    CAMERA_IDEAL,
    CAMERA_METHODS,
    CLAIMS,
    DETECTOR_CONDITIONS,
    RANDOM_MOVEMENTS,
    SAMPLE_COUNTS,
    SENSOR_SCALES,
    evaluate_claims,
)
from vizloc_sim.experiments.conditions import CameraWorld, Condition, Method
from vizloc_sim.experiments.report import code_version, write_report
from vizloc_sim.experiments.runner import executor_for, run
from vizloc_sim.experiments.stats import collect

__all__ = [
    "BAYES_STEPS",
    "CAMERA_CONDITIONS",
    "CAMERA_STEPS",
    "DETECTOR_STEPS",
    "FIELD_METHODS",
    "GROUPS",
    "HEAD_TO_HEAD",
    "HEAD_TO_HEAD_METHODS",
    "KIDNAP_STEPS",
    "MCL_STEPS",
    "SPL_CAMERA_SCOPE",
    "camera_conditions",
    "conditions_by_name",
    "detector_condition",
    "main",
]

#: Images per run: the walks of both methods (the same length, so the same bags), and the kidnap
#: runs of the claims (kidnapped half-way).
BAYES_STEPS = 50
MCL_STEPS = 50
KIDNAP_STEPS = 60

#: The head-to-head: every method on the same bags, 50 images each (kidnapped half-way).
HEAD_TO_HEAD_STEPS = 50

#: The timing-only Bayes conditions (larger fields): seeds and images.
TIMING_SEEDS = 4
TIMING_STEPS = 15

#: The SPL field's camera scope ``L``, metres (``config/maps/spl.yaml``: the camera that sees across it).
SPL_CAMERA_SCOPE = 6.0

#: Images per MuJoCo walk of the camera conditions: the localizers' walks (the detector at the
#: default light scored on the same bags), and the detector's other lighting conditions.
CAMERA_STEPS = 50
DETECTOR_STEPS = 20

#: The paper's "combined noise" (images).
COMBINED_IMAGE = {"p_offset": 0.2, "p_mutation": 0.001}


def _bayes(name: str, label: str, params: BayesParams = BAYES_PAPER, **world: Any) -> Condition:
    """A condition of the grid alone (the claims about Bayes), ``BAYES_STEPS`` images unless said."""
    world.setdefault("steps", BAYES_STEPS)
    return Condition(name, label, (Method("bayes", "bayes", params),), **world)


def _mcl(name: str, label: str, params: McParams = MCL_PAPER, **world: Any) -> Condition:
    """A condition of CONDENSATION alone (the claims about MCL), ``MCL_STEPS`` images unless said."""
    world.setdefault("steps", MCL_STEPS)
    return Condition(name, label, (Method("mcl", "mcl", params),), **world)


def _conditions() -> list[Condition]:
    paper = MCL_PAPER
    b, m = _bayes, _mcl
    hard: dict[str, Any] = {"motion_noise": 0.30, **COMBINED_IMAGE}
    noisy10: dict[str, Any] = {"motion_noise": 0.10, **COMBINED_IMAGE}
    exact: dict[str, Any] = {"motion_noise": 0.0, "noise_floors": False}
    out = [
        b("bayes_ideal", "Bayes (paper), no noise", **exact),
        b("bayes_base", "Bayes (paper), 10% motion noise"),
        b("bayes_combined", "Bayes (paper), combined noise", **hard),
        b(
            "bayes_symmetric",
            "Bayes (paper), symmetric colours, no noise",
            map_spec="robocup_symmetric",
            **exact,
        ),
        b(
            "bayes_beacons_6",
            "Bayes (paper), 6 beacons, no noise",
            map_spec="robocup_few",
            **exact,
        ),
        b(
            "bayes_beacons_24",
            "Bayes (paper), 24 beacons, no noise",
            map_spec="robocup:beacons=24",
            **exact,
        ),
        b(
            "bayes_size_1.5",
            "Bayes (paper), 1.5x field (timing)",
            map_spec="robocup:scale=1.5",
            steps=TIMING_STEPS,
            max_seeds=TIMING_SEEDS,
        ),
        b(
            "bayes_size_2",
            "Bayes (paper), large 2x field (timing)",
            map_spec="large",
            steps=TIMING_STEPS,
            max_seeds=TIMING_SEEDS,
        ),
        b(  # the default camera, as the other sizes: the series compares cells, not scopes
            "bayes_size_spl",
            "Bayes (paper), SPL field 9 m x 6 m (timing, the default camera)",
            map_spec="spl",
            steps=TIMING_STEPS,
            max_seeds=TIMING_SEEDS,
        ),
        b("bayes_kidnap", "Bayes (paper), kidnap", scenario="kidnap", steps=KIDNAP_STEPS),
        m("mcl_ideal", "MCL (paper), no noise", **exact),
        m("mcl_base", "MCL (paper), 10% motion noise"),
        m("mcl_noise10", "MCL (paper), 10% motion + image noise", **noisy10),
        m("mcl_noise30", "MCL (paper), combined noise (30%)", **hard),
        m("mcl_large", "MCL (paper), large map, 10% + image noise", map_spec="large", **noisy10),
        m(
            "mcl_size_1.5",
            "MCL (paper), 1.5x field, 10% + image noise",
            map_spec="robocup:scale=1.5",
            **noisy10,
        ),
        m("mcl_kidnap", "MCL (paper), kidnap", scenario="kidnap", steps=KIDNAP_STEPS),
    ]
    sweeps = [
        (f"mcl_rm_{rm:g}", f"MCL random movement {rm:.0%}", replace(paper, random_movement=rm))
        for rm in RANDOM_MOVEMENTS
        if rm != paper.random_movement
    ]
    sweeps += [
        (f"mcl_samples_{n}", f"MCL {n} samples", replace(paper, n_samples=n))
        for n in SAMPLE_COUNTS
        if n != paper.n_samples
    ]
    sweeps += [
        (
            f"mcl_scale_{scale:g}",
            f"MCL sensor model exp(-d^2/{scale:g})",
            replace(paper, sensor=replace(paper.sensor, scale=scale)),
        )
        for scale in SENSOR_SCALES
        if scale != paper.sensor.scale
    ]
    out += [m(name, label, params=params, **noisy10) for name, label, params in sweeps]
    for count in BEACON_COUNTS:
        if count != 12:
            spec = "robocup_few" if count == 6 else f"robocup:beacons={count}"
            out.append(m(f"mcl_beacons_{count}", f"MCL {count} beacons", map_spec=spec, **noisy10))
    return out


#: The methods of the head-to-head, in table order: the paper's and the best form of both filters,
#: the near-optimal particle filter and the exact-noise oracle (vizloc_sim.experiments.methods).
HEAD_TO_HEAD_METHODS = (
    Method("bayes_paper", "bayes", BAYES_PAPER, "Bayes (paper)"),
    Method("bayes_best", "bayes", BAYES_BEST, "Bayes (best)"),
    Method("mcl_paper", "mcl", MCL_PAPER, "MCL (paper)"),
    Method("mcl_best", "mcl", MCL_BEST, "MCL (best)"),
    Method("optimal", "optimal", None, "near-optimal PF"),
    Method("oracle", "oracle", None, "exact-noise oracle"),
)

#: The best configurations before the best presets (the robust presets), run beside them on the
#: conditions of the goals (claims ``*_best_*``), so the report shows before and after on the same bags.
BEFORE_METHODS = (
    Method("bayes_robust", "bayes", BAYES_ROBUST, "Bayes (robust: the best before)"),
    Method("mcl_robust", "mcl", MCL_ROBUST, "MCL (robust: the best before)"),
)


#: The methods on the larger fields at 30 % motion noise and on the SPL field (7.8 M cells at the
#: paper's resolution): the best forms of both filters, the paper's and the robust MCL, the
#: near-optimal filter and the oracle. The paper's and the robust grid are left out there: on the
#: large map at 30 % they took 72 and 188 s of the 340 s that its three grids stepped over the 20 bags, and
#: on the SPL field each would add a grid run of the 7.8 M-cell cube per bag to ``make paper``.
FIELD_METHODS = tuple(m for m in HEAD_TO_HEAD_METHODS if m.name != "bayes_paper") + BEFORE_METHODS[1:]

#: The larger fields at 30 % motion noise (the bound goals of claims.BOUND_CONDITIONS) run three times
#: the seeds (seeds 0-59 for the report's 0-19). Their goal reads a median inside after to 0.05, and
#: inside after varies there from 0 to 1 between runs. On the large map, over 20-seed subsets of seeds
#: 1000-1059, the gap between a best preset's median and the near-optimal filter's on the same seeds
#: spans -0.10 to +0.06 (the grid) and -0.09 to +0.12 (MCL), 5-95 %, where all 60 give -0.01 and +0.02:
#: 20 seeds alone read the noise.
BOUND_SEED_FACTOR = 3


def _head_to_head() -> list[Condition]:
    """Every method on the same bags: three motion-noise levels, the variants at 10 %, then the
    larger fields (the 6-beacon map, the large map and the SPL field) at 30 % and 10 %."""
    noisy: dict[str, Any] = {"steps": HEAD_TO_HEAD_STEPS, **COMBINED_IMAGE}

    def h(name: str, label: str, **world: Any) -> Condition:
        return Condition(name, label, HEAD_TO_HEAD_METHODS + BEFORE_METHODS, **{**noisy, **world})

    return [
        Condition(
            "h2h_noise0",
            "no noise",
            HEAD_TO_HEAD_METHODS,
            steps=HEAD_TO_HEAD_STEPS,
            motion_noise=0.0,
            noise_floors=False,
        ),
        h("h2h_noise10", "10% motion noise, P_offset 0.2, P_mutation 0.001", motion_noise=0.10),
        h(
            "h2h_noise30",
            "30% motion noise, P_offset 0.2, P_mutation 0.001 (the paper's hardest)",
            motion_noise=0.30,
        ),
        h("h2h_kidnap", "kidnap half-way, 10% motion + image noise", scenario="kidnap", motion_noise=0.10),
        h(
            "h2h_symmetric",
            "symmetric colours, 10% motion + image noise",
            map_spec="robocup_symmetric",
            motion_noise=0.10,
        ),
        h("h2h_few", "6 beacons, 10% motion + image noise", map_spec="robocup_few", motion_noise=0.10),
        h(
            "h2h_large",
            "large map (5.80 m x 4.80 m), 10% motion + image noise",
            map_spec="large",
            motion_noise=0.10,
        ),
        Condition(
            "h2h_few30",
            "6 beacons, 30% motion + image noise",
            FIELD_METHODS,
            seed_factor=BOUND_SEED_FACTOR,
            map_spec="robocup_few",
            **{**noisy, "motion_noise": 0.30},
        ),
        Condition(
            "h2h_large30",
            "large map (5.80 m x 4.80 m), 30% motion + image noise",
            FIELD_METHODS,
            seed_factor=BOUND_SEED_FACTOR,
            map_spec="large",
            **{**noisy, "motion_noise": 0.30},
        ),
        Condition(
            "h2h_spl30",
            "SPL field (9.00 m x 6.00 m, camera scope 6 m), 30% motion + image noise",
            FIELD_METHODS,
            seed_factor=BOUND_SEED_FACTOR,
            map_spec="spl",
            camera_scope=SPL_CAMERA_SCOPE,
            **{**noisy, "motion_noise": 0.30},
        ),
        Condition(
            "h2h_spl10",
            "SPL field (9.00 m x 6.00 m, camera scope 6 m), 10% motion + image noise",
            FIELD_METHODS,
            map_spec="spl",
            camera_scope=SPL_CAMERA_SCOPE,
            **{**noisy, "motion_noise": 0.10},
        ),
    ]


def detector_condition(
    lighting: str, name: str | None = None, steps: int = DETECTOR_STEPS, colours: str | None = None
) -> Condition:
    """The detector alone on MuJoCo walks under ``lighting`` (a name of
    :data:`vizloc_sim.experiments.camera.LIGHTING`), with the map's palette or a ``colours`` file;
    ``name`` defaults to the condition its claim reads (``camera_dark`` ...), else ``camera_default``."""
    if lighting not in LIGHTING:
        raise VizlocError(f"unknown lighting {lighting!r}; known: {', '.join(LIGHTING)}")
    _, key, words = DETECTOR_CONDITIONS[lighting]
    if name is None:
        name = key if "/" not in key else f"{CAMERA}_default"
    return Condition(
        name,
        f"the beacon detector, {words}",
        (Method("detector", "detector", colours, "beacon detector"),),
        steps=steps,
        motion_noise=0.0,
        camera_world=LIGHTING[lighting],
    )


def camera_conditions() -> list[Condition]:
    """The camera conditions: both best presets, both camera presets (the best ones with the MuJoCo
    robot's odometry calibration, ``config/*_camera.yaml``) and the detector on the detector's rows of
    MuJoCo walks (``camera``), the same presets on the ideal rows of the same bags (``camera_ideal``),
    and the detector alone under each other lighting condition of its goals (``camera_dark`` ...)."""
    presets = {
        "bayes_best": ("bayes", BAYES_BEST, "Bayes (best)"),
        "mcl_best": ("mcl", MCL_BEST, "MCL (best)"),
        "bayes_camera": ("bayes", BAYES_CAMERA, "Bayes (camera: config/bayes_camera.yaml)"),
        "mcl_camera": ("mcl", MCL_CAMERA, "MCL (camera: config/mcl_camera.yaml)"),
    }
    localizers = tuple(Method(name, *presets[name]) for name in CAMERA_METHODS)
    detector = Method("detector", "detector", None, "beacon detector")
    out = [
        Condition(
            CAMERA,
            "MuJoCo walks, the detector's rows",
            (*localizers, detector),
            steps=CAMERA_STEPS,
            motion_noise=0.0,
            camera_world=CameraWorld(rows="detector"),
        ),
        Condition(
            CAMERA_IDEAL,
            "MuJoCo walks, the ideal rows of the true poses",
            localizers,
            steps=CAMERA_STEPS,
            motion_noise=0.0,
            camera_world=CameraWorld(rows="ideal"),
        ),
    ]
    out += [
        detector_condition(lighting)
        for lighting, (_, key, _) in DETECTOR_CONDITIONS.items()
        if "/" not in key
    ]
    return out


#: The camera conditions' names, in report order.
CAMERA_CONDITIONS = tuple(c.name for c in camera_conditions())


#: The head-to-head conditions, in report order; the first three are the motion-noise series.
HEAD_TO_HEAD = tuple(c.name for c in _head_to_head())

#: Names ``--only`` takes for a group of conditions.
GROUPS = {"camera": CAMERA_CONDITIONS, "head_to_head": HEAD_TO_HEAD}


@functools.cache
def conditions_by_name() -> dict[str, Condition]:
    """Every condition of the paper run, by name: the claims' conditions, the head-to-head, then the
    camera conditions."""
    return {c.name: c for c in [*_conditions(), *_head_to_head(), *camera_conditions()]}


def main(argv: list[str] | None = None) -> int:
    """``python -m vizloc_sim.experiments.paper``; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.experiments.paper",
        description="Re-measure the paper's section 4 claims over many seeds; writes DIR/report.md "
        "(claim | paper's figure | measured | verdict), figures and results.json.",
    )
    parser.add_argument(
        "--out", help="output directory (created; its PNGs are replaced); required but with --list"
    )
    parser.add_argument("--seeds", type=int, default=20, help="seeds per condition (default 20)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument(
        "--executor",
        default="local",
        help="local (a process pool of --workers), dask (a local Dask cluster) or dask://HOST:PORT",
    )
    parser.add_argument(
        "--only",
        nargs="+",
        metavar="CONDITION",
        help="run only these conditions, or groups of them: camera (every camera condition), head_to_head "
        "(see --list)",
    )
    parser.add_argument(
        "--steps", type=int, help="override every condition's number of images (for quick runs)"
    )
    parser.add_argument(
        "--camera-bags",
        metavar="DIR",
        help="keep the camera conditions' bags (walk, detector rows, ideal rows per seed) in DIR "
        "(default: a temporary directory, removed)",
    )
    parser.add_argument("--list", action="store_true", help="list the conditions and claims, then exit")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    table = conditions_by_name()
    if args.list:
        for c in table.values():
            print(f"{c.name:<24} {c.label} [{c.describe()}]")
        for group, members in GROUPS.items():
            print(f"group {group:<22} {', '.join(members)}")
        for claim in CLAIMS:
            print(f"claim {claim.key:<22} needs {', '.join(claim.conditions)}")
        return 0
    if (
        args.seeds < 1
        or args.workers < 0
        or args.first_seed < 0
        or (args.steps is not None and args.steps < 2)
    ):
        print("error: --seeds must be >= 1, --workers and --first-seed >= 0, --steps >= 2", file=sys.stderr)
        return 2
    chosen = [member for name in args.only or () for member in GROUPS.get(name, (name,))]
    names = list(table) if not args.only else list(dict.fromkeys(chosen))
    unknown = [n for n in names if n not in table]
    if unknown:
        print(
            f"error: unknown condition {unknown[0]!r} (python -m vizloc_sim.experiments.paper --list)",
            file=sys.stderr,
        )
        return 2
    command = "python -m vizloc_sim.experiments.paper " + " ".join(argv if argv is not None else sys.argv[1:])
    started = time.monotonic()
    load = os.getloadavg()[0]
    code = code_version()
    conditions = [table[n] for n in names]
    not_run: dict[str, str] = {}
    if any(c.camera_world is not None for c in conditions):
        reason = renderer_unavailable()
        if reason is not None:
            not_run = {c.name: reason for c in conditions if c.camera_world is not None}
            conditions = [c for c in conditions if c.camera_world is None]
            print(f"camera conditions not run: {reason}", file=sys.stderr)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    try:
        executor = None if args.executor == "local" else executor_for(args.executor, args.workers)
        results = run(
            conditions,
            seeds,
            workers=args.workers,
            executor=executor,
            steps=args.steps,
            progress=not args.quiet,
            name="paper",
            workdir=args.camera_bags,
        )
    except KeyboardInterrupt:
        print("\ninterrupted: no report written", file=sys.stderr)
        return 130
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    stats = collect(conditions, results)
    verdicts = evaluate_claims(stats, not_run=not_run)
    info = {
        "seeds": args.seeds,
        "first_seed": args.first_seed,
        "timing_seeds": TIMING_SEEDS,
        "workers": args.workers,
        "executor": args.executor,
        "steps_override": args.steps,
        "runs": sum(len(r) for r in results.values()),
        "wall_s": time.monotonic() - started,
        "load": load,
        "code": code,
        "not_run": not_run,
    }
    path = write_report(
        Path(args.out),
        stats,
        verdicts,
        command,
        info,
        head_to_head=HEAD_TO_HEAD,
        series=HEAD_TO_HEAD[:3],
        camera=CAMERA_CONDITIONS,
    )
    width = max(len(c.key) for c, _ in verdicts)
    for claim, verdict in verdicts:
        print(f"{claim.key:<{width}}  {verdict.verdict:<13}  {verdict.measured}")
    print(f"report: {path} ({info['wall_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
