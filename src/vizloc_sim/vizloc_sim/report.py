"""Figures and ``report.md`` of an evaluation (matplotlib, Agg backend: no display needed).

Figures (PNG, in the output directory), named after the paper's:

- ``errors.png``: position and heading error against iteration, every method on one plot;
- ``fig2_bayes_belief.png``: the Bayes belief slice at the robot's true heading at a few
  iterations, from the Bayes core re-run over the input bag (the estimate bags hold only
  the top cells);
- ``fig3_mcl_samples.png``: the MCL samples (``/mcl/particles``) over the field at a few
  iterations, with the field lines, the beacons, the truth and the estimate;
- ``fig4_mcl_spread.png``: standard deviation of the samples in x, y and cos(theta);
- ``fig5_mcl_likely.png``: the number of likely samples (p(phi|v_t) > 0.8).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc as ArcPatch

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import Arc, FieldMap, load_map

__all__ = ["pick_iterations", "write_markdown", "write_report"]

_DPI = 100


def save(fig: plt.Figure, path: Path, dpi: int = _DPI) -> Path:
    """Lay out, write and close a figure; returns its path."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def pick_iterations(count: int, wanted: int = 4) -> list[int]:
    """Up to ``wanted`` 1-based iterations to show: the first ones and the last."""
    if count <= 0:
        return []
    chosen = [1, 2, min(5, count), count] if wanted >= 4 else [1, count]
    return sorted(set(i for i in chosen if 1 <= i <= count))[:wanted]


def draw_field(ax: Any, field: FieldMap) -> None:
    """Field extent, white lines (drawn grey) and the beacons in their colours."""
    ax.add_patch(plt.Rectangle((0, 0), field.width, field.height, fill=False, color="0.3", lw=1.0))
    for line in field.lines:
        if isinstance(line, Arc):
            ax.add_patch(
                ArcPatch(
                    line.centre,
                    2 * line.radius,
                    2 * line.radius,
                    theta1=math.degrees(line.start),
                    theta2=math.degrees(line.end),
                    color="0.6",
                    lw=1.0,
                )
            )
        else:
            ax.plot([line.start[0], line.end[0]], [line.start[1], line.end[1]], color="0.6", lw=1.0)
    for beacon in field.beacons:
        ax.scatter(
            beacon.x,
            beacon.y,
            s=60,
            color=np.array(beacon.colour.rgb) / 255.0,
            edgecolors="k",
            zorder=5,
            clip_on=False,
        )
    ax.set_xlim(-0.1, field.width + 0.1)
    ax.set_ylim(-0.1, field.height + 0.1)
    ax.set_aspect("equal")


def _arrow(ax: Any, pose: np.ndarray, colour: str, label: str) -> None:
    ax.quiver(pose[0], pose[1], math.cos(pose[2]), math.sin(pose[2]), color=colour, scale=12, width=0.012)
    ax.plot(pose[0], pose[1], "o", color=colour, ms=5, label=label)


def fig_errors(out: Path, runs: list, position_tolerance: float, heading_tolerance: float) -> Path:
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for run in runs:
        iterations = np.arange(1, run.position_error.size + 1)
        top.plot(iterations, 100 * run.position_error, label=run.name)
        bottom.plot(iterations, np.degrees(run.heading_error), label=run.name)
    top.axhline(100 * position_tolerance, color="k", ls=":", lw=1)
    bottom.axhline(math.degrees(heading_tolerance), color="k", ls=":", lw=1)
    top.set_ylabel("position error (cm)")
    bottom.set_ylabel("heading error (deg)")
    bottom.set_xlabel("iteration (image)")
    top.set_yscale("symlog", linthresh=10)
    top.set_ylim(bottom=0.0)
    top.legend()
    top.set_title("Error against ground truth (dotted: localized tolerance)")
    return save(fig, out / "errors.png")


def fig_spread(out: Path, mcl_runs: list, series: dict) -> Path | None:
    runs = [r for r in mcl_runs if "std_x" in series[r.name]]
    if not runs:
        return None
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
    for run in runs:
        s = series[run.name]
        iterations = np.arange(1, s["std_x"].size + 1)
        for ax, key in zip(axes, ("std_x", "std_y", "std_cos"), strict=True):
            ax.plot(iterations, s[key], label=run.name)
    for ax, title in zip(axes, ("std x (m)", "std y (m)", "std cos(theta)"), strict=True):
        ax.set_title(title)
        ax.set_xlabel("iteration")
    axes[0].legend()
    return save(fig, out / "fig4_mcl_spread.png")


def fig_likely(out: Path, mcl_runs: list, series: dict) -> Path | None:
    runs = [r for r in mcl_runs if "likely" in series[r.name]]
    if not runs:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for run in runs:
        s = series[run.name]
        ax.plot(np.arange(1, s["likely"].size + 1), s["likely"], label=f"{run.name} likely")
        if "n_samples" in s:
            ax.plot(
                np.arange(1, s["n_samples"].size + 1), s["n_samples"], ls=":", label=f"{run.name} samples"
            )
    ax.set_xlabel("iteration")
    ax.set_ylabel("samples")
    ax.set_title("Likely samples, p(phi|v_t) > 0.8 (Fig. 5)")
    ax.legend()
    return save(fig, out / "fig5_mcl_likely.png")


def fig_samples(out: Path, run: Any, truth: Any, field: FieldMap) -> Path | None:
    ok = np.flatnonzero(run.matched)
    shown = [i for i in pick_iterations(ok.size) if int(run.stamps[ok[i - 1]]) in run.particles]
    if not shown:
        return None
    fig, axes = plt.subplots(1, len(shown), figsize=(4 * len(shown), 3.8), squeeze=False)
    for ax, iteration in zip(axes[0], shown, strict=True):
        j = ok[iteration - 1]
        samples = run.particles[int(run.stamps[j])]
        draw_field(ax, field)
        ax.scatter(samples[:, 0], samples[:, 1], s=2, color="tab:blue", alpha=0.5, label="samples")
        _arrow(ax, truth.poses[run.truth_index[j]], "tab:green", "truth")
        _arrow(ax, run.poses[j], "tab:red", "estimate")
        ax.set_title(f"{run.name}: iteration {iteration} ({samples.shape[0]} shown)")
    axes[0][0].legend(loc="upper right", fontsize=7)
    return save(fig, out / "fig3_mcl_samples.png")


def bayes_belief_slices(
    input_bag: Path, truth: Any, field: FieldMap, params_json: str, iterations: list[int]
) -> tuple[list[tuple[int, np.ndarray, np.ndarray]], float, str]:
    """Re-run the Bayes core over the input bag.

    Returns ``[(iteration, truth pose (3,), slice (NX, NY))]`` at the true heading of each
    chosen iteration, the resolution, and a note on the parameters used.
    """
    from vizloc_bayes.grid import BayesGrid, BayesParams
    from vizloc_msgs_py.bagio import bag_metadata
    from vizloc_msgs_py.camera import Camera
    from vizloc_msgs_py.offline import load_inputs
    from vizloc_msgs_py.params import params_from_dict
    from vizloc_sim.evaluation import match_stamps

    recorded = bag_metadata(input_bag)
    camera = Camera(
        **{
            key: (int if key == "width" else float)(recorded[f"camera.{key}"])
            for key in ("alpha", "L", "width")
            if f"camera.{key}" in recorded
        }
    )
    note = "default BayesParams"
    params = BayesParams()
    if params_json:
        try:
            params = params_from_dict(BayesParams, json.loads(params_json))
            note = "the parameters recorded in the estimate bag"
        except (ValueError, VizlocError):
            pass
    odom_stamps, odom_poses, images = load_inputs(input_bag)
    core = BayesGrid(field, camera, params)
    wanted = set(iterations)
    slices = []

    from vizloc_msgs_py.offline import localize

    def grab(index: int, stamp: int, elapsed: float) -> None:
        if index + 1 in wanted:
            at = int(match_stamps(np.array([stamp]), truth.stamps)[0])
            if at >= 0:
                pose = truth.poses[at]
                slices.append((index + 1, pose, core.belief_slice(float(pose[2]))))

    last = max(iterations)
    localize(core, odom_stamps, odom_poses, images[:last], on_step=grab)
    return slices, core.resolution, note


def fig_belief(out: Path, slices: list, resolution: float, field: FieldMap) -> Path | None:
    if not slices:
        return None
    fig, axes = plt.subplots(1, len(slices), figsize=(4 * len(slices), 3.8), squeeze=False)
    for ax, (iteration, pose, belief) in zip(axes[0], slices, strict=True):
        nx, ny = belief.shape
        ax.imshow(
            belief.T,
            origin="lower",
            extent=(0, nx * resolution, 0, ny * resolution),
            cmap="gray",
            vmin=0.0,
            vmax=max(float(belief.max()), 1e-9),
            interpolation="nearest",
        )
        draw_field(ax, field)
        _arrow(ax, pose, "tab:green", "truth")
        ax.set_title(f"bayes: iteration {iteration}, slice {math.degrees(pose[2]):.0f} deg")
    return save(fig, out / "fig2_bayes_belief.png")


def write_report(out: Path, truth: Any, runs: list, lines: list[str], args: Any) -> dict[str, Path]:
    """Every figure that the data allow, then report.md; returns the figures by name."""
    from vizloc_sim.evaluate import spread_series

    position_tolerance = args.position_tolerance
    heading_tolerance = math.radians(args.heading_tolerance_deg)
    try:
        field = load_map(args.map or truth.map_name)
    except VizlocError:
        field = None
    figures: dict[str, Path] = {}
    notes: list[str] = []
    figures["errors"] = fig_errors(out, runs, position_tolerance, heading_tolerance)
    mcl_runs = [r for r in runs if r.name.startswith("mcl")]
    series = {r.name: spread_series(r) for r in mcl_runs}
    for name, maker in (("fig4", fig_spread), ("fig5", fig_likely)):
        path = maker(out, mcl_runs, series)
        if path is not None:
            figures[name] = path
    if any("from_particles" in s for s in series.values()):
        notes.append(
            "Fig. 4 spread computed from the published /mcl/particles (unweighted, at most max_particles "
            "samples): the bag has no /mcl/metrics."
        )
    if mcl_runs and "fig5" not in figures:
        notes.append("Fig. 5 not drawn: no /mcl/metrics with the 'likely' count in the bag.")
    if field is not None and mcl_runs:
        path = fig_samples(out, mcl_runs[0], truth, field)
        if path is not None:
            figures["fig3"] = path
    bayes_runs = [r for r in runs if r.name.startswith("bayes")]
    if field is not None and bayes_runs and not args.no_belief:
        iterations = pick_iterations(int(bayes_runs[0].matched.sum()))
        try:
            slices, resolution, note = bayes_belief_slices(
                truth.path, truth, field, bayes_runs[0].params, iterations
            )
            path = fig_belief(out, slices, resolution, field)
            if path is not None:
                figures["fig2"] = path
                notes.append(f"Fig. 2: the Bayes core re-run over {truth.path} with {note}.")
        except (ImportError, VizlocError) as error:
            notes.append(f"Fig. 2 not drawn: cannot re-run the Bayes core ({error}).")
    if field is None:
        notes.append(f"Fig. 2 and 3 not drawn: map {truth.map_name!r} not found (pass --map).")
    write_markdown(out, truth, runs, lines, figures=figures, args=args, notes=notes)
    return figures


_CAPTIONS = {
    "errors": "Position and heading error against iteration, every method",
    "fig2": "Fig. 2: Bayes belief slice at the robot's true heading (darker = less probable)",
    "fig3": "Fig. 3: MCL samples over the field (green: truth, red: estimate)",
    "fig4": "Fig. 4: MCL spread of the samples in x, y and cos(theta)",
    "fig5": "Fig. 5: MCL likely samples",
}


def write_markdown(
    out: Path,
    truth: Any,
    runs: list,
    lines: list[str],
    *,
    figures: dict[str, Path],
    args: Any,
    notes: list[str] | None = None,
) -> Path:
    """``out/report.md``: the table, the figures, the notes and how to run evo."""
    text = [
        "# vizloc evaluation",
        "",
        f"Input bag: `{truth.path}` ({truth.stamps.size} ground-truth poses, map `{truth.map_name}`).",
        f"Estimates: {', '.join(f'`{r.name}` from `{r.path}`' for r in runs)}.",
        "",
        f"Localized: error within {100 * args.position_tolerance:g} cm and {args.heading_tolerance_deg:g} deg "
        "from that iteration to the end (iterations count images, 1 = from the first).",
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
        "TUM files (`timestamp x y z qx qy qz qw`) in `tum/`, per-step errors in `errors_<method>.csv`:",
        "",
        "```",
        *[f"evo_ape tum tum/ground_truth.tum tum/{r.name.replace('@', '_')}.tum" for r in runs],
        "```",
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(text), encoding="utf-8")
    return path
