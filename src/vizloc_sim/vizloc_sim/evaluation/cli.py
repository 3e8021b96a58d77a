"""``evaluate``: score localizer estimates against the ground truth of a bag (no rclpy).

``evaluate INPUT_BAG [ESTIMATE_BAG ...] --out DIR``

- ``INPUT_BAG`` holds ``/ground_truth`` (``nav_msgs/Odometry``);
- each ``ESTIMATE_BAG`` holds ``/<method>/pose`` and optionally ``/<method>/particles``,
  ``/<method>/metrics`` and ``/<method>/belief``, as ``localize_bag`` writes them; with no
  estimate bag, the estimates are read from ``INPUT_BAG`` itself (a live recording holds both).

Estimates are matched to the ground truth by header stamp, exactly. Per method it prints the
metrics of :mod:`vizloc_sim.evaluation.metrics` (first within, inside after, RMSE after, final
error, NEES, stays within from, recovery after a kidnap) and ms per image (the median
``compute_ms`` of ``/<method>/metrics``; for a live recording without metrics, the median
latency from an image's arrival to its estimate's arrival, from the bag's log times). It writes
``DIR/report.md`` with PNG figures drawn from what the bags hold, per-image errors as CSV,
``DIR/summary.json``, and every trajectory as a TUM file in ``DIR/tum/`` (``evo_ape tum
DIR/tum/ground_truth.tum DIR/tum/mcl.tum``).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.evaluation.metrics import HEADING_TOLERANCE, POSITION_TOLERANCE
from vizloc_sim.evaluation.report import READING, export, table, write_report
from vizloc_sim.evaluation.runs import EvaluationError, evaluate

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="evaluate",
        description="Score localizer estimates (/<method>/pose) against the /ground_truth of a bag; "
        "print the metrics table, write DIR/report.md with figures, CSV, summary.json and TUM trajectories.",
    )
    parser.add_argument("input", help="input bag with /ground_truth")
    parser.add_argument(
        "estimates", nargs="*", help="estimate bags with /<method>/pose (default: the input bag itself)"
    )
    parser.add_argument("--out", required=True, help="output directory (created)")
    parser.add_argument(
        "--position-tolerance",
        type=float,
        default=POSITION_TOLERANCE,
        help="within the tolerance at this many metres (default 0.10)",
    )
    parser.add_argument(
        "--heading-tolerance-deg",
        type=float,
        default=math.degrees(HEADING_TOLERANCE),
        help="within the tolerance at this many degrees (default 10)",
    )
    parser.add_argument("--map", help="map name or path for the figures (default: the input bag's)")
    parser.add_argument("--no-figures", action="store_true", help="tables, CSV and TUM only")
    args = parser.parse_args(argv)
    if args.position_tolerance <= 0 or args.heading_tolerance_deg <= 0:
        print("error: --position-tolerance and --heading-tolerance-deg must be positive", file=sys.stderr)
        return 1
    out = Path(args.out)
    heading_tolerance = math.radians(args.heading_tolerance_deg)
    try:
        truth, runs = evaluate(args.input, args.estimates, args.position_tolerance, heading_tolerance)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise EvaluationError(f"{out}: cannot create output directory: {error.strerror}") from None
        export(truth, runs, out)
        lines = table(runs)
        write_report(
            out,
            truth,
            runs,
            lines,
            position_tolerance=args.position_tolerance,
            heading_tolerance=heading_tolerance,
            map_ref=args.map,
            figures=not args.no_figures,
        )
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    for run in runs:
        unmatched = int((~run.matched).sum())
        if unmatched:
            print(f"warning: {run.name}: {unmatched} estimates match no ground-truth stamp", file=sys.stderr)
    kidnap = f", kidnapped before image {truth.kidnaps[0] + 1}" if truth.kidnaps else ""
    print(
        f"tolerance: {100 * args.position_tolerance:g} cm, {args.heading_tolerance_deg:g} deg; "
        f"ground truth: {truth.stamps.size} poses from {truth.path}{kidnap}"
    )
    print("\n".join(lines))
    print(READING)
    print(f"report: {out / 'report.md'}  trajectories (TUM, for evo): {out / 'tum'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
