"""Grid Bayes speed: full step (motion + observation) on the default, the large and the SPL cube.

``run()`` returns :class:`benchrows.Row` values: the median (and p99) ms per step of the fast core on
robocup (58 x 48 x 360) and large (116 x 96 x 360), each with its ratio to a straightforward numpy step
on robocup timed in the same run: the row's steps in rounds of :data:`ROUND`, each round followed by a
block of the reference's steps, the ratio the median of the rounds' ratios (:class:`benchrows.Pacer`) (``distances_to_image`` on the pixel representation of every cell,
then the same log-odds update and a per-slice ``np.roll`` shift: the in-run reference that
``benchmarks/baseline.json`` holds the ratios to), start-up seconds and peak memory. Inputs: a 30%
motion-noise random walk from the simulator, with image noise. Run alone:
``OMP_NUM_THREADS=1 python benchmarks/bench_bayes.py``. The paper preset's step on robocup carries
issue 31's goal (at most 0.15x the straightforward update); the robust preset (normalised mode,
isotropic motion blur) and the best (the default: the heading motion model, :mod:`vizloc_bayes.drive`)
are timed on the same inputs for both cubes, with the goals of issue 13 as ratios: best / paper on each
cube (at most 1.5), and the best on a cube against the best on the first (at most 4.5 for the 4M-cell
cube). The best preset's cost follows the heading slices that hold belief (its ``motion_threshold``),
so each cube also gets the median count of those slices, and the best step of a tracking filter
(started at the walk's first true pose) with its count: the comparison without the images a lost filter
spends spread over most headings. The "every slice moved" rows time the best preset with
``motion_threshold`` 0, each slice moved exactly as a dense step does, on the same inputs.

The SPL rows (:func:`spl_rows`, issue 31 item 2) run in a fresh process, so that its peak RSS is the
SPL grid's own (Python, numpy and numba included): the best preset on ``config/maps/spl.yaml``
(180 x 120 x 360 = 7,776,000 cells, camera scope L = 6 m) over a 50-image walk that starts lost, and
again tracking from the walk's first true pose; goals: median <= 30 ms and p99 <= 60 ms lost, median
<= 15 ms tracking, peak memory <= 1.5 GB. The lost row's note counts the images the walk ends on the coarse
cube of a lost filter (:mod:`vizloc_bayes.lost`); its slices holding belief are the fine cube's after them.
``run(steps=3, maps=("robocup",), spl="spl:scale=0.25", spl_steps=3, block=2)`` is the few-second
form a test calls.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from vizloc_bayes.estimation import slice_peaks  # noqa: E402
from vizloc_bayes.grid import BayesGrid  # noqa: E402
from vizloc_bayes.params import BEST, PAPER, ROBUST  # noqa: E402
from vizloc_msgs_py.camera import Camera, ideal_pixels  # noqa: E402
from vizloc_msgs_py.geometry import relative_motion  # noqa: E402
from vizloc_msgs_py.localizer import Localizer  # noqa: E402
from vizloc_msgs_py.map_model import FieldMap, load_map  # noqa: E402
from vizloc_msgs_py.noise import ImageNoise  # noqa: E402
from vizloc_msgs_py.sensor.eq4 import distances_to_image  # noqa: E402
from vizloc_sim.maps import build_map  # noqa: E402
from vizloc_sim.simulator import SimParams, simulate  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchrows import Goal, Pacer, Row, rows_from_json, rows_to_json, slowed_as_asked, timed  # noqa: E402

Inputs = list[tuple[np.ndarray, np.ndarray]]

#: The tracking filter's start: the first true pose with these deviations (5 cm, 5 degrees).
TRACKING_COV = np.diag([0.05**2, 0.05**2, math.radians(5.0) ** 2])


def _inputs(
    field: FieldMap, steps: int, seed: int = 0, camera: Camera | None = None
) -> tuple[Inputs, np.ndarray]:
    """The walk's ``(increment, image)`` per step, and its first true pose."""
    params = SimParams(
        motion_noise_trans=0.3,
        motion_noise_rot=0.3,
        camera=Camera() if camera is None else camera,
        image_noise=ImageNoise(0.2, 4, 0.001),
    )
    run = simulate(field, "random_walk", params, seed, steps)
    out, previous = [], None
    for step in run:
        out.append((np.zeros(3) if previous is None else relative_motion(previous, step.odom), step.image))
        previous = step.odom
    return out, run[0].truth


def _timed(
    core: Localizer | _NumpyStep, inputs: Inputs, pacer: Pacer | None = None, coarse: list[int] | None = None
) -> tuple[list[float], float]:
    """The ms of each step, and (a grid's) median count of heading slices whose peak is within the
    best preset's ``motion_threshold`` of the cube's (0 for another core), over the images it ends on the
    fine cube; ``pacer`` ticked after each; ``coarse`` gets the number of images a grid ends on its coarse
    cube (:mod:`vizloc_bayes.lost`)."""
    times, held = [], []
    log_threshold = np.float32(math.log(BEST.motion_threshold))
    on_coarse = 0
    for increment, image in inputs:
        started = time.perf_counter()
        core.step(increment, image)
        times.append(1000.0 * (time.perf_counter() - started))
        if pacer is not None:
            pacer.tick()
        if isinstance(core, BayesGrid):
            if core.metrics().get("coarse", 0.0):
                on_coarse += 1
                continue
            peaks = slice_peaks(core.logodds)
            held.append(int(np.count_nonzero(peaks >= peaks.max() + log_threshold)))
    if coarse is not None:
        coarse.append(on_coarse)
    return times, float(np.median(held)) if held else 0.0


class _NumpyStep:
    """The straightforward numpy version of one step (for the speed ratio only)."""

    def __init__(self, grid: BayesGrid) -> None:
        self.grid = grid
        t, x, y = np.meshgrid(grid.thetas, grid.xs, grid.ys, indexing="ij")
        poses = np.stack([x.ravel(), y.ravel(), t.ravel()], axis=1)
        self.pixels = ideal_pixels(grid.field.beacon_xy, poses, grid.camera)
        self.cube = np.zeros(grid.shape, dtype=np.float32)

    def step(self, increment: np.ndarray, image: np.ndarray) -> None:
        g = self.grid
        sensor = g.params.sensor
        forward, lateral, rotation = increment
        for h, theta in enumerate(g.thetas):
            sx = round((forward * math.cos(theta) - lateral * math.sin(theta)) / g.resolution)
            sy = round((forward * math.sin(theta) + lateral * math.cos(theta)) / g.resolution)
            if sx or sy:
                self.cube[h] = np.roll(self.cube[h], (sx, sy), axis=(0, 1))
        self.cube = np.roll(self.cube, round(rotation / g.dtheta), axis=0)
        d = distances_to_image(self.pixels, g.field.beacon_colour_ids, image).reshape(g.shape)
        p = np.clip(np.exp(-(d**2) / sensor.scale), sensor.p_min, sensor.p_max)
        self.cube += np.log(p / (1 - p))
        np.clip(self.cube, g.l_min, g.l_max, out=self.cube)


def _peak_rss_mb() -> float:
    """This process's peak resident set, MiB: ``VmHWM`` of ``/proc/self/status`` (its own memory map's,
    where ``ru_maxrss`` would carry a parent's peak over ``fork``), else ``ru_maxrss``."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


#: Steps of a grid row per round: each round is closed by a block of the reference's steps.
ROUND = 10
#: The in-run reference of every grid row's ratio.
REFERENCE = "straightforward numpy update, robocup 1M"
#: The camera of the SPL field (``config/maps/spl.yaml``: scope L = 6 m, the camera parameter).
SPL_CAMERA = Camera(L=6.0)
#: Issue 31's goals on the SPL field, in ms and MB.
SPL_GOALS = {"lost": (30.0, 60.0), "tracking": 15.0, "memory": 1500.0}


def spl_rows(map_spec: str = "spl", steps: int = 50) -> list[Row]:
    """The best preset on the SPL field (issue 31 item 2), measured in this process: start-up, a
    ``steps``-image walk from a uniform start (median, p99), the same walk tracking from its first true
    pose, and this process's peak RSS (call it in a fresh one: :func:`spl_rows_in_subprocess`)."""
    field = build_map(map_spec)
    started = time.perf_counter()
    grid = BayesGrid(field, SPL_CAMERA, BEST)
    startup = time.perf_counter() - started
    inputs, start = _inputs(field, steps, camera=SPL_CAMERA)
    coarse: list[int] = []
    lost_ms, held = _timed(grid, inputs, coarse=coarse)
    grid.initialize(start, TRACKING_COV)
    tracking_ms, tracking_held = _timed(grid, inputs)
    name = f"{map_spec} {grid.nx}x{grid.ny}x{grid.nt} ({grid.size:,} cells)"
    median_goal, p99_goal = SPL_GOALS["lost"]
    issue = "issue 31"
    return [
        timed(
            f"grid best preset step, {steps}-image walk from lost, {name}",
            lost_ms,
            goals=(Goal("median", median_goal, issue), Goal("p99", p99_goal, issue)),
            note=f"camera L = {SPL_CAMERA.L:g} m; the first {coarse[0]} images on the coarse cube "
            f"(vizloc_bayes.lost), then median {held:g} of {grid.nt} slices hold belief",
        ),
        timed(
            f"grid best preset step, the walk tracking from the true pose, {map_spec}",
            tracking_ms,
            goals=(Goal("median", SPL_GOALS["tracking"], issue),),
            note=f"median {tracking_held:g} of {grid.nt} slices hold belief",
        ),
        Row(f"grid best preset start-up, {map_spec}", startup, "s"),
        Row(
            f"grid best preset peak RSS, {map_spec}",
            _peak_rss_mb(),
            "MB",
            goals=(Goal("median", SPL_GOALS["memory"], issue),),
            note="peak RSS (VmHWM) of a fresh process that builds the grid and runs both walks (Python, numpy, numba included)",
        ),
    ]


def spl_rows_in_subprocess(map_spec: str = "spl", steps: int = 50) -> list[Row]:
    """:func:`spl_rows` in a fresh Python process (its peak RSS the SPL grid's), single-threaded."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = subprocess.run(
        [sys.executable, __file__, "--spl", map_spec, "--steps", str(steps)],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(
            f"bench_bayes --spl {map_spec}: exit {done.returncode}: {done.stderr.strip()[-500:]}"
        )
    return list(rows_from_json(json.loads(done.stdout))["spl"])


class _Reference:
    """The straightforward update on robocup (:class:`_NumpyStep`), timed ``block`` steps at a time right
    after each round of a row it is the reference of: each ratio pairs a row with the reference on the
    same machine state (the machine's speed here changes for seconds at a time)."""

    def __init__(self, steps: int, block: int = 5) -> None:
        field = load_map("robocup")
        self._step = _NumpyStep(BayesGrid(field, Camera(), PAPER))
        self._inputs, _ = _inputs(field, max(block, steps // 4))
        self._block = block
        self._next = 0
        self.times: list[float] = []

    def block(self) -> list[float]:
        """The ms of the next ``block`` reference steps, timed now."""
        chosen = [self._inputs[(self._next + i) % len(self._inputs)] for i in range(self._block)]
        self._next += self._block
        times, _ = _timed(self._step, chosen)
        self.times += times
        return times

    def ratio(self, row: Row, block: list[float]) -> Row:
        """``row`` with its ratio to the reference's ``block`` (timed right after it)."""
        return replace(row, ratio=row.median / float(np.median(block)), reference=REFERENCE)

    def median_ms(self) -> float:
        """The median of a block timed now (a :class:`Pacer`'s reference)."""
        return float(np.median(self.block()))


def run(
    steps: int = 40,
    maps: Sequence[str] = ("robocup", "large"),
    reference: bool = True,
    spl: str | None = "spl",
    spl_steps: int = 50,
    block: int = 5,
) -> list[Row]:
    """The benchmark rows over ``steps`` simulated steps per cube of ``maps``, and the SPL rows of
    ``spl`` (a map spec; None: none) over ``spl_steps`` images.

    ``reference``: also time the straightforward numpy step on robocup (slow), ``block`` steps after
    each round of :data:`ROUND` steps of a step row, and give the row its ratio to them.
    """
    rows: list[Row] = []
    camera = Camera()
    first: dict[str, float] | None = None  # the first map's step times, by the kind of step
    straightforward = _Reference(steps, block) if reference else None

    def pacer() -> Pacer:
        return Pacer(None if straightforward is None else straightforward.median_ms, ROUND).start()

    def paced(core: Localizer, inputs: Inputs) -> tuple[tuple[list[float], Pacer], float]:
        """The step times of ``core`` over ``inputs`` in rounds, each closed by a reference block."""
        rounds = pacer()
        times, held = _timed(core, inputs, rounds)
        rounds.finish()
        return (times, rounds), held

    def row(label: str, pair: tuple[list[float], Pacer], goals: tuple[Goal, ...] = ()) -> Row:
        times_ms, rounds = pair
        return rounds.paired(timed(label, times_ms, goals=goals), times_ms, REFERENCE)

    issue13, issue31 = "issue 13", "issue 31"
    for position, name in enumerate(maps):
        field = load_map(name)
        started = time.perf_counter()
        grid = BayesGrid(field, camera, PAPER)
        startup = time.perf_counter() - started
        inputs, start = _inputs(field, steps)
        paper, _ = paced(grid, inputs)
        label = f"{name} {grid.nx}x{grid.ny}x{grid.nt} ({grid.size:,} cells)"
        paper_goals = (Goal("ratio", 0.15, issue31),) if name == "robocup" else ()
        rows.append(row(f"grid paper preset step, {label}", paper, paper_goals))
        robust = BayesGrid(field, camera, ROBUST, observation=grid.observation)
        rows.append(row(f"grid robust preset step (blur on), {name}", paced(robust, inputs)[0]))
        nt = grid.nt
        del robust, grid
        best = BayesGrid(field, camera, BEST)  # its own cache: the per-beacon sensor model
        lost, held = paced(best, inputs)
        best.initialize(start, TRACKING_COV)
        tracking, tracking_held = paced(best, inputs)
        best_observation = best.observation
        del best
        dense_grid = BayesGrid(
            field, camera, replace(BEST, motion_threshold=0.0), observation=best_observation
        )
        dense, _ = paced(dense_grid, inputs)
        del dense_grid, best_observation
        medians = {
            kind: float(np.median(pair[0]))
            for kind, pair in (
                ("", paper),
                ("best ", lost),
                ("best tracking ", tracking),
                ("best every slice ", dense),
            )
        }
        rows += [
            row(f"grid best preset step (heading model), {name}", lost),
            Row(
                f"grid best / paper step time, {name}",
                medians["best "] / medians[""],
                "x",
                goals=(Goal("median", 1.5, issue13),),
            ),
            Row(f"grid best preset slices holding belief (median of {nt}), {name}", held, ""),
            row(f"grid best preset step, tracking from the true pose, {name}", tracking),
            Row(f"grid best preset slices holding belief, tracking, {name}", tracking_held, ""),
            row(f"grid best, every slice moved (motion_threshold 0), {name}", dense),
        ]
        if first is None:
            first = medians
        else:
            for kind, ms in medians.items():
                goals = (Goal("median", 4.5, issue13),) if kind == "best " and name == "large" else ()
                rows.append(
                    Row(f"grid {kind}{name} / {kind}{maps[0]} step time", ms / first[kind], "x", goals=goals)
                )
        rows.append(Row(f"grid paper preset start-up, {name}", startup, "s"))
        whole = " (whole run so far)" if position == len(maps) - 1 and position > 0 else ""
        rows.append(
            Row(
                f"grid peak RSS after {name}{whole}",
                _peak_rss_mb(),
                "MB",
                note="peak RSS (VmHWM) of the make bench process"
                + ("" if straightforward is None else ", the reference's pixels of robocup's cells included"),
            )
        )
    if spl is not None:
        before = None if straightforward is None else straightforward.block()
        spl_part = spl_rows_in_subprocess(spl, spl_steps)
        if straightforward is not None and before is not None:  # the reference before and after the process
            around = before + straightforward.block()
            spl_part = [r if r.unit != "ms" else straightforward.ratio(r, around) for r in spl_part]
        rows += spl_part
    if straightforward is not None:
        rows.append(
            timed(
                "grid straightforward numpy update (the reference), robocup",
                straightforward.times,
                note=f"{len(straightforward.times)} steps in blocks of {block}, one after each round of {ROUND} steps of a row",
            )
        )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Grid Bayes speed benchmark (make bench runs it).")
    parser.add_argument("--spl", metavar="MAP", help="only the SPL rows on MAP, as JSON (for a subprocess)")
    parser.add_argument("--steps", type=int, default=50, help="images of the SPL walk")
    args = parser.parse_args(argv)
    if args.spl:
        with slowed_as_asked():  # run.py --slow reaches this process too
            rows = spl_rows(args.spl, args.steps)
        print(json.dumps(rows_to_json({"spl": rows}, {})))
        return 0
    for row in run():
        print(f"{row.label:<70} {row.median:>12.3f} {row.unit}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
