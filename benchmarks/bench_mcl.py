"""Monte Carlo (CONDENSATION) step time: prediction + update + resampling, median ms, one core.

Targets (issue 13): the best preset's step with its estimate (predict, weight, resample, estimate:
the "step+estimate" rows) no slower than a C++ particle filter with a bearing sensor model on this
machine, about 0.24 ms at N = 500, 2.5 ms at N = 5,000 and 27 ms at N = 50,000; the work the node
and ``localize_bag`` do around a step at N = 5,000, ``estimate()`` + ``particles(500)`` +
``metrics()`` (the "estimate+particles+metrics" rows), <= 0.5 ms. Each preset (paper, robust: the
old best, best) and N is timed in two phases: ``spread`` (the step after the first image from a
uniform start, samples all over the field) and ``tracking`` (samples concentrated around the true
pose, as for most of a run); each phase gives the step alone, the step with its estimate, and the
work around the step. The ``paper`` rows also split the step into its parts (prediction, the camera
model ``ideal_pixels``, the eq. 4 ``distances_to_image``, the per-beacon
``log_likelihoods_to_image``, resampling). The image of a timed step is the one taken after its
motion (the samples' own prediction of it), so it fits as a tracking filter's images do.

The ``walk`` rows time every image of :data:`WALKS` 50-image walks at 30 % motion and image noise with a
kidnap half-way (the first image after the reset and the kidnap's images included, where sensor
resetting scores its candidates): the median, p99 and max of the step with its estimate, per preset
at its own N (issue 13: every step of the best preset under about 15 ms at N = 10,000, for the
live soak's p99 image-to-pose <= 25 ms at 10 Hz).
The ``C++ reference`` rows time ``cpp/pf_reference.cpp`` (compiled here with g++ -O2; left out, with a
note, where there is no C++ compiler): a plain particle filter's step in C++ (predict with the best
preset's noise, a per-beacon bearing sensor model without occlusion, systematic resampling, the
weighted mean and covariance; no kidnap test, no main-cluster search) on the same map, image and
motion as the tracking rows. The two are timed in :data:`ROUNDS` rounds of :data:`BLOCK` steps, ours
then the reference's (the C++ program stays running between them; each side runs one step more first,
untimed, after the other's block), and "best / C++ reference" is the
median over the rounds of the two medians' ratio (:func:`paired_ratio`; the issue's goal: <= 1): this
machine's speed changes for seconds at a time, and each pair of blocks sees the same machine. The
"best without the kidnap test" rows are the best preset with ``kidnap_candidates`` 0, in the same
rounds: the work the reference does (its step scores no uniform candidates), so the part of the ratio
the kidnap test's 2,000 candidates take. The
"N=1" row is the best preset's step with one sample: the cost per step that does not shrink with N
(numpy's per-call overhead, the kidnap test's 2,000 candidates), the bound at small N.
Every row at an N carries its ratio to the C++ reference's step at that N, a block of :data:`BLOCK` of
its steps timed right after the row (the C++ program runs through the whole benchmark; the paired rows
their :func:`paired_ratio`): the ratio ``benchmarks/baseline.json`` holds it to. The SPL rows (:func:`spl_rows`, issue 31
item 5: step median <= 5 ms, p99 <= 15 ms) time the best preset on ``config/maps/spl.yaml`` with its
camera (L = 6 m) over the same kidnap walks, at its fixed N = 10,000 and with KLD-adaptive sampling,
each row noting the N it ran at and the fraction of its images inside 10 cm / 10 degrees, its ratio
against the C++ reference on the SPL field at that N.
Where numba is installed the step runs its compiled loops (:mod:`vizloc_msgs_py.jit`; every row above);
the "numpy only" rows time the best preset's tracking step+estimate again with them switched off, in the
same run, and "numpy only / compiled" is the gain. The timings start after :func:`warm_up`.
Run as ``python benchmarks/bench_mcl.py`` or through ``make bench`` (``run()``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import contextlib  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import NamedTuple  # noqa: E402

import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from vizloc_mcl.condensation import Condensation, warm_up  # noqa: E402
from vizloc_mcl.params import BEST, PAPER, ROBUST, McParams  # noqa: E402
from vizloc_msgs_py import jit  # noqa: E402
from vizloc_msgs_py.camera import Camera, ideal_image, ideal_pixels  # noqa: E402
from vizloc_msgs_py.geometry import compose, relative_motion  # noqa: E402
from vizloc_msgs_py.map_model import FieldMap, load_map  # noqa: E402
from vizloc_msgs_py.sensor.beacons import log_likelihoods_to_image  # noqa: E402
from vizloc_msgs_py.sensor.eq4 import distances_to_image  # noqa: E402
from vizloc_sim.evaluation.metrics import inside, pose_errors  # noqa: E402
from vizloc_sim.experiments.conditions import Condition, Method, method_rng  # noqa: E402
from vizloc_sim.maps import build_map  # noqa: E402
from vizloc_sim.simulator import simulate  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchrows import Goal, Pacer, Row, paired_ratio, timed  # noqa: E402

__all__ = ["Reference", "paired_ratio", "run", "walk_times"]

#: Timed steps per row (the default of :func:`run`).
REPEATS = 25
#: Sample counts N (the default of :func:`run`).
SIZES = (500, 5_000, 50_000)
#: Walks (seeds 0, 1, ...) of the ``walk`` rows (the default of :func:`run`).
WALKS = 5
#: Paired rounds of the C++ comparison, and the steps each side times per round (defaults of :func:`run`).
ROUNDS = 15
BLOCK = 5
#: Images per walk of the ``walk`` rows.
WALK_STEPS = 50


def _times_ms(fn: Callable[[], object], repeats: int = REPEATS, pacer: Pacer | None = None) -> list[float]:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        times.append(1000.0 * (time.perf_counter() - started))
        if pacer is not None:
            pacer.tick()
    return times


def _converged(core: Condensation, pose: tuple[float, float, float]) -> None:
    """Concentrate the set around ``pose`` (3 cm, 2 degrees): the tracking phase of a run."""
    core.initialize(np.array(pose), np.diag([0.03**2, 0.03**2, math.radians(2.0) ** 2]))


def _tracking_times(
    core: Condensation,
    truth: tuple[float, float, float],
    increment: NDArray[np.float64],
    image: NDArray[np.uint8],
    count: int,
    untimed: int = 0,
    pacer: Pacer | None = None,
) -> list[float]:
    """The ms of ``count`` tracking steps with their estimate: each from a set concentrated around
    ``truth`` (outside the timing), moved by ``increment``, weighted by ``image``; ``untimed`` more
    steps are run first and left out (the C++ reference leaves out the first step of each block)."""
    times = []
    for _ in range(untimed + count):
        _converged(core, truth)
        started = time.perf_counter()
        core.step(increment, image)
        core.estimate()
        times.append(1000.0 * (time.perf_counter() - started))
        if pacer is not None and len(times) > untimed:
            pacer.tick()
    return times[untimed:]


def _tracking_ms(
    core: Condensation,
    truth: tuple[float, float, float],
    increment: NDArray[np.float64],
    image: NDArray[np.uint8],
    count: int,
    untimed: int = 0,
) -> float:
    """The median of :func:`_tracking_times`."""
    return float(np.median(_tracking_times(core, truth, increment, image, count, untimed)))


class Walks(NamedTuple):
    """Every image of a few simulated walks: the ms of ``step`` + ``estimate``, the sample count after
    the step, and whether the estimate was inside the tolerance (10 cm, 10 degrees); ``(images,)`` each."""

    ms: NDArray[np.float64]
    n_samples: NDArray[np.float64]
    inside: NDArray[np.bool_]


def walk_times(
    params: McParams,
    walks: int,
    steps: int = 50,
    map_spec: str = "robocup",
    camera_scope: float | None = None,
    pacer: Pacer | None = None,
) -> Walks:
    """``step`` + ``estimate`` at every image of ``walks`` simulated walks (seeds 0, 1, ...) of ``steps``
    images on ``map_spec``, 30 % motion and image noise, a kidnap half-way (``pacer`` ticked after each)."""
    condition = Condition(
        "walk",
        "",
        (Method("m", "mcl", params),),
        map_spec=map_spec,
        scenario="kidnap",
        steps=steps,
        motion_noise=0.30,
        p_offset=0.2,
        p_mutation=0.001,
        camera_scope=camera_scope,
    )
    field = build_map(condition.map_spec)
    camera = condition.camera()
    times, counts, estimates, truths = [], [], [], []
    for seed in range(walks):
        run = simulate(field, condition.scenario, condition.sim_params(camera), seed, steps)
        core = Condensation(field, camera, params, method_rng(seed))
        previous = None
        for step in run:
            odom = np.asarray(step.odom)
            increment = np.zeros(3) if previous is None else relative_motion(previous, odom)
            previous = odom
            started = time.perf_counter()
            core.step(increment, step.image)
            estimate = core.estimate()
            times.append(time.perf_counter() - started)
            if pacer is not None:
                pacer.tick()
            counts.append(core.samples.shape[0])
            estimates.append(estimate.pose)
            truths.append(step.truth)
    ok = inside(*pose_errors(np.array(estimates), np.array(truths)))
    return Walks(1000.0 * np.array(times), np.array(counts, dtype=float), ok)


class Reference:
    """The C++ reference filter (``cpp/pf_reference.cpp``: predict, weight, resample, estimate; tracking,
    set around ``truth`` before each step), compiled here with ``g++ -O2`` and kept running, so that its
    timings can be taken a block at a time between the Python ones (:meth:`median_ms`).

    Use as a context manager; :meth:`start` returns None, with a note on stderr, where no C++ compiler
    is found.
    """

    def __init__(self, process: subprocess.Popen[str], tmp: tempfile.TemporaryDirectory[str]) -> None:
        self._process = process
        self._tmp = tmp

    @classmethod
    def start(
        cls,
        field: FieldMap,
        truth: tuple[float, float, float],
        increment: NDArray[np.float64],
        camera: Camera,
    ) -> Reference | None:
        """Compile and start the reference on ``field``, the image after ``increment`` from ``truth``."""
        compiler = shutil.which("g++") or shutil.which("c++")
        if compiler is None:
            print("bench_mcl: no C++ compiler (g++): the C++ reference rows are left out", file=sys.stderr)
            return None
        source = Path(__file__).resolve().parent / "cpp" / "pf_reference.cpp"
        moved = compose(np.array(truth), increment)
        seen = ideal_pixels(field.beacon_xy, moved[None, :], camera)[0]
        sensor = BEST.sensor
        lines = [
            f"{float(field.width)!r} {float(field.height)!r} {float(camera.alpha)!r} {float(camera.L)!r} "
            f"{camera.width} {sensor.sigma!r} {sensor.p_miss!r} {sensor.p_false!r} {len(field.beacon_xy)}",
            *(f"{float(x)!r} {float(y)!r}" for x, y in field.beacon_xy),
            " ".join(str(int(v)) for v in seen),
            " ".join(repr(float(v)) for v in increment),
            f"{BEST.random_movement!r} {BEST.random_movement!r} {BEST.min_sigma_xy!r} "
            f"{BEST.min_sigma_theta!r} {BEST.lateral_ratio!r}",
            " ".join(repr(float(v)) for v in truth),
        ]
        tmp = tempfile.TemporaryDirectory()
        binary = Path(tmp.name) / "pf_reference"
        subprocess.run([compiler, "-O2", "-std=c++17", "-o", str(binary), str(source)], check=True)
        process = subprocess.Popen(
            [str(binary)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
        )
        assert process.stdin is not None
        process.stdin.write("\n".join(lines) + "\n")
        return cls(process, tmp)

    def median_ms(self, n: int, repeats: int) -> float:
        """The median ms of ``repeats`` reference steps at ``n`` samples, timed now."""
        stdin, stdout = self._process.stdin, self._process.stdout
        assert stdin is not None and stdout is not None
        stdin.write(f"{n} {repeats}\n")
        stdin.flush()
        reply = stdout.readline().split()
        if len(reply) != 2 or int(reply[0]) != n:
            raise RuntimeError(f"bench_mcl: the C++ reference answered {reply!r} to {n} {repeats}")
        return float(reply[1])

    def __enter__(self) -> Reference:
        return self

    def __exit__(self, *exc: object) -> None:
        if self._process.stdin is not None:
            self._process.stdin.close()  # end of input: the program writes its checksum and ends
        self._process.wait(timeout=60)
        if self._process.stdout is not None:
            self._process.stdout.close()
        self._tmp.cleanup()


#: The SPL field (``config/maps/spl.yaml``) and its camera scope (metres) for the SPL rows.
SPL = ("spl", 6.0)
#: Issue 31 item 5's goals for MCL on the SPL field: median and p99 ms of a step.
SPL_GOALS = (5.0, 15.0)
#: The in-run reference of the MCL rows' ratios.
REFERENCE = "C++ particle filter, same N"


def spl_rows(
    walks: int,
    steps: int = 50,
    spl: tuple[str, float] = SPL,
    pair: Callable[[Row, int], Row] = lambda row, n: row,
) -> list[Row]:
    """The best preset on the SPL field, fixed N and KLD-adaptive (issue 31 item 5), over ``walks``
    kidnap walks of ``steps`` images: rows of the step+estimate (median, p99, the N in its note), each
    handed to ``pair`` with its median N right after its walks (for its ratio to the C++ reference)."""
    map_spec, scope = spl
    median_goal, p99_goal = SPL_GOALS
    goals = (Goal("median", median_goal, "issue 31"), Goal("p99", p99_goal, "issue 31"))
    rows = []
    fixed = BEST.at_fixed_n(BEST.n_samples)
    for name, params in (("best", BEST), (f"best at a fixed N = {BEST.n_samples:,}", fixed)):
        walked = walk_times(params, walks, steps, map_spec, scope)
        n = int(np.median(walked.n_samples))
        if params.kld:
            counts = f"N median {n:,} ({int(walked.n_samples.min()):,}-{int(walked.n_samples.max()):,}, KLD {params.kld_min:,}-{params.kld_max:,})"
        else:
            counts = f"N = {n:,}"
        note = f"{counts}; camera L = {scope:g} m; {walked.inside.mean():.2f} of the images inside 10 cm / 10 deg"
        label = f"mcl {name} on {map_spec}, {walks} kidnap walks of {steps} images, step+estimate"
        rows.append(
            replace(pair(timed(label, walked.ms.tolist(), goals=goals, note=note), n), checked=params is BEST)
        )  # the fixed N: shown, not held
    return rows


def run(
    sizes: tuple[int, ...] = SIZES,
    repeats: int = REPEATS,
    walks: int = WALKS,
    rounds: int = ROUNDS,
    block: int = BLOCK,
    spl: tuple[str, float] | None = SPL,
) -> list[Row]:
    """The rows, for each N in ``sizes``, over ``repeats`` timings, the ``walk`` rows over ``walks``
    walks (and on the ``spl`` field: its map spec and camera scope, None: none), and the C++ comparison
    over ``rounds`` paired rounds of ``block`` steps each; every row at an N gets its ratio to a block of
    ``block`` C++ reference steps at that N timed right after it (``run(sizes=(200,), repeats=2, walks=1, rounds=3, spl=("spl:scale=0.25", 6.0))``
    is a quick smoke run)."""

    warm_up()
    field = load_map("robocup")
    camera = Camera()
    truth = (1.2, 1.0, 0.3)
    increment = np.array([0.1, 0.0, math.radians(10.0)])
    rows: list[Row] = []
    with contextlib.ExitStack() as stack:
        reference = Reference.start(field, truth, increment, camera)
        if reference is not None:
            stack.enter_context(reference)
        spl_reference = None
        if spl is not None and walks > 0 and reference is not None:
            spl_field = build_map(spl[0])
            spl_truth = (spl_field.width / 2, spl_field.height / 2, 0.3)
            spl_reference = Reference.start(spl_field, spl_truth, increment, Camera(L=spl[1]))
            if spl_reference is not None:
                stack.enter_context(spl_reference)
        _rows(rows, reference, spl_reference, sizes, repeats, walks, rounds, block, spl)
    return rows


def _rows(
    rows: list[Row],
    reference: Reference | None,
    spl_reference: Reference | None,
    sizes: tuple[int, ...],
    repeats: int,
    walks: int,
    rounds: int,
    block: int,
    spl: tuple[str, float] | None,
) -> None:
    """:func:`run`'s rows into ``rows``, each row at an N with its ratio to a block of ``reference``'s
    steps at that N timed right after it (where there is a reference)."""

    def pacer(n: int, every: int = block) -> Pacer:
        """Rounds of ``every`` timed steps, each closed by a block of the reference's at ``n``."""
        measure = None if reference is None else (lambda: reference.median_ms(n, block))
        return Pacer(measure, every).start()

    def part(label: str, fn: Callable[[], object], n: int) -> None:
        paced = pacer(n)
        times = _times_ms(fn, repeats, paced)
        paced.finish()
        rows.append(replace(paced.paired(timed(label, times), times, REFERENCE), checked=False))

    field = load_map("robocup")
    camera = Camera()
    truth = (1.2, 1.0, 0.3)
    image = ideal_image(field, truth, camera)
    increment = np.array([0.1, 0.0, math.radians(10.0)])
    moved = ideal_image(field, tuple(compose(np.array(truth), increment)), camera)  # after the motion

    best_tracking: dict[int, float] = {}
    for name, base in (("paper", PAPER), ("robust", ROBUST), ("best", BEST)):
        for n in sizes:
            for phase in ("spread", "tracking"):
                core = Condensation(field, camera, base.at_fixed_n(n), np.random.default_rng(0))

                step, with_estimate, around = [], [], []
                paced = pacer(n)
                for _ in range(repeats):
                    if phase == "tracking":  # set up outside the timing, before each step
                        _converged(core, truth)
                    else:
                        core.reset()
                        core.step(np.zeros(3), image)  # after one image: still spread, as early on
                    started = time.perf_counter()
                    core.step(increment, moved)
                    stepped = time.perf_counter()
                    core.estimate()
                    estimated = time.perf_counter()
                    core.particles(500)
                    core.metrics()
                    done = time.perf_counter()
                    step.append(1000.0 * (stepped - started))
                    with_estimate.append(1000.0 * (estimated - started))
                    around.append(1000.0 * (done - stepped))
                    paced.tick()
                paced.finish()
                label = f"mcl {name} N={n} {phase}"
                checked = name == "best"  # the other presets' rows: shown, not held to the baseline
                rows.append(
                    replace(paced.paired(timed(f"{label} step", step), step, REFERENCE), checked=checked)
                )
                rows.append(
                    replace(
                        paced.paired(
                            timed(f"{label} step+estimate", with_estimate), with_estimate, REFERENCE
                        ),
                        checked=checked,
                    )
                )
                goals = (
                    (Goal("median", 0.5, "issue 13"),)
                    if (name, n, phase) == ("best", 5_000, "tracking")
                    else ()
                )
                rows.append(timed(f"{label} estimate+particles+metrics", around, goals=goals))
                if name == "best" and phase == "tracking":
                    best_tracking[n] = float(np.median(with_estimate))
            if name == "paper":
                core = Condensation(field, camera, base.at_fixed_n(n), np.random.default_rng(0))
                core.step(np.zeros(3), image)
                samples = core.samples.copy()
                pixels = ideal_pixels(field.beacon_xy, samples, camera)
                beacons = ROBUST.sensor.beacons
                part(f"mcl paper, part: predict N={n}", lambda c=core: c.predict(increment), n)
                part(
                    f"mcl paper, part: ideal_pixels N={n}",
                    lambda s=samples: ideal_pixels(field.beacon_xy, s, camera),
                    n,
                )
                part(
                    f"mcl paper, part: distances_to_image N={n}",
                    lambda p=pixels: distances_to_image(p, field.beacon_colour_ids, image),
                    n,
                )
                part(
                    f"mcl paper, part: log_likelihoods_to_image N={n}",
                    lambda p=pixels, b=beacons: log_likelihoods_to_image(
                        p, field.beacon_colour_ids, image, b
                    ),
                    n,
                )
                part(f"mcl paper, part: resample N={n}", core.resample, n)
        if walks > 0:
            paced = pacer(base.n_samples, every=WALK_STEPS)  # a round per walk
            walked = walk_times(base.at_fixed_n(base.n_samples), walks, pacer=paced)
            paced.finish()
            label = f"mcl {name} N={base.n_samples} walk step+estimate"
            goals = (Goal("p99", 15.0, "issue 13"),) if name == "best" else ()
            note = f"{walks} kidnap walks of {WALK_STEPS} images; {walked.inside.mean():.2f} of the images inside"
            times = walked.ms.tolist()
            row = paced.paired(timed(label, times, goals=goals, note=note), times, REFERENCE)
            rows.append(replace(row, checked=name == "best"))
            rows.append(Row(f"{label} max", float(walked.ms.max()), "ms"))
    if spl is not None and walks > 0:

        def spl_pair(row: Row, n: int) -> Row:
            if spl_reference is None:
                return row
            ms = float(np.median([spl_reference.median_ms(n, block) for _ in range(rounds)]))
            reference = f"C++ particle filter on {spl[0]}, same N, {rounds} blocks after the walks"
            return replace(row, ratio=row.median / ms, reference=reference)

        rows += spl_rows(walks, spl=spl, pair=spl_pair)
    # the best preset's cost per step that does not grow with N: one sample
    core = Condensation(field, camera, BEST.at_fixed_n(1), np.random.default_rng(0))
    fixed = _tracking_times(core, truth, increment, moved, max(repeats, 25))
    rows.append(
        timed("mcl best N=1 tracking step+estimate (the fixed cost)", fixed)
    )  # no ratio: C++ N=1 is noise
    if jit.AVAILABLE:  # the same tracking step+estimate with the compiled loops switched off
        jit.AVAILABLE = False
        try:
            for n in sizes:
                core = Condensation(field, camera, BEST.at_fixed_n(n), np.random.default_rng(0))
                paced = pacer(n)
                numpy_ms = _tracking_times(core, truth, increment, moved, repeats, pacer=paced)
                paced.finish()
                row = timed(f"mcl best N={n} tracking step+estimate, numpy only", numpy_ms)
                rows.append(replace(paced.paired(row, numpy_ms, REFERENCE), checked=False))
                gain = float(np.median(numpy_ms)) / best_tracking[n]
                rows.append(Row(f"mcl best numpy only / compiled N={n} tracking step+estimate", gain, "x"))
        finally:
            jit.AVAILABLE = True
    if reference is not None:  # rounds of one block each, ours then the reference's, at each N
        for n in sizes:
            best = BEST.at_fixed_n(n)
            cores = {  # the best preset, and without its kidnap test: nearer the reference's work
                "best": Condensation(field, camera, best, np.random.default_rng(0)),
                "best without the kidnap test": Condensation(
                    field, camera, replace(best, kidnap_candidates=0), np.random.default_rng(0)
                ),
            }
            ours: dict[str, list[float]] = {name: [] for name in cores}
            theirs: list[float] = []
            for _ in range(rounds):
                for name, core in cores.items():
                    ours[name].append(_tracking_ms(core, truth, increment, moved, block, untimed=1))
                theirs.append(reference.median_ms(n, block))
            label = f"N={n} tracking step+estimate"
            rows.append(
                Row(
                    f"mcl C++ reference (the reference) {label}",
                    float(np.median(theirs)),
                    note=f"median of {rounds} rounds' medians",
                )
            )
            for name, rounds_ms in ours.items():
                goals = (Goal("ratio", 1.0, "issue 13"),) if name == "best" else ()
                rows.append(
                    Row(
                        f"mcl {name} {label}, paired",
                        float(np.median(rounds_ms)),
                        ratio=paired_ratio(rounds_ms, theirs),
                        reference="C++ particle filter, paired rounds",
                        goals=goals,
                        note=f"ratio: median of {rounds} rounds' ratios",
                    )
                )


if __name__ == "__main__":
    for row in run():
        print(f"{row.label:<70} {row.median:12.3f} {row.unit}")
