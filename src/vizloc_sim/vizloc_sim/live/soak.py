"""``make soak``: the live pipeline for a long time, watching memory, drops and latency.

Starts ``bayes_node`` and ``mcl_node`` with their default, best configurations (``config/bayes.yaml``,
``config/mcl.yaml``; the installed executables, as processes of a
:class:`~vizloc_sim.live.graph.Graph`), waits until both subscribe to the camera, then
``sim_node`` at ``--rate`` Hz (default 10) of wall-clock time, scenario ``random_walk``
(``--lap`` steps per run, ``loop:=true``, so the simulator never stops; each new lap
puts the robot back at the start, a kidnap the localizers must recover from).

An observer node in this process (never in the data path) records, by image stamp,
when each ``/camera/image`` and each ``/<method>/pose`` arrives; every
``--sample-every`` seconds it reads each localizer's resident memory (``VmRSS`` in
``/proc/<pid>/status``). At the end it reports, per localizer:

- resident-memory growth after warm-up: ``(RSS at the end - RSS at the end of the
  warm-up) / RSS at the end of the warm-up`` (goal < 5 %), and the peak;
- images the observer received vs poses received for them (goal: none dropped;
  images of the last second, whose poses may still be in flight, are not counted);
- p50 / p99 / max image-to-pose latency: when the pose reached the observer minus when
  ``sim_node`` published the image with the same stamp, both as the middleware timed them
  (the samples' message info; goal <= 25 ms), so the observer's own scheduling is not in the
  figure; and, as before, the same from the times the observer's callbacks ran (``callback``
  columns: the pose's callback minus the image's, both in this process).

``--world mujoco`` soaks the camera chain instead: ``beacon_detector`` and both localizers on
``sim_node world:=mujoco camera_rate:=<rate>`` (default 30 Hz: the MuJoCo world streamed in real
time, the robot driving continuously; both localizers with :data:`STREAM_UPDATE`,
``update_min_d`` 5 cm and ``update_min_a`` 5 degrees, as ``make demo-camera``). The images are then the rendered ``/camera/image_raw``
frames, so each latency is the whole chain image -> row -> pose (goal: p99 <= 33 ms, issue 30); a
``beacon_detector`` row gives the rows' own (image -> row) and the frames the detector dropped.

``--json`` writes the figures as JSON. Exit status 0 when the run completed (goals
met or not, see the report; ``--strict`` makes a missed goal exit 2), 1 when a
process failed (one that fails as it is stopped at the end still gets the report and the
JSON), 130 when interrupted.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_sim.live.graph import (
    DemoError,
    Graph,
    GraphError,
    executable,
    private_domain,
    sigterm_as_interrupt,
)
from vizloc_sim.live.probe import Probe

__all__ = ["SoakResult", "main", "rss_kib"]

METHODS = ("bayes", "mcl")
GOAL_RSS_GROWTH = 0.05
GOAL_LATENCY_MS = 25.0
#: What every localizer of the streamed camera run gets (``DriverParams``): a filter update once the
#: odometry has moved 5 cm or turned 5 degrees since the last one, the frames between dead-reckoned
#: (30 Hz frames 33 ms apart are nearly one observation). Chosen on streamed 30 Hz walks of seeds
#: 1000-1005 (20 random-walk steps, the detector's rows, both best presets): the grid's inside-after
#: 0.77-0.99 -> 0.97-1.00 and NEES 1.8-4.3 -> 0.35-1.10, MCL's inside-after 1.00 as before.
STREAM_UPDATE = {"update_min_d": 0.05, "update_min_a": math.radians(5.0)}

#: Issue 30's goal on the camera chain's p99, image -> row -> pose, with the camera at 30 Hz.
GOAL_CAMERA_LATENCY_MS = 33.0
#: The camera chain's figures of ``beacon_detector`` itself: rendered image -> row.
DETECTOR = "beacon_detector"
#: Images this close to the end (seconds) may still have their pose in flight: not counted.
_TAIL_S = 1.0


def rss_kib(pid: int) -> int | None:
    """Resident memory of process ``pid`` in KiB (``VmRSS``), None if it is gone."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return None


@dataclass
class MethodFigures:
    """What the soak measured for one localizer."""

    images: int = 0
    poses: int = 0
    dropped: int = 0
    dropped_at: list[int] = field(default_factory=list)  # indices (in arrival order) of dropped images
    latency_ms: list[float] = field(default_factory=list)  # image published -> pose received (middleware)
    callback_latency_ms: list[float] = field(default_factory=list)  # image callback -> pose callback
    rss_samples: list[tuple[float, int]] = field(default_factory=list)  # (seconds since sim start, KiB)


@dataclass
class SoakResult:
    """The figures of one soak run."""

    seconds: float
    warmup_s: float
    rate: float
    images_received: int
    methods: dict[str, MethodFigures]
    #: How a process failed after the run's figures were taken (None: none failed).
    failure: str | None = None
    #: The goal on each localizer's p99 latency, ms.
    goal_ms: float = GOAL_LATENCY_MS
    #: The world: cone (the rows sim_node publishes) or mujoco (the camera chain from rendered images).
    world: str = "cone"

    def summary(self) -> dict[str, dict[str, Any]]:
        """Per method: rss_start_kib, rss_end_kib, rss_peak_kib, rss_growth, images, poses, dropped, p50/p99/max ms."""
        out: dict[str, dict[str, Any]] = {}
        for method, figures in self.methods.items():
            after = [kib for t, kib in figures.rss_samples if t >= self.warmup_s]
            start = after[0] if after else None
            end = after[-1] if after else None
            lat = np.array(figures.latency_ms) if figures.latency_ms else None
            cb = np.array(figures.callback_latency_ms) if figures.callback_latency_ms else None
            out[method] = {
                "rss_start_kib": start,
                "rss_end_kib": end,
                "rss_peak_kib": max(after) if after else None,
                "rss_growth": (end - start) / start if start and end is not None else None,
                "rss_samples": len(after),
                "images": figures.images,
                "poses": figures.poses,
                "dropped": figures.dropped,
                "dropped_at": figures.dropped_at[:100],
                "latency_p50_ms": None if lat is None else float(np.percentile(lat, 50)),
                "latency_p99_ms": None if lat is None else float(np.percentile(lat, 99)),
                "latency_max_ms": None if lat is None else float(lat.max()),
                "latency_count": len(figures.latency_ms),
                "callback_latency_p50_ms": None if cb is None else float(np.percentile(cb, 50)),
                "callback_latency_p99_ms": None if cb is None else float(np.percentile(cb, 99)),
            }
        return out

    def goals(self) -> dict[str, bool]:
        """``<method>.<goal>`` -> met."""
        met: dict[str, bool] = {}
        for method, s in self.summary().items():
            met[f"{method}.rss_growth<5%"] = s["rss_growth"] is not None and s["rss_growth"] < GOAL_RSS_GROWTH
            met[f"{method}.none_dropped"] = s["images"] > 0 and s["dropped"] == 0
            if method != DETECTOR:
                met[f"{method}.p99<={self.goal_ms:g}ms"] = (
                    s["latency_p99_ms"] is not None and s["latency_p99_ms"] <= self.goal_ms
                )
        return met

    def report(self) -> str:
        """The human-readable table."""
        what = "camera frames (MuJoCo world, image -> row -> pose)" if self.world == "mujoco" else "images"
        lines = [
            f"soak: {self.seconds / 60:.1f} min of sim_node at {self.rate:g} Hz, warm-up {self.warmup_s:.0f} s, "
            f"{self.images_received} {what} received by the observer",
            "method  images  poses  dropped  p50 ms  p99 ms  max ms  callback p50/p99 ms  "
            "RSS warm-up -> end (peak) MiB  growth",
        ]

        def fmt(value: float | int | None, spec: str) -> str:
            return "n/a" if value is None else format(value, spec)

        for method, s in self.summary().items():
            mib = {
                k: None if s[k] is None else s[k] / 1024
                for k in ("rss_start_kib", "rss_end_kib", "rss_peak_kib")
            }
            growth = "n/a" if s["rss_growth"] is None else f"{100 * s['rss_growth']:+.2f} %"
            lines.append(
                f"{method:<6}  {s['images']:>6}  {s['poses']:>5}  {s['dropped']:>7}  "
                f"{fmt(s['latency_p50_ms'], '6.1f'):>6}  {fmt(s['latency_p99_ms'], '6.1f'):>6}  "
                f"{fmt(s['latency_max_ms'], '6.1f'):>6}  "
                f"{fmt(s['callback_latency_p50_ms'], '.1f'):>8} / {fmt(s['callback_latency_p99_ms'], '.1f'):<8}  "
                f"{fmt(mib['rss_start_kib'], '.1f')} -> {fmt(mib['rss_end_kib'], '.1f')} "
                f"({fmt(mib['rss_peak_kib'], '.1f')})  {growth}"
            )
        for goal, ok in self.goals().items():
            lines.append(f"  goal {goal}: {'met' if ok else 'NOT met'}")
        return "\n".join(lines)

    def to_json(self) -> dict:
        return {
            "seconds": self.seconds,
            "warmup_s": self.warmup_s,
            "rate": self.rate,
            "images_received": self.images_received,
            "methods": self.summary(),
            "goals": self.goals(),
            "failure": self.failure,
            "world": self.world,
            "goal_ms": self.goal_ms,
        }


def figures_of(observer: Probe, method: str, end_ns: int) -> MethodFigures:
    """Images, poses matched by stamp, drops (images older than the tail without a pose), latencies
    (an image the observer has no publication time for, if any, counts in the callback ones only).

    The images are those sim_node published: the rows of the cone world, or with ``observer.camera``
    the rendered ``/camera/image_raw`` frames of the MuJoCo world, so that a pose's latency is the
    whole chain image -> row -> pose; ``method`` :data:`DETECTOR` gives the rows' own figures (a
    frame without a row is one the detector dropped)."""
    figures = MethodFigures()
    if method == DETECTOR:
        poses, received = observer.image_arrival, observer.image_received
    else:
        poses, received = observer.pose_arrival[method], observer.pose_received[method]
    if observer.camera:
        images, sent = observer.raw_arrival, observer.raw_sent
    else:
        images, sent = observer.image_arrival, observer.image_sent
    cutoff = end_ns - int(_TAIL_S * 1e9)
    for index, (stamp, arrived) in enumerate(images.items()):
        if arrived > cutoff:
            continue
        figures.images += 1
        pose_at = poses.get(stamp)
        if pose_at is None:
            figures.dropped += 1
            figures.dropped_at.append(index)
        else:
            figures.poses += 1
            figures.callback_latency_ms.append((pose_at - arrived) / 1e6)
            if stamp in sent and stamp in received:
                figures.latency_ms.append((received[stamp] - sent[stamp]) / 1e6)
    return figures


def latency_lines(figures: dict[str, MethodFigures]) -> list[str]:
    """A table of the images, poses, drops and latencies of :func:`figures_of`'s figures."""
    lines = ["node            images  poses  dropped  p50 ms  p99 ms  max ms  callback p50/p99 ms"]
    for name, f in figures.items():
        lat = np.array(f.latency_ms) if f.latency_ms else np.full(1, np.nan)
        cb = np.array(f.callback_latency_ms) if f.callback_latency_ms else np.full(1, np.nan)
        lines.append(
            f"{name:<15} {f.images:>6}  {f.poses:>5}  {f.dropped:>7}  {np.percentile(lat, 50):6.1f}  "
            f"{np.percentile(lat, 99):6.1f}  {lat.max():6.1f}  "
            f"{np.percentile(cb, 50):8.1f} / {np.percentile(cb, 99):.1f}"
        )
    return lines


def config_file(method: str) -> Path:
    """The method's default (best) parameter file, ``config/<method>.yaml``, as installed."""
    from vizloc_msgs_py.paths import shipped_dir

    directory = shipped_dir(f"vizloc_{method}", "config", "config")
    if directory is None or not (directory / f"{method}.yaml").is_file():
        raise DemoError(f"{method}.yaml: parameter file not found (run `make setup`)")
    return directory / f"{method}.yaml"


def soak(args: argparse.Namespace) -> SoakResult:
    """Run the graph for ``args.minutes``; GraphError/DemoError on a failed process."""
    methods = list(args.methods)
    camera = args.world == "mujoco"
    names = ["sim_node", *(f"{m}_node" for m in methods), *([DETECTOR] if camera else [])]
    exes = {name: executable(name, {}) for name in names}
    env = dict(os.environ)
    domain = (
        args.domain_id if args.domain_id is not None else int(env.get("ROS_DOMAIN_ID") or private_domain())
    )
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    duration = 60.0 * args.minutes
    warmup = args.warmup if args.warmup is not None else min(120.0, max(10.0, 0.1 * duration))
    print(
        f"soak: ROS_DOMAIN_ID {domain}, {args.minutes:g} min at {args.rate:g} Hz, warm-up {warmup:.0f} s, "
        f"logs in {args.out}",
        flush=True,
    )
    observer = Probe("vizloc_soak_observer", methods, camera=camera)
    try:
        with sigterm_as_interrupt(), Graph(Path(args.out), env) as graph:
            nodes = {}
            if camera:
                nodes[DETECTOR] = graph.start(
                    DETECTOR, [exes[DETECTOR], "--ros-args", "-p", f"map:={args.map}"]
                )
            for method in methods:
                extra = ["-p", f"seed:={args.seed}"] if method == "mcl" else []
                if camera:  # the streamed camera run's filter-update thresholds, as make demo-camera's
                    extra += [
                        item for key, value in STREAM_UPDATE.items() for item in ("-p", f"{key}:={value!r}")
                    ]
                argv = [exes[f"{method}_node"], "--ros-args", "--params-file", str(config_file(method))]
                nodes[method] = graph.start(f"{method}_node", [*argv, "-p", f"map:={args.map}", *extra])
            deadline = time.monotonic() + args.startup_timeout
            while not (
                observer.subscribers("/camera/image") >= 1 + len(methods)
                and all(observer.publishers(f"/{m}/pose") >= 1 for m in methods)
                and (not camera or observer.subscribers("/camera/image_raw") >= 2)
            ):
                graph.check()
                if time.monotonic() > deadline:
                    raise DemoError(
                        f"timed out after {args.startup_timeout:.0f} s waiting for the localizers"
                    )
                observer.spin(0.1)
            sim_params = {
                "map": args.map,
                "scenario": "random_walk",
                "seed": args.seed,
                "steps": args.lap,
                "loop": "true",
                "rate": args.rate,
                "log_every": int(60 * args.rate),
                "start_delay": args.sim_delay,
            }
            if camera:  # streamed in real time, the camera at --rate
                sim_params.update(world="mujoco", camera_rate=args.rate)
            argv = [exes["sim_node"], "--ros-args"]
            for key, value in sim_params.items():
                argv += ["-p", f"{key}:={value}"]
            graph.start("sim_node", argv)
            # the clock starts at the first image
            while not (observer.raw_arrival if camera else observer.image_arrival):
                graph.check()
                if time.monotonic() > deadline + 60.0:
                    raise DemoError("sim_node published no image")
                observer.spin(0.1)
            started = time.monotonic()
            samples: dict[str, list[tuple[float, int]]] = {m: [] for m in nodes}
            next_sample = started
            next_progress = started + 60.0
            while (now := time.monotonic()) - started < duration:
                if now >= next_sample:
                    graph.check()
                    for method, process in nodes.items():
                        kib = rss_kib(process.pid)
                        if kib is not None:
                            samples[method].append((now - started, kib))
                    next_sample += args.sample_every
                if now >= next_progress:
                    counts = ", ".join(f"{m} {len(observer.pose_arrival[m])}" for m in methods)
                    print(
                        f"  {(now - started) / 60:.0f} min: {len(observer.image_arrival)} images, poses {counts}",
                        flush=True,
                    )
                    next_progress += 60.0
                observer.spin(0.02)
            end_ns = time.monotonic_ns()
            graph.stop(graph.get("sim_node"))
            settle = time.monotonic() + 1.5 * _TAIL_S
            while time.monotonic() < settle:
                observer.spin(0.02)
            figures = {}
            for method in nodes:
                figures[method] = figures_of(observer, method, end_ns)
                figures[method].rss_samples = samples[method]
            received = len(observer.raw_arrival if camera else observer.image_arrival)
            goal = GOAL_CAMERA_LATENCY_MS if camera else GOAL_LATENCY_MS
            result = SoakResult(
                duration, warmup, args.rate, received, figures, goal_ms=goal, world=args.world
            )
            try:  # a process that failed as it stopped: the figures stand, the failure is reported
                graph.check()
            except GraphError as error:
                result.failure = str(error)
            return result
    finally:
        observer.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="soak", description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, default=30.0, help="duration of the run (default 30)")
    parser.add_argument(
        "--rate",
        type=float,
        help="sim_node steps per second (default 10); --world mujoco: camera frames per second (default 30)",
    )
    parser.add_argument(
        "--warmup", type=float, help="seconds before the memory baseline (default 10%%, 10-120 s)"
    )
    parser.add_argument(
        "--sample-every", type=float, default=5.0, help="seconds between RSS samples (default 5)"
    )
    parser.add_argument("--lap", type=int, default=600, help="random_walk steps per lap (default 600)")
    parser.add_argument("--map", default="robocup", help="map (default robocup)")
    parser.add_argument(
        "--world",
        choices=("cone", "mujoco"),
        default="cone",
        help="cone (default): sim_node's rows; mujoco: the MuJoCo world streamed in real time with the camera "
        "at --rate, beacon_detector, and the latency of the chain image -> row -> pose",
    )
    parser.add_argument("--seed", type=int, default=1, help="seed of the simulator and MCL (default 1)")
    parser.add_argument(
        "--domain-id", type=int, help="ROS_DOMAIN_ID (default: $ROS_DOMAIN_ID or a private one)"
    )
    parser.add_argument(
        "--out", default="reports/tmp/soak", help="node logs directory (default reports/tmp/soak)"
    )
    parser.add_argument("--json", type=Path, help="write the figures to this JSON file")
    parser.add_argument("--startup-timeout", type=float, default=60.0, help="seconds for the nodes to start")
    parser.add_argument(
        "--sim-delay",
        type=float,
        default=3.0,
        help="seconds sim_node waits before its first step (default 3)",
    )
    parser.add_argument(
        "--methods",
        type=lambda text: [m.strip() for m in text.split(",") if m.strip()],
        default=list(METHODS),
        help="localizers to run, comma-separated (default bayes,mcl; one alone shows its latency uncontended)",
    )
    parser.add_argument("--strict", action="store_true", help="exit 2 when a goal is not met")
    args = parser.parse_args(argv)
    if args.rate is None:
        args.rate = 30.0 if args.world == "mujoco" else 10.0
    unknown = [m for m in args.methods if m not in METHODS]
    if unknown or not args.methods:
        parser.error(f"--methods: of {', '.join(METHODS)}, got {','.join(args.methods) or 'none'}")
    if args.minutes <= 0 or args.rate <= 0 or args.sample_every <= 0 or args.lap < 2:
        parser.error("--minutes, --rate and --sample-every must be positive, --lap at least 2")
    try:
        result = soak(args)
    except (DemoError, GraphError) as error:
        print(f"soak: error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("soak: interrupted; every process stopped", file=sys.stderr)
        return 130
    print(result.report())
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(result.to_json(), indent=2) + "\n", encoding="utf-8")
        print(f"figures: {args.json}")
    if result.failure is not None:
        print(f"soak: error after the run: {result.failure}", file=sys.stderr)
        return 1
    if args.strict and not all(result.goals().values()):
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
