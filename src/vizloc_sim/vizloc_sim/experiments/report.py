"""The report of ``make paper``: ``report.md`` (claims table, conditions, figures) and ``results.json``.

A view of the results: everything here is read from the :class:`~vizloc_sim.experiments.stats.Stats`
of the runs, nothing is re-run.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_sim.evaluation.metrics import NEES_CONSISTENT
from vizloc_sim.experiments.claims import (
    BEACON_COUNTS,
    FAILS,
    HOLDS,
    NOT_RUN,
    PARTLY,
    RANDOM_MOVEMENTS,
    SAMPLE_COUNTS,
    SENSOR_SCALES,
    Claim,
    Verdict,
    cm_text,
    images_text,
    seeds_text,
    sweep_name,
)
from vizloc_sim.experiments.conditions import Condition
from vizloc_sim.experiments.stats import Stats, median
from vizloc_sim.maps import build_map

__all__ = ["camera_tables", "code_version", "write_report"]


def _condition(s: Stats) -> Condition:
    assert s.condition is not None, "Stats without a condition"
    return s.condition


def _label(s: Stats) -> str:
    """The condition's label, with the method's when the condition runs several."""
    c = _condition(s)
    if len(c.methods) > 1 and s.method is not None:
        return f"{c.label}: {s.method.title}"
    return c.label


def _median_curve(values: np.ndarray) -> np.ndarray:
    return np.median(values, axis=0)


def _figures(out: Path, stats: dict[str, Stats]) -> list[tuple[str, str]]:
    """Write the PNG figures of the conditions present; ``[(file, caption)]``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vizloc_sim.evaluation.figures import save as save_figure

    written: list[tuple[str, str]] = []

    def save(fig: Any, name: str, caption: str) -> None:
        save_figure(fig, out / name, dpi=100)
        written.append((name, caption))

    def error_plot(names: list[str], file: str, caption: str, kidnap: bool = False) -> None:
        present = [n for n in names if n in stats]
        if not present:
            return
        fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
        for n in present:
            curves = stats[n].curves
            it = np.arange(1, curves["pos_err"].shape[1] + 1)
            axes[0].plot(it, np.maximum(100 * _median_curve(curves["pos_err"]), 0.1), label=_label(stats[n]))
            axes[1].plot(
                it, np.maximum(np.degrees(_median_curve(curves["head_err"])), 0.1), label=_label(stats[n])
            )
            if kidnap:
                for ax in axes:
                    ax.axvline(stats[n].start + 1, color="0.6", ls=":", lw=1)
        axes[0].set_ylabel("position error, cm (median over seeds)")
        axes[1].set_ylabel("heading error, degrees (median)")
        for ax in axes:
            ax.set_xlabel("iteration (image)")
            ax.set_yscale("log")
            ax.grid(alpha=0.3)
        axes[0].axhline(10, color="k", lw=0.8, ls="--")
        axes[1].axhline(10, color="k", lw=0.8, ls="--")
        axes[1].legend(fontsize=7)
        save(fig, file, caption)

    error_plot(
        [
            "bayes_ideal",
            "bayes_base",
            "bayes_combined",
            "bayes_symmetric",
            "bayes_beacons_6",
            "bayes_beacons_24",
        ],
        "bayes_errors.png",
        "Bayes: median error against iteration per condition (dashed: 10 cm / 10°).",
    )
    error_plot(
        ["mcl_ideal", "mcl_base", "mcl_noise10", "mcl_noise30", "mcl_large"],
        "mcl_errors.png",
        "MCL: median error against iteration per condition (dashed: 10 cm / 10°).",
    )
    error_plot(
        ["bayes_kidnap", "mcl_kidnap"],
        "kidnap.png",
        "Kidnap: median error against iteration (dotted: the kidnap).",
        kidnap=True,
    )

    pair = [n for n in ("mcl_noise10", "mcl_large") if n in stats and "std_x" in stats[n].curves]
    if pair:
        fig, axes = plt.subplots(1, 3, figsize=(12, 3.5))
        for n in pair:
            style = ":" if n == "mcl_noise10" else "-"
            c = stats[n].curves
            it = np.arange(1, c["std_x"].shape[1] + 1)
            for ax, key, title in zip(
                axes, ("std_x", "std_y", "std_cos"), ("x, m", "y, m", "cos θ"), strict=True
            ):
                ax.plot(
                    it,
                    _median_curve(c[key]),
                    style,
                    color="k",
                    label=build_map(_condition(stats[n]).map_spec).name,
                )
                ax.set_title(f"std of the samples in {title}")
                ax.set_xlabel("iteration")
                ax.grid(alpha=0.3)
        axes[2].legend()
        save(
            fig,
            "fig4_mcl_spread.png",
            "Paper Fig. 4: spread of the samples (median over seeds), robocup dotted, "
            "large continuous (10% motion + image noise).",
        )
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for n in pair:
            c = stats[n].curves
            ax.plot(
                np.arange(1, c["likely"].shape[1] + 1),
                _median_curve(c["likely"]),
                ":" if n == "mcl_noise10" else "-",
                color="k",
                label=build_map(_condition(stats[n]).map_spec).name,
            )
        ax.set_xlabel("iteration")
        ax.set_ylabel("likely samples, p(φ|v) > 0.8")
        ax.grid(alpha=0.3)
        ax.legend()
        save(
            fig,
            "fig5_mcl_likely.png",
            "Paper Fig. 5: likely samples (median over seeds), robocup dotted, large continuous.",
        )

    sweeps = [
        ("rm", RANDOM_MOVEMENTS, "random movement", False),
        ("samples", SAMPLE_COUNTS, "samples N", True),
        ("beacons", BEACON_COUNTS, "beacons", False),
        ("scale", SENSOR_SCALES, "sensor scale (exp(-d²/scale))", True),
    ]
    available = [(k, v, t, log) for k, v, t, log in sweeps if all(sweep_name(k, x) in stats for x in v)]
    if available:
        fig, axes = plt.subplots(1, len(available), figsize=(3.6 * len(available), 3.4), squeeze=False)
        for ax, (kind, values, title, log) in zip(axes[0], available, strict=True):
            runs = [stats[sweep_name(kind, x)] for x in values]
            ax.plot(values, [100 * r.success for r in runs], "o-", color="C0")
            ax.set_ylabel("localized at the end, %", color="C0")
            ax.set_ylim(-5, 105)
            twin = ax.twinx()
            twin.plot(values, [100 * r.median_final_pos for r in runs], "s--", color="C3")
            twin.set_ylabel("final error median, cm", color="C3")
            twin.set_yscale("log")
            ax.set_xlabel(title)
            if log:
                ax.set_xscale("log")
            ax.grid(alpha=0.3)
        save(fig, "mcl_sweeps.png", "MCL (paper preset, 10% motion + image noise): the parameter sweeps.")

    beacon_names = ["bayes_beacons_6", "bayes_ideal", "bayes_beacons_24"]
    if all(n in stats for n in beacon_names):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        steps = stats["bayes_ideal"].curves["pos_err"].shape[1]
        for name, count in zip(beacon_names, (6, 12, 24), strict=True):
            for counts, dx, colour in (
                (stats[name].iterations, -0.8, "C0"),
                (stats[name].first_within, 0.8, "C2"),
            ):
                shown = np.where(np.isfinite(counts), counts, steps + 1)
                ax.boxplot(
                    [shown],
                    positions=[count + dx],
                    widths=1.2,
                    boxprops={"color": colour},
                    medianprops={"color": colour},
                )
        ax.plot([], [], color="C0", label="iterations to localize (stays within)")
        ax.plot([], [], color="C2", label="first image within 10 cm / 10°")
        ax.legend(fontsize=7)
        ax.set_xlim(3, 27)
        ax.set_xticks([6, 12, 24], ["6", "12", "24"])
        ax.set_xlabel("beacons")
        ax.set_ylabel(f"images ({steps + 1} = never)")
        ax.set_title("Bayes (paper settings), no noise")
        ax.grid(alpha=0.3)
        save(fig, "bayes_beacons.png", "Bayes: iterations to localize against the number of beacons.")

    timing = [
        ("Bayes", ["bayes_base", "bayes_size_1.5", "bayes_size_2"]),
        ("MCL", ["mcl_noise10", "mcl_size_1.5", "mcl_large"]),
    ]
    if any(all(n in stats for n in names) for _, names in timing):
        fig, ax = plt.subplots(figsize=(5, 3.5))
        for method, names in timing:
            if all(n in stats for n in names):
                areas = [
                    build_map(_condition(stats[n]).map_spec).width
                    * build_map(_condition(stats[n]).map_spec).height
                    for n in names
                ]
                ax.plot(areas, [stats[n].median_ms for n in names], "o-", label=method)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("field area, m² (1x, 1.5x, 2x robocup)")
        ax.set_ylabel("ms per image (median)")
        ax.grid(alpha=0.3, which="both")
        ax.legend()
        save(
            fig,
            "time_vs_map.png",
            "Time per image against the field size (timings of this machine, under load).",
        )
    return written


def _preset_lines(stats: dict[str, Stats]) -> list[str]:
    """One line per configuration beyond the paper used: the parameters that differ from the paper's."""
    from vizloc_bayes.params import PAPER as BAYES_PAPER
    from vizloc_mcl.params import PAPER as MCL_PAPER

    shown: dict[str, Any] = {}
    for s in stats.values():
        method = s.method
        if method is None or method.kind not in ("bayes", "mcl") or method.params in (BAYES_PAPER, MCL_PAPER):
            continue
        shown.setdefault(f"{method.kind} {method.name}", method.params)
    out = []
    for label, params in shown.items():
        paper_params = BAYES_PAPER if label.startswith("bayes") else MCL_PAPER
        diff = [
            f"{name}={value!r}"
            for name, value in _flat(params).items()
            if value != _flat(paper_params).get(name)
        ]
        out.append(f"- {label}: {', '.join(diff) or 'same as paper'}")
    return out or ["- (none run)"]


def _flat(params: Any) -> dict[str, Any]:
    """A parameter dataclass as ``{dotted name: value}``, nested blocks flattened (``sensor.scale``)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if dataclasses.is_dataclass(value):
            out.update({f"{f.name}.{k}": v for k, v in _flat(value).items()})
        else:
            out[f.name] = value
    return out


def code_version() -> str:
    """``git`` commit of the source tree and whether tracked files under src/ or config/ differ from it."""
    import subprocess

    root = Path(__file__).resolve().parents[3]
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no", "--", "src", "config"],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        ).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return "unknown (no git)"
    if not commit:
        return "unknown (not a git checkout)"
    changed = sorted({line[3:] for line in dirty if line.strip()})
    if not changed:
        return commit
    listed = ", ".join(changed[:6]) + (f" and {len(changed) - 6} more" if len(changed) > 6 else "")
    return f"{commit} with uncommitted changes in {listed}"


def _condition_rows(stats: dict[str, Stats]) -> list[str]:
    rows = [
        "| condition | method, settings | map, scenario, noise | runs | localized | iterations median (IQR) "
        "| first within (median) | final error median / p90 | final heading median | ms / image |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in stats.items():
        c = _condition(s)
        lo, hi = s.iqr()
        rows.append(
            f"| `{name}` | {_label(s)} | {c.describe()} | {s.runs} | {s.localized} | "
            f"{images_text(s.median_iterations)} ({images_text(lo)}-{images_text(hi)}) | {images_text(median(s.first_within))} | "
            f"{cm_text(s.median_final_pos)} / "
            f"{cm_text(float(np.percentile(s.final_pos, 90)))} | {s.median_final_head_deg:.1f}° | {s.median_ms:.2f} |"
        )
    return rows


#: The metrics of the head-to-head figures: (Stats attribute, axis label, scale for display, log axis).
_H2H_METRICS = (
    ("first_within", "first within, image", 1.0, False),
    ("inside_after", "inside after (fraction of images)", 1.0, False),
    ("rmse_after", "RMSE after, cm", 100.0, True),
    ("final_pos", "final position error, cm", 100.0, True),
    ("nees", "2-D NEES (median of the run)", 1.0, True),
)


def _method_values(s: Stats, attribute: str) -> np.ndarray:
    values = np.asarray(getattr(s, attribute), float)
    return values


def head_to_head_figures(out: Path, stats: dict[str, Stats], series: Sequence[str]) -> list[tuple[str, str]]:
    """One figure per metric against motion noise (the conditions ``series``), a line per method:
    the median over seeds with the interquartile band. ``[(file, caption)]``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vizloc_sim.evaluation.figures import save as save_figure

    present = [c for c in series if any(k.startswith(f"{c}/") for k in stats)]
    if len(present) < 2:
        return []
    conditions = [next(s.condition for k, s in stats.items() if k.startswith(f"{c}/")) for c in present]
    noise = [100 * c.motion_noise for c in conditions if c is not None]
    methods = [m for m in conditions[0].methods] if conditions[0] is not None else []
    written = []
    for attribute, label, scale, log in _H2H_METRICS:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        for i, method in enumerate(methods):
            if method.bound and attribute == "first_within":
                continue
            rows = [stats.get(f"{c}/{method.name}") for c in present]
            if any(r is None for r in rows):
                continue
            values = [scale * _method_values(r, attribute) for r in rows if r is not None]
            finite = [v[np.isfinite(v)] for v in values]
            mid = [float(np.median(v)) if v.size else np.nan for v in finite]
            lo = [float(np.percentile(v, 25)) if v.size else np.nan for v in finite]
            hi = [float(np.percentile(v, 75)) if v.size else np.nan for v in finite]
            style = "--" if method.kind in ("optimal", "oracle") else "-"
            ax.plot(noise, mid, style, marker="o", color=f"C{i}", label=method.title)
            ax.fill_between(noise, lo, hi, color=f"C{i}", alpha=0.15, linewidth=0)
        ax.set_xticks(noise, [f"{n:g}%" for n in noise])
        ax.set_xlabel("motion noise (P_offset 0.2, P_mutation 0.001 at 10% and 30%)")
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
            ax.yaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.set_title(
            f"Head-to-head, same bags: {label.split(',')[0]} against motion noise\n(median over seeds, band: interquartile range)",
            fontsize=9,
        )
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
        name = f"h2h_{attribute}.png"
        save_figure(fig, out / name, dpi=100)
        written.append((name, f"Head-to-head: {label} against motion noise, every method on the same bags."))
    return written


def head_to_head_table(stats: dict[str, Stats], condition: str) -> list[str]:
    """The markdown table of one head-to-head condition: a row per method, medians over seeds."""
    rows = [
        "| method | runs within at some image | first within (median) | inside after | RMSE after | final error | "
        "final within 2.5 cm and 5° | NEES (2-D) | NEES (heading) | stays within from | recovery | ms / image |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for key, s in stats.items():
        if not key.startswith(f"{condition}/") or s.method is None:
            continue
        bound = s.method.bound
        c = _cells(s)
        recovery = "–" if bound or not len(s.recovery) else images_text(median(s.recovery))
        rows.append(
            f"| {s.method.title} | {c['ever']} | {'–' if bound else c['first']} | {c['inside']} | {c['rmse']} | "
            f"{c['final']} | {int(s.final_fine.sum())}/{s.runs} | {c['nees']} | {c['nees_heading']} | "
            f"{'–' if bound else images_text(s.median_iterations)} | {recovery} | {c['ms']} |"
        )
    return rows


def _cells(s: Stats) -> dict[str, str]:
    """The medians a table row of one method's runs shows, formatted: runs ever within, first within,
    inside after, RMSE after, final error, 2-D and heading NEES, ms per image."""
    return {
        "ever": f"{int(np.isfinite(s.first_within).sum())}/{s.runs}",
        "first": images_text(s.median_first_within),
        "inside": _num(s.nanmedian("inside_after"), ".3f"),
        "rmse": f"{_num(100 * s.nanmedian('rmse_after'), '.1f')} cm",
        "final": f"{cm_text(s.median_final_pos)}, {s.median_final_head_deg:.1f}°",
        "nees": _num(s.nanmedian("nees"), ".2f"),
        "nees_heading": _num(s.nanmedian("nees_heading"), ".2f"),
        "ms": _num(s.median_ms, ".2f"),
    }


def camera_tables(stats: dict[str, Stats], camera: Sequence[str]) -> list[str]:
    """The markdown tables of the camera conditions ``camera`` present in ``stats``: the localizers
    on the detector's and on the ideal rows (medians over seeds), then the detector per lighting."""
    located = [
        (k, s)
        for k, s in stats.items()
        if s.condition is not None and s.condition.name in camera and s.detection is None and s.method
    ]
    detected = [
        (k, s)
        for k, s in stats.items()
        if s.condition is not None and s.condition.name in camera and s.detection is not None
    ]
    lines: list[str] = []
    if located:
        lines += [
            "| rows | method | seeds | runs within at some image | first within (median) | inside after | "
            "RMSE after | final error | NEES (2-D) | NEES (heading) | ms / image |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for _, s in located:
            world, m = _condition(s).camera_world, s.method
            assert m is not None and world is not None
            c = _cells(s)
            lines.append(
                f"| {world.rows} | {m.title} | {seeds_text(s.seeds)} | {c['ever']} | {c['first']} | {c['inside']} | "
                f"{c['rmse']} | {c['final']} | {c['nees']} | {c['nees_heading']} | {c['ms']} |"
            )
        lines.append("")
    if detected:
        lines += [
            "| detector, lighting | images per walk | seeds | images | beacons in view | recall | "
            "median \\|bearing error\\| (p95) | false beacons (per 100 images) |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for _, s in detected:
            world, d = _condition(s).camera_world, s.detection
            assert world is not None
            lines.append(
                f"| {world.describe()} | {round(d.images / max(s.runs, 1))} | {seeds_text(s.seeds)} | {d.images} | "
                f"{d.in_view} | "
                f"{_num(d.recall, '.4f')} | {_num(d.median_error_deg, '.3f')}° ({_num(d.p95_error_deg, '.3f')}°) | "
                f"{d.false} ({d.false_per_100:.2f}) |"
            )
        lines.append("")
    return lines


def write_report(
    out: Path,
    stats: dict[str, Stats],
    verdicts: list[tuple[Claim, Verdict]],
    command: str,
    info: dict[str, Any],
    *,
    head_to_head: Sequence[str] = (),
    series: Sequence[str] = (),
    camera: Sequence[str] = (),
) -> Path:
    """``out/report.md`` + figures + ``out/results.json``; returns the report's path.

    head_to_head : the conditions of the head-to-head section, in order; series : those of them
    that form the motion-noise series of its figures; camera : the camera conditions (their section;
    ``info["not_run"]``, condition -> reason, says why those that could not run did not).
    """
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.png"):
        old.unlink()
    figures = _figures(out, stats)
    h2h_figures = head_to_head_figures(out, stats, series)
    counts = {v: sum(1 for _, x in verdicts if x.verdict == v) for v in (HOLDS, PARTLY, FAILS, NOT_RUN)}
    lines = [
        "# The paper's claims, re-measured",
        "",
        "Crespo, Cañas, Matellán: *Comparing Bayesian and Montecarlo localization for a robot with local vision*,",
        "section 4 (and the conclusions' timing claims), regenerated by",
        "",
        f"    {command}",
        "",
        f"{info['runs']} simulated runs, {info['seeds']} seeds per condition (timing-only conditions: at most "
        f"{info.get('timing_seeds', '-')}), "
        f"{info['workers']} worker(s), {info['wall_s'] / 60:.1f} min wall time, load average "
        f"{info['load']:.2f} at the start; code: {info['code']}. Every number except the times is deterministic for the same seeds. "
        "A run is *localized* when its estimate stays within 10 cm and 10° of the truth from some image on to "
        "the end; its *iterations* count images up to that one (the first image is 1; for a kidnap, counted "
        "from the kidnap); *first within* is the first image inside both tolerances (the estimate may leave "
        "them again). Medians are over runs, a run never localized counting as infinitely many "
        'iterations ("never"); IQRs are nearest-rank. Times are wall-clock milliseconds of `core.step` on this machine '
        "(2 cores shared with other jobs), so only their ratios compare with the paper's Pentium-III seconds.",
        "",
        f"**{counts[HOLDS]} hold, {counts[PARTLY]} partly, {counts[FAILS]} do not hold, {counts[NOT_RUN]} not run.**",
        "",
        "| claim | paper's figure | measured | verdict |",
        "|---|---|---|---|",
    ]
    section = None
    for claim, verdict in verdicts:
        if claim.section != section:
            section = claim.section
            lines.append(f"| **{section}** | | | |")
        cells = [claim.text, claim.paper, verdict.measured, f"**{verdict.verdict}** ({verdict.rule})"]
        lines.append("| " + " | ".join(cell.replace("|", "\\|") for cell in cells) + " |")
    present = [c for c in head_to_head if any(k.startswith(f"{c}/") for k in stats)]
    if present:
        lines += [
            "",
            "## Head-to-head: every method on the same bags",
            "",
            f"Each condition is one set of bags (seed s is the same simulated run for every method, "
            f"{next(s.condition.steps for k, s in stats.items() if s.condition and s.condition.name == present[0])} images); "
            "on it run the paper-faithful and the best configuration of both filters (`config/*_paper.yaml`, "
            "`config/*.yaml`), the near-optimal particle filter (50,000 samples, the simulator's own motion and "
            "image-noise models) and the exact-noise oracle (it knows the previous true pose: the bound no "
            "filter beats on average); beside them on the conditions of the goals, the robust presets, the best "
            "configurations before the best ones (so before and after read on the same bags). "
            '*First within* is the paper\'s "iterations to locate"; *inside after* '
            "is the fraction of the images from then on within 10 cm and 10°, *RMSE after* the position error "
            "over them; *final* is the last image; *NEES* the median over runs of each run's median 2-D (and "
            f"heading) NEES after first within, about {NEES_CONSISTENT:.2f} (and 0.45) for an honest covariance. "
            "Medians over runs; a kidnap run is scored from the image after the kidnap (recovery = its first within).",
            "",
        ]
        for condition in present:
            first = next(s for k, s in stats.items() if k.startswith(f"{condition}/"))
            c, seeds = first.condition, seeds_text(first.seeds)
            lines += [
                f"### {c.label if c else condition} (`{condition}`: {c.describe() if c else ''}; seeds {seeds})",
                "",
            ]
            lines += [*head_to_head_table(stats, condition), ""]
        for name, caption in h2h_figures:
            lines += [f"![{caption}]({name})", "", caption, ""]
    not_run = dict(info.get("not_run") or {})
    camera_present = [k for k, s in stats.items() if s.condition is not None and s.condition.name in camera]
    if camera_present or any(c in not_run for c in camera):
        lines += [
            "",
            "## From camera images: the MuJoCo world, the beacon detector and both best localizers",
            "",
        ]
        reasons = sorted({r for c, r in not_run.items() if c in camera})
        if reasons:
            lines += [f"Camera conditions not run on this machine: {'; '.join(reasons)}", ""]
        if camera_present:
            lines += [
                "Per seed s, one MuJoCo walk (`make_bag --world mujoco --map robocup --scenario random_walk "
                "--seed s`: rendered 320 x 240 images, wheel-encoder odometry, the physics' own motion noise), "
                "`detect_bag` of it (*detector* rows), and beside it the same bag with each row replaced by the "
                "ideal row of the true pose (*ideal* rows, the same `/odom`), so the detector's share of the error "
                "reads as the difference; both best presets read each (MCL seeded with s), and are scored against "
                "the bag's `/ground_truth`. The detector is scored on the rendered images against the true "
                "bearings of the beacons in view (whole cylinder in the image, >= 6 px tall, not hidden), on the "
                "same walks at the default light and on shorter walks of the same seeds under the other lighting "
                "(orange balls placed by `numpy.random.default_rng(s + 7919)`).",
                "",
                *camera_tables(stats, camera),
            ]
    claims_only = {
        k: s
        for k, s in stats.items()
        if not any(k.startswith(f"{c}/") for c in head_to_head)
        and (s.condition is None or s.condition.name not in camera)
    }
    lines += ["", "## Conditions of the claims", "", *_condition_rows(claims_only), ""]
    lines += [
        "Settings: *paper* = `vizloc_bayes.params.PAPER` (5 cm x 5 cm x 1° cells, p = e^{-d²}, clamps 1e-6 / "
        "0.999999) and `vizloc_mcl.params.PAPER` (1000 samples, e^{-d²/256} clamped to [0.30, 0.95], 15% "
        "random movement, multinomial resampling); *best* = the `best` presets (the nodes' defaults, "
        "`config/bayes.yaml`, `config/mcl.yaml`), *robust* = the `robust` presets (the best before them). Seed s drives the "
        "simulator and, as `numpy.random.default_rng(s)`, every method that samples (the seeding rule of "
        "`vizloc_sim.experiments.conditions`). Scenario `random_walk` from a random start; `kidnap`: the robot is carried "
        "at least 1 m away half-way. Derived maps: `robocup:beacons=N` (a subset of the border beacons, or "
        "extra beacons at midpoints), `robocup:scale=F` (the field scaled).",
        "",
    ]
    lines += [
        "## Settings beyond the paper (differences from the paper's)",
        "",
        *_preset_lines(stats),
        "",
    ]
    lines += [
        'Not regenerated: "the localization improvement after a new observation depends more on the '
        'discriminative power of the last image than on the previous history of the cells" (Bayes) and "more '
        "beacons or more samples don't always help\" (MCL; the sweeps show it qualitatively): the paper "
        "gives no measure to reproduce.",
        "",
    ]
    if figures:
        lines += ["## Figures", ""]
        for name, caption in figures:
            lines += [f"![{caption}]({name})", "", caption, ""]
    path = out / "report.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    results = {
        "command": command,
        "info": info,
        "claims": [
            {"key": c.key, "claim": c.text, "paper": c.paper, **dataclasses.asdict(v)} for c, v in verdicts
        ],
        "conditions": {
            name: _detection_json(s)
            if s.detection is not None
            else {
                "runs": s.runs,
                "seeds": [int(v) for v in s.seeds],
                "localized": s.localized,
                "iterations": [None if not math.isfinite(i) else int(i) for i in s.iterations],
                "first_within": [None if not math.isfinite(i) else int(i) for i in s.first_within],
                "final_pos_m": [round(float(v), 6) for v in s.final_pos],
                "final_heading_deg": [round(math.degrees(float(v)), 4) for v in s.final_head],
                "final_dcos": [round(float(v), 6) for v in s.final_dcos],
                "ms_per_image": [round(float(v), 3) for v in s.ms],
                "startup_s": [round(float(v), 3) for v in s.startup_s],
            }
            for name, s in stats.items()
        },
    }
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return path


def _detection_json(s: Stats) -> dict[str, Any]:
    """A detector's results: its counts over all runs and each run's (by seed)."""

    def counts(d: Any) -> dict[str, Any]:
        return {
            "images": d.images,
            "in_view": d.in_view,
            "found": d.found,
            "false": d.false,
            "recall": None if not math.isfinite(d.recall) else round(d.recall, 6),
            "median_error_deg": None
            if not math.isfinite(d.median_error_deg)
            else round(d.median_error_deg, 5),
            "false_per_100": round(d.false_per_100, 4),
        }

    return {
        "runs": s.runs,
        "seeds": [int(v) for v in s.seeds],
        "detector": counts(s.detection),
        "per_seed": [counts(d) for d in s.detections],
    }


def stats_table(stats: dict[str, Stats]) -> list[str]:
    """Per key, the medians over seeds of the metrics of :mod:`vizloc_sim.evaluation.metrics`, as text.

    Columns: runs; ``ever`` (runs within the tolerance at some image); first within (median; ``-`` for
    the oracle, which knows the start); inside after, RMSE after (cm), final error (cm, degrees), fine
    (runs ending within 2.5 cm and 5 degrees), 2-D and heading NEES (medians of the runs' medians);
    stays within from (median, ``never`` counted as infinite); recovery after a kidnap; ms per image.
    """
    width = max([6, *(len(k) for k in stats)]) + 2
    lines = [
        f"{'':<{width}}{'runs':>5}{'ever':>6}{'first':>7}{'in after':>9}{'RMSE cm':>8}{'final cm':>9}{'deg':>6}"
        f"{'fine':>6}{'NEES':>7}{'NEES th':>8}{'stays':>7}{'recov':>6}{'ms':>8}"
    ]
    for key, s in stats.items():
        if s.detection is not None:  # a detector: no estimates (camera_tables shows it)
            continue
        bound = s.method is not None and s.method.bound
        ever = int(np.isfinite(s.first_within).sum())
        first = "-" if bound else images_text(s.median_first_within)
        recovery = "-" if not len(s.recovery) or bound else images_text(median(s.recovery))
        stays = "-" if bound else images_text(s.median_iterations)
        lines.append(
            f"{key:<{width}}{s.runs:>5}{f'{ever}/{s.runs}':>6}{first:>7}{_num(s.nanmedian('inside_after'), '.3f'):>9}"
            f"{_num(100 * s.nanmedian('rmse_after'), '.1f'):>8}{100 * s.median_final_pos:>9.1f}"
            f"{s.median_final_head_deg:>6.1f}{f'{int(s.final_fine.sum())}/{s.runs}':>6}"
            f"{_num(s.nanmedian('nees'), '.2f'):>7}{_num(s.nanmedian('nees_heading'), '.2f'):>8}"
            f"{stays:>7}{recovery:>6}{_num(s.median_ms, '.2f'):>8}"
        )
    return lines


def _num(value: float, spec: str) -> str:
    return "-" if not math.isfinite(value) else format(value, spec)
