"""``make paper``: every claim of the paper's section 4, re-measured over many seeds.

``python -m vizloc_sim.paper --out DIR [--seeds N] [--workers W] [--only CONDITION ...]``
writes ``DIR/report.md`` (the table ``claim | paper's figure | measured | verdict``, the
per-condition numbers, the figures), ``DIR/*.png`` and ``DIR/results.json``.

How it works
------------
A *condition* (:class:`Condition`, the table built by :func:`conditions_by_name`) is one method (``bayes``
or ``mcl``) with one parameter set, on one map, scenario and noise level. Each condition is
run over ``--seeds`` seeds (default 20): seed ``s`` drives the simulator
(:func:`vizloc_sim.simulator.simulate`, so every condition on the same map and noise sees
the same trajectories and images) and, for MCL, the filter's generator
(``numpy.random.default_rng([s, 1])``). The core runs over the simulated steps with
:func:`vizloc_msgs_py.offline.localize`; :func:`vizloc_sim.evaluation.summarize` gives the
iterations to localize (the estimate stays within 10 cm and 10 degrees until the end; for
a kidnap the count starts at the kidnap step) and the errors.

A *claim* (:class:`Claim`, the table :data:`CLAIMS`) names the conditions it needs and an
explicit verdict rule, a small function of their statistics (:class:`Stats`) returning
the measured text and one of ``holds``, ``partly``, ``does not hold`` (or ``not run`` when a
condition it needs was not run). The rules are stated in words in the report, next to the
verdict.

Everything except the timings is deterministic: the same seeds give the same numbers, for
any number of workers. Bayes cubes (the costly start-up) are built once per worker and
condition and reused for all its seeds (``reset()`` between runs).

Maps: the shipped ones by name, and derived ones (:func:`build_map`):
``robocup:beacons=N`` (a subset of the 12 border beacons, evenly spread, or extra beacons
at the midpoints between neighbours) and ``robocup:scale=F`` (the field and its beacons
scaled; ``scale=2`` is ``large``).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import itertools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import Arc, Beacon, FieldMap, Segment, load_map
from vizloc_msgs_py.noise import ImageNoise

__all__ = [
    "CLAIMS",
    "FAILS",
    "HOLDS",
    "NOT_RUN",
    "PARTLY",
    "Claim",
    "Condition",
    "RunResult",
    "Stats",
    "Verdict",
    "build_map",
    "conditions_by_name",
    "evaluate_claims",
    "growth_exponent",
    "main",
    "minimum_sufficient",
    "range_verdict",
    "run_conditions",
    "run_one",
]

HOLDS = "holds"
PARTLY = "partly"
FAILS = "does not hold"
NOT_RUN = "not run"

#: Images per run: the Bayes and MCL walks, and the kidnap runs (kidnapped half-way).
BAYES_STEPS = 30
MCL_STEPS = 50
KIDNAP_STEPS = 60

#: The timing-only Bayes conditions (larger fields): seeds and images.
TIMING_SEEDS = 4
TIMING_STEPS = 15

#: The paper's "combined noise" (images) and the motion noise levels.
COMBINED_IMAGE = {"p_offset": 0.2, "p_mutation": 0.001}

#: A run's final pose counts as "within" the paper's MCL accuracy at these (Sec. 4).
MCL_POS_CLAIM = 0.10
MCL_COS_CLAIM = 0.12


# -- maps ---------------------------------------------------------------------------------


def _scale_line(line: Segment | Arc, f: float) -> Segment | Arc:
    if isinstance(line, Arc):
        return Arc((line.centre[0] * f, line.centre[1] * f), line.radius * f, line.start, line.end)
    return Segment((line.start[0] * f, line.start[1] * f), (line.end[0] * f, line.end[1] * f))


@functools.lru_cache(maxsize=32)
def build_map(spec: str) -> FieldMap:
    """A shipped map by name, or a derived one: ``NAME:beacons=N`` or ``NAME:scale=F``.

    ``beacons=N`` below the map's count keeps ``N`` beacons evenly spread over the file's
    order (the border, going round); above it (at most twice the count) adds beacons at
    the midpoints between consecutive beacons (evenly chosen gaps), each taking the colour
    of the beacon half-way round the border from it. ``scale=F`` multiplies the extent,
    the lines and the beacon positions by ``F``.
    """
    name, _, option = spec.partition(":")
    base = load_map(name)
    if not option:
        return base
    key, _, text = option.partition("=")
    try:
        value = float(text)
    except ValueError:
        raise VizlocError(f"map {spec}: expected beacons=N or scale=F") from None
    if key == "scale" and value > 0:
        return replace(
            base,
            name=spec,
            width=base.width * value,
            height=base.height * value,
            lines=tuple(_scale_line(line, value) for line in base.lines),
            beacons=tuple(replace(b, x=b.x * value, y=b.y * value) for b in base.beacons),
        )
    count, total = round(value), len(base.beacons)
    if key != "beacons" or count != value or not 1 <= count <= 2 * total:
        raise VizlocError(f"map {spec}: expected beacons=N with 1 <= N <= {2 * total}, or scale=F > 0")
    if count <= total:
        keep = np.round(np.linspace(0, total, count, endpoint=False)).astype(int)
        return replace(base, name=spec, beacons=tuple(base.beacons[i] for i in keep))
    gaps = np.round(np.linspace(0, total, count - total, endpoint=False)).astype(int)
    beacons = list(base.beacons)
    next_id = max(b.id for b in base.beacons) + 1
    extra: dict[int, Beacon] = {}
    for n, i in enumerate(gaps):
        a, b = base.beacons[i], base.beacons[(i + 1) % total]
        colour = base.beacons[(i + total // 2) % total].colour
        extra[int(i)] = Beacon(next_id + n, (a.x + b.x) / 2, (a.y + b.y) / 2, colour)
    ordered: list[Beacon] = []
    for i, beacon in enumerate(beacons):
        ordered.append(beacon)
        if i in extra:
            ordered.append(extra[i])
    return replace(base, name=spec, beacons=tuple(ordered))


# -- conditions ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Condition:
    """One method, one parameter set, one map, scenario and noise; run over many seeds.

    params : ``vizloc_bayes.grid.BayesParams`` or ``vizloc_mcl.condensation.McParams``
    max_seeds : run at most this many seeds (the timing-only conditions), None = all
    noise_floors : keep the simulator's absolute motion-noise floors (False: exact motion)
    """

    name: str
    method: str
    label: str
    params: Any
    map_spec: str = "robocup"
    scenario: str = "random_walk"
    steps: int = MCL_STEPS
    motion_noise: float = 0.10
    p_offset: float = 0.0
    p_mutation: float = 0.0
    max_seeds: int | None = None
    noise_floors: bool = True

    def sim_params(self, camera: Camera) -> Any:
        from vizloc_sim.simulator import SimParams

        floors = {} if self.noise_floors else {"noise_floor_trans": 0.0, "noise_floor_rot": 0.0}
        return SimParams(
            **floors,
            motion_noise_trans=self.motion_noise,
            motion_noise_rot=self.motion_noise,
            camera=camera,
            image_noise=ImageNoise(p_offset=self.p_offset, p_mutation=self.p_mutation),
        )

    def describe(self) -> str:
        """Map, scenario and noise in words."""
        noise = (
            f"{self.motion_noise:.0%} motion" if self.noise_floors or self.motion_noise else "no motion noise"
        )
        if self.p_offset or self.p_mutation:
            noise += f", P_offset {self.p_offset:g}, P_mutation {self.p_mutation:g}"
        return f"{self.map_spec}, {self.scenario} x {self.steps}, {noise}"


def bayes_robust_path() -> Path | None:
    """``config/bayes_robust.yaml`` of the source tree (or the current directory), if it exists."""
    candidates = [Path.cwd() / "config" / "bayes_robust.yaml"]
    candidates += [parent / "config" / "bayes_robust.yaml" for parent in Path(__file__).resolve().parents]
    for path in candidates:
        if path.is_file():
            return path
    return None


def bayes_robust_params() -> tuple[Any, str] | tuple[None, None]:
    """The robust Bayes settings and where they came from, or ``(None, None)``.

    ``config/bayes_robust.yaml`` (``bayes_node: ros__parameters:``, node-only keys ignored)
    when it exists, else the ``robust`` preset of :mod:`vizloc_bayes.grid` when it has one.
    """
    import yaml

    from vizloc_bayes import grid
    from vizloc_msgs_py.params import params_from_dict

    path = bayes_robust_path()
    if path is not None:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        values = (data.get("bayes_node") or {}).get("ros__parameters") or {}
        names = {f.name for f in dataclasses.fields(grid.BayesParams)}
        params = params_from_dict(grid.BayesParams, {k: v for k, v in values.items() if k in names})
        return params, f"config/{path.name}"
    presets = getattr(grid, "PRESETS", {})
    if "robust" in presets:
        return presets[
            "robust"
        ], 'vizloc_bayes.grid.preset("robust") (config/bayes_robust.yaml does not exist yet)'
    return None, None


def _conditions() -> list[Condition]:
    from vizloc_bayes.grid import BayesParams
    from vizloc_mcl.condensation import preset

    bayes, paper, robust = BayesParams(), preset("paper"), preset("robust")
    b = functools.partial(Condition, method="bayes", params=bayes, steps=BAYES_STEPS)
    m = functools.partial(Condition, method="mcl", params=paper, steps=MCL_STEPS)
    hard = {"motion_noise": 0.30, **COMBINED_IMAGE}
    noisy10 = {"motion_noise": 0.10, **COMBINED_IMAGE}
    exact = {"motion_noise": 0.0, "noise_floors": False}
    out = [
        b(name="bayes_ideal", label="Bayes (paper), no noise", **exact),
        b(name="bayes_base", label="Bayes (paper), 10% motion noise"),
        b(name="bayes_combined", label="Bayes (paper), combined noise", **hard),
        b(
            name="bayes_symmetric",
            label="Bayes (paper), symmetric colours, no noise",
            map_spec="robocup_symmetric",
            **exact,
        ),
        b(
            name="bayes_beacons_6",
            label="Bayes (paper), 6 beacons, no noise",
            map_spec="robocup_few",
            **exact,
        ),
        b(
            name="bayes_beacons_24",
            label="Bayes (paper), 24 beacons, no noise",
            map_spec="robocup:beacons=24",
            **exact,
        ),
        b(
            name="bayes_size_1.5",
            label="Bayes (paper), 1.5x field (timing)",
            map_spec="robocup:scale=1.5",
            steps=TIMING_STEPS,
            max_seeds=TIMING_SEEDS,
        ),
        b(
            name="bayes_size_2",
            label="Bayes (paper), large 2x field (timing)",
            map_spec="large",
            steps=TIMING_STEPS,
            max_seeds=TIMING_SEEDS,
        ),
        b(name="bayes_kidnap", label="Bayes (paper), kidnap", scenario="kidnap", steps=KIDNAP_STEPS),
        m(name="mcl_ideal", label="MCL (paper), no noise", **exact),
        m(name="mcl_base", label="MCL (paper), 10% motion noise"),
        m(name="mcl_noise10", label="MCL (paper), 10% motion + image noise", **noisy10),
        m(name="mcl_noise30", label="MCL (paper), combined noise (30%)", **hard),
        m(name="mcl_large", label="MCL (paper), large map, 10% + image noise", map_spec="large", **noisy10),
        m(
            name="mcl_size_1.5",
            label="MCL (paper), 1.5x field, 10% + image noise",
            map_spec="robocup:scale=1.5",
            **noisy10,
        ),
        m(name="mcl_kidnap", label="MCL (paper), kidnap", scenario="kidnap", steps=KIDNAP_STEPS),
        m(name="mcl_robust_combined", label="MCL (robust), combined noise (30%)", params=robust, **hard),
        m(
            name="mcl_robust_kidnap",
            label="MCL (robust), kidnap",
            params=robust,
            scenario="kidnap",
            steps=KIDNAP_STEPS,
        ),
    ]
    for rm in RANDOM_MOVEMENTS:
        if rm != paper.random_movement:
            out.append(
                m(
                    name=f"mcl_rm_{rm:g}",
                    label=f"MCL random movement {rm:.0%}",
                    params=replace(paper, random_movement=rm),
                    **noisy10,
                )
            )
    for n in SAMPLE_COUNTS:
        if n != paper.n_samples:
            out.append(
                m(
                    name=f"mcl_samples_{n}",
                    label=f"MCL {n} samples",
                    params=replace(paper, n_samples=n),
                    **noisy10,
                )
            )
    for count in BEACON_COUNTS:
        if count != 12:
            spec = "robocup_few" if count == 6 else f"robocup:beacons={count}"
            out.append(m(name=f"mcl_beacons_{count}", label=f"MCL {count} beacons", map_spec=spec, **noisy10))
    for scale in SENSOR_SCALES:
        if scale != paper.sensor_scale:
            out.append(
                m(
                    name=f"mcl_scale_{scale:g}",
                    label=f"MCL sensor model exp(-d^2/{scale:g})",
                    params=replace(paper, sensor_scale=scale),
                    **noisy10,
                )
            )
    robust_bayes, _ = bayes_robust_params()
    if robust_bayes is not None:
        out += [
            b(
                name="bayes_robust_combined",
                label="Bayes (robust), combined noise",
                params=robust_bayes,
                **hard,
            ),
            b(
                name="bayes_robust_kidnap",
                label="Bayes (robust), kidnap",
                params=robust_bayes,
                scenario="kidnap",
                steps=KIDNAP_STEPS,
            ),
        ]
    return out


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


@functools.cache
def conditions_by_name() -> dict[str, Condition]:
    """Every condition of the paper run, by name (robust Bayes only when its config exists)."""
    return {c.name: c for c in _conditions()}


# -- one run ------------------------------------------------------------------------------


@dataclass(frozen=True)
class RunResult:
    """One seed of one condition.

    pos_err, head_err, compute_ms : (T,) metres, radians, milliseconds per image
    metrics : name -> (T,) the core's per-step metrics
    start : the index the iterations count from (the kidnap step, else 0)
    first_within : images until the estimate is first within 10 cm and 10 degrees (may leave again)
    final_dcos : ``|cos theta_est - cos theta|`` at the last image
    startup_s : seconds it took to build the core (a reused Bayes cube reports its one build)
    """

    condition: str
    seed: int
    iterations: int | None
    first_within: int | None
    pos_err: np.ndarray
    head_err: np.ndarray
    compute_ms: np.ndarray
    metrics: dict[str, np.ndarray]
    start: int
    final_dcos: float
    startup_s: float


_CORE_CACHE: dict[str, Any] = {}


def _bayes_core(condition: Condition, field_map: FieldMap, camera: Camera) -> tuple[Any, float]:
    """The condition's Bayes cube and its build time; built once per process and reused (reset) for
    every seed of every condition with the same map and parameters (one kept at a time: they are large)."""
    from vizloc_bayes.grid import BayesGrid

    key = repr((condition.map_spec, condition.params, camera))
    cached = _CORE_CACHE.get(key)
    if cached is not None:
        core, elapsed = cached
        core.reset()
        return core, elapsed
    _CORE_CACHE.clear()
    started = time.perf_counter()
    core = BayesGrid(field_map, camera, condition.params)
    elapsed = time.perf_counter() - started
    _CORE_CACHE[key] = (core, elapsed)
    return core, elapsed


def run_one(condition: Condition, seed: int, steps: int | None = None) -> RunResult:
    """Simulate ``condition`` with ``seed`` (``steps`` overrides its step count) and localize."""
    from vizloc_sim.evaluation import first_within, iterations_to_localize, localize_steps, pose_errors
    from vizloc_sim.simulator import simulate

    field_map = build_map(condition.map_spec)
    camera = Camera()
    count = condition.steps if steps is None else steps
    run = simulate(field_map, condition.scenario, condition.sim_params(camera), seed, count)
    if condition.method == "bayes":
        core, startup = _bayes_core(condition, field_map, camera)
    else:
        from vizloc_mcl.condensation import Condensation

        started = time.perf_counter()
        core = Condensation(field_map, camera, condition.params, np.random.default_rng([seed, 1]))
        startup = time.perf_counter() - started
    result = localize_steps(core, run)
    truth = np.array([s.truth for s in run])
    pos_err, head_err = pose_errors(result.poses, truth)
    kidnaps = [s.index for s in run if s.kidnapped]
    start = kidnaps[0] if kidnaps else 0
    keys = sorted({k for m in result.metrics for k in m})
    metrics = {k: np.array([m.get(k, np.nan) for m in result.metrics], dtype=np.float64) for k in keys}
    return RunResult(
        condition=condition.name,
        seed=int(seed),
        iterations=iterations_to_localize(pos_err[start:], head_err[start:]),
        first_within=first_within(pos_err[start:], head_err[start:]),
        pos_err=pos_err,
        head_err=head_err,
        compute_ms=np.asarray(result.compute_ms, dtype=np.float64),
        metrics=metrics,
        start=start,
        final_dcos=abs(math.cos(result.poses[-1, 2]) - math.cos(truth[-1, 2])),
        startup_s=startup,
    )


def _job(args: tuple[Condition, int, int | None]) -> RunResult:
    condition, seed, steps = args
    return run_one(condition, seed, steps)


def _worker_init() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


class Progress:
    """A progress line on stderr: rewritten with ``\\r`` on a terminal, else a line every 5 %."""

    def __init__(self, total: int, stream: Any = None) -> None:
        self.total = max(1, total)
        self.done = 0
        self.stream = sys.stderr if stream is None else stream
        self.started = time.monotonic()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_bucket = -1

    def step(self, what: str = "") -> None:
        self.done += 1
        fraction = self.done / self.total
        elapsed = time.monotonic() - self.started
        eta = elapsed / fraction - elapsed if fraction > 0 else 0.0
        width = 30
        bar = "#" * round(width * fraction) + "." * (width - round(width * fraction))
        text = (
            f"paper: [{bar}] {self.done}/{self.total} runs {fraction:4.0%} "
            f"{elapsed / 60:4.1f} min, ~{eta / 60:.1f} min left {what}"
        )
        if self.tty:
            print(f"\r{text[:120]:<120}", end="" if self.done < self.total else "\n", file=self.stream)
            self.stream.flush()
        else:
            bucket = int(fraction * 20)
            if bucket != self._last_bucket or self.done == self.total:
                self._last_bucket = bucket
                print(text, file=self.stream, flush=True)


def run_conditions(
    names: Sequence[str], seeds: int, workers: int = 2, steps: int | None = None, progress: bool = True
) -> dict[str, list[RunResult]]:
    """Run the named conditions over seeds ``0 .. seeds-1``; results by condition, in seed order.

    Jobs run costliest first (Bayes before MCL) in ``workers`` spawned processes
    (single-threaded numpy); ``workers <= 1`` runs them here.
    """
    table = conditions_by_name()
    jobs: list[tuple[Condition, int, int | None]] = []
    for name in names:
        condition = table[name]
        count = seeds if condition.max_seeds is None else min(seeds, condition.max_seeds)
        jobs += [(condition, seed, steps) for seed in range(count)]  # the parameters travel with the job

    def cost(job: tuple[Condition, int, int | None]) -> float:
        condition = job[0]
        return (50.0 if condition.method == "bayes" else 1.0) * (job[2] or condition.steps)

    order = sorted(range(len(jobs)), key=lambda i: (-cost(jobs[i]), i))
    jobs = [jobs[i] for i in order]
    bar = Progress(len(jobs)) if progress else None
    results: dict[str, list[RunResult]] = {name: [] for name in names}
    if workers <= 1:
        outputs: Iterable[RunResult] = map(_job, jobs)
        for result in outputs:
            results[result.condition].append(result)
            if bar:
                bar.step(result.condition)
    else:
        import multiprocessing

        context = multiprocessing.get_context("spawn")
        with context.Pool(workers, initializer=_worker_init) as pool:
            for result in pool.imap_unordered(_job, jobs, chunksize=1):
                results[result.condition].append(result)
                if bar:
                    bar.step(result.condition)
    for name in names:
        results[name].sort(key=lambda r: r.seed)
    return results


# -- statistics and verdicts -------------------------------------------------------------


def _median(values: np.ndarray) -> float:
    """Median, NaN for no values."""
    return float(np.median(values)) if len(values) else float("nan")


@dataclass
class Stats:
    """What the verdict rules read of one condition: per-run arrays ``(R,)``.

    iterations : iterations to localize, ``inf`` for a run never localized
    first_within : images until first within the tolerances, ``inf`` if never
    final_pos, final_head : metres, radians at the last image
    final_dcos : ``|cos theta_est - cos theta|`` at the last image
    ms : median milliseconds per image of each run
    metric_means : name -> (R,) mean over the run's images of a core metric
    metric_final : name -> (R,) the metric at the last image
    curves : name -> (R, T) per image (``pos_err``, ``head_err`` and the metrics)
    startup_s : (R,) core build time of each run, seconds (a reused Bayes cube repeats its build time)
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

    @classmethod
    def from_runs(cls, runs: Sequence[RunResult]) -> Stats:
        """Collect the runs of one condition."""
        keys = sorted({k for r in runs for k in r.metrics})
        length = min(len(r.pos_err) for r in runs)
        curves = {
            "pos_err": np.array([r.pos_err[:length] for r in runs]),
            "head_err": np.array([r.head_err[:length] for r in runs]),
        }
        for k in keys:
            curves[k] = np.array([r.metrics[k][:length] for r in runs])
        return cls(
            iterations=np.array([np.inf if r.iterations is None else r.iterations for r in runs], float),
            final_pos=np.array([r.pos_err[-1] for r in runs]),
            final_head=np.array([r.head_err[-1] for r in runs]),
            final_dcos=np.array([r.final_dcos for r in runs]),
            ms=np.array([float(np.median(r.compute_ms)) for r in runs]),
            metric_means={k: np.array([float(np.nanmean(r.metrics[k])) for r in runs]) for k in keys},
            metric_final={k: np.array([float(r.metrics[k][-1]) for r in runs]) for k in keys},
            curves=curves,
            startup_s=np.array([r.startup_s for r in runs]),
            start=runs[0].start,
            first_within=np.array(
                [np.inf if r.first_within is None else r.first_within for r in runs], float
            ),
        )

    @property
    def runs(self) -> int:
        return len(self.final_pos)

    @property
    def success(self) -> float:
        """Fraction of runs localized at the end (within 10 cm and 10 degrees from some image on)."""
        return float(np.mean(np.isfinite(self.iterations))) if self.runs else float("nan")

    @property
    def ever_within(self) -> float:
        """Fraction of runs whose estimate was within the tolerances at some image (NaN if unknown)."""
        return float(np.mean(np.isfinite(self.first_within))) if len(self.first_within) else float("nan")

    @property
    def localized(self) -> int:
        return int(np.isfinite(self.iterations).sum())

    @property
    def median_iterations(self) -> float:
        """Median over all runs, a run never localized counting as infinite."""
        return float(np.median(self.iterations))

    def iqr(self) -> tuple[float, float]:
        return _quantile(self.iterations, 25), _quantile(self.iterations, 75)

    @property
    def median_final_pos(self) -> float:
        return _median(self.final_pos)

    @property
    def median_final_head_deg(self) -> float:
        return math.degrees(_median(self.final_head))

    @property
    def median_ms(self) -> float:
        return _median(self.ms)

    def metric(self, name: str, final: bool = False) -> float:
        """Median over runs of a metric's mean over the run (or its last value)."""
        values = (self.metric_final if final else self.metric_means).get(name)
        return float(np.median(values)) if values is not None and len(values) else float("nan")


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


def _quantile(values: np.ndarray, q: float) -> float:
    """Percentile ``q`` of values that may hold ``inf`` (never localized): the nearest rank, no interpolation."""
    return float(np.percentile(np.asarray(values, float), q, method="nearest"))


def _iters(value: float) -> str:
    return "never" if not math.isfinite(value) else f"{value:g}"


def _iter_text(s: Stats) -> str:
    lo, hi = s.iqr()
    return f"median {_iters(s.median_iterations)} (IQR {_iters(lo)}-{_iters(hi)}), {s.localized}/{s.runs} localized"


def _cm(metres: float) -> str:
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


def _iteration_verdict(r: Stats, lo: float, hi: float) -> str:
    verdict = range_verdict(r.iterations, lo, hi)
    if verdict == FAILS and len(r.first_within) and lo <= _median(r.first_within) <= hi:
        return PARTLY
    return verdict


def _iteration_rule(name: str, lo: float, hi: float) -> Callable[[dict[str, Stats]], Verdict]:
    """Iterations to localize of condition ``name`` against the paper's ``[lo, hi]``."""

    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[name]
        first = (
            f"; first within at image {_iters(_median(r.first_within))} (median)"
            if len(r.first_within)
            else ""
        )
        return Verdict(
            _iter_text(r) + first,
            _iteration_verdict(r, lo, hi),
            f"median iterations in [{lo:g}, {hi:g}]; partly if >= 25% of runs are, or the median first-within is",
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
        f"final error median {_cm(b.median_final_pos)} (p90 {_cm(float(np.percentile(b.final_pos, 90)))}), "
        f"heading {b.median_final_head_deg:.1f}°; {_iter_text(b)}"
    )
    return Verdict(measured, verdict, "median final error < 2.5 cm and heading < 5°; partly if one")


def rule_symmetric_iterations(s: dict[str, Stats]) -> Verdict:
    base, sym = s["bayes_ideal"], s["bayes_symmetric"]
    a, b = base.median_iterations, sym.median_iterations
    fa, fb = _median(base.first_within), _median(sym.first_within)
    same = math.isfinite(a) and math.isfinite(b) and abs(a - b) <= 1
    same_first = math.isfinite(fa) and math.isfinite(fb) and abs(fa - fb) <= 1
    verdict = HOLDS if same else PARTLY if same_first else FAILS
    measured = (
        f"robocup: {_iter_text(base)}, first within {_iters(fa)}; symmetric: {_iter_text(sym)}, "
        f"first within {_iters(fb)}"
    )
    return Verdict(
        measured,
        verdict,
        "median iterations differ by at most 1; partly if the median first-within images do",
    )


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
    med = [r.median_iterations for r in runs]
    first = [_median(r.first_within) for r in runs]
    verdict = HOLDS if _decreasing(med) else PARTLY if _decreasing(first) else FAILS
    measured = "; ".join(
        f"{n} beacons: {_iter_text(r)}, first within {_iters(f)}"
        for n, r, f in zip((6, 12, 24), runs, first, strict=True)
    )
    return Verdict(
        measured,
        verdict,
        "median iterations 6 >= 12 >= 24 beacons and 6 > 24; partly if the median first-within images are",
    )


def rule_fewer_beacons(s: dict[str, Stats]) -> Verdict:
    few, base = s["bayes_beacons_6"], s["bayes_ideal"]
    ok = few.success > 0 and few.success >= 0.5 * base.success
    ever = (few.ever_within, base.ever_within)
    verdict = HOLDS if ok else PARTLY if ever[0] > 0 and ever[0] >= 0.5 * ever[1] else FAILS
    measured = (
        f"localized {few.localized}/{few.runs} with 6 beacons vs {base.localized}/{base.runs} with 12 "
        f"(ever within: {ever[0]:.0%} vs {ever[1]:.0%}); final error median {_cm(few.median_final_pos)} vs "
        f"{_cm(base.median_final_pos)}"
    )
    return Verdict(
        measured,
        verdict,
        "6 beacons localize at least half as often as 12 (and > 0); partly if they are ever within that often",
    )


def _cells(condition: str) -> float:
    c = conditions_by_name()[condition]
    f = build_map(c.map_spec)
    res = c.params.resolution
    return (
        math.ceil(round(f.width / res, 6))
        * math.ceil(round(f.height / res, 6))
        * round(360 / c.params.angle_resolution_deg)
    )


def rule_bayes_growth(s: dict[str, Stats]) -> Verdict:
    names = ["bayes_base", "bayes_size_1.5", "bayes_size_2"]
    cells = [_cells(n) for n in names]
    ms = [s[n].median_ms for n in names]
    k = growth_exponent(cells, ms)
    startup = [float(np.median(s[n].startup_s)) if len(s[n].startup_s) else float("nan") for n in names]
    verdict = HOLDS if k > 1.2 else PARTLY if k >= 0.8 else FAILS
    measured = (
        "; ".join(
            f"{c / 1e6:.2f} M cells: {t:.1f} ms/image, start-up {u:.1f} s"
            for c, t, u in zip(cells, ms, startup, strict=True)
        )
        + f"; ms ∝ cells^{k:.2f}"
    )
    return Verdict(
        measured,
        verdict,
        "k > 1.2 in ms ∝ cells^k (faster than the cells); partly if 0.8 <= k <= 1.2 "
        "(grows with the cells, i.e. the area, not exponentially)",
    )


def rule_mcl_noise(s: dict[str, Stats]) -> Verdict:
    m = s["mcl_noise10"]
    within = (m.final_pos <= MCL_POS_CLAIM) & (m.final_dcos <= MCL_COS_CLAIM)
    frac = float(np.mean(within))
    medians_ok = m.median_final_pos <= MCL_POS_CLAIM and float(np.median(m.final_dcos)) <= MCL_COS_CLAIM
    verdict = HOLDS if frac >= 0.8 else PARTLY if medians_ok else FAILS
    measured = (
        f"{int(within.sum())}/{m.runs} runs end within 10 cm and 0.12 in cos θ; final error median "
        f"{_cm(m.median_final_pos)} (p90 {_cm(float(np.percentile(m.final_pos, 90)))}), final |Δcos θ| median "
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
        f"final error median {_cm(lo.median_final_pos)} at 10% vs {_cm(hi.median_final_pos)} at 30%; "
        f"likely samples at the end {likely[0]:.0f} vs {likely[1]:.0f}"
    )
    return Verdict(
        measured, verdict, "30% ends further and with fewer likely samples than 10%; partly if one"
    )


def rule_mcl_vs_bayes_noise(s: dict[str, Stats]) -> Verdict:
    b, m = s["bayes_combined"], s["mcl_noise30"]
    verdict = HOLDS if m.success < b.success else FAILS
    measured = (
        f"combined noise, paper settings: Bayes localized {b.localized}/{b.runs} "
        f"(final {_cm(b.median_final_pos)}), MCL {m.localized}/{m.runs} (final {_cm(m.median_final_pos)})"
    )
    return Verdict(measured, verdict, "MCL localizes fewer runs than Bayes under the same combined noise")


def _sweep(s: dict[str, Stats], kind: str, values: Sequence[float]) -> list[Stats]:
    return [s[sweep_name(kind, v)] for v in values]


def rule_random_movement(s: dict[str, Stats]) -> Verdict:
    runs = _sweep(s, "rm", RANDOM_MOVEMENTS)
    errors = [r.median_final_pos for r in runs]
    best = RANDOM_MOVEMENTS[int(np.argmin(errors))]
    at15 = errors[RANDOM_MOVEMENTS.index(0.15)]
    verdict = HOLDS if best == 0.15 else PARTLY if at15 <= 1.2 * min(errors) else FAILS
    measured = "; ".join(
        f"{v:.0%}: {_cm(e)}, {r.localized}/{r.runs}"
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
        f"final error median {_cm(small.median_final_pos)} robocup, {_cm(large.median_final_pos)} large; "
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
    b, m = s["bayes_base"], s["mcl_base"]
    ratio = b.median_ms / m.median_ms
    verdict = HOLDS if ratio >= 2 else PARTLY if ratio > 1 else FAILS
    measured = (
        f"{b.median_ms:.1f} ms per Bayes image, {m.median_ms:.2f} ms per MCL image (N = "
        f"{conditions_by_name()['mcl_base'].params.n_samples}): {ratio:.1f}x; paper ~12 s vs 4 s (3x) on a "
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


def _goal_rule(name: str) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[name]
        ok = r.median_final_pos <= 0.05 and r.median_iterations <= 8
        verdict = HOLDS if ok else PARTLY if r.success >= 0.8 else FAILS
        measured = f"final error median {_cm(r.median_final_pos)}, heading {r.median_final_head_deg:.1f}°; {_iter_text(r)}"
        return Verdict(
            measured,
            verdict,
            "median final error <= 5 cm and median iterations <= 8; partly if >= 80% localized",
        )

    return rule


def _kidnap_rule(name: str) -> Callable[[dict[str, Stats]], Verdict]:
    def rule(s: dict[str, Stats]) -> Verdict:
        r = s[name]
        verdict = HOLDS if r.success >= 0.8 else PARTLY if r.success >= 0.5 else FAILS
        measured = f"after the kidnap (image {r.start + 1}): {_iter_text(r)}, final error median {_cm(r.median_final_pos)}"
        return Verdict(measured, verdict, ">= 80% of runs localized again by the end; partly if >= 50%")

    return rule


_BAYES = "Bayes (Sec. 4)"
_MCL = "Monte Carlo (Sec. 4)"
_BOTH = "Both methods (Sec. 4-5)"
_BEYOND = "Beyond the paper"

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
        ("bayes_base", "bayes_size_1.5", "bayes_size_2"),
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
        ("bayes_combined", "mcl_noise30"),
        rule_mcl_vs_bayes_noise,
    ),
    Claim(
        "mcl_faster",
        _BOTH,
        "MCL iterations are much faster than Bayes ones",
        "4 s vs 24-48 s / 2-4 iterations",
        ("bayes_base", "mcl_base"),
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
        "mcl_robust",
        _BEYOND,
        "Robust MCL preset on the hardest condition (30% motion, P_offset 0.2, P_mutation 0.001)",
        "— (project goal: <= 5 cm, <= 8 iterations)",
        ("mcl_robust_combined",),
        _goal_rule("mcl_robust_combined"),
    ),
    Claim(
        "bayes_robust",
        _BEYOND,
        "Robust Bayes settings (config/bayes_robust.yaml) on the hardest condition",
        "— (project goal: <= 5 cm, <= 8 iterations)",
        ("bayes_robust_combined",),
        _goal_rule("bayes_robust_combined"),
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
        "mcl_robust_kidnap",
        _BEYOND,
        "Kidnap recovery, MCL robust preset (augmented-MCL injection)",
        "—",
        ("mcl_robust_kidnap",),
        _kidnap_rule("mcl_robust_kidnap"),
    ),
    Claim(
        "bayes_kidnap",
        _BEYOND,
        "Kidnap recovery, Bayes paper settings",
        "—",
        ("bayes_kidnap",),
        _kidnap_rule("bayes_kidnap"),
    ),
    Claim(
        "bayes_robust_kidnap",
        _BEYOND,
        "Kidnap recovery, Bayes robust settings",
        "—",
        ("bayes_robust_kidnap",),
        _kidnap_rule("bayes_robust_kidnap"),
    ),
)


def evaluate_claims(stats: dict[str, Stats], claims: Sequence[Claim] = CLAIMS) -> list[tuple[Claim, Verdict]]:
    """Each claim's verdict; ``not run`` naming the missing conditions when some were not run."""
    out = []
    for claim in claims:
        missing = [c for c in claim.conditions if c not in stats]
        if missing:
            reason = "condition(s) not run: " + ", ".join(missing)
            if any(c.startswith("bayes_robust") for c in missing) and bayes_robust_params()[0] is None:
                reason = "no robust Bayes settings: config/bayes_robust.yaml does not exist yet"
            out.append((claim, Verdict("—", NOT_RUN, reason)))
        else:
            out.append((claim, claim.rule(stats)))
    return out


# -- report -------------------------------------------------------------------------------


def _median_curve(values: np.ndarray) -> np.ndarray:
    return np.median(values, axis=0)


def _figures(out: Path, stats: dict[str, Stats]) -> list[tuple[str, str]]:
    """Write the PNG figures of the conditions present; ``[(file, caption)]``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from vizloc_sim.report import save as save_figure

    table = conditions_by_name()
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
            axes[0].plot(it, np.maximum(100 * _median_curve(curves["pos_err"]), 0.1), label=table[n].label)
            axes[1].plot(
                it, np.maximum(np.degrees(_median_curve(curves["head_err"])), 0.1), label=table[n].label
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
            "bayes_robust_combined",
        ],
        "bayes_errors.png",
        "Bayes: median error against iteration per condition (dashed: 10 cm / 10°).",
    )
    error_plot(
        ["mcl_ideal", "mcl_base", "mcl_noise10", "mcl_noise30", "mcl_large", "mcl_robust_combined"],
        "mcl_errors.png",
        "MCL: median error against iteration per condition (dashed: 10 cm / 10°).",
    )
    error_plot(
        ["bayes_kidnap", "bayes_robust_kidnap", "mcl_kidnap", "mcl_robust_kidnap"],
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
                ax.plot(it, _median_curve(c[key]), style, color="k", label=build_map(table[n].map_spec).name)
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
                label=build_map(table[n].map_spec).name,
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
        for n, count in zip(beacon_names, (6, 12, 24), strict=True):
            for values, dx, colour in ((stats[n].iterations, -0.8, "C0"), (stats[n].first_within, 0.8, "C2")):
                shown = np.where(np.isfinite(values), values, steps + 1)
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
                    build_map(table[n].map_spec).width * build_map(table[n].map_spec).height for n in names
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
    """One line per robust preset used: the parameters that differ from the paper's."""
    from vizloc_bayes.grid import BayesParams
    from vizloc_mcl.condensation import preset

    table = conditions_by_name()
    shown: dict[str, Any] = {}
    for name in stats:
        c = table[name]
        if "robust" in name:
            shown.setdefault(f"{c.method} robust", c.params)
    out = []
    for label, params in shown.items():
        paper_params = BayesParams() if label.startswith("bayes") else preset("paper")
        diff = [
            f"{f.name}={getattr(params, f.name)!r}"
            for f in dataclasses.fields(params)
            if getattr(params, f.name) != getattr(paper_params, f.name)
        ]
        out.append(f"- {label}: {', '.join(diff) or 'same as paper'}")
    return out or ["- (no robust condition run)"]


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
    table = conditions_by_name()
    rows = [
        "| condition | method, settings | map, scenario, noise | runs | localized | iterations median (IQR) "
        "| first within (median) | final error median / p90 | final heading median | ms / image |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in stats.items():
        c = table[name]
        lo, hi = s.iqr()
        rows.append(
            f"| `{name}` | {c.label} | {c.describe()} | {s.runs} | {s.localized} | "
            f"{_iters(s.median_iterations)} ({_iters(lo)}-{_iters(hi)}) | {_iters(_median(s.first_within))} | "
            f"{_cm(s.median_final_pos)} / "
            f"{_cm(float(np.percentile(s.final_pos, 90)))} | {s.median_final_head_deg:.1f}° | {s.median_ms:.2f} |"
        )
    return rows


def write_report(
    out: Path,
    stats: dict[str, Stats],
    verdicts: list[tuple[Claim, Verdict]],
    command: str,
    info: dict[str, Any],
) -> Path:
    """``out/report.md`` + figures + ``out/results.json``; returns the report's path."""
    out.mkdir(parents=True, exist_ok=True)
    for old in out.glob("*.png"):
        old.unlink()
    figures = _figures(out, stats)
    counts = {v: sum(1 for _, x in verdicts if x.verdict == v) for v in (HOLDS, PARTLY, FAILS, NOT_RUN)}
    lines = [
        "# The paper's claims, re-measured",
        "",
        "Crespo, Cañas, Matellán: *Comparing Bayesian and Montecarlo localization for a robot with local vision*,",
        "section 4 (and the conclusions' timing claims), regenerated by",
        "",
        f"    {command}",
        "",
        f"{info['runs']} simulated runs, {info['seeds']} seeds per condition (timing-only conditions: at most {TIMING_SEEDS}), "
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
    lines += ["", "## Conditions", "", *_condition_rows(stats), ""]
    lines += [
        "Settings: *paper* = `BayesParams()` (5 cm x 5 cm x 1° cells, p = e^{-d²}, clamps 1e-6 / 0.999999) and "
        '`vizloc_mcl.condensation.preset("paper")` (1000 samples, e^{-d²/256} clamped to [0.30, 0.95], 15% '
        'random movement, multinomial resampling); *robust* = `preset("robust")` and '
        "`config/bayes_robust.yaml`. Scenario `random_walk` from a random start; `kidnap`: the robot is carried "
        "at least 1 m away half-way. Derived maps: `robocup:beacons=N` (a subset of the border beacons, or "
        "extra beacons at midpoints), `robocup:scale=F` (the field scaled).",
        "",
    ]
    lines += [
        "## Settings of the robust presets (differences from the paper's)",
        "",
        *_preset_lines(stats),
        "",
    ]
    robust_source = bayes_robust_params()[1]
    if robust_source is None:
        lines += ["Not run: the robust Bayes conditions (`config/bayes_robust.yaml` does not exist yet).", ""]
    else:
        lines += [f"Robust Bayes settings from {robust_source}.", ""]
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
            name: {
                "runs": s.runs,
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


# -- command line -------------------------------------------------------------------------


def main(argv: list[str] | None = None) -> int:
    """``python -m vizloc_sim.paper``; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.paper",
        description="Re-measure the paper's section 4 claims over many seeds; writes DIR/report.md "
        "(claim | paper's figure | measured | verdict), figures and results.json.",
    )
    parser.add_argument("--out", required=True, help="output directory (created; its PNGs are replaced)")
    parser.add_argument("--seeds", type=int, default=20, help="seeds per condition (default 20)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument(
        "--only", nargs="+", metavar="CONDITION", help="run only these conditions (see --list)"
    )
    parser.add_argument(
        "--steps", type=int, help="override every condition's number of images (for quick runs)"
    )
    parser.add_argument("--list", action="store_true", help="list the conditions and claims, then exit")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    try:
        table = conditions_by_name()
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    if args.list:
        for c in table.values():
            print(f"{c.name:<24} {c.label} [{c.describe()}]")
        for claim in CLAIMS:
            print(f"claim {claim.key:<22} needs {', '.join(claim.conditions)}")
        return 0
    if args.seeds < 1 or args.workers < 0 or (args.steps is not None and args.steps < 2):
        print("error: --seeds must be >= 1, --workers >= 0, --steps >= 2", file=sys.stderr)
        return 2
    names = list(table) if not args.only else list(dict.fromkeys(args.only))
    unknown = [n for n in names if n not in table]
    if unknown:
        print(f"error: unknown condition {unknown[0]!r} (python -m vizloc_sim.paper --list)", file=sys.stderr)
        return 2
    command = "python -m vizloc_sim.paper " + " ".join(argv if argv is not None else sys.argv[1:])
    started = time.monotonic()
    load = os.getloadavg()[0]
    code = code_version()
    try:
        results = run_conditions(names, args.seeds, args.workers, args.steps, progress=not args.quiet)
    except KeyboardInterrupt:
        print("\ninterrupted: no report written", file=sys.stderr)
        return 130
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    stats = {name: Stats.from_runs(results[name]) for name in names}
    verdicts = evaluate_claims(stats)
    info = {
        "seeds": args.seeds,
        "workers": args.workers,
        "steps_override": args.steps,
        "runs": sum(len(r) for r in results.values()),
        "wall_s": time.monotonic() - started,
        "load": load,
        "code": code,
    }
    path = write_report(Path(args.out), stats, verdicts, command, info)
    width = max(len(c.key) for c, _ in verdicts)
    for claim, verdict in verdicts:
        print(f"{claim.key:<{width}}  {verdict.verdict:<13}  {verdict.measured}")
    print(f"report: {path} ({info['wall_s'] / 60:.1f} min)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
