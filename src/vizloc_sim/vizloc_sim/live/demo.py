"""``make demo``: the paper's and the best form of both methods, live on one simulated run, compared.

``python -m vizloc_sim.live.demo`` starts, as separate processes over DDS on a private
``ROS_DOMAIN_ID`` (discovery on this machine only):

1. ``record`` (every topic of the graph into an MCAP bag),
2. four localizers, each a node in a namespace of its own: ``bayes_node`` and ``mcl_node`` with the
   paper-faithful presets in ``/paper`` (``config/bayes_paper.yaml``, ``config/mcl_paper.yaml``) and
   with the best configurations, their defaults, in ``/best`` (``config/bayes.yaml``,
   ``config/mcl.yaml``): ``/paper/bayes/pose``, ``/best/mcl/pose``, ...; it waits until all four are
   subscribed to ``/camera/image`` (the grids precompute first) and ``record`` to their poses,
3. ``sim_node`` on the paper's hardest condition: a random walk with 30% motion noise, P_offset 0.2
   and P_mutation 0.001 (``--motion-noise`` and the other options change it),

waits for every image's estimates, stops the graph (SIGINT, as ``ros2 launch`` does), runs
``evaluate`` on the recorded bag and prints its table for the four localizers (first within,
inside after, RMSE after, final error, NEES, ...) and where the report, the error figure
(``report/errors.png``) and the TUM trajectories are. Every process it started is stopped, also on
failure, Ctrl-C or SIGTERM; it exits 1 if any node failed or a localizer published no estimate.
Output in ``--out`` (default ``reports/tmp/demo``): ``bag/``, ``logs/<process>.log``, ``params/``,
``report/``.

``--world mujoco`` (``make demo-camera``) runs the camera chain instead: ``sim_node world:=mujoco``
(physics, wheel-encoder odometry, rendered 320 x 240 ``/camera/image_raw`` with ``/camera/camera_info``,
offscreen through EGL) and ``beacon_detector``, which makes the ``/camera/image`` rows the localizers
read; by default the two best localizers (``best/bayes``, ``best/mcl``). The cone world's noise options
do not apply there (the motion noise is the physics'). The bag records the rows, not the rendered
images. The world streams in real time (``--camera-rate``, default 30 Hz: ``sim_node camera_rate:=30``,
the robot driving its ``--steps`` commands one after the other, odometry at 100 Hz), and the demo
prints, beside the table, the latency of the chain image -> row -> pose of each localizer and of
the rows (as ``soak --world mujoco`` measures it: :func:`vizloc_sim.live.soak.figures_of`) and the
frames each dropped; streaming, the bag leaves out ``/camera/detections_image`` (rgb8 at 30 Hz), so
the detector draws none. Streaming, both localizers get :data:`STREAM_UPDATE` (``update_min_d`` 5 cm,
``update_min_a`` 5 degrees: a filter update per 5 cm or 5 degrees of odometry, the frames between
dead-reckoned, as nav2_amcl does with its scans; ``--update-min-d`` and ``--update-min-a`` change them, 0
and 0 observe every frame). ``--camera-rate 0`` steps instead, one image per ``--rate`` tick.

``--offline`` runs the same four configurations in this process instead (no ROS): the experiment
runner on the same simulated run, the same table.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import yaml

from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.live.graph import (
    DemoError,
    Graph,
    GraphError,
    executable,
    private_domain,
    sigterm_as_interrupt,
)
from vizloc_sim.live.probe import Probe
from vizloc_sim.live.soak import DETECTOR, STREAM_UPDATE, figures_of, latency_lines

__all__ = ["main", "run_live", "run_offline"]

#: The localizers of the comparison: ``namespace/method``, each with its parameter file of config/.
LOCALIZERS = {
    "paper/bayes": "bayes_paper.yaml",
    "best/bayes": "bayes.yaml",
    "paper/mcl": "mcl_paper.yaml",
    "best/mcl": "mcl.yaml",
}
#: The one localizer of the four that publishes ``map -> odom`` on ``/tf`` (four would make RViz's
#: robot jump between them): the best MCL, ``mcl_node``'s own default.
TF_FROM = "best/mcl"
SIM_TOPICS = (
    "/odom",
    "/camera/image",
    "/camera/image_color",
    "/ground_truth",
    "/field_markers",
    "/tf",
    "/tf_static",
)
_OUTPUTS = ("pose", "particles", "metrics", "belief")
#: What the demo records of the MuJoCo world's camera chain (the rows, not the rendered images).
CAMERA_TOPICS = (
    "/odom",
    "/camera/image",
    "/camera/camera_info",
    "/camera/detections_image",
    "/ground_truth",
    "/field_markers",
    "/tf",
    "/tf_static",
)
#: The localizers ``--world mujoco`` runs unless told: the best configurations.
CAMERA_LOCALIZERS = ("best/bayes", "best/mcl")


def run_offline(args: argparse.Namespace) -> int:
    """The four configurations on one simulated run in this process (the experiment runner)."""
    from vizloc_sim.experiments import paper
    from vizloc_sim.experiments.conditions import Condition
    from vizloc_sim.experiments.report import stats_table
    from vizloc_sim.experiments.runner import run
    from vizloc_sim.experiments.stats import collect

    methods = tuple(m for m in paper.HEAD_TO_HEAD_METHODS if m.kind in ("bayes", "mcl"))
    condition = Condition(
        "demo",
        "the demo's run",
        methods,
        map_spec=args.map,
        scenario=args.scenario,
        steps=args.steps,
        motion_noise=args.motion_noise,
        p_offset=args.p_offset,
        p_mutation=args.p_mutation,
    )
    print(f"vizloc demo (offline, no ROS processes): {condition.describe()}, seed {args.seed}")
    results = run([condition], [args.seed], workers=1, progress=False)
    print("\n".join(stats_table(collect([condition], results))))
    return 0


def _wait(graph: Graph, watcher: Probe, done, timeout: float, what: str) -> float:
    """Spin and watch the graph until ``done()``; DemoError after ``timeout`` seconds. Returns seconds taken."""
    started = time.monotonic()
    while not done():
        graph.check()
        if time.monotonic() - started > timeout:
            raise DemoError(f"timed out after {timeout:.0f} s waiting for {what}")
        watcher.spin(0.1)
    return time.monotonic() - started


def _wait_steps(graph: Graph, watcher: Probe, args: argparse.Namespace) -> None:
    """Until sim_node's ``--steps`` images have gone out (their ground truth received)."""
    expected = args.steps
    last = [-1]

    def progress() -> bool:
        if watcher.truths // 10 != last[0] // 10 or watcher.truths == expected:
            if watcher.truths != last[0]:
                counts = ", ".join(f"{m} {n}" for m, n in watcher.poses.items())
                print(f"  image {watcher.truths}/{expected}: estimates {counts}")
            last[0] = watcher.truths
        return watcher.truths >= expected

    run_timeout = args.sim_delay + expected / args.rate + 30.0
    _wait(graph, watcher, progress, run_timeout, f"{expected} ground-truth messages from sim_node")


#: Seconds without a new frame after which a streamed run has ended.
_STREAM_END_S = 3.0


def _wait_stream(graph: Graph, watcher: Probe, args: argparse.Namespace) -> None:
    """Until the streamed run has ended (no new frame for :data:`_STREAM_END_S`), a progress line
    every 10 seconds."""
    seen = [0, time.monotonic(), time.monotonic()]  # frames, when the count last grew, last line

    def progress() -> bool:
        now = time.monotonic()
        if watcher.truths != seen[0]:
            seen[0], seen[1] = watcher.truths, now
        if now - seen[2] >= 10.0 and watcher.truths:
            counts = ", ".join(f"{m} {n}" for m, n in watcher.poses.items())
            print(f"  frame {watcher.truths}: estimates {counts}")
            seen[2] = now
        return watcher.truths > 0 and now - seen[1] > _STREAM_END_S

    run_timeout = args.sim_delay + 4.0 * args.steps + 60.0  # a command takes 1-2 s of simulated time
    _wait(graph, watcher, progress, run_timeout, f"the {args.steps} streamed steps of sim_node")


def recorded_counts(log_path: Path) -> dict[str, int]:
    """The messages per topic that ``record`` wrote, from the summary line it prints as it ends
    (``record: wrote BAG: /topic N, ...``); empty if it printed none."""
    text = log_path.read_text(encoding="utf-8", errors="replace") if log_path.exists() else ""
    lines = [line for line in text.splitlines() if line.startswith("record: wrote ")]
    if not lines:
        return {}
    counts = {}
    for item in lines[-1].rpartition(": ")[2].split(", "):
        topic, _, count = item.rpartition(" ")
        if topic.startswith("/") and count.isdigit():
            counts[topic] = int(count)
    return counts


def shortfall(watcher: Probe, counts: dict[str, int]) -> str:
    """The topics the recording holds fewer messages of than the watcher heard, as ``topic N of M``."""
    heard = {"/ground_truth": watcher.truths, **{f"/{n}/pose": k for n, k in watcher.poses.items()}}
    return ", ".join(
        f"{topic} {counts.get(topic, 0)} of {n}" for topic, n in heard.items() if counts.get(topic, 0) < n
    )


def subscribers_of(localizers: int, camera: bool, streaming: bool) -> str:
    """sim_node's ``wait_for``: the subscriptions the demo's graph makes to its outputs (the recorder's,
    the watcher's, the localizers', the detector's), so that the first step waits for all of them."""
    wanted = {"/ground_truth": 2, "/odom": localizers + 1}  # the watcher, record; the localizers, record
    if camera:
        wanted["/camera/image_raw"] = 1 + int(streaming)  # the detector (and a streamed run's watcher)
        wanted["/camera/camera_info"] = 2  # the detector, record
    else:
        wanted["/camera/image"] = localizers + 2  # the localizers, the watcher, record
    return ",".join(f"{topic}:{count}" for topic, count in wanted.items())


def sim_arguments(args: argparse.Namespace, wait_for: str = "") -> list[str]:
    """sim_node's ROS parameters for the run (``wait_for``: :func:`subscribers_of`)."""
    params: dict[str, object] = {
        "world": args.world,
        "map": args.map,
        "scenario": args.scenario,
        "seed": args.seed,
        "steps": args.steps,
        "rate": args.rate,
    }
    if args.world == "cone":  # the MuJoCo world's noise is its physics'
        params.update(
            {
                "motion_noise_trans": args.motion_noise,
                "motion_noise_rot": args.motion_noise,
                "image_noise.p_offset": args.p_offset,
                "image_noise.p_mutation": args.p_mutation,
            }
        )
    if args.world == "mujoco" and getattr(args, "camera_rate", 0.0) > 0.0:
        params["camera_rate"] = args.camera_rate
    params.update(log_every=300 if "camera_rate" in params else 10, start_delay=args.sim_delay)
    if wait_for:
        params["wait_for"] = wait_for
    out = ["--ros-args"]
    for key, value in params.items():
        out += ["-p", f"{key}:={value}"]
    return out


def params_file(name: str, config: str, out: Path, args: argparse.Namespace) -> Path:
    """The parameter file of ``namespace/method``: ``config`` of the installed package (or the source
    tree), keyed by the node's full name so that it applies in its namespace; the map and seed of the run,
    ``tf_broadcast`` on for :data:`TF_FROM` only, and :data:`STREAM_UPDATE` for a streamed camera run."""
    from vizloc_msgs_py.params import read_params_file
    from vizloc_msgs_py.paths import shipped_dir

    namespace, method = name.split("/")
    directory = shipped_dir(f"vizloc_{method}", "config", "config")
    if directory is None or not (directory / config).is_file():
        raise DemoError(f"{config}: parameter file not found (run `make setup`)")
    values = read_params_file(directory / config, f"{method}_node")
    values["map"] = args.map
    values["tf_broadcast"] = name == TF_FROM
    if args.world == "mujoco" and getattr(args, "camera_rate", 0.0) > 0.0:
        values["update_min_d"] = getattr(args, "update_min_d", STREAM_UPDATE["update_min_d"])
        values["update_min_a"] = getattr(args, "update_min_a", STREAM_UPDATE["update_min_a"])
    if method == "mcl":
        values["seed"] = args.seed
    path = out / "params" / f"{namespace}_{method}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        yaml.safe_dump({f"/{namespace}/{method}_node": {"ros__parameters": values}}), encoding="utf-8"
    )
    return path


def run_live(args: argparse.Namespace) -> int:
    """The live pipeline; returns the exit status."""
    camera = args.world == "mujoco"
    streaming = camera and args.camera_rate > 0.0
    if args.localizers is None:
        args.localizers = ",".join(CAMERA_LOCALIZERS if camera else LOCALIZERS)
    names = [n for n in args.localizers.split(",") if n]
    unknown = sorted(set(names) - set(LOCALIZERS))
    if unknown or not names:
        print(
            f"demo: error: --localizers: expected some of {', '.join(LOCALIZERS)}, got {args.localizers!r}",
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
    watcher: Probe | None = None
    status = 1
    try:
        needed = ("record", "sim_node", "evaluate", *(("beacon_detector",) if camera else ()))
        exes = {name: executable(name, overrides) for name in needed}
        methods = sorted({n.split("/")[1] for n in names})
        exes.update({f"{m}_node": executable(f"{m}_node", overrides) for m in methods})
        out.mkdir(parents=True, exist_ok=True)
        files = {name: params_file(name, LOCALIZERS[name], out, args) for name in names}
        world: tuple[str, ...] = CAMERA_TOPICS if camera else SIM_TOPICS
        if streaming:
            world = tuple(t for t in world if t != "/camera/detections_image")
        recorded = [*world, *(f"/{n}/{kind}" for n in names for kind in _OUTPUTS)]
        noise = (
            "the MuJoCo world (physics, rendered camera, beacon_detector)"
            if camera
            else f"motion noise {args.motion_noise:g}, P_offset {args.p_offset:g}, P_mutation {args.p_mutation:g}"
        )
        pace = (
            f"{args.steps} steps streamed, camera at {args.camera_rate:g} Hz"
            if streaming
            else f"{args.steps} images at {args.rate:g} Hz"
        )
        print(
            f"vizloc demo: {', '.join(names)} live on ROS_DOMAIN_ID {env['ROS_DOMAIN_ID']} (localhost); map "
            f"{args.map}, {args.scenario}, {pace}, seed {args.seed}, {noise}"
        )
        with sigterm_as_interrupt(), Graph(out / "logs", env) as graph:
            watcher = Probe("vizloc_demo_watcher", names, camera=streaming)
            graph.start("record", [exes["record"], str(bag), *recorded, "--overwrite"])
            if camera:
                detector = [exes["beacon_detector"], "--ros-args", "-p", f"map:={args.map}"]
                graph.start("beacon_detector", detector)
            for name in names:
                namespace, method = name.split("/")
                graph.start(
                    f"{namespace}_{method}_node",
                    [
                        exes[f"{method}_node"],
                        "--ros-args",
                        "-r",
                        f"__ns:=/{namespace}",
                        "--params-file",
                        str(files[name]),
                    ],
                )
            print(f"  started record and {len(names)} localizers; waiting for them to subscribe")
            took = _wait(
                graph,
                watcher,
                lambda: (
                    watcher.subscribers("/camera/image") >= len(names)
                    and all(watcher.subscribers(f"/{n}/pose") >= 2 for n in names)
                    and (not camera or watcher.subscribers("/camera/image_raw") >= 1 + int(streaming))
                ),
                args.startup_timeout,
                "the localizers to subscribe to /camera/image and record to their poses"
                + (" and beacon_detector to /camera/image_raw" if camera else ""),
            )
            ready = "localizers and beacon_detector" if camera else "localizers"
            print(f"  {ready} ready after {took:.1f} s; starting sim_node")
            wait_for = subscribers_of(len(names), camera, streaming)
            graph.start("sim_node", [exes["sim_node"], *sim_arguments(args, wait_for)])
            if streaming:
                _wait_stream(graph, watcher, args)
            else:
                _wait_steps(graph, watcher, args)
            try:
                _wait(
                    graph,
                    watcher,
                    lambda: all(n >= watcher.truths for n in watcher.poses.values()),
                    args.settle_timeout,
                    "the last estimates",
                )
            except DemoError as error:
                print(f"  warning: {error}; estimates so far: {watcher.poses}")
            watcher.spin(0.3)
            end_ns = time.monotonic_ns() + 10**10  # every frame counts: its estimates had their time
            latency = (
                {name: figures_of(watcher, name, end_ns) for name in [DETECTOR, *names]} if streaming else {}
            )
            for process in list(graph.processes):
                if process.name != "record":
                    graph.stop(process)
            graph.stop(graph.get("record"))
            graph.check()
        print(f"  graph stopped after {time.monotonic() - started:.0f} s; recorded {bag}")
        short = shortfall(watcher, recorded_counts(out / "logs" / "record.log"))
        if short:
            print(f"  warning: the recording holds fewer messages than the watcher heard: {short}")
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
        if result.returncode != 0:
            raise DemoError(f"evaluate failed: {result.stderr.strip()}")
        count = "four" if len(names) == 4 else str(len(names))
        run = "live camera run" if camera else "live run"
        print(f"\nThe {count} localizers on the same {run} (evaluate):\n" + result.stdout.rstrip())
        if result.stderr.strip():
            print(result.stderr.rstrip())
        if latency:
            print(
                "\nLatency of the chain image -> row -> pose (rendered image published by sim_node -> "
                "row / pose received; goal p99 <= 33 ms), and the frames dropped:\n"
                + "\n".join(latency_lines(latency))
            )
        print(
            f"\nerror figure: {report / 'errors.png'}   report: {report / 'report.md'}   TUM: {report / 'tum'}"
        )
        print(f"bag: {bag}   node logs: {out / 'logs'}   total {time.monotonic() - started:.0f} s")
        status = 0
    except (DemoError, GraphError, VizlocError) as error:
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
    parser.add_argument(
        "--world",
        choices=("cone", "mujoco"),
        default="cone",
        help="cone: the paper's cone camera (default); mujoco: the MuJoCo world's rendered camera and "
        "beacon_detector (make demo-camera)",
    )
    parser.add_argument("--map", default="robocup", help="map name or path (default robocup)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--steps", type=int, default=40, help="images in the run (default 40)")
    parser.add_argument("--scenario", default="random_walk", help="sim_node scenario (default random_walk)")
    parser.add_argument("--rate", type=float, default=2.0, help="simulator steps per second (default 2)")
    parser.add_argument(
        "--camera-rate",
        type=float,
        default=30.0,
        help="--world mujoco: camera frames per second of the world streamed in real time (default 30); "
        "0 steps it, one image per --rate tick",
    )
    parser.add_argument(
        "--update-min-d",
        type=float,
        default=STREAM_UPDATE["update_min_d"],
        help="--world mujoco streamed: the localizers' update_min_d, m (default 0.05; 0 with "
        "--update-min-a 0: a filter update on every frame)",
    )
    parser.add_argument(
        "--update-min-a",
        type=float,
        default=STREAM_UPDATE["update_min_a"],
        help="--world mujoco streamed: the localizers' update_min_a, rad (default 0.0873, 5 degrees)",
    )
    parser.add_argument(
        "--motion-noise",
        type=float,
        default=0.3,
        help="actuation noise fraction (default 0.3, the paper's hardest)",
    )
    parser.add_argument("--p-offset", type=float, default=0.2, help="image offset probability (default 0.2)")
    parser.add_argument("--p-mutation", type=float, default=0.001, help="pixel mutation probability (0.001)")
    parser.add_argument(
        "--localizers",
        default=None,
        help=f"namespace/method to run, comma-separated (default all four: {','.join(LOCALIZERS)}; "
        f"--world mujoco: {','.join(CAMERA_LOCALIZERS)})",
    )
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
    if args.update_min_d < 0 or args.update_min_a < 0:
        parser.error("--update-min-d and --update-min-a must be at least 0")
    if any("=" not in pair for pair in args.executable):
        parser.error("--executable: expected NAME=PATH")
    if args.offline and args.world != "cone":
        parser.error("--offline: the cone world only (the MuJoCo world runs live)")
    return run_offline(args) if args.offline else run_live(args)


if __name__ == "__main__":
    sys.exit(main())
