"""The paper's claims as data: each names the results it needs and an explicit verdict rule.

A :class:`Claim` (the table :data:`CLAIMS`) names the results it reads (the keys of
:func:`vizloc_sim.experiments.stats.collect`: the conditions of :mod:`vizloc_sim.experiments.paper`)
and a rule, a small function of their :class:`~vizloc_sim.experiments.stats.Stats` returning a
:class:`Verdict`: the measured text, one of ``holds``, ``partly``, ``does not hold`` (``not run``
when a result it needs is missing), and the rule in words, printed beside the verdict.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from vizloc_sim.experiments.stats import Paired, Stats, median, paired_signs, quantile
from vizloc_sim.maps import build_map

__all__ = [
    "BEACON_COUNTS",
    "BOUND_CONDITIONS",
    "CAMERA",
    "CAMERA_IDEAL",
    "CAMERA_METHODS",
    "CLAIMS",
    "DETECTOR_CONDITIONS",
    "FAILS",
    "GOAL_CAMERA_FIRST_WITHIN",
    "GOAL_CAMERA_INSIDE_AFTER",
    "GOAL_CAMERA_RMSE_AFTER",
    "GOAL_DETECTOR_ERROR_DEG",
    "GOAL_DETECTOR_FALSE_PER_100",
    "GOAL_DETECTOR_RECALL",
    "GOAL_NEES",
    "GROWTH_CONDITIONS",
    "HOLDS",
    "MCL_COS_CLAIM",
    "MCL_POS_CLAIM",
    "NEES_CONDITIONS",
    "NOT_RUN",
    "PARTLY",
    "RANDOM_MOVEMENTS",
    "SAMPLE_COUNTS",
    "SENSOR_SCALES",
    "Claim",
    "Verdict",
    "cm_text",
    "detector_goal",
    "evaluate_claims",
    "exponential_prediction",
    "growth_exponent",
    "images_text",
    "minimum_sufficient",
    "range_verdict",
    "seeds_text",
    "sweep_name",
]

HOLDS = "holds"
PARTLY = "partly"
FAILS = "does not hold"
NOT_RUN = "not run"

#: A run's final pose counts as "within" the paper's MCL accuracy at these (Sec. 4).
MCL_POS_CLAIM = 0.10
MCL_COS_CLAIM = 0.12

#: The sweeps of the paper preset's MCL parameters (each value a condition, :func:`sweep_name`).
RANDOM_MOVEMENTS = (0.05, 0.10, 0.15, 0.25, 0.40)
SAMPLE_COUNTS = (100, 250, 500, 1000, 2000)
BEACON_COUNTS = (6, 9, 12, 18, 24)
SENSOR_SCALES = (16.0, 64.0, 256.0, 1024.0, 4096.0)


def sweep_name(kind: str, value: float) -> str:
    """The condition holding one point of a paper-preset MCL sweep (the paper's value is ``mcl_noise10``)."""
    defaults = {"rm": 0.15, "samples": 1000, "beacons": 12, "scale": 256.0}
    if value == defaults[kind]:
        return "mcl_noise10"
    return f"mcl_{kind}_{value:g}"


@dataclass(frozen=True)
class Verdict:
    """A claim's outcome: what was measured and whether the claim holds, with the rule applied."""

    measured: str
    verdict: str
    rule: str


@dataclass(frozen=True)
class Claim:
    """A claim of the paper (or beyond it) with the conditions it needs and its verdict rule."""

    key: str
    section: str
    text: str
    paper: str
    conditions: tuple[str, ...]
    rule: Callable[[dict[str, Stats]], Verdict]


def images_text(value: float) -> str:
    return "never" if not math.isfinite(value) else f"{value:g}"


def _iter_text(s: Stats) -> str:
    """First within (the paper's "iterations to locate") and, beside it, stays within from."""
    lo, hi = quantile(s.first_within, 25), quantile(s.first_within, 75)
    return (
        f"first within: median {images_text(s.median_first_within)} (IQR {images_text(lo)}-{images_text(hi)}), "
        f"{int(np.isfinite(s.first_within).sum())}/{s.runs} runs; stays within from: median "
        f"{images_text(s.median_iterations)}, {s.localized}/{s.runs} runs"
    )


def cm_text(metres: float) -> str:
    return f"{metres * 100:.1f} cm"


def range_verdict(values: np.ndarray, lo: float, hi: float) -> str:
    """``holds`` if the median of ``values`` lies in ``[lo, hi]``, ``partly`` if at least a
    quarter of the values do, else ``does not hold``."""
    values = np.asarray(values, float)
    if lo <= float(np.median(values)) <= hi:
        return HOLDS
    if np.mean((values >= lo) & (values <= hi)) >= 0.25:
        return PARTLY
    return FAILS


def minimum_sufficient(counts: Sequence[float], success: Sequence[float], fraction: float = 0.8) -> float:
    """The smallest count whose success rate reaches ``fraction`` of the best rate of the sweep."""
    best = max(success)
    if best <= 0.0:
        return float("inf")
    for count, rate in sorted(zip(counts, success, strict=True)):
        if rate >= fraction * best:
            return count
    return float("inf")


def growth_exponent(cells: Sequence[float], ms: Sequence[float]) -> float:
    """``k`` of the least-squares fit ``log ms = k log cells + c``."""
    x, y = np.log(np.asarray(cells, float)), np.log(np.asarray(ms, float))
    return float(np.polyfit(x, y, 1)[0])


def _threshold_verdict(value: float, target: float, adjacent: Sequence[float]) -> str:
    if value == target:
        return HOLDS
    return PARTLY if value in adjacent else FAILS


def _neighbours(values: Sequence[float], target: float) -> list[float]:
    ordered = sorted(values)
    i = ordered.index(target)
    return [ordered[j] for j in (i - 1, i + 1) if 0 <= j < len(ordered)]


# Each rule below returns its rule in words (Verdict.rule), printed next to the verdict in the report.


def _iteration_rule(name: str, lo: float, hi: float) -> Callable[[dict[str, Stats]], Verdict]:
    """The paper's "locates the robot in [lo, hi] iterations", read as first within, for ``name``."""

    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[name]
        return Verdict(
            _iter_text(r),
            range_verdict(r.first_within, lo, hi),
            f"median first within in [{lo:g}, {hi:g}] images; partly if >= 25% of runs are",
        )

    return rule


rule_bayes_iterations = _iteration_rule("bayes_ideal", 2, 4)
rule_mcl_iterations = _iteration_rule("mcl_ideal", 13, 16)


def rule_bayes_combined(s: dict[str, Stats]) -> Verdict:
    b = s["bayes_combined"]
    pos_ok = b.median_final_pos < 0.025
    head_ok = b.median_final_head_deg < 5.0
    verdict = HOLDS if pos_ok and head_ok else PARTLY if pos_ok or head_ok else FAILS
    measured = (
        f"final error median {cm_text(b.median_final_pos)} (p90 {cm_text(float(np.percentile(b.final_pos, 90)))}), "
        f"heading {b.median_final_head_deg:.1f}°; {_iter_text(b)}"
    )
    return Verdict(measured, verdict, "median final error < 2.5 cm and heading < 5°; partly if one")


def rule_symmetric_iterations(s: dict[str, Stats]) -> Verdict:
    base, sym = s["bayes_ideal"], s["bayes_symmetric"]
    fa, fb = base.median_first_within, sym.median_first_within
    both = math.isfinite(fa) and math.isfinite(fb)
    verdict = HOLDS if both and abs(fa - fb) <= 1 else PARTLY if both and abs(fa - fb) <= 2 else FAILS
    measured = f"robocup: {_iter_text(base)}; symmetric: {_iter_text(sym)}"
    return Verdict(measured, verdict, "median first within differs by at most 1 image; partly if by 2")


def rule_symmetric_likelihood(s: dict[str, Stats]) -> Verdict:
    base, sym = s["bayes_ideal"], s["bayes_symmetric"]
    tied = (base.metric("mode_cells"), sym.metric("mode_cells"))
    floor = (base.metric("floor_fraction"), sym.metric("floor_fraction"))
    votes = int(tied[1] > tied[0]) + int(floor[1] < floor[0])
    verdict = HOLDS if votes == 2 else PARTLY if votes == 1 else FAILS
    measured = (
        f"cells tied at the maximum (mean over images, median over runs): {tied[0]:.0f} robocup, {tied[1]:.0f} "
        f"symmetric; fraction of the cube at the floor: {floor[0]:.3f} robocup, {floor[1]:.3f} symmetric"
    )
    return Verdict(
        measured, verdict, "symmetric has more cells tied at the top and fewer at the floor; partly if one"
    )


def _decreasing(values: Sequence[float]) -> bool:
    """Non-increasing and the first strictly above the last."""
    return all(x >= y for x, y in itertools.pairwise(values)) and values[0] > values[-1]


def rule_more_beacons(s: dict[str, Stats]) -> Verdict:
    runs = [s["bayes_beacons_6"], s["bayes_ideal"], s["bayes_beacons_24"]]
    first = [r.median_first_within for r in runs]
    mean_first = [float(np.mean(np.minimum(r.first_within, r.curves["pos_err"].shape[1] + 1))) for r in runs]
    verdict = HOLDS if _decreasing(first) else PARTLY if _decreasing(mean_first) else FAILS
    measured = "; ".join(f"{n} beacons: {_iter_text(r)}" for n, r in zip((6, 12, 24), runs, strict=True))
    return Verdict(
        measured,
        verdict,
        "median first within 6 >= 12 >= 24 beacons and 6 > 24; partly if the mean first within is (never = "
        "the run's length + 1)",
    )


def rule_fewer_beacons(s: dict[str, Stats]) -> Verdict:
    few, base = s["bayes_beacons_6"], s["bayes_ideal"]
    ever = (few.ever_within, base.ever_within)
    inside = (few.nanmedian("inside_after"), base.nanmedian("inside_after"))
    tracks = math.isfinite(inside[0]) and math.isfinite(inside[1]) and inside[0] >= 0.5 * inside[1]
    verdict = (
        HOLDS if ever[0] > 0 and ever[0] >= 0.5 * ever[1] and tracks else PARTLY if ever[0] > 0 else FAILS
    )
    measured = (
        f"within at some image: {ever[0]:.0%} of runs with 6 beacons vs {ever[1]:.0%} with 12; inside after "
        f"(median) {inside[0]:.2f} vs {inside[1]:.2f}; {_iter_text(few)}; final error median "
        f"{cm_text(few.median_final_pos)} vs {cm_text(base.median_final_pos)}"
    )
    return Verdict(
        measured,
        verdict,
        "with 6 beacons runs get within at least half as often as with 12 (and some do) and track at least half "
        "as well (inside after); partly if some get within",
    )


def _cells(s: Stats) -> float:
    """Cells of the grid of a Bayes condition's cube."""
    assert s.condition is not None and s.method is not None
    f = build_map(s.condition.map_spec)
    params = s.method.params
    res = params.resolution
    return (
        math.ceil(round(f.width / res, 6))
        * math.ceil(round(f.height / res, 6))
        * round(360 / params.angle_resolution_deg)
    )


#: The timing conditions of the grid's growth with the field: robocup (1.0 M cells), 1.5x (2.3 M),
#: the large map (4.0 M) and the SPL field (7.8 M).
GROWTH_CONDITIONS = ("bayes_base", "bayes_size_1.5", "bayes_size_2", "bayes_size_spl")


def exponential_prediction(cells: Sequence[float], ms: Sequence[float]) -> float:
    """The time at the largest cube of an exponential in the cells through the two smallest:
    ``ms_0 * (ms_1 / ms_0) ** ((c_n - c_0) / (c_1 - c_0))``."""
    order = np.argsort(np.asarray(cells, float))
    c = np.asarray(cells, float)[order]
    t = np.asarray(ms, float)[order]
    return float(t[0] * (t[1] / t[0]) ** ((c[-1] - c[0]) / (c[1] - c[0])))


def rule_bayes_growth(s: dict[str, Stats]) -> Verdict:
    names = list(GROWTH_CONDITIONS)
    cells = [_cells(s[n]) for n in names]
    ms = [s[n].median_ms for n in names]
    k = growth_exponent(cells, ms)
    predicted = exponential_prediction(cells, ms)
    startup = [float(np.median(s[n].startup_s)) if len(s[n].startup_s) else float("nan") for n in names]
    verdict = HOLDS if ms[-1] >= predicted else PARTLY if k >= 0.8 else FAILS
    measured = (
        "; ".join(
            f"{c / 1e6:.2f} M cells: {t:.1f} ms/image, start-up {u:.1f} s"
            for c, t, u in zip(cells, ms, startup, strict=True)
        )
        + f"; ms ∝ cells^{k:.2f}; {cells[0] / 1e6:.1f} M to {cells[-1] / 1e6:.1f} M cells "
        f"(x{cells[-1] / cells[0]:.1f}): x{ms[-1] / ms[0]:.1f} in time, where an exponential through the two "
        f"smallest cubes would give x{predicted / ms[0]:.3g}"
    )
    return Verdict(
        measured,
        verdict,
        "holds if the largest cube's time reaches the exponential through the two smallest; partly if "
        "0.8 <= k in ms ∝ cells^k (it grows with the cells, i.e. the area, as a power, not exponentially)",
    )


def rule_mcl_noise(s: dict[str, Stats]) -> Verdict:
    m = s["mcl_noise10"]
    within = (m.final_pos <= MCL_POS_CLAIM) & (m.final_dcos <= MCL_COS_CLAIM)
    frac = float(np.mean(within))
    medians_ok = m.median_final_pos <= MCL_POS_CLAIM and float(np.median(m.final_dcos)) <= MCL_COS_CLAIM
    verdict = HOLDS if frac >= 0.8 else PARTLY if medians_ok else FAILS
    measured = (
        f"{int(within.sum())}/{m.runs} runs end within 10 cm and 0.12 in cos θ; final error median "
        f"{cm_text(m.median_final_pos)} (p90 {cm_text(float(np.percentile(m.final_pos, 90)))}), final |Δcos θ| median "
        f"{float(np.median(m.final_dcos)):.3f}"
    )
    return Verdict(
        measured, verdict, ">= 80% of runs end within 10 cm and 0.12 in cos θ; partly if the medians are"
    )


def rule_mcl_more_noise(s: dict[str, Stats]) -> Verdict:
    lo, hi = s["mcl_noise10"], s["mcl_noise30"]
    further = hi.median_final_pos > lo.median_final_pos
    likely = (lo.metric("likely", final=True), hi.metric("likely", final=True))
    fewer = likely[1] < likely[0]
    verdict = HOLDS if further and fewer else PARTLY if further or fewer else FAILS
    measured = (
        f"final error median {cm_text(lo.median_final_pos)} at 10% vs {cm_text(hi.median_final_pos)} at 30%; "
        f"likely samples at the end {likely[0]:.0f} vs {likely[1]:.0f}"
    )
    return Verdict(
        measured, verdict, "30% ends further and with fewer likely samples than 10%; partly if one"
    )


def _tracked(s: Stats) -> float:
    """The share of the images, over all runs, inside the tolerance after first within (0 for a run never within)."""
    values = np.where(np.isfinite(s.inside_after), s.inside_after, 0.0)
    return float(np.mean(values)) if len(values) else float("nan")


def rule_mcl_vs_bayes_noise(s: dict[str, Stats]) -> Verdict:
    b, m = s["h2h_noise30/bayes_paper"], s["h2h_noise30/mcl_paper"]
    tb, tm = _tracked(b), _tracked(m)
    verdict = HOLDS if tm < tb and m.ever_within <= b.ever_within else PARTLY if tm < tb else FAILS
    measured = (
        f"the same bags, 30% motion + image noise, paper presets: Bayes within at some image in "
        f"{b.ever_within:.0%} of runs, tracked {tb:.2f}, final {cm_text(b.median_final_pos)}; MCL "
        f"{m.ever_within:.0%}, tracked {tm:.2f}, final {cm_text(m.median_final_pos)}"
    )
    return Verdict(
        measured,
        verdict,
        "on the same bags MCL tracks less (mean inside after, 0 for a run never within) and gets within no more "
        "often than Bayes; partly if it only tracks less",
    )


def _sweep(s: dict[str, Stats], kind: str, values: Sequence[float]) -> list[Stats]:
    return [s[sweep_name(kind, v)] for v in values]


def rule_random_movement(s: dict[str, Stats]) -> Verdict:
    runs = _sweep(s, "rm", RANDOM_MOVEMENTS)
    errors = [r.median_final_pos for r in runs]
    best = RANDOM_MOVEMENTS[int(np.argmin(errors))]
    at15 = errors[RANDOM_MOVEMENTS.index(0.15)]
    verdict = HOLDS if best == 0.15 else PARTLY if at15 <= 1.2 * min(errors) else FAILS
    measured = "; ".join(
        f"{v:.0%}: {cm_text(e)}, {r.localized}/{r.runs}"
        for v, e, r in zip(RANDOM_MOVEMENTS, errors, runs, strict=True)
    )
    return Verdict(
        f"final error median, localized: {measured}",
        verdict,
        "15% has the lowest median final error; partly if within 1.2x of the lowest",
    )


def _minimum_rule(
    s: dict[str, Stats], kind: str, values: Sequence[float], target: float, unit: str
) -> Verdict:
    runs = _sweep(s, kind, values)
    rates = [r.success for r in runs]
    minimum = minimum_sufficient(values, rates)
    verdict = _threshold_verdict(minimum, target, _neighbours(values, target))
    measured = "; ".join(f"{v:g}: {r.localized}/{r.runs}" for v, r in zip(values, runs, strict=True))
    return Verdict(
        f"localized: {measured}; smallest {unit} reaching 80% of the best rate: {minimum:g}",
        verdict,
        f"that smallest {unit} is {target:g}; partly if it is the next value below or above",
    )


def rule_samples(s: dict[str, Stats]) -> Verdict:
    return _minimum_rule(s, "samples", SAMPLE_COUNTS, 500, "N")


def rule_beacons(s: dict[str, Stats]) -> Verdict:
    return _minimum_rule(s, "beacons", BEACON_COUNTS, 12, "beacon count")


def rule_sensor_model(s: dict[str, Stats]) -> Verdict:
    runs = _sweep(s, "scale", SENSOR_SCALES)
    rates = [r.success for r in runs]
    at = rates[SENSOR_SCALES.index(256.0)]
    others = [r for v, r in zip(SENSOR_SCALES, rates, strict=True) if v != 256.0]
    verdict = HOLDS if all(at >= r + 0.2 for r in others) else PARTLY if at >= max(rates) - 0.1 else FAILS
    measured = "; ".join(f"{v:g}: {r.localized}/{r.runs}" for v, r in zip(SENSOR_SCALES, runs, strict=True))
    return Verdict(
        f"localized, by the scale of exp(-d^2/scale): {measured}",
        verdict,
        "256 localizes >= 20 points more often than every other scale; partly if within 10 points of the best",
    )


def rule_large_ratio(s: dict[str, Stats]) -> Verdict:
    small, large = s["mcl_noise10"], s["mcl_large"]
    sizes = (build_map("robocup"), build_map("large"))
    diag = [math.hypot(f.width, f.height) for f in sizes]
    ratios = (small.median_final_pos / diag[0], large.median_final_pos / diag[1])
    bigger = large.median_final_pos > small.median_final_pos
    constant = ratios[0] > 0 and 2 / 3 <= ratios[1] / ratios[0] <= 1.5
    verdict = HOLDS if bigger and constant else PARTLY if bigger or constant else FAILS
    measured = (
        f"final error median {cm_text(small.median_final_pos)} robocup, {cm_text(large.median_final_pos)} large; "
        f"error / diagonal {ratios[0]:.4f} vs {ratios[1]:.4f}; localized {small.localized}/{small.runs} vs "
        f"{large.localized}/{large.runs}"
    )
    return Verdict(
        measured,
        verdict,
        "larger absolute error on large and ratio large/robocup of error/diagonal in "
        "[2/3, 1.5]; partly if one",
    )


def rule_mcl_faster(s: dict[str, Stats]) -> Verdict:
    b, m = s["h2h_noise10/bayes_paper"], s["h2h_noise10/mcl_paper"]
    ratio = b.median_ms / m.median_ms
    verdict = HOLDS if ratio >= 2 else PARTLY if ratio > 1 else FAILS
    measured = (
        f"{b.median_ms:.1f} ms per Bayes image, {m.median_ms:.2f} ms per MCL image (N = "
        f"{m.method.params.n_samples if m.method else '?'}): {ratio:.1f}x; paper ~12 s vs 4 s (3x) on a "
        "Pentium-III 1.1 GHz"
    )
    return Verdict(measured, verdict, "a Bayes image costs >= 2x an MCL one; partly if > 1x")


def rule_mcl_scales(s: dict[str, Stats]) -> Verdict:
    names = ["mcl_noise10", "mcl_size_1.5", "mcl_large"]
    ms = [s[n].median_ms for n in names]
    ratio = ms[2] / ms[0]
    measured = "; ".join(f"{f}: {t:.2f} ms/image" for f, t in zip(("1x", "1.5x", "2x"), ms, strict=True))
    return Verdict(
        f"{measured}; 2x / 1x = {ratio:.2f}",
        HOLDS if ratio < 1.5 else FAILS,
        "time per image on the 2x field < 1.5x that on robocup",
    )


#: The goals of the best configurations (issue 13) on the head-to-head bags: at 30% motion noise
#: (P_offset 0.2, P_mutation 0.001) as good as the near-optimal filter; tracking at 10%; recovery.
GOAL_FIRST_WITHIN = 4
GOAL_INSIDE_AFTER = 0.90
GOAL_RMSE_AFTER = 0.062
GOAL_NEES = (0.6, 2.5)
GOAL_INSIDE_AFTER_10 = 0.97
GOAL_RECOVERY = 6
#: "No worse than before" on the 6-beacon and large maps allows this much less inside after (one
#: image in a hundred): the medians over 20 seeds move by that much between seed sets.
GOAL_INSIDE_SLACK = 0.01


def _check(text: str, ok: bool) -> str:
    return f"{text} {'✓' if ok else '✗'}"


def _goal_verdict(checks: Sequence[tuple[str, bool]], rule: str) -> Verdict:
    """HOLDS when every check holds, PARTLY when most do, else FAILS; the measured text marks each."""
    passed = sum(ok for _, ok in checks)
    verdict = HOLDS if passed == len(checks) else PARTLY if 2 * passed > len(checks) else FAILS
    return Verdict("; ".join(_check(t, ok) for t, ok in checks), verdict, rule)


def _bound_text(s: dict[str, Stats], condition: str) -> str:
    """The near-optimal filter's and the oracle's figures on the same bags, where they ran."""
    parts = []
    optimal, oracle = s.get(f"{condition}/optimal"), s.get(f"{condition}/oracle")
    if optimal is not None:
        parts.append(
            f"near-optimal: first within {images_text(optimal.median_first_within)}, inside after "
            f"{optimal.nanmedian('inside_after'):.3f}, RMSE after {100 * optimal.nanmedian('rmse_after'):.1f} cm, "
            f"NEES {optimal.nanmedian('nees'):.2f}"
        )
    if oracle is not None:
        parts.append(f"oracle: inside after {oracle.nanmedian('inside_after'):.3f}")
    return f" (same bags: {'; '.join(parts)})" if parts else ""


def _tracking_verdict(
    r: Stats, first_max: float, inside_min: float, rmse_max: float, where: str = ""
) -> Verdict:
    """The tracking goals on one method's runs: median first within, inside after and RMSE after against
    their limits, the median NEES in GOAL_NEES, every run within at some image; partly if most."""
    first, inside, rmse, nees, ever = _camera_figures(r)
    checks = [
        (f"first within {images_text(first)}", first <= first_max),
        (f"inside after {inside:.3f}", inside >= inside_min),
        (f"RMSE after {100 * rmse:.1f} cm", rmse <= rmse_max),
        (f"NEES {nees:.2f}", GOAL_NEES[0] <= nees <= GOAL_NEES[1]),
        (f"within at some image {ever}/{r.runs}", ever == r.runs),
    ]
    return _goal_verdict(
        checks,
        f"{where}median first within <= {first_max:g}, inside after >= {inside_min:g}, RMSE after <= "
        f"{100 * rmse_max:.1f} cm, NEES in [{GOAL_NEES[0]}, {GOAL_NEES[1]}], every run within at some image; "
        "partly if most",
    )


def _hardest_goal(method: str, condition: str = "h2h_noise30") -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        verdict = _tracking_verdict(
            s[f"{condition}/{method}"], GOAL_FIRST_WITHIN, GOAL_INSIDE_AFTER, GOAL_RMSE_AFTER
        )
        return dataclasses.replace(verdict, measured=verdict.measured + _bound_text(s, condition))

    return rule


def _tracking_goal(method: str, condition: str = "h2h_noise10") -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        inside = s[f"{condition}/{method}"].nanmedian("inside_after")
        verdict = _goal_verdict(
            [(f"inside after {inside:.3f}", inside >= GOAL_INSIDE_AFTER_10)],
            f"median inside after >= {GOAL_INSIDE_AFTER_10}",
        )
        return dataclasses.replace(verdict, measured=verdict.measured + _bound_text(s, condition))

    return rule


def _recovery_goal(method: str, condition: str = "h2h_kidnap") -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[f"{condition}/{method}"]
        recovery = median(r.recovery)
        recovered = int(np.isfinite(r.recovery).sum())
        verdict = _goal_verdict(
            [
                (
                    f"recovery {images_text(recovery)} images ({recovered}/{r.runs} runs)",
                    recovery <= GOAL_RECOVERY,
                )
            ],
            f"median recovery (first within again after the kidnap) <= {GOAL_RECOVERY} images",
        )
        optimal = s.get(f"{condition}/optimal")
        bound = f" (near-optimal: {images_text(median(optimal.recovery))})" if optimal is not None else ""
        return dataclasses.replace(verdict, measured=verdict.measured + bound)

    return rule


def _paired_text(paired: Paired, above: str, below: str) -> str:
    """``"paired: later on 9, sooner on 6 of 20 bags, sign test p 0.61"`` (``p < 0.01`` below that)."""
    total = paired.greater + paired.less + paired.ties
    p = "p < 0.01" if paired.p < 0.01 else f"p {paired.p:.2f}"
    return f"paired: {above} on {paired.greater}, {below} on {paired.less} of {total} bags, sign test {p}"


def _no_worse_goal(
    method: str, before: str, conditions: Sequence[str] = ("h2h_few", "h2h_large")
) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        checks = []
        for condition in conditions:
            now, then = s[f"{condition}/{method}"], s[f"{condition}/{before}"]
            first = (now.median_first_within, then.median_first_within)
            inside = (now.nanmedian("inside_after"), then.nanmedian("inside_after"))
            where = condition.removeprefix("h2h_")
            later = paired_signs(now.first_within, then.first_within, now.seeds, then.seeds)
            lower = paired_signs(then.inside_after, now.inside_after, then.seeds, now.seeds)
            optimal = s.get(f"{condition}/optimal")  # the yardstick on the same bags, where it ran
            first_bound = f"near-optimal {images_text(optimal.median_first_within)}; " if optimal else ""
            inside_bound = f"near-optimal {optimal.nanmedian('inside_after'):.3f}; " if optimal else ""
            checks.append(
                (
                    f"{where}: first within {images_text(first[0])} (before {images_text(first[1])}; "
                    f"{first_bound}{_paired_text(later, 'later', 'sooner')})",
                    first[0] <= first[1],
                )
            )
            checks.append(
                (
                    f"{where}: inside after {inside[0]:.3f} (before {inside[1]:.3f}; "
                    f"{inside_bound}{_paired_text(lower, 'lower', 'higher')})",
                    inside[0] >= inside[1] - GOAL_INSIDE_SLACK,
                )
            )
        return _goal_verdict(
            checks,
            f"on each map median first within no later and median inside after at most {GOAL_INSIDE_SLACK} lower "
            f"than {before} on the same bags; partly if most (the run-by-run counts and their sign test are "
            "for reading the medians, not part of the rule)",
        )

    return rule


#: The larger fields of issue 31 at 30 % motion noise (P_offset 0.2, P_mutation 0.001): each best
#: form within GOAL_BOUND_INSIDE of the near-optimal filter's inside after, and its first within at
#: most GOAL_BOUND_FIRST images after the near-optimal filter's, on the same bags.
BOUND_CONDITIONS = ("h2h_large30", "h2h_spl30", "h2h_few30")
GOAL_BOUND_INSIDE = 0.05
GOAL_BOUND_FIRST = 2
#: Every map at 10 % and at 30 % motion noise: the median 2-D NEES in GOAL_NEES.
NEES_CONDITIONS = (
    "h2h_noise10",
    "h2h_noise30",
    "h2h_few",
    "h2h_few30",
    "h2h_large",
    "h2h_large30",
    "h2h_spl10",
    "h2h_spl30",
)


def _bound_goal(
    method: str, conditions: Sequence[str] = BOUND_CONDITIONS
) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        checks = []
        for condition in conditions:
            now, optimal = s[f"{condition}/{method}"], s[f"{condition}/optimal"]
            first = (now.median_first_within, optimal.median_first_within)
            inside = (now.nanmedian("inside_after"), optimal.nanmedian("inside_after"))
            where = condition.removeprefix("h2h_")
            checks.append(
                (
                    f"{where}: first within {images_text(first[0])} (near-optimal {images_text(first[1])})",
                    first[0] <= first[1] + GOAL_BOUND_FIRST,
                )
            )
            checks.append(
                (
                    f"{where}: inside after {inside[0]:.3f} (near-optimal {inside[1]:.3f})",
                    inside[0] >= inside[1] - GOAL_BOUND_INSIDE,
                )
            )
        verdict = _goal_verdict(
            checks,
            f"on each map median first within at most {GOAL_BOUND_FIRST} images after the near-optimal filter's "
            f"and median inside after at most {GOAL_BOUND_INSIDE} below it, on the same bags; partly if most",
        )
        bounds = "; ".join(
            f"{c.removeprefix('h2h_')}, seeds {seeds_text(s[f'{c}/optimal'].seeds)}{_bound_text(s, c)}"
            for c in conditions
        )
        return dataclasses.replace(verdict, measured=f"{verdict.measured}. {bounds}")

    return rule


def _nees_goal(
    method: str, conditions: Sequence[str] = NEES_CONDITIONS
) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        checks = []
        for condition in conditions:
            nees = s[f"{condition}/{method}"].nanmedian("nees")
            optimal = s.get(f"{condition}/optimal")
            bound = f" (near-optimal {optimal.nanmedian('nees'):.2f})" if optimal is not None else ""
            where = condition.removeprefix("h2h_")
            checks.append((f"{where}: {nees:.2f}{bound}", GOAL_NEES[0] <= nees <= GOAL_NEES[1]))
        return _goal_verdict(
            checks,
            f"median 2-D NEES in [{GOAL_NEES[0]}, {GOAL_NEES[1]}] on every map at 10% and 30% motion noise; "
            "partly if on most",
        )

    return rule


#: Issue 30's goals from camera images. The detector on the MuJoCo bags of each lighting condition,
#: against the true bearings: median |bearing error|, recall of the beacons in view (at least 6
#: pixels tall), false beacons per 100 images.
GOAL_DETECTOR_ERROR_DEG = 0.25
GOAL_DETECTOR_RECALL = 0.97
GOAL_DETECTOR_FALSE_PER_100 = 1.0
#: Both best presets on the detector's rows of the MuJoCo walks (and GOAL_NEES, every run within).
GOAL_CAMERA_FIRST_WITHIN = 5
GOAL_CAMERA_INSIDE_AFTER = 0.90
GOAL_CAMERA_RMSE_AFTER = 0.06
#: The camera conditions: the detector's rows (the localizers and the detector at the default
#: light), the ideal rows of the same bags' true poses, and the detector's other lighting conditions.
CAMERA = "camera_detector"
CAMERA_IDEAL = "camera_ideal"
#: The localizers on them: the best presets (the defaults), and the camera presets: the best ones with
#: the odometry calibration of the MuJoCo robot, whose wheels drift about 1 % (config/*_camera.yaml:
#: the grid's noise margin 1, MCL's low noise level 0.01), as nav2_amcl's alpha1-4 are set per robot.
CAMERA_METHODS = ("bayes_best", "mcl_best", "bayes_camera", "mcl_camera")
#: The detector's claims by lighting condition (the names of vizloc_sim.experiments.camera.LIGHTING):
#: (claim key, the results it reads: a condition of the detector alone, or the detector of CAMERA, words).
DETECTOR_CONDITIONS = {
    "default": ("detector_default", f"{CAMERA}/detector", "the default light"),
    "light x0.5": ("detector_dark", "camera_dark", "light x0.5"),
    "light x1.5": ("detector_bright", "camera_bright", "light x1.5"),
    "warm tint": ("detector_warm", "camera_warm", "a warm tint"),
    "orange balls": ("detector_balls", "camera_balls", "three orange balls on the floor"),
}


def detector_goal(key: str) -> Callable[[dict[str, Stats]], Verdict]:
    """The rule of the detector's goals on the detector results ``key``."""

    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[key]
        score = r.detection
        if score is None:
            return Verdict("—", NOT_RUN, f"{key} holds no detector scores")
        checks = [
            (
                f"median |bearing error| {score.median_error_deg:.3f}°",
                score.median_error_deg <= GOAL_DETECTOR_ERROR_DEG,
            ),
            (
                f"recall {score.recall:.4f} ({score.found} of {score.in_view} beacons in view)",
                score.recall >= GOAL_DETECTOR_RECALL,
            ),
            (
                f"{score.false_per_100:.2f} false beacons per 100 images ({score.false} in {score.images})",
                score.false_per_100 <= GOAL_DETECTOR_FALSE_PER_100,
            ),
        ]
        verdict = _goal_verdict(
            checks,
            f"median |bearing error| <= {GOAL_DETECTOR_ERROR_DEG}°, recall >= {GOAL_DETECTOR_RECALL} of the "
            f"beacons in view and >= 6 px tall, <= {GOAL_DETECTOR_FALSE_PER_100:g} false beacon per 100 images; "
            "partly if most",
        )
        seeds = f"seeds {seeds_text(r.seeds)}"
        extra = f"; p95 |bearing error| {score.p95_error_deg:.3f}°; {seeds}"
        return dataclasses.replace(verdict, measured=verdict.measured + extra)

    return rule


def seeds_text(seeds: np.ndarray | Sequence[int]) -> str:
    """``0-19`` for a run of consecutive seeds, else the list."""
    values = [int(v) for v in seeds]
    if values and values == list(range(values[0], values[0] + len(values))):
        return f"{values[0]}-{values[-1]}" if len(values) > 1 else str(values[0])
    return ", ".join(map(str, values))


def _camera_figures(r: Stats) -> tuple[float, float, float, float, int]:
    """Median first within, inside after, RMSE after and NEES over the runs, and the runs ever within."""
    return (
        r.median_first_within,
        r.nanmedian("inside_after"),
        r.nanmedian("rmse_after"),
        r.nanmedian("nees"),
        int(np.isfinite(r.first_within).sum()),
    )


def _camera_goal(method: str) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[f"{CAMERA}/{method}"]
        verdict = _tracking_verdict(
            r,
            GOAL_CAMERA_FIRST_WITHIN,
            GOAL_CAMERA_INSIDE_AFTER,
            GOAL_CAMERA_RMSE_AFTER,
            "on the detector's rows: ",
        )
        ideal = s[f"{CAMERA_IDEAL}/{method}"]
        i_first, i_inside, i_rmse, i_nees, i_ever = _camera_figures(ideal)
        beside = (
            f" (the ideal rows of the true poses, same bags: first within {images_text(i_first)}, inside after "
            f"{i_inside:.3f}, RMSE after {100 * i_rmse:.1f} cm, NEES {i_nees:.2f}, within {i_ever}/{ideal.runs}); "
            f"seeds {seeds_text(r.seeds)}"
        )
        return dataclasses.replace(verdict, measured=verdict.measured + beside)

    return rule


def _kidnap_rule(name: str) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[name]
        recovered = float(np.mean(np.isfinite(r.recovery))) if len(r.recovery) else 0.0
        verdict = HOLDS if recovered >= 0.8 else PARTLY if recovered >= 0.5 else FAILS
        measured = (
            f"after the kidnap (image {r.start + 1}): recovered (first within again) in "
            f"{int(np.isfinite(r.recovery).sum())}/{r.runs} runs, median {images_text(median(r.recovery))} images; "
            f"stays within from: {r.localized}/{r.runs} runs; final error median {cm_text(r.median_final_pos)}"
        )
        return Verdict(
            measured, verdict, ">= 80% of runs within the tolerance again after the kidnap; partly if >= 50%"
        )

    return rule


_BAYES = "Bayes (Sec. 4)"
_MCL = "Monte Carlo (Sec. 4)"
_BOTH = "Both methods (Sec. 4-5)"
_BEYOND = "Beyond the paper"
_CAMERA = "From camera images (MuJoCo world, beacon detector; issue 30)"

CLAIMS: tuple[Claim, ...] = (
    Claim(
        "bayes_iterations",
        _BAYES,
        "Bayes locates the robot in 2-4 iterations (no noise)",
        "2-4 iterations",
        ("bayes_ideal",),
        rule_bayes_iterations,
    ),
    Claim(
        "bayes_iterations_noisy",
        _BAYES,
        "Bayes locates the robot in 2-4 iterations (10% motion noise)",
        "2-4 iterations",
        ("bayes_base",),
        _iteration_rule("bayes_base", 2, 4),
    ),
    Claim(
        "bayes_combined",
        _BAYES,
        "Combined noise (30% motion, P_offset 0.2, P_mutation 0.001): small errors",
        "< 2.5 cm in x, y and < 5° in orientation",
        ("bayes_combined",),
        rule_bayes_combined,
    ),
    Claim(
        "symmetric_iterations",
        _BAYES,
        "Bottom-up symmetric colours: same number of iterations",
        "same iterations",
        ("bayes_ideal", "bayes_symmetric"),
        rule_symmetric_iterations,
    ),
    Claim(
        "symmetric_likelihood",
        _BAYES,
        "Symmetric colours: smaller likelihood differences among cells",
        "smaller differences",
        ("bayes_ideal", "bayes_symmetric"),
        rule_symmetric_likelihood,
    ),
    Claim(
        "more_beacons",
        _BAYES,
        "The more beacons, the shorter it takes to locate the robot",
        "more -> faster",
        ("bayes_beacons_6", "bayes_ideal", "bayes_beacons_24"),
        rule_more_beacons,
    ),
    Claim(
        "fewer_beacons",
        _BAYES,
        "Bayes degrades gracefully with fewer beacons",
        "graceful",
        ("bayes_beacons_6", "bayes_ideal"),
        rule_fewer_beacons,
    ),
    Claim(
        "bayes_growth",
        _BAYES,
        "Bayes time per iteration grows exponentially with the environment size",
        "24-48 s for 2-4 iterations (P-III 1.1 GHz); 'grows exponentially' (Sec. 5)",
        GROWTH_CONDITIONS,
        rule_bayes_growth,
    ),
    Claim(
        "mcl_iterations",
        _MCL,
        "MCL needs 13-16 iterations to locate the robot (no noise)",
        "13-16 iterations",
        ("mcl_ideal",),
        rule_mcl_iterations,
    ),
    Claim(
        "mcl_iterations_noisy",
        _MCL,
        "MCL needs 13-16 iterations to locate the robot (10% motion noise)",
        "13-16 iterations",
        ("mcl_base",),
        _iteration_rule("mcl_base", 13, 16),
    ),
    Claim(
        "mcl_noise",
        _MCL,
        "10% motion noise, P_offset 0.2, P_mutation 0.001: MCL still localizes",
        "<= 10 cm, 0.12 in cos θ",
        ("mcl_noise10",),
        rule_mcl_noise,
    ),
    Claim(
        "mcl_more_noise",
        _MCL,
        "Bigger noise: the estimate ends further away and fewer samples are likely",
        "qualitative",
        ("mcl_noise10", "mcl_noise30"),
        rule_mcl_more_noise,
    ),
    Claim(
        "random_movement",
        _MCL,
        "The best random movement is 15%",
        "15%",
        tuple(sweep_name("rm", v) for v in RANDOM_MOVEMENTS),
        rule_random_movement,
    ),
    Claim(
        "samples_minimum",
        _MCL,
        "Under 500 samples MCL does not get good position guesses",
        "minimum 500",
        tuple(sweep_name("samples", v) for v in SAMPLE_COUNTS),
        rule_samples,
    ),
    Claim(
        "beacons_minimum",
        _MCL,
        "Under 12 beacons MCL does not get good position guesses",
        "minimum 12",
        tuple(sweep_name("beacons", v) for v in BEACON_COUNTS),
        rule_beacons,
    ),
    Claim(
        "sensor_model",
        _MCL,
        "The sensor model e^{-d²/256}; sharper or softer ones didn't work",
        "only 256 works",
        tuple(sweep_name("scale", v) for v in SENSOR_SCALES),
        rule_sensor_model,
    ),
    Claim(
        "large_ratio",
        _MCL,
        "Large map (5.80 x 4.80): bigger error, same error / map size ratio",
        "ratio constant",
        ("mcl_noise10", "mcl_large"),
        rule_large_ratio,
    ),
    Claim(
        "mcl_vs_bayes_noise",
        _BOTH,
        "MCL is more sensitive to actuation and sensor errors than Bayes",
        "Bayes copes with 30%, MCL with 10%",
        ("h2h_noise30/bayes_paper", "h2h_noise30/mcl_paper"),
        rule_mcl_vs_bayes_noise,
    ),
    Claim(
        "mcl_faster",
        _BOTH,
        "MCL iterations are much faster than Bayes ones",
        "4 s vs 24-48 s / 2-4 iterations",
        ("h2h_noise10/bayes_paper", "h2h_noise10/mcl_paper"),
        rule_mcl_faster,
    ),
    Claim(
        "mcl_scales",
        _BOTH,
        "MCL scales to bigger environments (time does not grow with the map)",
        "Sec. 5",
        ("mcl_noise10", "mcl_size_1.5", "mcl_large"),
        rule_mcl_scales,
    ),
    Claim(
        "bayes_best_hardest",
        _BEYOND,
        "Bayes (best, the default) on the hardest condition (30% motion, P_offset 0.2, P_mutation 0.001): "
        "as good as the near-optimal filter",
        "— (goal)",
        ("h2h_noise30/bayes_best",),
        _hardest_goal("bayes_best"),
    ),
    Claim(
        "bayes_best_tracking",
        _BEYOND,
        "Bayes (best) tracks at 10% motion noise + image noise",
        "— (goal)",
        ("h2h_noise10/bayes_best",),
        _tracking_goal("bayes_best"),
    ),
    Claim(
        "bayes_best_recovery",
        _BEYOND,
        "Bayes (best) recovers from a kidnap",
        "— (goal)",
        ("h2h_kidnap/bayes_best",),
        _recovery_goal("bayes_best"),
    ),
    Claim(
        "bayes_best_maps",
        _BEYOND,
        "Bayes (best) on the 6-beacon and the large map: no worse than the robust preset (the best before)",
        "— (goal)",
        ("h2h_few/bayes_best", "h2h_few/bayes_robust", "h2h_large/bayes_best", "h2h_large/bayes_robust"),
        _no_worse_goal("bayes_best", "bayes_robust"),
    ),
    Claim(
        "mcl_best_hardest",
        _BEYOND,
        "MCL (best, the default) on the hardest condition (30% motion, P_offset 0.2, P_mutation 0.001): "
        "as good as the near-optimal filter",
        "— (goal)",
        ("h2h_noise30/mcl_best",),
        _hardest_goal("mcl_best"),
    ),
    Claim(
        "mcl_best_tracking",
        _BEYOND,
        "MCL (best) tracks at 10% motion noise + image noise",
        "— (goal)",
        ("h2h_noise10/mcl_best",),
        _tracking_goal("mcl_best"),
    ),
    Claim(
        "mcl_best_recovery",
        _BEYOND,
        "MCL (best) recovers from a kidnap",
        "— (goal)",
        ("h2h_kidnap/mcl_best",),
        _recovery_goal("mcl_best"),
    ),
    Claim(
        "mcl_best_maps",
        _BEYOND,
        "MCL (best) on the 6-beacon and the large map: no worse than the robust preset (the best before)",
        "— (goal)",
        ("h2h_few/mcl_best", "h2h_few/mcl_robust", "h2h_large/mcl_best", "h2h_large/mcl_robust"),
        _no_worse_goal("mcl_best", "mcl_robust"),
    ),
    Claim(
        "bayes_best_bound",
        _BEYOND,
        "Bayes (best) near the bound on the larger fields (large map, SPL field, 6 beacons; 30% motion noise)",
        "— (goal)",
        tuple(f"{c}/{m}" for c in BOUND_CONDITIONS for m in ("bayes_best", "optimal")),
        _bound_goal("bayes_best"),
    ),
    Claim(
        "mcl_best_bound",
        _BEYOND,
        "MCL (best) near the bound on the larger fields (large map, SPL field, 6 beacons; 30% motion noise)",
        "— (goal)",
        tuple(f"{c}/{m}" for c in BOUND_CONDITIONS for m in ("mcl_best", "optimal")),
        _bound_goal("mcl_best"),
    ),
    Claim(
        "bayes_best_nees",
        _BEYOND,
        "Bayes (best) publishes an honest covariance on every map at 10% and 30% motion noise",
        "— (goal)",
        tuple(f"{c}/bayes_best" for c in NEES_CONDITIONS),
        _nees_goal("bayes_best"),
    ),
    Claim(
        "mcl_best_nees",
        _BEYOND,
        "MCL (best) publishes an honest covariance on every map at 10% and 30% motion noise",
        "— (goal)",
        tuple(f"{c}/mcl_best" for c in NEES_CONDITIONS),
        _nees_goal("mcl_best"),
    ),
    Claim(
        "mcl_kidnap",
        _BEYOND,
        "Kidnap recovery, MCL paper preset (no injection)",
        "—",
        ("mcl_kidnap",),
        _kidnap_rule("mcl_kidnap"),
    ),
    Claim(
        "bayes_kidnap",
        _BEYOND,
        "Kidnap recovery, Bayes paper settings",
        "—",
        ("bayes_kidnap",),
        _kidnap_rule("bayes_kidnap"),
    ),
)


CLAIMS += tuple(
    Claim(
        claim_key,
        _CAMERA,
        f"The beacon detector on rendered MuJoCo images, {words}: bearings, recall, false beacons",
        "— (goal)",
        (key,),
        detector_goal(key),
    )
    for claim_key, key, words in DETECTOR_CONDITIONS.values()
) + tuple(
    Claim(
        f"camera_{method}",
        _CAMERA,
        f"{'Bayes' if method.startswith('bayes') else 'MCL'} "
        f"({'best' if method.endswith('best') else 'camera preset: the robot odometry calibration'}) localizes "
        "from the detector's rows of 50-image MuJoCo walks (the physics' own motion noise)",
        "— (goal)",
        (f"{CAMERA}/{method}", f"{CAMERA_IDEAL}/{method}"),
        _camera_goal(method),
    )
    for method in CAMERA_METHODS
)


def evaluate_claims(
    stats: dict[str, Stats], claims: Sequence[Claim] = CLAIMS, not_run: dict[str, str] | None = None
) -> list[tuple[Claim, Verdict]]:
    """Each claim's verdict; ``not run`` naming the missing conditions when some were not run, with
    the reason ``not_run`` gives for a condition (by name) that could not run here."""
    reasons = not_run or {}
    out = []
    for claim in claims:
        missing = [c for c in claim.conditions if c not in stats]
        if missing:
            why = [reasons[c.split("/")[0]] for c in missing if c.split("/")[0] in reasons]
            text = f"not run here: {why[0]}" if why else "condition(s) not run: " + ", ".join(missing)
            out.append((claim, Verdict("—", NOT_RUN, text)))
        else:
            out.append((claim, claim.rule(stats)))
    return out
