"""The rows of ``make bench``, their report (``reports/bench/latest.md`` and ``.json``) and the baseline check.

A benchmark module (``benchmarks/bench_*.py``) returns :class:`Row` values: a figure's median (and its
99th percentile where it is timed step by step), and, where the run timed a reference on the same
machine state, its ratio to that reference (the straightforward numpy update for the grid, the C++
particle filter for MCL, the core step for the work around it). Ratios, not times, are what
:func:`compare` holds against ``benchmarks/baseline.json``: a slow machine slows the reference too.

The baseline (:func:`baseline_from_runs`) records each ratio over a few runs; a ratio's limit is
:data:`TOLERANCE` times the highest of its recorded runs, so a reference that swings on its own (the C++
step does, for seconds at a time) has its measured swing as slack, and a stable ratio fails once it is
1.5x behind.
"""

from __future__ import annotations

import datetime
import json
import math
import os
import platform
import subprocess
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import asdict, dataclass, field, replace
from importlib import import_module
from pathlib import Path
from typing import Any

import numpy as np

#: How far behind its baseline a ratio may fall before ``make bench`` fails: the limit is this times
#: the highest of the ratio's baseline runs.
TOLERANCE = 1.5

#: What the baseline's limits mean, written into ``baseline.json``.
HOW = (
    "Each ratio's limit is {tolerance} x the highest of its values over the {runs} runs listed under it "
    "(written by python benchmarks/run.py --write-baseline: each run a fresh process, one after the "
    "other, on the machine named here); a reference that swings on its own between runs (the C++ step) "
    "so has its measured spread as slack, and make bench fails naming every ratio above its limit. "
    "Diagnostic rows (the paper and robust MCL presets, MCL's parts, numpy-only and KLD rows, the paper "
    "presets' work around the step) are shown with their ratios but not held to it."
)


@dataclass(frozen=True)
class Goal:
    """An issue's goal on one figure of a row: ``figure`` at most ``at_most``."""

    #: ``median``, ``p99`` or ``ratio``.
    figure: str
    #: The bound, in the row's unit (``ratio``: a plain ratio).
    at_most: float
    #: Where the goal comes from, e.g. ``issue 31``.
    source: str

    def met(self, row: Row) -> bool | None:
        """Whether ``row`` meets the goal (None where the row lacks the figure)."""
        value = {"median": row.median, "p99": row.p99, "ratio": row.ratio}[self.figure]
        return None if value is None else value <= self.at_most


@dataclass(frozen=True)
class Row:
    """One figure of ``make bench``."""

    #: What was measured, unique within a run.
    label: str
    #: The median (a time, a count, a size or a ratio, in ``unit``).
    median: float
    #: ``ms``, ``s``, ``MB``, ``x`` (a ratio) or ``""`` (a count).
    unit: str = "ms"
    #: The 99th percentile, where the row is timed step by step.
    p99: float | None = None
    #: ``median`` against the in-run reference named by ``reference``.
    ratio: float | None = None
    #: The in-run reference of ``ratio``, in a few words.
    reference: str | None = None
    #: The issues' goals on this row's figures.
    goals: tuple[Goal, ...] = ()
    #: A word on how it was measured (the N, the memory measure, ...).
    note: str = ""
    #: Whether ``make bench`` holds the ratio to the baseline (false: a diagnostic row, shown only).
    checked: bool = True


def timed(
    label: str, times_ms: Sequence[float], *, goals: tuple[Goal, ...] = (), note: str = "", p99: bool = True
) -> Row:
    """A row of step times in ms: their median and (``p99``) 99th percentile."""
    times = np.asarray(times_ms, dtype=float)
    if times.size == 0:
        raise ValueError(f"{label}: no times")
    tail = float(np.percentile(times, 99)) if p99 else None
    return Row(label, float(np.median(times)), "ms", tail, goals=goals, note=note)


def paired_ratio(ours_ms: Sequence[float], reference_ms: Sequence[float]) -> float:
    """The median over rounds of ``ours / reference``, each pair timed one right after the other.

    The machine's speed here changes from one second to the next (the C++ step alone takes 0.24 or
    0.38-0.42 ms for seconds at a time at N = 500, on either core), so a ratio of medians taken a minute
    apart measures the machine as much as the code; the pairs see the same machine.
    """
    if len(ours_ms) != len(reference_ms) or not ours_ms:
        raise ValueError("paired_ratio needs as many rounds of each, and at least one")
    return float(np.median(np.asarray(ours_ms) / np.asarray(reference_ms)))


class Pacer:
    """Rounds of a timed loop, each closed by a block of the in-run reference timed right after it.

    A loop calls :meth:`tick` after each timed step (outside its timing); every ``every`` ticks, and at
    :meth:`finish` for a part-round, the pacer times the reference (``reference()``: its median ms over a
    block, timed now). :meth:`ratio` is then the :func:`paired_ratio` of the rounds' medians of a series
    of the loop's times against the reference's: a burst of load that slows one round slows its
    reference block too, or is one round of several.
    """

    def __init__(self, reference: Callable[[], float] | None, every: int) -> None:
        if every < 1:
            raise ValueError(f"Pacer: every must be at least 1, got {every}")
        self._reference = reference
        self._every = every
        self._ticks = 0
        self._rounds: list[tuple[int, int, float]] = []  # (first tick, end tick, reference ms)

    def start(self) -> Pacer:
        """Begin a loop (its ticks count from 0 again)."""
        self._ticks = 0
        self._rounds = []
        return self

    def tick(self) -> None:
        """One timed step done: close the round where it is full."""
        self._ticks += 1
        if self._ticks % self._every == 0:
            self._close()

    def finish(self) -> None:
        """The loop is done: close a part-round."""
        if self._ticks % self._every:
            self._close()

    def _close(self) -> None:
        if self._reference is not None:
            first = self._rounds[-1][1] if self._rounds else 0
            self._rounds.append((first, self._ticks, self._reference()))

    def ratio(self, times: Sequence[float]) -> float | None:
        """The paired ratio of ``times`` (one per tick) to the reference; None without a reference."""
        if not self._rounds:
            return None
        if len(times) != self._ticks:
            raise ValueError(f"Pacer.ratio: {len(times)} times for {self._ticks} ticks")
        ours = [float(np.median(times[first:end])) for first, end, _ in self._rounds]
        return paired_ratio(ours, [ms for _, _, ms in self._rounds])

    def paired(self, row: Row, times: Sequence[float], reference: str) -> Row:
        """``row`` with its ratio to the reference (:meth:`ratio` of ``times``), where there is one."""
        ratio = self.ratio(times)
        return row if ratio is None else replace(row, ratio=ratio, reference=reference)


# ---------------------------------------------------------------------------------------------- machine


def machine() -> dict[str, Any]:
    """The machine and code of a run: CPU model (``/proc/cpuinfo``), cores, Python, git commit, date."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        try:
            done = subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, check=True)
        except (OSError, subprocess.CalledProcessError):
            return ""
        return done.stdout.strip()

    dirty = git("status", "--porcelain", "--untracked-files=no", "--", "src", "benchmarks")
    return {
        "cpu": model,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "commit": git("rev-parse", "HEAD"),
        "modified": bool(dirty),  # src/ or benchmarks/ differ from the commit
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "load_average": list(os.getloadavg()),
    }


# ---------------------------------------------------------------------------------------------- baseline


def baseline_from_runs(runs: Sequence[Sequence[Row]], info: Mapping[str, Any]) -> dict[str, Any]:
    """The baseline of every ratio found in all of ``runs``: its median, its runs and its limit."""
    if not runs:
        raise ValueError("a baseline needs at least one run")
    by_run = [{row.label: row.ratio for row in run if row.ratio is not None and row.checked} for run in runs]
    labels = [label for label in by_run[0] if all(label in ratios for ratios in by_run)]
    ratios = {}
    for label in labels:
        values = [ratios_of_run[label] for ratios_of_run in by_run]
        ratios[label] = {
            "ratio": round(float(np.median(values)), 4),
            "runs": [round(v, 4) for v in values],
            "limit": round(TOLERANCE * max(values), 4),
        }
    return {
        "how": HOW.format(tolerance=TOLERANCE, runs=len(runs)),
        "commit": info.get("commit", ""),
        "date": info.get("date", ""),
        "machine": {key: info.get(key) for key in ("cpu", "cores", "python", "load_average")},
        "ratios": ratios,
    }


def extend_baseline(
    baseline: Mapping[str, Any], runs: Sequence[Sequence[Row]], info: Mapping[str, Any]
) -> dict[str, Any]:
    """``baseline`` with the ratios of ``runs`` added to its recorded runs (more of the spread seen):
    each ratio's median and limit again from all of its runs; a ratio not in every new run is dropped."""
    by_run = [{row.label: row.ratio for row in run if row.ratio is not None and row.checked} for run in runs]
    ratios = {}
    for label, entry in baseline["ratios"].items():
        if not all(label in ratios_of_run for ratios_of_run in by_run):
            continue
        values = [*entry["runs"], *(ratios_of_run[label] for ratios_of_run in by_run)]
        ratios[label] = {
            "ratio": round(float(np.median(values)), 4),
            "runs": [round(v, 4) for v in values],
            "limit": round(TOLERANCE * max(values), 4),
        }
    count = len(next(iter(ratios.values()))["runs"]) if ratios else 0
    return {
        **baseline,
        "how": HOW.format(tolerance=TOLERANCE, runs=count)
        + f" The last {len(runs)} of them added by --write-baseline --extend --from that run's latest.json.",
        "commit": info.get("commit", ""),
        "date": info.get("date", ""),
        "ratios": ratios,
    }


@dataclass(frozen=True)
class Check:
    """A run's ratios against the baseline."""

    #: ``(label, ratio, limit, baseline ratio)`` of every ratio above its limit.
    behind: list[tuple[str, float, float, float]] = field(default_factory=list)
    #: Ratios of the run the baseline does not hold.
    new: list[str] = field(default_factory=list)
    #: Ratios of the baseline the run does not have.
    missing: list[str] = field(default_factory=list)
    #: ``label -> (baseline ratio, limit)`` of every ratio of the run the baseline holds.
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)

    def messages(self) -> list[str]:
        """One line per ratio behind its baseline."""
        return [
            f"{label}: ratio {ratio:.3f} is more than {TOLERANCE}x behind its baseline "
            f"{base:.3f} (limit {limit:.3f})"
            for label, ratio, limit, base in self.behind
        ]


def compare(rows: Iterable[Row], baseline: Mapping[str, Any]) -> Check:
    """Every ratio of ``rows`` against its limit in ``baseline`` (:func:`baseline_from_runs`)."""
    recorded: Mapping[str, Mapping[str, Any]] = baseline.get("ratios", {})
    check = Check()
    seen = set()
    for row in rows:
        if row.ratio is None or not row.checked:
            continue
        seen.add(row.label)
        entry = recorded.get(row.label)
        if entry is None:
            check.new.append(row.label)
            continue
        check.limits[row.label] = (float(entry["ratio"]), float(entry["limit"]))
        if not row.ratio <= entry["limit"]:  # a NaN ratio is behind too
            check.behind.append((row.label, row.ratio, float(entry["limit"]), float(entry["ratio"])))
    check.missing.extend(label for label in recorded if label not in seen)
    return check


def read_baseline(path: Path) -> dict[str, Any] | None:
    """The baseline in ``path``, or None where there is none."""
    if not path.exists():
        return None
    loaded: dict[str, Any] = json.loads(path.read_text())
    return loaded


# ---------------------------------------------------------------------------------------------- report


def rows_to_json(sections: Mapping[str, Sequence[Row]], info: Mapping[str, Any]) -> dict[str, Any]:
    """The run as JSON: the machine and code, and every row by its benchmark module."""
    return {
        "machine": dict(info),
        "benchmarks": {
            name: [
                {
                    k: v
                    for k, v in asdict(row).items()
                    if k in ("label", "median", "unit") or v not in (None, "", ())
                }
                for row in rows
            ]
            for name, rows in sections.items()
        },
    }


def rows_from_json(data: Mapping[str, Any]) -> dict[str, list[Row]]:
    """The sections of :func:`rows_to_json`'s output, as rows again."""
    out: dict[str, list[Row]] = {}
    for name, rows in data["benchmarks"].items():
        out[name] = [
            Row(**{**row, "goals": tuple(Goal(**goal) for goal in row.get("goals", ()))}) for row in rows
        ]
    return out


def _figure(value: float | None, unit: str) -> str:
    if value is None:
        return ""
    if not math.isfinite(value):
        return str(value)
    if unit == "x":
        return f"{value:.3g}x"
    if unit == "":
        return f"{value:,.6g}"
    digits = 3 if abs(value) < 100 else 0
    return f"{value:,.{digits}f} {unit}" if digits == 0 else f"{value:.{digits}g} {unit}"


def _goal_text(goal: Goal, row: Row) -> str:
    unit = "x" if goal.figure == "ratio" else row.unit
    verdict = {True: "met", False: "**missed**", None: "not measured"}[goal.met(row)]
    return f"{goal.figure} <= {_figure(goal.at_most, unit)} ({goal.source}): {verdict}"


def markdown(
    sections: Mapping[str, Sequence[Row]], info: Mapping[str, Any], check: Check | None, took_s: float
) -> str:
    """``reports/bench/latest.md``: the machine, every row, and the ratios behind their baseline."""
    load = ", ".join(f"{v:.2f}" for v in info.get("load_average", []))
    lines = [
        "# make bench: the latest run",
        "",
        f"- machine: {info.get('cpu')}, {info.get('cores')} cores (shared; load average at the start {load}), "
        f"Python {info.get('python')}, one thread",
        f"- code: commit `{info.get('commit', '')[:10]}`{' with local changes' if info.get('modified') else ''}"
        f", run {info.get('date')}, {took_s / 60:.1f} min",
        "- median and p99 over the steps of a row; ratio: the median against the in-run reference named "
        "beside it (same run, same machine state); baseline: that ratio in `benchmarks/baseline.json` "
        "and the limit above which `make bench` fails",
        "",
    ]
    if check is None:
        lines += ["No baseline (`benchmarks/baseline.json`): ratios not checked.", ""]
    elif check.behind:
        lines += [f"**{len(check.behind)} ratio(s) more than {TOLERANCE}x behind the baseline:**", ""]
        lines += [f"- {message}" for message in check.messages()]
        lines.append("")
    else:
        lines += [f"Every ratio within its baseline limit ({TOLERANCE}x the highest baseline run).", ""]
    behind = set() if check is None else {label for label, *_ in check.behind}
    limits = {} if check is None else check.limits
    for name, rows in sections.items():
        lines += [
            f"## {name}",
            "",
            "| row | median | p99 | ratio | against | baseline (limit) | goal | note |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for row in rows:
            ratio = _figure(row.ratio, "x")
            if row.label in behind:
                ratio = f"**{ratio} behind**"
            base = "" if row.checked or row.ratio is None else "not checked"
            if row.label in limits:
                base = f"{limits[row.label][0]:.3g}x ({limits[row.label][1]:.3g}x)"
            goals = "; ".join(_goal_text(goal, row) for goal in row.goals)
            lines.append(
                f"| {row.label} | {_figure(row.median, row.unit)} | {_figure(row.p99, row.unit)} | {ratio} "
                f"| {row.reference or ''} | {base} | {goals} | {row.note} |"
            )
        lines.append("")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- slowing


#: The environment variable that hands ``--slow`` on to the benchmarks' own subprocesses
#: (``target=factor`` entries separated by ``;``).
SLOW_ENV = "VIZLOC_BENCH_SLOW"


@contextmanager
def slowed_as_asked() -> Iterator[None]:
    """Every :func:`slowed` that :data:`SLOW_ENV` names, while inside (a benchmark's subprocess)."""
    with ExitStack() as stack:
        for entry in filter(None, os.environ.get(SLOW_ENV, "").split(";")):
            target, _, factor = entry.rpartition("=")
            stack.enter_context(slowed(target, float(factor)))
        yield


@contextmanager
def slowed(target: str, factor: float) -> Iterator[None]:
    """Run ``target`` (``module:attribute.path``, e.g. ``vizloc_bayes.grid:BayesGrid.step``) ``factor``
    times as long while inside: each call is followed by a busy wait of ``factor - 1`` times its own time.

    For checking the baseline end to end (``run.py --slow``) without touching the cores; a benchmark's
    subprocess started inside applies it too (:func:`slowed_as_asked`, through :data:`SLOW_ENV`).
    """
    import time

    module_name, _, path = target.partition(":")
    if not path or factor < 1.0:
        raise ValueError(f"--slow: expected module:attribute and a factor >= 1, got {target!r} x{factor:g}")
    owner: Any = import_module(module_name)
    *parents, name = path.split(".")
    for parent in parents:
        owner = getattr(owner, parent)
    original = getattr(owner, name)

    def slow(*args: Any, **kwargs: Any) -> Any:
        started = time.perf_counter()
        result = original(*args, **kwargs)
        until = time.perf_counter() + (factor - 1.0) * (time.perf_counter() - started)
        while time.perf_counter() < until:
            pass
        return result

    setattr(owner, name, slow)
    before = os.environ.get(SLOW_ENV)
    os.environ[SLOW_ENV] = ";".join(filter(None, (before, f"{target}={factor:g}")))
    try:
        yield
    finally:
        setattr(owner, name, original)
        if before is None:
            del os.environ[SLOW_ENV]
        else:
            os.environ[SLOW_ENV] = before
