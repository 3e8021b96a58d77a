"""Statistics over the runs of one method on one condition: what the claims and tables read.

:class:`Stats` collects the per-run metrics of :class:`vizloc_sim.evaluation.metrics.RunMetrics`
into arrays ``(R,)`` (one value per seed; ``inf`` for an image count that never happened, so a
median over runs counts such a run as "never"), the per-image curves ``(R, T)`` and the core's
metrics; for a ``detector`` method, the detector's scores (:attr:`Stats.detection`, the runs' counts
added, and :attr:`Stats.detections`, one per run). Quantiles over runs are nearest-rank (no interpolation between "4" and "never"); medians are
numpy's (a run that never got there counts as infinitely many images).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vizloc_sim.experiments.conditions import Condition, Method
from vizloc_sim.experiments.runner import RunResult

__all__ = ["Paired", "Stats", "collect", "median", "paired_signs", "quantile"]


def median(values: np.ndarray | Sequence[float]) -> float:
    """Median (the mean of the middle two for an even count; ``inf`` when one of them is), NaN for none."""
    values = np.asarray(values, float)
    return float(np.median(values)) if len(values) else float("nan")


def quantile(values: np.ndarray | Sequence[float], q: float) -> float:
    """Percentile ``q`` of values that may hold ``inf`` (never): the nearest rank, no interpolation."""
    values = np.asarray(values, float)
    return float(np.percentile(values, q, method="nearest")) if len(values) else float("nan")


@dataclass(frozen=True)
class Paired:
    """Two methods compared run by run on the same seeds: how many runs the first is above the
    second (``greater``), below it (``less``), the ties, and the exact two-sided sign test's ``p``
    (the chance of a split at least this uneven were either side equally likely; 1 with no untied run)."""

    greater: int
    less: int
    ties: int
    p: float


def paired_signs(
    a: np.ndarray | Sequence[float],
    b: np.ndarray | Sequence[float],
    seeds_a: np.ndarray | Sequence[int] | None = None,
    seeds_b: np.ndarray | Sequence[int] | None = None,
) -> Paired:
    """:class:`Paired` of per-run values ``a`` against ``b`` (``(R,)`` each; ``inf`` is a value, so
    two runs that never got there tie; a NaN on either side drops the pair). With ``seeds_a`` and
    ``seeds_b`` (one per run), the runs are paired by seed (the seeds both have); else position by
    position."""
    x, y = np.asarray(a, float), np.asarray(b, float)
    by_seed = (
        seeds_a is not None and seeds_b is not None and len(seeds_a) == len(x) and len(seeds_b) == len(y)
    )
    if by_seed:
        _, ia, ib = np.intersect1d(np.asarray(seeds_a), np.asarray(seeds_b), return_indices=True)
        x, y = x[ia], y[ib]
    elif x.shape != y.shape:
        raise ValueError(f"paired_signs: {x.shape[0]} runs against {y.shape[0]} and no seeds to pair them")
    both = ~(np.isnan(x) | np.isnan(y))
    x, y = x[both], y[both]
    greater, less = int(np.count_nonzero(x > y)), int(np.count_nonzero(x < y))
    n, k = greater + less, min(greater, less)
    p = min(1.0, 2.0 * sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n) if n else 1.0
    return Paired(greater, less, int(x.shape[0]) - n, p)


def _count(value: int | None) -> float:
    return np.inf if value is None else float(value)


@dataclass
class Stats:
    """The runs of one method on one condition, as arrays ``(R,)`` over runs (seeds).

    iterations : stays-within-from images (``inf``: the last image is outside)
    first_within : images until first within (``inf``: never)
    inside_after, rmse_after : tracking after first within (NaN when never within)
    final_pos, final_head : metres, radians at the last image; final_fine : within 2.5 cm and 5 degrees
    final_dcos : ``|cos theta_est - cos theta|`` at the last image
    nees, nees_heading : the run's median 2-D position and heading NEES after first within
    recovery : images until first within after a kidnap (``inf``: never; empty without kidnap)
    ms : median milliseconds per image of each run; startup_s : core build time of each run
    metric_means, metric_final : name -> (R,) mean over the run's images / last value of a core metric
    curves : name -> (R, T) per image (``pos_err``, ``head_err`` and the core's metrics)
    start : the image (0-based) the counts start from (the kidnap, else 0)
    detection : a detector's score over every run's images (a ``vizloc_vision.evaluation.DetectionScore``:
        its counts and their median bearing error, recall and false beacons per 100 images), None for a
        localizer; detections : the score of each run (the localization arrays are then empty)
    """

    iterations: np.ndarray
    final_pos: np.ndarray
    final_head: np.ndarray = field(default_factory=lambda: np.zeros(0))
    final_dcos: np.ndarray = field(default_factory=lambda: np.zeros(0))
    ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    metric_means: dict[str, np.ndarray] = field(default_factory=dict)
    metric_final: dict[str, np.ndarray] = field(default_factory=dict)
    curves: dict[str, np.ndarray] = field(default_factory=dict)
    startup_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    start: int = 0
    first_within: np.ndarray = field(default_factory=lambda: np.zeros(0))
    inside_after: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rmse_after: np.ndarray = field(default_factory=lambda: np.zeros(0))
    final_fine: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    nees: np.ndarray = field(default_factory=lambda: np.zeros(0))
    nees_heading: np.ndarray = field(default_factory=lambda: np.zeros(0))
    recovery: np.ndarray = field(default_factory=lambda: np.zeros(0))
    seeds: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    condition: Condition | None = None
    method: Method | None = None
    detection: Any = None
    detections: tuple[Any, ...] = ()

    @classmethod
    def from_runs(
        cls, runs: Sequence[RunResult], condition: Condition | None = None, method: Method | None = None
    ) -> Stats:
        """Collect the runs of ``method`` on ``condition``."""
        if any(r.detection is not None for r in runs):
            return cls.from_detections(runs, condition, method)
        keys = sorted({k for r in runs for k in r.core_metrics})
        length = min(len(r.pos_err) for r in runs)
        curves = {
            "pos_err": np.array([r.pos_err[:length] for r in runs]),
            "head_err": np.array([r.head_err[:length] for r in runs]),
        }
        for k in keys:
            curves[k] = np.array([r.core_metrics.get(k, np.full(length, np.nan))[:length] for r in runs])
        m = [r.metrics for r in runs if r.metrics is not None]
        if len(m) != len(runs):
            raise ValueError("Stats.from_runs: runs without metrics (a detector's) among a localizer's")
        with np.errstate(all="ignore"):
            means = {
                k: np.array(
                    [float(np.nanmean(r.core_metrics[k])) if k in r.core_metrics else np.nan for r in runs]
                )
                for k in keys
            }
        return cls(
            iterations=np.array([_count(x.stays_within_from) for x in m]),
            final_pos=np.array([x.final_position for x in m]),
            final_head=np.array([x.final_heading for x in m]),
            final_dcos=np.array([r.final_dcos for r in runs]),
            ms=np.array([x.median_ms for x in m]),
            metric_means=means,
            metric_final={
                k: np.array([float(r.core_metrics[k][-1]) if k in r.core_metrics else np.nan for r in runs])
                for k in keys
            },
            curves=curves,
            startup_s=np.array([r.startup_s for r in runs]),
            start=m[0].start,
            first_within=np.array([_count(x.first_within) for x in m]),
            inside_after=np.array([x.inside_after for x in m]),
            rmse_after=np.array([x.rmse_after for x in m]),
            final_fine=np.array([x.final_fine for x in m], dtype=bool),
            nees=np.array([x.nees_median for x in m]),
            nees_heading=np.array([x.nees_heading_median for x in m]),
            recovery=np.array([_count(x.recovery) for x in m if x.start > 0]),
            seeds=np.array([r.seed for r in runs], dtype=np.int64),
            condition=condition,
            method=method,
        )

    @classmethod
    def from_detections(
        cls, runs: Sequence[RunResult], condition: Condition | None = None, method: Method | None = None
    ) -> Stats:
        """Collect the scores of a detector's runs (their counts added with the score's own ``add``)."""
        scores = tuple(r.detection for r in runs)
        if any(s is None for s in scores):
            raise ValueError("Stats.from_detections: a run without a detector's score")
        total = type(scores[0])()
        for score in scores:
            total.add(score)
        empty = np.zeros(0)
        return cls(
            iterations=empty,
            final_pos=empty,
            seeds=np.array([r.seed for r in runs], dtype=np.int64),
            condition=condition,
            method=method,
            detection=total,
            detections=scores,
        )

    @property
    def runs(self) -> int:
        return len(self.detections) if self.detection is not None else len(self.final_pos)

    @property
    def success(self) -> float:
        """Fraction of runs that stay within the tolerances from some image to the end."""
        return float(np.mean(np.isfinite(self.iterations))) if self.runs else float("nan")

    @property
    def ever_within(self) -> float:
        """Fraction of runs whose estimate was within the tolerances at some image (NaN if unknown)."""
        return float(np.mean(np.isfinite(self.first_within))) if len(self.first_within) else float("nan")

    @property
    def localized(self) -> int:
        """Runs that stay within the tolerances from some image to the end."""
        return int(np.isfinite(self.iterations).sum())

    @property
    def median_iterations(self) -> float:
        """Median stays-within-from over all runs (a run that ends outside counts as infinite)."""
        return median(self.iterations)

    @property
    def median_first_within(self) -> float:
        """Median first-within image over all runs (never within counts as infinite)."""
        return median(self.first_within)

    def iqr(self) -> tuple[float, float]:
        return quantile(self.iterations, 25), quantile(self.iterations, 75)

    @property
    def median_final_pos(self) -> float:
        return median(self.final_pos)

    @property
    def median_final_head_deg(self) -> float:
        return math.degrees(median(self.final_head))

    @property
    def median_ms(self) -> float:
        return median(self.ms)

    def metric(self, name: str, final: bool = False) -> float:
        """Median over runs of a core metric's mean over the run (or its last value)."""
        values = (self.metric_final if final else self.metric_means).get(name)
        return float(np.nanmedian(values)) if values is not None and len(values) else float("nan")

    def nanmedian(self, name: str) -> float:
        """Median over the runs where it is defined of ``inside_after``, ``rmse_after``, ``nees`` ..."""
        values = np.asarray(getattr(self, name), float)
        values = values[np.isfinite(values)]
        return float(np.median(values)) if values.size else float("nan")


def collect(conditions: Sequence[Condition], results: dict[str, list[RunResult]]) -> dict[str, Stats]:
    """The :class:`Stats` of every (condition, method) that has results, by key."""
    out = {}
    for condition in conditions:
        for method in condition.methods:
            runs = results.get(condition.key(method))
            if runs:
                out[condition.key(method)] = Stats.from_runs(runs, condition, method)
    return out
