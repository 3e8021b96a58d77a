"""``evaluate``: compare localizer estimates against the ground truth of a bag.

``evaluate INPUT_BAG [ESTIMATE_BAG ...] --out DIR``

- ``INPUT_BAG`` holds ``/ground_truth`` (``nav_msgs/Odometry``); with ``/odom`` and
  ``/camera/image`` too, the Bayes belief of Fig. 2 is re-computed over it.
- each ``ESTIMATE_BAG`` holds ``/<method>/pose`` (``geometry_msgs/PoseWithCovarianceStamped``),
  optionally ``/<method>/particles`` and ``/<method>/metrics`` (as written by
  ``localize_bag``); the method name is the topic's namespace. With no estimate bag,
  the estimates are read from ``INPUT_BAG`` itself (a live recording holds both).

Estimates are matched to the ground truth by header stamp, exactly. Per method it
reports the steps matched, iterations to localize (first step from which the error
stays within ``--position-tolerance`` and ``--heading-tolerance-deg`` to the end),
final / mean / median / max position error, final heading error, and ms per step
(the median ``compute_ms`` of ``/<method>/metrics``; for a live recording without
metrics, the median latency from an image's arrival to its estimate's arrival, from
the bag's log times). It prints a table and writes ``DIR/report.md`` with PNG
figures, per-step errors as CSV, ``DIR/summary.json``, and every trajectory as a TUM
file in ``DIR/tum/`` (``evo_ape tum DIR/tum/ground_truth.tum DIR/tum/mcl.tum``).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vizloc_msgs_py import conversions, topics
from vizloc_msgs_py.bagio import bag_metadata, bag_topics, read_messages
from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.evaluation import (
    HEADING_TOLERANCE,
    POSITION_TOLERANCE,
    Summary,
    match_stamps,
    pose_errors,
    sample_spread,
    summarize,
    write_tum,
)

__all__ = ["MethodRun", "Truth", "evaluate", "load_estimates", "load_truth", "main"]

POSE_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"
_POSE_TOPIC = re.compile(r"^/([A-Za-z0-9_]+)/pose$")


class EvaluationError(VizlocError):
    """Inputs that cannot be evaluated (no ground truth, nothing matched)."""


@dataclass
class Truth:
    """Ground truth of the input bag, in stamp order."""

    stamps: np.ndarray  # (T,) int64 ns
    poses: np.ndarray  # (T, 3)
    map_name: str
    path: Path


@dataclass
class MethodRun:
    """One method's estimates, in stamp order, matched against the truth."""

    name: str
    path: Path
    stamps: np.ndarray  # (N,) int64, header stamps of /<method>/pose
    poses: np.ndarray  # (N, 3)
    covs: np.ndarray  # (N, 3, 3)
    particles: dict[int, np.ndarray] = field(default_factory=dict)  # stamp -> (K, 3)
    metrics: dict[str, np.ndarray] = field(default_factory=dict)  # key -> (N,), NaN if absent
    latency_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    params: str = ""
    # filled by match()
    truth_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    position_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    heading_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    summary: Summary | None = None

    @property
    def matched(self) -> np.ndarray:
        """Boolean mask ``(N,)`` of estimates whose stamp has a ground truth."""
        return self.truth_index >= 0

    @property
    def ms_per_step(self) -> tuple[float, str]:
        """Median ms per step and where it comes from (``compute`` or ``latency``)."""
        compute = self.metrics.get("compute_ms")
        if compute is not None and np.isfinite(compute).any():
            return float(np.nanmedian(compute)), "compute"
        if self.latency_ms.size:
            return float(np.median(self.latency_ms)), "latency"
        return float("nan"), "none"


def _topic_list(available: dict[str, str]) -> str:
    return ", ".join(sorted(available)) or "none"


def load_truth(path: str | Path) -> Truth:
    """The ``/ground_truth`` of a bag (header stamps); EvaluationError if it has none."""
    path = Path(path)
    available = bag_topics(path)
    if topics.GROUND_TRUTH not in available:
        raise EvaluationError(f"{path}: no {topics.GROUND_TRUTH} topic (topics: {_topic_list(available)})")
    stamps, poses = [], []
    for message in read_messages(path, [topics.GROUND_TRUTH]):
        stamps.append(conversions.stamp_to_ns(message.msg.header.stamp))
        poses.append(conversions.odometry_to_pose(message.msg))
    if not stamps:
        raise EvaluationError(f"{path}: {topics.GROUND_TRUTH} has no messages")
    order = np.argsort(np.array(stamps, dtype=np.int64), kind="stable")
    meta = bag_metadata(path)
    return Truth(
        np.array(stamps, dtype=np.int64)[order],
        np.array(poses, dtype=np.float64).reshape(-1, 3)[order],
        meta.get("map", "robocup"),
        path,
    )


def _metric_values(msg) -> dict[str, float]:
    values = {}
    for item in msg.values:
        try:
            values[item.key] = float(item.value)
        except ValueError:
            continue
    return values


def load_estimates(path: str | Path) -> list[MethodRun]:
    """Every method's estimates in one bag (topics ``/<method>/pose``)."""
    path = Path(path)
    available = bag_topics(path)
    methods = sorted(
        m.group(1) for t, kind in available.items() if kind == POSE_TYPE and (m := _POSE_TOPIC.match(t))
    )
    if not methods:
        raise EvaluationError(f"{path}: no /<method>/pose topic (topics: {_topic_list(available)})")
    meta = bag_metadata(path)
    wanted = [topics.CAMERA_IMAGE] if topics.CAMERA_IMAGE in available else []
    for method in methods:
        wanted += [f"/{method}/pose", f"/{method}/particles", f"/{method}/metrics"]
    poses: dict[str, list] = {m: [] for m in methods}
    particles: dict[str, dict[int, np.ndarray]] = {m: {} for m in methods}
    metrics: dict[str, list[tuple[int, dict[str, float]]]] = {m: [] for m in methods}
    image_log: dict[int, int] = {}
    for message in read_messages(path, [t for t in wanted if t in available]):
        if message.topic == topics.CAMERA_IMAGE:
            image_log.setdefault(conversions.stamp_to_ns(message.msg.header.stamp), message.stamp_ns)
            continue
        method, kind = message.topic.strip("/").split("/")
        if kind == "pose":
            pose, cov = conversions.msg_to_pose(message.msg)
            stamp = conversions.stamp_to_ns(message.msg.header.stamp)
            poses[method].append((stamp, pose, cov, message.stamp_ns))
        elif kind == "particles":
            stamp = conversions.stamp_to_ns(message.msg.header.stamp)
            particles[method][stamp] = conversions.pose_array_to_poses(message.msg)
        else:
            metrics[method].append((message.stamp_ns, _metric_values(message.msg)))
    runs = []
    for method in methods:
        if not poses[method]:
            raise EvaluationError(f"{path}: /{method}/pose has no messages")
        rows = sorted(poses[method], key=lambda row: row[0])
        stamps = np.array([r[0] for r in rows], dtype=np.int64)
        run = MethodRun(
            method,
            path,
            stamps,
            np.array([r[1] for r in rows]).reshape(-1, 3),
            np.array([r[2] for r in rows]).reshape(-1, 3, 3),
            particles[method],
            _align_metrics(stamps, metrics[method]),
            params=meta.get("params", "") if meta.get("method") == method else "",
        )
        latency = [(log - image_log[stamp]) / 1e6 for stamp, _, _, log in rows if stamp in image_log]
        run.latency_ms = np.array([v for v in latency if v >= 0.0])
        runs.append(run)
    return runs


def _align_metrics(stamps: np.ndarray, rows: list[tuple[int, dict[str, float]]]) -> dict[str, np.ndarray]:
    """Metrics per estimate: by log time equal to the estimate's stamp (localize_bag), else in order."""
    if not rows:
        return {}
    keys = sorted({k for _, values in rows for k in values})
    out = {k: np.full(stamps.shape, np.nan) for k in keys}
    index = match_stamps(np.array([log for log, _ in rows], dtype=np.int64), stamps)
    if (index < 0).all():
        index = np.arange(len(rows)) if len(rows) == stamps.size else index
    for i, (_, values) in zip(index, rows, strict=True):
        if 0 <= i < stamps.size:
            for k, v in values.items():
                out[k][i] = v
    return out


def match(run: MethodRun, truth: Truth, position_tolerance: float, heading_tolerance: float) -> None:
    """Match a run's stamps to the truth and compute its errors and summary; EvaluationError if none match."""
    run.truth_index = match_stamps(run.stamps, truth.stamps)
    if not run.matched.any():
        raise EvaluationError(
            f"{run.path}: none of the {run.stamps.size} /{run.name}/pose stamps matches a "
            f"{topics.GROUND_TRUTH} stamp of {truth.path} (stamps {run.stamps[0]}..{run.stamps[-1]} ns vs "
            f"{truth.stamps[0]}..{truth.stamps[-1]} ns)"
        )
    ok = run.matched
    estimates, reference = run.poses[ok], truth.poses[run.truth_index[ok]]
    run.position_error, run.heading_error = pose_errors(estimates, reference)
    compute = run.metrics.get("compute_ms", np.zeros(0))
    ms = compute[ok][np.isfinite(compute[ok])] if compute.size else run.latency_ms
    run.summary = summarize(estimates, reference, ms, position_tolerance, heading_tolerance)


def spread_series(run: MethodRun) -> dict[str, np.ndarray]:
    """Fig. 4/5 series of matched steps: std_x, std_y, std_cos (metrics, else from particles), likely."""
    ok = run.matched
    series = {}
    for key in ("std_x", "std_y", "std_cos", "likely", "n_samples"):
        if key in run.metrics and np.isfinite(run.metrics[key][ok]).any():
            series[key] = run.metrics[key][ok]
    if "std_x" not in series and run.particles:
        spread = np.array(
            [sample_spread(run.particles.get(int(s), np.zeros((0, 3)))) for s in run.stamps[ok]]
        ).reshape(-1, 3)
        series.update(std_x=spread[:, 0], std_y=spread[:, 1], std_cos=spread[:, 2], from_particles=np.ones(1))
    return series


def evaluate(
    input_bag: str | Path,
    estimate_bags: list[str | Path],
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> tuple[Truth, list[MethodRun]]:
    """Load and match everything; the runs are in the order of the bags, methods sorted in a bag."""
    truth = load_truth(input_bag)
    runs: list[MethodRun] = []
    for path in estimate_bags or [input_bag]:
        for run in load_estimates(path):
            if any(r.name == run.name for r in runs):
                run.name = f"{run.name}@{Path(path).name}"
            match(run, truth, position_tolerance, heading_tolerance)
            runs.append(run)
    return truth, runs


def _fmt_iterations(summary: Summary) -> str:
    return "never" if summary.iterations is None else str(summary.iterations)


def table(runs: list[MethodRun]) -> list[str]:
    """The comparison as aligned text lines."""
    head = (
        f"{'method':<10}{'steps':>7}{'iterations':>12}{'final cm':>10}{'final deg':>11}"
        f"{'mean cm':>9}{'median cm':>11}{'max cm':>8}{'ms/step':>9}"
    )
    lines = [head]
    for run in runs:
        s = run.summary
        assert s is not None
        ms, source = run.ms_per_step
        mark = "" if source == "compute" else ("*" if source == "latency" else "")
        lines.append(
            f"{run.name:<10}{int(run.matched.sum()):>7}{_fmt_iterations(s):>12}{100 * s.final_position:>10.1f}"
            f"{math.degrees(s.final_heading):>11.1f}{100 * s.mean_position:>9.1f}{100 * s.median_position:>11.1f}"
            f"{100 * s.max_position:>8.1f}{ms:>8.1f}{mark:1}"
        )
    if any(run.ms_per_step[1] == "latency" for run in runs):
        lines.append("* no /<method>/metrics: median latency image -> estimate from the bag's log times")
    return lines


def export(truth: Truth, runs: list[MethodRun], out: Path) -> dict[str, Path]:
    """TUM trajectories, per-step CSV and summary.json into ``out``; returns the TUM files by name."""
    tum_dir = out / "tum"
    tum_dir.mkdir(parents=True, exist_ok=True)
    files = {"ground_truth": tum_dir / "ground_truth.tum"}
    write_tum(files["ground_truth"], truth.stamps, truth.poses)
    summary = {}
    for run in runs:
        files[run.name] = tum_dir / f"{run.name.replace('@', '_')}.tum"
        write_tum(files[run.name], run.stamps, run.poses)
        ok = run.matched
        columns = {
            "iteration": np.arange(1, int(ok.sum()) + 1),
            "stamp_ns": run.stamps[ok],
            "x": run.poses[ok, 0],
            "y": run.poses[ok, 1],
            "theta": run.poses[ok, 2],
            "position_error": run.position_error,
            "heading_error_deg": np.degrees(run.heading_error),
        }
        columns.update({k: v[ok] for k, v in sorted(run.metrics.items())})
        with open(out / f"errors_{run.name.replace('@', '_')}.csv", "w", encoding="utf-8") as handle:
            handle.write(",".join(columns) + "\n")
            for row in zip(*columns.values(), strict=True):
                handle.write(",".join(str(int(v)) if i < 2 else f"{v:.6g}" for i, v in enumerate(row)) + "\n")
        s = run.summary
        assert s is not None
        ms, source = run.ms_per_step
        summary[run.name] = {
            "bag": str(run.path),
            "steps": int(ok.sum()),
            "unmatched": int((~ok).sum()),
            "iterations": s.iterations,
            "final_position_m": s.final_position,
            "final_heading_deg": math.degrees(s.final_heading),
            "mean_position_m": s.mean_position,
            "median_position_m": s.median_position,
            "max_position_m": s.max_position,
            "ms_per_step": None if math.isnan(ms) else ms,
            "ms_source": source,
            "tum": str(files[run.name]),
        }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="evaluate",
        description="Compare localizer estimates (/<method>/pose) with the /ground_truth of a bag; "
        "print a table, write DIR/report.md with figures and TUM trajectories.",
    )
    parser.add_argument("input", help="input bag with /ground_truth (and /odom, /camera/image for Fig. 2)")
    parser.add_argument(
        "estimates", nargs="*", help="estimate bags with /<method>/pose (default: the input bag itself)"
    )
    parser.add_argument("--out", required=True, help="output directory (created)")
    parser.add_argument(
        "--position-tolerance",
        type=float,
        default=POSITION_TOLERANCE,
        help="localized within this many metres (default 0.10)",
    )
    parser.add_argument(
        "--heading-tolerance-deg",
        type=float,
        default=math.degrees(HEADING_TOLERANCE),
        help="localized within this many degrees (default 10)",
    )
    parser.add_argument("--map", help="map name or path for the figures (default: the input bag's)")
    parser.add_argument("--no-figures", action="store_true", help="tables, CSV and TUM only")
    parser.add_argument(
        "--no-belief", action="store_true", help="do not re-run the Bayes grid for the Fig. 2 belief slices"
    )
    args = parser.parse_args(argv)
    if args.position_tolerance <= 0 or args.heading_tolerance_deg <= 0:
        print("error: --position-tolerance and --heading-tolerance-deg must be positive", file=sys.stderr)
        return 1
    out = Path(args.out)
    try:
        truth, runs = evaluate(
            args.input, args.estimates, args.position_tolerance, math.radians(args.heading_tolerance_deg)
        )
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise EvaluationError(f"{out}: cannot create output directory: {error.strerror}") from None
        export(truth, runs, out)
        lines = table(runs)
        if args.no_figures:
            from vizloc_sim.report import write_markdown

            write_markdown(out, truth, runs, lines, figures={}, args=args)
        else:
            from vizloc_sim.report import write_report

            write_report(out, truth, runs, lines, args)
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    for run in runs:
        unmatched = int((~run.matched).sum())
        if unmatched:
            print(f"warning: {run.name}: {unmatched} estimates match no ground-truth stamp", file=sys.stderr)
    print(
        f"tolerances: {100 * args.position_tolerance:g} cm, {args.heading_tolerance_deg:g} deg; "
        f"ground truth: {truth.stamps.size} poses from {truth.path}"
    )
    print("\n".join(lines))
    print(f"report: {out / 'report.md'}  trajectories (TUM, for evo): {out / 'tum'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
