"""``python -m vizloc_vision.ros.mujoco_study``: the detector on MuJoCo-world bags, scored against
their ground truth (:mod:`vizloc_vision.evaluation`), per lighting condition: the default light,
x0.5, x1.5, a warm tint, and orange balls on the floor.

Each lighting condition is the detector condition of ``make paper``
(:func:`vizloc_sim.experiments.paper.detector_condition`; the worlds of
:data:`vizloc_sim.experiments.camera.LIGHTING`), run by its one runner: per seed a MuJoCo walk
(``make_bag --world mujoco --seed S``, the balls placed by ``numpy.random.default_rng(S + 7919)``),
the detector over its images, scored against the true bearings. One line per condition, with the
verdict of issue 30's detector goals. Needs ``vizloc_sim`` and MuJoCo's EGL rendering. Seeds 0-19
are the reporting seeds; tune on seeds from 1000 on.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from vizloc_msgs_py.errors import VizlocError
from vizloc_vision.evaluation import DetectionScore

if TYPE_CHECKING:
    from vizloc_sim.experiments.claims import Verdict

__all__ = ["main", "parse_seeds", "run_conditions"]


def parse_seeds(text: str) -> list[int]:
    """Seeds from ``0-19`` or ``0,3,5`` (ValueError for anything else)."""
    out: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        out.extend(range(int(lo), int(hi or lo) + 1))
    return out


def run_conditions(
    names: list[str],
    seeds: list[int],
    steps: int,
    *,
    colours: str | None = None,
    workers: int = 2,
    workdir: Path | None = None,
    progress: bool = True,
) -> dict[str, tuple[DetectionScore, Verdict]]:
    """The detector under each lighting condition of ``names`` on ``seeds`` (walks of ``steps``
    images): name -> (its :class:`vizloc_vision.evaluation.DetectionScore` over every image, the
    claim's verdict)."""
    from vizloc_sim.experiments import paper
    from vizloc_sim.experiments.claims import detector_goal
    from vizloc_sim.experiments.runner import run
    from vizloc_sim.experiments.stats import collect

    conditions = [
        paper.detector_condition(name, f"detector_{i}", steps=steps, colours=colours)
        for i, name in enumerate(names)
    ]
    results = run(conditions, seeds, workers=workers, progress=progress, name="mujoco_study", workdir=workdir)
    stats = collect(conditions, results)
    return {
        name: (stats[c.name].detection, detector_goal(c.name)(stats))
        for name, c in zip(names, conditions, strict=True)
    }


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    from vizloc_sim.experiments.camera import LIGHTING, renderer_unavailable

    parser = argparse.ArgumentParser(prog="python -m vizloc_vision.ros.mujoco_study", description=__doc__)
    parser.add_argument("--seeds", default="0-19", help="seeds, e.g. 0-19 or 1000-1004 (default 0-19)")
    parser.add_argument("--steps", type=int, default=50, help="images per bag (default 50)")
    parser.add_argument("--conditions", default=",".join(LIGHTING), help="comma-separated conditions")
    parser.add_argument("--colours", help="colour file (default: the map's palette)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError:
        print(f"error: --seeds: expected e.g. 0-19 or 1000-1004, got {args.seeds!r}", file=sys.stderr)
        return 1
    names = [n.strip() for n in args.conditions.split(",") if n.strip()]
    unknown = [n for n in names if n not in LIGHTING]
    if unknown:
        print(f"error: unknown condition {unknown[0]!r}; known: {', '.join(LIGHTING)}", file=sys.stderr)
        return 1
    reason = renderer_unavailable()
    if reason is not None:
        print(f"error: {reason}", file=sys.stderr)
        return 1
    try:
        scores = run_conditions(
            names, seeds, args.steps, colours=args.colours, workers=args.workers, progress=not args.quiet
        )
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    for name, (score, verdict) in scores.items():
        print(f"{name} (seeds {args.seeds}): {score.line()}; goals {verdict.verdict}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
