"""``python -m vizloc_vision.ros.camera_study``: both best localizers from camera images, against
issue 30's localization goals, with the detector's share of the error.

The camera conditions of ``make paper`` (:func:`vizloc_sim.experiments.paper.camera_conditions`:
``camera_detector`` and ``camera_ideal``) run by its one runner, on the seeds and walk length given:
per seed a MuJoCo walk (``make_bag --world mujoco --map robocup --scenario random_walk --seed S
--steps N``: rendered images, wheel-encoder odometry, the physics' own motion noise), ``detect_bag``
of it (the detector's rows), and beside it the same bag with the ideal rows of the true poses
(:func:`vizloc_vision.ros.ideal_rows.ideal_bag`; the same ``/odom``); on both, vizloc_mcl (seeded
with S) and vizloc_bayes at their best presets, with ``localize_bag``'s loop, scored against the
bag's ``/ground_truth`` by :mod:`vizloc_sim.evaluation.metrics`; and the detector scored against
the true bearings on the same walks. Prints the claims of ``make paper`` that these conditions
answer (goals and verdicts) and its camera tables. Seeds 0-19 are the reporting seeds (never
tuned on). ``--out DIR`` gets ``camera_study.md`` and ``camera_study.json`` (every run's metrics);
``--keep DIR`` keeps the bags. Needs ``vizloc_sim``, ``vizloc_mcl``, ``vizloc_bayes`` and MuJoCo's
EGL rendering.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

from vizloc_msgs_py.errors import VizlocError
from vizloc_vision.ros.ideal_rows import ideal_bag
from vizloc_vision.ros.mujoco_study import parse_seeds

__all__ = ["CONDITIONS", "ideal_bag", "main", "study"]

#: The conditions of ``make paper`` this study runs.
CONDITIONS = ("camera_detector", "camera_ideal")


def study(
    seeds: list[int], steps: int, workers: int = 2, keep: Path | None = None, progress: bool = True
) -> tuple[dict[str, Any], list[Any]]:
    """Run the camera conditions on ``seeds`` (walks of ``steps`` images): ``(stats by key, the
    verdicts of the claims they answer)``."""
    from vizloc_sim.experiments import paper
    from vizloc_sim.experiments.claims import CLAIMS, evaluate_claims
    from vizloc_sim.experiments.runner import run
    from vizloc_sim.experiments.stats import collect

    table = paper.conditions_by_name()
    conditions = [dataclasses.replace(table[name], steps=steps) for name in CONDITIONS]
    results = run(conditions, seeds, workers=workers, progress=progress, name="camera_study", workdir=keep)
    stats = collect(conditions, results)
    claims = [c for c in CLAIMS if all(k in stats for k in c.conditions)]
    return stats, evaluate_claims(stats, claims)


def markdown(stats: dict[str, Any], verdicts: list[Any], command: str) -> str:
    """The claims (goal, measured, verdict), the camera tables and the command that made them."""
    from vizloc_sim.experiments.report import camera_tables

    lines = [f"`{command}`", "", "| claim | measured | verdict |", "|---|---|---|"]
    for claim, verdict in verdicts:
        cells = [claim.text, verdict.measured, f"**{verdict.verdict}** ({verdict.rule})"]
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    return "\n".join([*lines, "", *camera_tables(stats, CONDITIONS)]).rstrip()


def _runs_json(stats: dict[str, Any]) -> dict[str, Any]:
    """Per key, per seed: the run's metrics (localizers) or its detector counts."""
    out: dict[str, Any] = {}
    for key, s in stats.items():
        if s.detection is not None:
            out[key] = {
                str(int(seed)): {"images": d.images, "in_view": d.in_view, "found": d.found, "false": d.false}
                for seed, d in zip(s.seeds, s.detections, strict=True)
            }
        else:
            out[key] = {
                str(int(seed)): {
                    "first_within": None if first == float("inf") else int(first),
                    "inside_after": float(inside),
                    "rmse_after": float(rmse),
                    "nees_median": float(nees),
                }
                for seed, first, inside, rmse, nees in zip(
                    s.seeds, s.first_within, s.inside_after, s.rmse_after, s.nees, strict=True
                )
            }
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m vizloc_vision.ros.camera_study", description=__doc__)
    parser.add_argument("--seeds", default="0-19", help="seeds, e.g. 0-19 or 0,3,5 (default 0-19)")
    parser.add_argument("--steps", type=int, default=50, help="images per walk (default 50)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--out", type=Path, help="directory for camera_study.md and camera_study.json")
    parser.add_argument(
        "--keep", type=Path, help="keep the bags in this directory (default: a temporary one)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError:
        print(f"error: --seeds: expected e.g. 0-19 or 0,3,5, got {args.seeds!r}", file=sys.stderr)
        return 1
    if args.steps < 2:
        print(f"error: --steps: at least 2 images, got {args.steps}", file=sys.stderr)
        return 1
    from vizloc_sim.experiments.camera import renderer_unavailable

    reason = renderer_unavailable()
    if reason is not None:
        print(f"error: {reason}", file=sys.stderr)
        return 1
    command = f"python -m vizloc_vision.ros.camera_study --seeds {args.seeds} --steps {args.steps}"
    started = time.monotonic()
    try:
        stats, verdicts = study(seeds, args.steps, args.workers, args.keep, progress=not args.quiet)
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    text = markdown(stats, verdicts, command)
    print(text)
    print(f"camera_study: {len(seeds)} seeds in {time.monotonic() - started:.0f} s", file=sys.stderr)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "camera_study.md").write_text(text + "\n")
        data = {
            "command": command,
            "seeds": seeds,
            "claims": [{"key": c.key, "claim": c.text, **dataclasses.asdict(v)} for c, v in verdicts],
            "runs": _runs_json(stats),
        }
        (args.out / "camera_study.json").write_text(json.dumps(data, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
