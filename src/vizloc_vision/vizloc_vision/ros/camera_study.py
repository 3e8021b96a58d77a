"""``python -m vizloc_vision.ros.camera_study``: both best localizers from camera images, against
issue 30's localization goals, with the detector's share of the error.

Per seed: ``make_bag --world mujoco --map robocup --scenario random_walk --seed S --steps N`` (a
MuJoCo walk: rendered images, wheel-encoder odometry, the physics' own motion noise), ``detect_bag``
(the detector's 80-pixel rows), and beside it the **ideal** bag: the same bag with each
``/camera/image`` replaced by the cone camera's ideal image (:func:`vizloc_msgs_py.camera.ideal_image`)
at the image's ``/ground_truth`` pose, with the row camera ``detect_bag`` recorded (``camera.*``);
the same ``/odom``. On both: ``localize_bag`` of vizloc_mcl (``-p seed=S``) and of vizloc_bayes, each
at its best preset, and ``evaluate``. The table gives, per input (detector, ideal) and method, the
medians over the seeds of first within, inside after, RMSE after and the 2-D NEES, and how many runs
were within at some image, against the goals. Seeds 0-19 are the reporting seeds (never tuned on).
Progress goes to stderr; ``--out DIR`` gets ``camera_study.md`` (the table) and ``camera_study.json``
(every run's metrics). Needs ``vizloc_sim``, ``vizloc_mcl``, ``vizloc_bayes`` and MuJoCo's EGL rendering.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.camera import ideal_image
from vizloc_msgs_py.errors import BagError, VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import BagWriter, read_raw
from vizloc_vision.ros.camera_bag import connections
from vizloc_vision.ros.mujoco_study import parse_seeds
from vizloc_vision.ros.outputs import DETECTIONS_IMAGE

__all__ = ["GOALS", "INPUTS", "METHODS", "ideal_bag", "main", "run_seed", "summarise"]

#: The localizers, as ``evaluate`` names them.
METHODS = ("mcl", "bayes")

#: The rows each localizer reads: the detector's, and the ideal rows of the true poses.
INPUTS = ("detector", "ideal")

#: Issue 30's goals on the medians over seeds: name -> (summary key, test, words).
GOALS: dict[str, tuple[str, Callable[[float], bool], str]] = {
    "first within": ("first_within", lambda v: v <= 5, "<= 5"),
    "inside after": ("inside_after", lambda v: v >= 0.90, ">= 0.90"),
    "RMSE after (cm)": ("rmse_after", lambda v: 100.0 * v <= 6.0, "<= 6"),
    "NEES": ("nees_median", lambda v: 0.6 <= v <= 2.5, "in [0.6, 2.5]"),
}


def ideal_bag(rows: str | Path, out: str | Path) -> int:
    """Write ``out``: the bag ``rows`` (a ``detect_bag`` output) with every ``/camera/image`` replaced by
    the ideal image at the ``/ground_truth`` pose of its stamp, in the row camera of ``rows``'s
    metadata, and without ``/camera/detections_image``; returns the images written."""
    contract = contract_of(rows)
    field, camera = load_map(contract.map_ref), contract.camera
    truth: dict[int, tuple[float, float, float]] = {}
    for message in read_raw(rows, [topics.GROUND_TRUTH]):
        msg = messages.deserialize(message.data, message.msgtype)
        x, y, theta = messages.odometry_to_pose(msg)
        truth[messages.stamp_to_ns(msg.header.stamp)] = (float(x), float(y), float(theta))
    if not truth:
        raise BagError(f"{rows}: has no {topics.GROUND_TRUTH}: no true poses for the ideal rows")
    stamps = np.array(sorted(truth), dtype=np.int64)
    written = 0
    with BagWriter(out, overwrite=True) as writer:
        for c in connections(rows):
            if c.topic != DETECTIONS_IMAGE:
                writer.add_topic(c.topic, c.msgtype, latched=c.latched, msgdef=c.msgdef)
        for message in read_raw(rows):
            if message.topic == DETECTIONS_IMAGE:
                continue
            if message.topic != topics.CAMERA_IMAGE:
                writer.write(message.topic, message.stamp_ns, message.data)
                continue
            msg = messages.deserialize(message.data, message.msgtype)
            stamp = messages.stamp_to_ns(msg.header.stamp)
            nearest = int(stamps[np.argmin(np.abs(stamps - stamp))])
            if abs(nearest - stamp) > 1_000_000:  # 1 ms: a true pose of another moment is no ideal row
                raise BagError(f"{rows}: no {topics.GROUND_TRUTH} at the image stamped {stamp} ns")
            image = ideal_image(field, truth[nearest], camera)
            ideal = messages.image_to_msg(image, stamp, str(msg.header.frame_id))
            writer.write(message.topic, message.stamp_ns, messages.serialize(ideal))
            written += 1
        for key, value in contract.metadata.items():
            writer.set_metadata(key, value)
        writer.set_metadata("ideal_rows_of", str(rows))
    return written


def _call(main: Callable[[list[str]], int], argv: list[str], what: str) -> None:
    """Run a tool's ``main(argv)`` in this process, its stdout dropped (its errors and warnings go to
    stderr); VizlocError if it fails."""
    with open(os.devnull, "w") as devnull, contextlib.redirect_stdout(devnull):
        status = main(argv)
    if status != 0:
        raise VizlocError(f"{what} {' '.join(argv)}: exited {status}")


def run_seed(seed: int, steps: int, workdir: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """``{input: {method: evaluate's summary}}`` of one seed's walk (see the module docstring)."""
    from vizloc_bayes.localize_bag import main as bayes_localize
    from vizloc_mcl.localize_bag import main as mcl_localize
    from vizloc_sim.evaluation.cli import main as evaluate
    from vizloc_sim.tools.make_bag import main as make_bag
    from vizloc_vision.ros.detect_bag import main as detect_bag

    base = workdir / f"seed{seed}"
    base.mkdir(parents=True, exist_ok=True)
    walk = ["--world", "mujoco", "--map", "robocup", "--scenario", "random_walk"]
    _call(make_bag, [str(base / "walk"), *walk, "--seed", str(seed), "--steps", str(steps)], "make_bag")
    _call(detect_bag, [str(base / "walk"), "--out", str(base / "detector"), "--overwrite"], "detect_bag")
    ideal_bag(base / "detector", base / "ideal")
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for name in INPUTS:
        rows = base / name
        localized = {"mcl": base / f"{name}_mcl", "bayes": base / f"{name}_bayes"}
        common = ["--overwrite", "--quiet"]
        _call(mcl_localize, [str(rows), "--out", str(localized["mcl"]), *common, "-p", f"seed={seed}"], "mcl")
        _call(bayes_localize, [str(rows), "--out", str(localized["bayes"]), *common], "bayes")
        evaluated = base / f"{name}_eval"
        argv = [str(rows), *map(str, localized.values()), "--out", str(evaluated), "--no-figures"]
        _call(evaluate, argv, "evaluate")
        summary = json.loads((evaluated / "summary.json").read_text())
        out[name] = {method: summary[method] for method in METHODS}
    return out


def _median(values: Sequence[float | None]) -> float:
    """The median, a run that never was within counting as infinitely late (``first_within``)."""
    return float(statistics.median(math.inf if v is None else float(v) for v in values))


def summarise(runs: dict[int, dict[str, dict[str, dict[str, Any]]]]) -> list[dict[str, Any]]:
    """One row per (input, method): the medians over seeds of each goal's figure, the runs within at
    some image, and whether each goal is met."""
    table = []
    for name in INPUTS:
        for method in METHODS:
            summaries = [runs[seed][name][method] for seed in sorted(runs)]
            row: dict[str, Any] = {"input": name, "method": method, "seeds": len(summaries)}
            met: dict[str, bool] = {}
            for label, (key, test, _) in GOALS.items():
                values = [s[key] for s in summaries]
                if key != "first_within":
                    values = [v for v in values if v is not None and not math.isnan(float(v))]
                value = _median(values) if values else math.nan
                row[label] = value
                met[label] = bool(values) and test(value)
            within = sum(1 for s in summaries if s["first_within"] is not None)
            row["runs within"] = within
            met["every run within"] = within == len(summaries)
            row["met"] = met
            table.append(row)
    return table


def markdown(table: list[dict[str, Any]], command: str) -> str:
    """The table, its goals and the command that made it."""
    labels = list(GOALS)
    lines = [
        f"`{command}`",
        "",
        "| rows | method | " + " | ".join(labels) + " | runs within | goals missed |",
        "|---|---|" + "---|" * len(labels) + "---|---|",
        "| goal | | " + " | ".join(GOALS[label][2] for label in labels) + " | every run | |",
    ]
    for row in table:
        figures = []
        for label in labels:
            value = row[label]
            if label == "RMSE after (cm)":
                value = 100.0 * value
            figures.append("-" if math.isinf(value) else f"{value:.3g}")
        missed = [label for label, ok in row["met"].items() if not ok]
        lines.append(
            f"| {row['input']} | {row['method']} | " + " | ".join(figures) + f" | {row['runs within']} of "
            f"{row['seeds']} | {', '.join(missed) or 'none'} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m vizloc_vision.ros.camera_study", description=__doc__)
    parser.add_argument("--seeds", default="0-19", help="seeds, e.g. 0-19 or 0,3,5 (default 0-19)")
    parser.add_argument("--steps", type=int, default=50, help="images per walk (default 50)")
    parser.add_argument("--out", type=Path, help="directory for camera_study.md and camera_study.json")
    parser.add_argument(
        "--keep", type=Path, help="keep the bags in this directory (default: a temporary one)"
    )
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError:
        print(f"error: --seeds: expected e.g. 0-19 or 0,3,5, got {args.seeds!r}", file=sys.stderr)
        return 1
    if args.steps < 2:
        print(f"error: --steps: at least 2 images, got {args.steps}", file=sys.stderr)
        return 1
    command = f"python -m vizloc_vision.ros.camera_study --seeds {args.seeds} --steps {args.steps}"
    runs: dict[int, dict[str, dict[str, dict[str, Any]]]] = {}
    with contextlib.ExitStack() as stack:
        workdir = args.keep or Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="vizloc_camera_")))
        started = time.perf_counter()
        for index, seed in enumerate(seeds):
            try:
                runs[seed] = run_seed(seed, args.steps, workdir)
            except VizlocError as error:
                print(f"error: seed {seed}: {error}", file=sys.stderr)
                return 1
            firsts = ", ".join(
                f"{name} {method} {runs[seed][name][method]['first_within']}"
                for name in INPUTS
                for method in METHODS
            )
            print(
                f"camera_study: seed {seed} ({index + 1} of {len(seeds)}, "
                f"{time.perf_counter() - started:.0f} s): first within {firsts}",
                file=sys.stderr,
                flush=True,
            )
    table = summarise(runs)
    text = markdown(table, command)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "camera_study.md").write_text(text + "\n")
        data = {"command": command, "table": table, "runs": {str(k): v for k, v in runs.items()}}
        (args.out / "camera_study.json").write_text(json.dumps(data, indent=1, default=str) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
