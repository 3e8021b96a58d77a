"""``make demo``: the live ROS 2 pipeline on the default map, then the evaluation.

``python -m vizloc_sim.live.demo`` starts, as separate processes over DDS on a private
``ROS_DOMAIN_ID`` (discovery on this machine only):

1. ``record`` (all topics of the graph into an MCAP bag),
2. ``bayes_node`` and ``mcl_node``, and waits until both are subscribed to
   ``/camera/image`` (the Bayes cube precomputes first) and ``record`` to their poses,
3. ``sim_node`` with the paper's scenario (the Fig. 2 run: observe, forward 0.50 m,
   turn 45 degrees until the next beacon shows, continued) and the paper's combined
   noise (10% motion, P_offset 0.2, P_mutation 0.001),

waits for every image's estimates, stops the graph (SIGINT, as ``ros2 launch`` does),
runs ``evaluate`` on the recorded bag and prints the comparison (iterations to localize,
final error, ms per step) and where the report, figures and TUM trajectories are.
Every process it started is stopped, also on failure, Ctrl-C or SIGTERM; it exits 1 if
any node failed or a method published no estimate. Output in ``--out`` (default
``reports/tmp/demo``): ``bag/``, ``logs/<process>.log``, ``report/``.

``--offline`` runs the earlier in-process form instead (no ROS processes): the Fig. 2
camera run printed as text, then both cores on one random walk.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py import Camera, ImageNoise, load_map
from vizloc_msgs_py.driver import localize
from vizloc_msgs_py.localizer import Localizer
from vizloc_sim.evaluation.metrics import run_metrics
from vizloc_sim.live.graph import (
    DemoError,
    Graph,
    GraphError,
    executable,
    private_domain,
    sigterm_as_interrupt,
)
from vizloc_sim.simulator import SimParams, simulate

__all__ = ["main", "run_live", "run_offline"]

METHODS = ("bayes", "mcl")
RECORDED = (
    "/odom",
    "/camera/image",
    "/camera/image_color",
    "/ground_truth",
    "/field_markers",
    "/bayes/pose",
    "/bayes/particles",
    "/bayes/belief",
    "/bayes/metrics",
    "/mcl/pose",
    "/mcl/particles",
    "/mcl/metrics",
)


def image_row(image: np.ndarray, letters: dict[int, str]) -> str:
    """An image as text: '.' for no beacon, the colour's initial otherwise."""
    return "".join(letters.get(int(v), "?") if v else "." for v in image)


def localizers(field: Any, camera: Camera, seed: int) -> dict[str, Callable[[], Localizer]]:
    """The localizer cores that exist, by name."""
    cores: dict[str, Callable[[], Localizer]] = {}
    try:
        from vizloc_bayes.grid import BayesGrid
        from vizloc_bayes.params import BayesParams

        cores["bayes"] = lambda: BayesGrid(field, camera, BayesParams())
    except ImportError as error:
        print(f"(bayes localizer not available: {error})")
    try:
        from vizloc_mcl.condensation import Condensation
        from vizloc_mcl.params import PAPER

        cores["mcl"] = lambda: Condensation(field, camera, PAPER, np.random.default_rng(seed))
    except ImportError as error:
        print(f"(mcl localizer not available: {error})")
    return cores


def run_offline(args: argparse.Namespace) -> int:
    """The offline form: the Fig. 2 camera run, then both cores on one random walk in this process."""

    field = load_map(args.map)
    camera = Camera()
    letters = {c.id: c.name[0].upper() for c in field.colours}
    print(f"vizloc demo on {field.name}: {field.width} m x {field.height} m, {len(field.beacons)} beacons")
    print("(offline form: no ROS processes; `python -m vizloc_sim.live.demo` runs the live pipeline)\n")

    print("1. The paper's Fig. 2 run: what the cone camera sees (alpha 60 deg, L 2.5 m)")
    for step in simulate(field, "paper", SimParams(camera=camera), seed=args.seed):
        x, y, theta = step.truth
        print(
            f"  step {step.index:2d}  ({x:4.2f}, {y:4.2f}, {math.degrees(theta):6.1f} deg)  |{image_row(step.image, letters)}|"
        )

    noise = ImageNoise(p_offset=0.2, p_mutation=0.001)
    params = SimParams(motion_noise_trans=0.10, motion_noise_rot=0.10, camera=camera, image_noise=noise)
    steps = simulate(field, "random_walk", params, seed=args.seed, steps=args.steps)
    stamps = [s.stamp_ns for s in steps]
    odom = np.array([s.odom for s in steps])
    images = [(s.stamp_ns, s.image) for s in steps]
    truth = np.array([s.truth for s in steps])
    print(
        f"\n2. Random walk, {len(steps)} images, 10% motion noise, P_offset 0.2, P_mutation 0.001, seed {args.seed}"
    )
    print(f"  {'method':<8}{'iterations':>12}{'final cm':>10}{'final deg':>11}{'ms/step':>10}{'total s':>9}")
    cores = localizers(field, camera, args.seed)
    for name, make in cores.items():
        started = time.perf_counter()
        run = localize(make(), stamps, odom, images)
        total = time.perf_counter() - started
        summary = run_metrics(run.poses, run.covs, truth, run.compute_ms)
        iterations = "never" if summary.stays_within_from is None else str(summary.stays_within_from)
        print(
            f"  {name:<8}{iterations:>12}{100 * summary.final_position:>10.1f}"
            f"{math.degrees(summary.final_heading):>11.1f}{summary.median_ms:>10.1f}{total:>9.1f}"
        )
    if not cores:
        print("  no localizer is available yet")
    return 0


class Watcher:
    """An rclpy node of the demo itself: graph queries and message counts, never in the data path."""

    def __init__(self, methods: list[str]) -> None:
        import rclpy
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav_msgs.msg import Odometry
        from rclpy.signals import SignalHandlerOptions

        from vizloc_msgs_py.ros.node import SENSOR_QOS

        self.rclpy = rclpy
        # no rclpy signal handlers: Ctrl-C must raise KeyboardInterrupt here so the graph is stopped
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node("vizloc_demo_watcher")
        self.truth = 0
        self.poses = dict.fromkeys(methods, 0)
        self.node.create_subscription(Odometry, "/ground_truth", self._on_truth, SENSOR_QOS)
        for method in methods:
            self.node.create_subscription(
                PoseWithCovarianceStamped,
                f"/{method}/pose",
                lambda _m, k=method: self._on_pose(k),
                SENSOR_QOS,
            )

    def _on_truth(self, _msg: object) -> None:
        self.truth += 1

    def _on_pose(self, method: str) -> None:
        self.poses[method] += 1

    def spin(self, seconds: float) -> None:
        self.rclpy.spin_once(self.node, timeout_sec=seconds)

    def subscribers(self, topic: str) -> int:
        return self.node.count_subscribers(topic)

    def close(self) -> None:
        self.node.destroy_node()
        self.rclpy.try_shutdown()


def _wait(graph: Graph, watcher: Watcher, done, timeout: float, what: str) -> float:
    """Spin and watch the graph until ``done()``; DemoError after ``timeout`` seconds. Returns seconds taken."""
    started = time.monotonic()
    while not done():
        graph.check()
        if time.monotonic() - started > timeout:
            raise DemoError(f"timed out after {timeout:.0f} s waiting for {what}")
        watcher.spin(0.1)
    return time.monotonic() - started


def sim_arguments(args: argparse.Namespace) -> list[str]:
    """sim_node's ROS parameters for the run."""
    params = {
        "map": args.map,
        "scenario": args.scenario,
        "seed": args.seed,
        "steps": args.steps,
        "rate": args.rate,
        "motion_noise_trans": args.motion_noise,
        "motion_noise_rot": args.motion_noise,
        "image_noise.p_offset": args.p_offset,
        "image_noise.p_mutation": args.p_mutation,
        "log_every": 10,
        "start_delay": args.sim_delay,
    }
    out = ["--ros-args"]
    for key, value in params.items():
        out += ["-p", f"{key}:={value}"]
    return out


def run_live(args: argparse.Namespace) -> int:
    """The live pipeline; returns the exit status."""
    methods = [m for m in args.methods.split(",") if m]
    unknown = sorted(set(methods) - set(METHODS))
    if unknown or not methods:
        print(
            f"demo: error: --methods: expected some of {', '.join(METHODS)}, got {args.methods!r}",
            file=sys.stderr,
        )
        return 1
    overrides = dict(pair.split("=", 1) for pair in args.executable)
    out = Path(args.out)
    bag, report = out / "bag", out / "report"
    env = dict(os.environ)
    env.update(
        ROS_DOMAIN_ID=str(args.domain_id if args.domain_id is not None else private_domain()),
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        PYTHONUNBUFFERED="1",
    )
    os.environ.update(ROS_DOMAIN_ID=env["ROS_DOMAIN_ID"], ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    started = time.monotonic()
    watcher = None
    status = 1
    try:
        exes = {name: executable(name, overrides) for name in ("record", "sim_node", "evaluate")}
        exes.update({f"{m}_node": executable(f"{m}_node", overrides) for m in methods})
        out.mkdir(parents=True, exist_ok=True)
        print(
            f"vizloc demo: live ROS 2 pipeline on ROS_DOMAIN_ID {env['ROS_DOMAIN_ID']} (localhost), map {args.map}, "
            f"scenario {args.scenario}, {args.steps} steps at {args.rate:g} Hz, seed {args.seed}, "
            f"motion noise {args.motion_noise:g}, P_offset {args.p_offset:g}, P_mutation {args.p_mutation:g}"
        )
        with sigterm_as_interrupt(), Graph(out / "logs", env) as graph:
            watcher = Watcher(methods)
            graph.start("record", [exes["record"], str(bag), *RECORDED, "--overwrite"])
            for method in methods:
                graph.start(
                    f"{method}_node",
                    [exes[f"{method}_node"], "--ros-args", "-p", f"map:={args.map}"]
                    + (["-p", f"seed:={args.seed}"] if method == "mcl" else []),
                )
            print(
                f"  started record and {', '.join(f'{m}_node' for m in methods)}; waiting for them to subscribe"
            )
            took = _wait(
                graph,
                watcher,
                lambda: (
                    watcher.subscribers("/camera/image") >= len(methods)
                    and all(watcher.subscribers(f"/{m}/pose") >= 2 for m in methods)
                ),
                args.startup_timeout,
                "the localizers to subscribe to /camera/image and record to their poses",
            )
            print(f"  localizers ready after {took:.1f} s; starting sim_node")
            graph.start("sim_node", [exes["sim_node"], *sim_arguments(args)])
            expected = args.steps
            run_timeout = args.sim_delay + expected / args.rate + 30.0
            last = [-1]

            def progress() -> bool:
                if watcher.truth // 10 != last[0] // 10 or watcher.truth == expected:
                    if watcher.truth != last[0]:
                        counts = ", ".join(f"{m} {n}" for m, n in watcher.poses.items())
                        print(f"  step {watcher.truth}/{expected}: estimates {counts}")
                    last[0] = watcher.truth
                return watcher.truth >= expected

            _wait(graph, watcher, progress, run_timeout, f"{expected} ground-truth messages from sim_node")
            try:
                _wait(
                    graph,
                    watcher,
                    lambda: all(n >= watcher.truth for n in watcher.poses.values()),
                    args.settle_timeout,
                    "the last estimates",
                )
            except DemoError as error:
                print(f"  warning: {error}; estimates so far: {watcher.poses}")
            watcher.spin(0.3)
            for name in ["sim_node", *(f"{m}_node" for m in methods), "record"]:
                graph.stop(graph.get(name))
            graph.check()
        print(f"  graph stopped; recorded {bag}  ({graph.get('record').log_tail(1)})")
        missing = [m for m, n in watcher.poses.items() if n == 0]
        if missing:
            raise DemoError(f"no estimate arrived from {', '.join(missing)}")
        result = subprocess.run(
            [exes["evaluate"], str(bag), "--out", str(report)],
            env=env,
            capture_output=True,
            text=True,
            check=False,
        )
        print("\nevaluate:\n" + result.stdout.rstrip())
        if result.returncode != 0:
            raise DemoError(f"evaluate failed: {result.stderr.strip()}")
        if result.stderr.strip():
            print(result.stderr.rstrip())
        summary = json.loads((report / "summary.json").read_text(encoding="utf-8"))
        print("\nComparison (live, identical data for both methods):")
        for method, s in summary.items():
            iterations = "never" if s["stays_within_from"] is None else s["stays_within_from"]
            ms = "n/a" if s["ms_per_step"] is None else f"{s['ms_per_step']:.1f} ms ({s['ms_source']})"
            print(
                f"  {method:<6} localized after {iterations} iterations (of {s['steps']}), final error "
                f"{100 * s['final_position']:.1f} cm / {math.degrees(s['final_heading']):.1f} deg, per step {ms}"
            )
        print(f"\nreport: {report / 'report.md'}  (figures: {report}/*.png, TUM: {report / 'tum'})")
        print(f"bag: {bag}   node logs: {out / 'logs'}   total {time.monotonic() - started:.0f} s")
        status = 0
    except (DemoError, GraphError) as error:
        print(f"demo: error: {error}", file=sys.stderr)
    except KeyboardInterrupt:
        print("demo: interrupted; every process stopped", file=sys.stderr)
        status = 130
    finally:
        if watcher is not None:
            watcher.close()
    return status


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--offline", action="store_true", help="the in-process form (no ROS processes)")
    parser.add_argument("--map", default="robocup", help="map name or path (default robocup)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--steps", type=int, default=40, help="images in the run (default 40)")
    parser.add_argument("--scenario", default="paper", help="sim_node scenario (default paper)")
    parser.add_argument("--rate", type=float, default=2.0, help="simulator steps per second (default 2)")
    parser.add_argument(
        "--motion-noise", type=float, default=0.1, help="actuation noise fraction (default 0.1)"
    )
    parser.add_argument("--p-offset", type=float, default=0.2, help="image offset probability (default 0.2)")
    parser.add_argument("--p-mutation", type=float, default=0.001, help="pixel mutation probability (0.001)")
    parser.add_argument("--methods", default=",".join(METHODS), help="localizers to run (default bayes,mcl)")
    parser.add_argument(
        "--out", default="reports/tmp/demo", help="output directory (default reports/tmp/demo)"
    )
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: a private one)")
    parser.add_argument(
        "--sim-delay",
        type=float,
        default=4.0,
        help="seconds sim_node waits before its first step, for DDS discovery (default 4)",
    )
    parser.add_argument("--startup-timeout", type=float, default=60.0, help="seconds for the nodes to start")
    parser.add_argument("--settle-timeout", type=float, default=10.0, help="seconds for the last estimates")
    parser.add_argument(
        "--executable", action="append", default=[], metavar="NAME=PATH", help=argparse.SUPPRESS
    )  # for tests: replace an installed executable
    args = parser.parse_args(argv)
    if args.steps < 1 or args.rate <= 0:
        parser.error("--steps must be at least 1 and --rate positive")
    if any("=" not in pair for pair in args.executable):
        parser.error("--executable: expected NAME=PATH")
    return run_offline(args) if args.offline else run_live(args)


if __name__ == "__main__":
    sys.exit(main())
