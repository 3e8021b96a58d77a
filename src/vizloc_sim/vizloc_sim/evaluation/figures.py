"""The figures of an evaluation (matplotlib, Agg backend: no display needed), named after the paper's.

Every figure is drawn from what was recorded (:mod:`vizloc_sim.evaluation.runs`):

- ``errors.png``: position and heading error against image, every method on one plot;
- ``fig2_bayes_belief.png``: the Bayes belief slices recorded on ``/bayes/belief`` (the cube's slice
  at the *estimated* heading of each image) at a few images;
- ``fig3_mcl_samples.png``: the MCL samples (``/mcl/particles``) over the field at a few images, with
  the field lines, the beacons, the truth and the estimate;
- ``fig4_mcl_spread.png``: standard deviation of the samples in x, y and cos(theta);
- ``fig5_mcl_likely.png``: the number of likely samples (p(phi|v_t) > 0.8).

:func:`save` lays out, writes and closes any figure of vizloc (``make paper`` uses it too).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc as ArcPatch

from vizloc_msgs_py.map_model import Arc, FieldMap

__all__ = [
    "belief_slices",
    "draw_field",
    "fig_belief",
    "fig_errors",
    "fig_likely",
    "fig_samples",
    "fig_spread",
    "pick_iterations",
    "save",
]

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


def belief_slices(
    run: Any, truth: Any, wanted: list[int]
) -> list[tuple[int, np.ndarray, np.ndarray, np.ndarray, float]]:
    """The recorded belief slices of a Bayes run at the 1-based matched images ``wanted``:
    ``[(image, truth pose, estimated pose, slice (NX, NY), resolution)]`` (images without one skipped)."""
    ok = np.flatnonzero(run.matched)
    out = []
    for image in wanted:
        if not 1 <= image <= ok.size:
            continue
        j = ok[image - 1]
        recorded = run.beliefs.get(int(run.stamps[j]))
        if recorded is not None:
            out.append((image, truth.poses[run.truth_index[j]], run.poses[j], recorded[0], recorded[1]))
    return out


def fig_belief(out: Path, run: Any, truth: Any, field: FieldMap) -> Path | None:
    """Paper Fig. 2 from ``/<method>/belief``: the cube's slice at the estimated heading, a few images."""
    slices = belief_slices(run, truth, pick_iterations(int(run.matched.sum())))
    if not slices:
        return None
    fig, axes = plt.subplots(1, len(slices), figsize=(4 * len(slices), 3.8), squeeze=False)
    for ax, (image, true_pose, estimate, belief, resolution) in zip(axes[0], slices, strict=True):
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
        _arrow(ax, true_pose, "tab:green", "truth")
        _arrow(ax, estimate, "tab:red", "estimate")
        ax.set_title(
            f"{run.name}: image {image}, slice at {math.degrees(estimate[2]):.0f}°\n"
            f"(estimated heading; truth {math.degrees(true_pose[2]):.0f}°)",
            fontsize=9,
        )
    axes[0][0].legend(loc="upper right", fontsize=7)
    return save(fig, out / "fig2_bayes_belief.png")
