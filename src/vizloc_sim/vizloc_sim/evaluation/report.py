"""The outputs of ``evaluate``: the metrics table, ``report.md`` with figures, CSV, JSON and TUM files.

:func:`metrics_table` is the one text table of the per-run metrics of
:mod:`vizloc_sim.evaluation.metrics` (first within, inside after, RMSE after, final error, NEES,
stays within from, recovery, ms per image): ``evaluate`` prints it, ``make demo`` shows it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_sim.evaluation.figures import fig_belief, fig_errors, fig_likely, fig_samples, fig_spread
from vizloc_sim.evaluation.metrics import NEES_CONSISTENT, RunMetrics, write_tum
from vizloc_sim.evaluation.runs import MethodRun, Truth, spread_series

__all__ = ["READING", "export", "metrics_table", "write_markdown", "write_report"]

#: How to read the table, in words (printed under it and in report.md).
READING = (
    "first: first image within the tolerance (the paper's 'iterations to locate'); in after: fraction of the "
    "images from then on inside it (tracking); RMSE after: position RMSE over those images; final: error at "
    "the last image (fine: within 2.5 cm and 5 deg); NEES: median 2-D position NEES after first within "
    f"(an honest covariance gives about {NEES_CONSISTENT:.2f}; smaller: over-cautious, larger: over-confident) "
    "and heading NEES (about 0.45); stays from: first image from which it stays inside to the end; "
    "recovery: images until first within after a kidnap; ms: median per image."
)


def _images(value: int | None) -> str:
    return "never" if value is None else str(value)


def _number(value: float, spec: str) -> str:
    return "-" if value is None or not math.isfinite(value) else format(value, spec)


def metrics_table(rows: list[tuple[str, RunMetrics, str]]) -> list[str]:
    """The metrics of each ``(name, metrics, ms note)`` as aligned text lines (a header first)."""
    width = max([6, *(len(name) for name, _, _ in rows)]) + 2
    head = (
        f"{'method':<{width}}{'images':>7}{'first':>7}{'in after':>9}{'RMSE cm':>8}{'final cm':>9}{'deg':>6}"
        f"{'fine':>5}{'NEES':>7}{'NEES th':>8}{'stays':>7}{'recov':>6}{'ms':>8}"
    )
    lines = [head]
    for name, m, note in rows:
        lines.append(
            f"{name:<{width}}{m.images:>7}{_images(m.first_within):>7}{_number(m.inside_after, '.2f'):>9}"
            f"{_number(100 * m.rmse_after, '.1f'):>8}{100 * m.final_position:>9.1f}"
            f"{math.degrees(m.final_heading):>6.1f}{'yes' if m.final_fine else 'no':>5}"
            f"{_number(m.nees_median, '.2f'):>7}{_number(m.nees_heading_median, '.2f'):>8}"
            f"{_images(m.stays_within_from):>7}{'-' if m.start == 0 else _images(m.recovery):>6}"
            f"{_number(m.median_ms, '.1f'):>7}{note:1}"
        )
    return lines


def table(runs: list[MethodRun]) -> list[str]:
    """The comparison of the matched runs as aligned text lines."""
    rows = []
    for run in runs:
        assert run.summary is not None
        _, source = run.ms_per_step
        rows.append((run.name, run.summary, "*" if source == "latency" else ""))
    lines = metrics_table(rows)
    if any(run.ms_per_step[1] == "latency" for run in runs):
        lines.append(
            "* no /<method>/metrics: ms is the median latency image -> estimate from the bag's log times"
        )
    return lines


def export(truth: Truth, runs: list[MethodRun], out: Path) -> dict[str, Path]:
    """TUM trajectories, per-image CSV and summary.json into ``out``; returns the TUM files by name."""
    tum_dir = out / "tum"
    tum_dir.mkdir(parents=True, exist_ok=True)
    files = {"ground_truth": tum_dir / "ground_truth.tum"}
    write_tum(files["ground_truth"], truth.stamps, truth.poses)
    summary = {}
    for run in runs:
        safe = run.name.replace("@", "_").replace("/", "_")
        files[run.name] = tum_dir / f"{safe}.tum"
        write_tum(files[run.name], run.stamps, run.poses)
        ok = run.matched
        columns = {
            "image": np.arange(1, int(ok.sum()) + 1),
            "stamp_ns": run.stamps[ok],
            "x": run.poses[ok, 0],
            "y": run.poses[ok, 1],
            "theta": run.poses[ok, 2],
            "position_error": run.position_error,
            "heading_error_deg": np.degrees(run.heading_error),
        }
        columns.update({k: v[ok] for k, v in sorted(run.metrics.items())})
        with open(out / f"errors_{safe}.csv", "w", encoding="utf-8") as handle:
            handle.write(",".join(columns) + "\n")
            for row in zip(*columns.values(), strict=True):
                handle.write(",".join(str(int(v)) if i < 2 else f"{v:.6g}" for i, v in enumerate(row)) + "\n")
        assert run.summary is not None
        ms, source = run.ms_per_step
        summary[run.name] = {
            "bag": str(run.path),
            "steps": int(ok.sum()),
            "unmatched": int((~ok).sum()),
            **{k: _json_value(v) for k, v in run.summary.as_dict().items()},
            "ms_per_step": None if math.isnan(ms) else ms,
            "ms_source": source,
            "tum": str(files[run.name]),
        }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return files


def _json_value(value: object) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


_CAPTIONS = {
    "errors": "Position and heading error against image, every method",
    "fig2": "Fig. 2: the recorded Bayes belief slice at the estimated heading (darker = less probable)",
    "fig3": "Fig. 3: MCL samples over the field (green: truth, red: estimate)",
    "fig4": "Fig. 4: MCL spread of the samples in x, y and cos(theta)",
    "fig5": "Fig. 5: MCL likely samples",
}


def write_report(
    out: Path,
    truth: Truth,
    runs: list[MethodRun],
    lines: list[str],
    *,
    position_tolerance: float,
    heading_tolerance: float,
    map_ref: str | None = None,
    figures: bool = True,
) -> dict[str, Path]:
    """Every figure that the recorded data allow (none with ``figures=False``), then ``report.md``;
    returns the figures by name."""
    drawn: dict[str, Path] = {}
    notes: list[str] = []
    if figures:
        try:
            field = load_map(map_ref or truth.map_name)
        except VizlocError:
            field = None
            notes.append(f"Fig. 2 and 3 not drawn: map {truth.map_name!r} not found (pass --map).")
        drawn["errors"] = fig_errors(out, runs, position_tolerance, heading_tolerance)
        mcl_runs = [r for r in runs if r.name.rpartition("/")[2].startswith("mcl")]
        series = {r.name: spread_series(r) for r in mcl_runs}
        for name, maker in (("fig4", fig_spread), ("fig5", fig_likely)):
            path = maker(out, mcl_runs, series)
            if path is not None:
                drawn[name] = path
        if any("from_particles" in s for s in series.values()):
            notes.append(
                "Fig. 4 spread computed from the published /mcl/particles (unweighted, at most max_particles "
                "samples): the bag has no /mcl/metrics."
            )
        if mcl_runs and "fig5" not in drawn:
            notes.append("Fig. 5 not drawn: no /mcl/metrics with the 'likely' count in the bag.")
        if field is not None and mcl_runs:
            path = fig_samples(out, mcl_runs[0], truth, field)
            if path is not None:
                drawn["fig3"] = path
        belief_runs = [r for r in runs if r.beliefs]
        if field is not None and belief_runs:
            path = fig_belief(out, belief_runs[0], truth, field)
            if path is not None:
                drawn["fig2"] = path
        elif any(r.name.rpartition("/")[2].startswith("bayes") for r in runs):
            notes.append(
                "Fig. 2 not drawn: the bag holds no /bayes/belief (localize_bag and bayes_node record it)."
            )
    write_markdown(
        out,
        truth,
        runs,
        lines,
        figures=drawn,
        position_tolerance=position_tolerance,
        heading_tolerance=heading_tolerance,
        notes=notes,
    )
    return drawn


def write_markdown(
    out: Path,
    truth: Truth,
    runs: list[MethodRun],
    lines: list[str],
    *,
    figures: dict[str, Path],
    position_tolerance: float,
    heading_tolerance: float,
    notes: list[str] | None = None,
) -> Path:
    """``out/report.md``: the table, how to read it, the figures, the notes and how to run evo."""
    kidnap = f", kidnapped before image {truth.kidnaps[0] + 1}" if truth.kidnaps else ""
    text = [
        "# vizloc evaluation",
        "",
        f"Input bag: `{truth.path}` ({truth.stamps.size} ground-truth poses, map `{truth.map_name}`{kidnap}).",
        f"Estimates: {', '.join(f'`{r.name}` from `{r.path}`' for r in runs)}.",
        "",
        f"Tolerance: {100 * position_tolerance:g} cm and {math.degrees(heading_tolerance):g} deg. Images count "
        "from 1 (from the kidnap on a kidnapped run). " + READING,
        "",
        "```",
        *lines,
        "```",
        "",
    ]
    for name, path in figures.items():
        text += [f"## {_CAPTIONS.get(name, name)}", "", f"![{name}]({path.name})", ""]
    if notes:
        text += ["## Notes", "", *[f"- {n}" for n in notes], ""]
    text += [
        "## Trajectories",
        "",
        "TUM files (`timestamp x y z qx qy qz qw`) in `tum/`, per-image errors in `errors_<method>.csv`:",
        "",
        "```",
        *[
            f"evo_ape tum tum/ground_truth.tum tum/{r.name.replace('@', '_').replace('/', '_')}.tum"
            for r in runs
        ],
        "```",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(text), encoding="utf-8")
    return path
