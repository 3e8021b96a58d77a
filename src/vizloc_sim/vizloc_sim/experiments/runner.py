"""The one experiment runner: conditions x methods x seeds, on any ``concurrent.futures`` executor.

A *job* is one method on one seed of one condition (:class:`Job`): it simulates the condition's
world with that seed (the seeding rule of :mod:`vizloc_sim.experiments.conditions`), or reads its
bag, or, for a camera condition, reads the seed's bags recorded in the run's work directory
(:func:`vizloc_sim.experiments.camera.camera_bag`: the first job of a seed records them), runs the
method over the images with the same loop as ``localize_bag``
(:func:`vizloc_msgs_py.driver.localize`), and scores the estimates with
:func:`vizloc_sim.evaluation.metrics.run_metrics` into a :class:`RunResult`; a ``detector`` job
scores the beacon detector on the seed's camera images against the true bearings instead
(:attr:`RunResult.detection`). :func:`run` runs
every job of a table of conditions, the costliest first, on a local process pool (spawned,
single-threaded numpy, ``workers`` processes, a progress bar) or on any executor handed in, such
as a Dask ``distributed`` cluster's (:func:`executor_for`; camera conditions need a work directory
every worker sees), and returns the results by key, in seed order. Everything but the timings is deterministic: the same seeds give the same numbers on
any executor and any number of workers.
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import math
import multiprocessing
import os
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import DriverParams, LocalizationRun, localize
from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.evaluation.metrics import RunMetrics, pose_errors, run_metrics
from vizloc_sim.experiments.camera import camera_bag, score_detector
from vizloc_sim.experiments.conditions import Condition, Method, method_rng
from vizloc_sim.experiments.methods import make_core, oracle_run
from vizloc_sim.maps import build_map
from vizloc_sim.simulator import simulate

__all__ = ["Job", "Progress", "RunResult", "executor_for", "jobs_of", "run", "run_job"]


@dataclass(frozen=True)
class Job:
    """One method on one seed of one condition; ``steps`` overrides the condition's images;
    ``workdir`` holds a camera condition's recorded bags (shared by the jobs of a run)."""

    condition: Condition
    method: Method
    seed: int
    steps: int | None = None
    workdir: str | None = None


@dataclass(frozen=True)
class RunResult:
    """What one job measured.

    pos_err, head_err, compute_ms : (T,) metres, radians, milliseconds per image
    poses, covs, truth : (T, 3), (T, 3, 3), (T, 3) the estimates and the ground truth
    core_metrics : name -> (T,) the core's per-image metrics (NaN where absent)
    final_dcos : ``|cos theta_est - cos theta|`` at the last image; startup_s : the core's build time
    detection : a ``detector`` job's score (a :class:`vizloc_vision.evaluation.DetectionScore` over
        the run's images); then ``metrics`` is None and the arrays are empty
    """

    key: str
    condition: str
    method: str
    seed: int
    metrics: RunMetrics | None
    pos_err: np.ndarray
    head_err: np.ndarray
    compute_ms: np.ndarray
    poses: np.ndarray
    covs: np.ndarray
    truth: np.ndarray
    core_metrics: dict[str, np.ndarray] = field(default_factory=dict)
    final_dcos: float = float("nan")
    startup_s: float = 0.0
    detection: Any = None


def _bag_of(job: Job) -> str | None:
    """The recorded bag a job reads: the condition's, or its seed's camera rows (recorded on first use)."""
    condition = job.condition
    if condition.camera_world is None:
        return condition.bag
    if job.workdir is None:
        raise VizlocError(f"{condition.name}: a camera condition needs a work directory for its bags")
    steps = condition.steps if job.steps is None else job.steps
    stage = "walk" if job.method.kind == "detector" else condition.camera_world.rows
    return str(camera_bag(condition, job.seed, steps, job.workdir, stage))


def _camera(condition: Condition, bag: str | None) -> Camera:
    """The camera of a job's images: the one its bag recorded, else the condition's."""
    if bag is None:
        return condition.camera()
    from vizloc_msgs_py.ros.bag_contract import contract_of

    return contract_of(bag).camera


def _inputs(
    condition: Condition, seed: int, steps: int | None, camera: Camera, bag: str | None = None
) -> tuple[Any, ...]:
    """``(odom stamps, odom poses, images, truth, kidnaps, simulated steps or None)`` of a job."""
    if bag is not None:
        from vizloc_msgs_py.ros import messages  # the bag readers: rosbags only
        from vizloc_msgs_py.ros.bag_contract import contract_of
        from vizloc_msgs_py.ros.bagio import read_messages
        from vizloc_msgs_py.ros.localize_bag import load_inputs

        inputs = load_inputs(bag, camera.width)
        truth = {
            messages.stamp_to_ns(m.msg.header.stamp): messages.odometry_to_pose(m.msg)
            for m in read_messages(bag, ["/ground_truth"])
        }
        kidnaps = contract_of(bag).kidnaps
        return inputs.odom_stamps, inputs.odom_poses, inputs.images, truth, kidnaps, None
    field_map = build_map(condition.map_spec)
    count = condition.steps if steps is None else steps
    run = simulate(
        field_map,
        condition.scenario,
        condition.sim_params(camera),
        seed,
        count,
        **condition.scenario_options(),
    )
    truth = {s.stamp_ns: s.truth for s in run}
    kidnaps = tuple(s.index for s in run if s.kidnapped)
    stamps = np.array([s.stamp_ns for s in run], dtype=np.int64)
    return stamps, np.array([s.odom for s in run]), [(s.stamp_ns, s.image) for s in run], truth, kidnaps, run


def run_job(job: Job) -> RunResult:
    """Run one job (see the module docstring)."""
    condition, method = job.condition, job.method
    bag = _bag_of(job)
    if method.kind == "detector":
        assert bag is not None  # a detector runs on a camera condition (Condition checks it)
        return _detector_result(job, score_detector(bag, method.params))
    field_map = build_map(condition.map_spec)
    camera = _camera(condition, bag)
    odom_stamps, odom_poses, images, truth_by_stamp, kidnaps, steps = _inputs(
        condition, job.seed, job.steps, camera, bag
    )
    if method.kind == "oracle":
        if steps is None:
            raise VizlocError(f"{condition.name}: the oracle needs a simulated world, not a bag")
        run: LocalizationRun = oracle_run(steps, condition, field_map, camera, method_rng(job.seed))
        startup = 0.0
    else:
        core, startup = make_core(method, field_map, camera, condition, job.seed)
        run = localize(
            core,
            odom_stamps,
            odom_poses,
            images,
            colour_ids=field_map.colour_ids,
            max_odom_jump=DriverParams().max_odom_jump,
        )
    truth = np.array([truth_by_stamp[int(s)] for s in run.stamps]).reshape(-1, 3)
    pos_err, head_err = pose_errors(run.poses, truth)
    keys = sorted({k for m in run.metrics for k in m})
    core_metrics = {k: np.array([m.get(k, np.nan) for m in run.metrics], dtype=np.float64) for k in keys}
    return RunResult(
        key=condition.key(method),
        condition=condition.name,
        method=method.name,
        seed=int(job.seed),
        metrics=run_metrics(run.poses, run.covs, truth, run.compute_ms, kidnaps),
        pos_err=pos_err,
        head_err=head_err,
        compute_ms=np.asarray(run.compute_ms, dtype=np.float64),
        poses=run.poses,
        covs=run.covs,
        truth=truth,
        core_metrics=core_metrics,
        final_dcos=abs(math.cos(run.poses[-1, 2]) - math.cos(truth[-1, 2])),
        startup_s=startup,
    )


def _detector_result(job: Job, score: Any) -> RunResult:
    """A ``detector`` job's result: its score, no estimates."""
    empty = np.zeros(0)
    return RunResult(
        key=job.condition.key(job.method),
        condition=job.condition.name,
        method=job.method.name,
        seed=int(job.seed),
        metrics=None,
        pos_err=empty,
        head_err=empty,
        compute_ms=empty,
        poses=np.zeros((0, 3)),
        covs=np.zeros((0, 3, 3)),
        truth=np.zeros((0, 3)),
        detection=score,
    )


def jobs_of(
    conditions: Iterable[Condition],
    seeds: Sequence[int],
    steps: int | None = None,
    workdir: str | None = None,
) -> list[Job]:
    """Every job of the conditions over ``seeds`` (each condition's :meth:`Condition.seeds_of` them),
    the costliest first."""
    jobs = []
    for condition in conditions:
        chosen = condition.seeds_of(seeds)
        jobs += [
            Job(condition, method, seed, steps, workdir) for method in condition.methods for seed in chosen
        ]
    order = sorted(range(len(jobs)), key=lambda i: (-jobs[i].condition.cost(jobs[i].method), i))
    return [jobs[i] for i in order]


class Progress:
    """A progress line on stderr: rewritten with ``\\r`` on a terminal, else a line every 5 %."""

    def __init__(self, total: int, name: str = "runs", stream: Any = None) -> None:
        self.total = max(1, total)
        self.name = name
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
            f"{self.name}: [{bar}] {self.done}/{self.total} {fraction:4.0%} "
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


def _single_threaded() -> None:
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


def executor_for(spec: str, workers: int = 2) -> concurrent.futures.Executor:
    """An executor from a command-line spec: ``local`` (a spawned process pool of ``workers``
    single-threaded processes), ``dask`` (a local Dask cluster of ``workers`` processes) or
    ``dask://HOST:PORT`` / ``tcp://HOST:PORT`` (an existing Dask scheduler). Dask is imported only here."""
    if spec == "local":
        return concurrent.futures.ProcessPoolExecutor(
            max_workers=max(1, workers),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_single_threaded,
        )
    if spec == "dask" or spec.startswith(("dask://", "tcp://")):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise VizlocError(
                "--executor dask needs the 'distributed' package (pip install distributed)"
            ) from None
        if spec == "dask":
            cluster = LocalCluster(n_workers=max(1, workers), threads_per_worker=1, processes=True)
            client = Client(cluster)
        else:
            client = Client(spec.replace("dask://", "tcp://", 1))
        executor: concurrent.futures.Executor = client.get_executor()
        return executor
    raise VizlocError(f"--executor: expected local, dask or dask://HOST:PORT, got {spec!r}")


def run(
    conditions: Iterable[Condition],
    seeds: Sequence[int],
    *,
    workers: int = 2,
    executor: concurrent.futures.Executor | None = None,
    steps: int | None = None,
    progress: bool = True,
    name: str = "runs",
    workdir: str | Path | None = None,
) -> dict[str, list[RunResult]]:
    """Run every job of ``conditions`` over ``seeds``; results by key (:meth:`Condition.key`), in
    seed order. ``executor`` (any ``concurrent.futures.Executor``) runs the jobs; without one,
    ``workers <= 1`` runs them in this process and more a local process pool of that size.
    ``workdir`` keeps the camera conditions' bags (default: a temporary directory, removed after)."""
    conditions = list(conditions)
    with contextlib.ExitStack() as stack:
        if workdir is None and any(c.camera_world is not None for c in conditions):
            workdir = stack.enter_context(tempfile.TemporaryDirectory(prefix="vizloc_camera_bags_"))
        jobs = jobs_of(conditions, seeds, steps, None if workdir is None else str(workdir))
        return _run_jobs(conditions, jobs, workers, executor, progress, name)


def _run_jobs(
    conditions: list[Condition],
    jobs: list[Job],
    workers: int,
    executor: concurrent.futures.Executor | None,
    progress: bool,
    name: str,
) -> dict[str, list[RunResult]]:
    """Run ``jobs`` (see :func:`run`); results by key, in seed order."""
    bar = Progress(len(jobs), name) if progress else None
    results: dict[str, list[RunResult]] = {key: [] for c in conditions for key in c.keys()}

    def collect(result: RunResult) -> None:
        results[result.key].append(result)
        if bar is not None:
            bar.step(result.key)

    if executor is None and workers <= 1:
        for job in jobs:
            collect(run_job(job))
    else:
        owned = executor is None
        pool = executor_for("local", workers) if executor is None else executor
        try:
            futures = [pool.submit(run_job, job) for job in jobs]
            for future in concurrent.futures.as_completed(futures):
                collect(future.result())
        finally:
            if owned:
                pool.shutdown(wait=True, cancel_futures=True)
    for values in results.values():
        values.sort(key=lambda r: r.seed)
    return results
