"""``localize_bag``: run a localizer core over a recorded bag, offline, for either method.

Reads ``/odom`` and ``/camera/image`` from the input bag; for each image, takes the
odometry at the image's stamp (the latest at or before it), applies the motion since
the previous image and the observation, and writes, stamped as the input image:

- ``/<method>/pose`` (``geometry_msgs/PoseWithCovarianceStamped``),
- ``/<method>/particles`` (``geometry_msgs/PoseArray``),
- ``/<method>/metrics`` (``diagnostic_msgs/DiagnosticStatus``, ``name`` = method): the
  per-step compute time ``compute_ms`` (wall-clock milliseconds of ``core.step``) and the
  core's own metrics, as key/value strings.

The map and camera default to those recorded in the input bag's metadata (keys ``map``,
``camera.alpha``, ``camera.L``, ``camera.width``, written by ``make_bag``). The output
bag's metadata records the method, its parameters and the median step time. Ctrl-C or
SIGTERM stops early and still finalises the output bag with every estimate so far.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vizloc_msgs_py import conversions, topics
from vizloc_msgs_py.bagio import BagWriter, bag_metadata, bag_topics, read_messages
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import BagError, ParameterError, VizlocError
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.localizer_node import DriverParams, guard_image, is_odom_jump
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.motion import relative_motion
from vizloc_msgs_py.params import param_infos, params_from_dict

__all__ = ["LocalizationRun", "load_inputs", "localize", "localize_bag_main"]

METRICS_TYPE = "diagnostic_msgs/msg/DiagnosticStatus"

#: Keys of a node parameter file that configure the node, not the core (ignored here).
_NODE_ONLY = {"map", "camera", "use_sim_time"} | {info.name for info in param_infos(DriverParams)}


@dataclasses.dataclass
class LocalizationRun:
    """What one offline run produced, per image."""

    stamps: list[int]
    poses: np.ndarray  # (T, 3)
    covs: np.ndarray  # (T, 3, 3)
    compute_ms: np.ndarray  # (T,)
    metrics: list[dict[str, float]]


def load_inputs(path: str | Path) -> tuple[list[int], np.ndarray, list[tuple[int, np.ndarray]]]:
    """``(odom stamps, odom poses (M, 3), [(image stamp, image)])`` of a bag, images in stamp order."""
    available = bag_topics(path)
    for needed in (topics.ODOM, topics.CAMERA_IMAGE):
        if needed not in available:
            raise BagError(
                f"{path}: has no {needed} topic (topics: {', '.join(sorted(available)) or 'none'})"
            )
    odom: list[tuple[int, np.ndarray]] = []
    images: list[tuple[int, np.ndarray]] = []
    for message in read_messages(path, [topics.ODOM, topics.CAMERA_IMAGE]):
        stamp = conversions.stamp_to_ns(message.msg.header.stamp)
        try:
            if message.topic == topics.ODOM:
                odom.append((stamp, conversions.odometry_to_pose(message.msg)))
            else:
                images.append((stamp, conversions.msg_to_image(message.msg)))
        except VizlocError as error:
            print(f"warning: {path}: skipping {message.topic} at {stamp}: {error}", file=sys.stderr)
    if not images:
        raise BagError(f"{path}: no valid {topics.CAMERA_IMAGE} messages")
    odom.sort(key=lambda item: item[0])
    images.sort(key=lambda item: item[0])
    stamps = [s for s, _ in odom]
    poses = np.array([p for _, p in odom]).reshape(-1, 3)
    return stamps, poses, images


def localize(
    core: Localizer,
    odom_stamps: list[int],
    odom_poses: np.ndarray,
    images: list[tuple[int, np.ndarray]],
    on_step: Callable[[int, int, float], None] | None = None,
    *,
    colour_ids: np.ndarray | None = None,
    max_odom_jump: float = 0.0,
    warn: Callable[[str], None] | None = None,
) -> LocalizationRun:
    """Run ``core`` over the images; ``on_step(index, stamp, compute_ms)`` is called after each.

    The node's guards (:mod:`vizloc_msgs_py.localizer_node`) apply: an image with the stamp
    of the previous one is skipped; with ``colour_ids`` (the map's palette) unknown colour
    ids are treated as no beacon; an odometry translation longer than ``max_odom_jump``
    (0 = never) resets the core (a kidnap). ``warn(text)`` is told once per kind.
    """
    run = LocalizationRun([], np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros(0), [])
    poses, covs, times = [], [], []
    previous = None
    last_stamp = None
    warned: set[str] = set()

    def tell(kind: str, text: str) -> None:
        if warn is not None and kind not in warned:
            warned.add(kind)
            warn(text)

    for index, (stamp, image) in enumerate(images):
        if stamp == last_stamp:
            tell("duplicate", f"skipping /camera/image at {stamp}: same stamp as the previous image")
            continue
        last_stamp = stamp
        if colour_ids is not None:
            image, unknown = guard_image(image, colour_ids)
            if unknown:
                tell(
                    "colour", f"/camera/image at {stamp} holds colour ids {unknown} not in the map: no beacon"
                )
        at = int(np.searchsorted(odom_stamps, stamp, side="right")) - 1
        current = odom_poses[at] if at >= 0 else None
        if previous is None or current is None:
            increment = np.zeros(3)
        else:
            increment = relative_motion(previous, current)
        if current is not None:
            previous = current
        if is_odom_jump(increment, max_odom_jump):
            tell(
                f"jump{index}",
                f"odometry jumped {np.hypot(increment[0], increment[1]):.2f} m before the image at {stamp}: "
                "treated as a kidnap, resetting",
            )
            core.reset()
            increment = np.zeros(3)
        started = time.perf_counter()
        core.step(increment, image)
        elapsed = 1000.0 * (time.perf_counter() - started)
        estimate = core.estimate()
        run.stamps.append(stamp)
        poses.append(estimate.pose)
        covs.append(estimate.cov)
        times.append(elapsed)
        run.metrics.append(core.metrics())
        if on_step is not None:
            on_step(index, stamp, elapsed)
    run.poses = np.array(poses).reshape(-1, 3)
    run.covs = np.array(covs).reshape(-1, 3, 3)
    run.compute_ms = np.array(times)
    return run


def _read_params_file(path: str, method: str) -> dict[str, Any]:
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {}
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(f"{path}: cannot read parameter file: {error}") from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a mapping of node names")
    node = data.get(f"{method}_node", data.get("/**", next(iter(data.values()), {})))
    params = node.get("ros__parameters", node) if isinstance(node, dict) else {}
    return dict(params)


def _parse_sets(pairs: list[str]) -> dict[str, Any]:
    values: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep:
            raise ParameterError(f"-p {pair}: expected name=value")
        values[key.strip()] = yaml.safe_load(text)
    return values


def localize_bag_main(
    method: str,
    params_cls: type,
    make_core: Callable[[FieldMap, Camera, Any], Localizer],
    argv: list[str] | None = None,
) -> int:
    """The ``localize_bag`` command line of a method; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="localize_bag",
        description=f"Run the {method} localizer over a bag offline and write its estimates to a new bag "
        f"(/{method}/pose, /{method}/particles, /{method}/metrics with per-step compute_ms).",
    )
    parser.add_argument("input", help="input bag directory (needs /odom and /camera/image)")
    parser.add_argument(
        "--out", required=True, help="output bag directory (must not exist unless --overwrite)"
    )
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output bag")
    parser.add_argument("--map", help="map name or YAML path (default: the one recorded in the input bag)")
    parser.add_argument("--params-file", help=f"ROS parameter file (config/{method}.yaml format)")
    parser.add_argument(
        "-p", "--param", action="append", default=[], metavar="NAME=VALUE", help="set a core parameter"
    )
    parser.add_argument(
        "--max-particles", type=int, default=500, help="most poses per PoseArray (default 500)"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)

    interrupted = False

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    try:
        recorded = bag_metadata(args.input)
        field = load_map(args.map or recorded.get("map", "robocup"))
        camera = Camera(
            **{
                key: float(recorded[f"camera.{key}"]) if key != "width" else int(recorded[f"camera.{key}"])
                for key in ("alpha", "L", "width")
                if f"camera.{key}" in recorded
            }
        )
        values = _read_params_file(args.params_file, method) if args.params_file else {}
        values.update(_parse_sets(args.param))
        max_jump = values.get("max_odom_jump", DriverParams.max_odom_jump)
        if not isinstance(max_jump, (int, float)) or isinstance(max_jump, bool) or max_jump < 0:
            raise ParameterError(f"max_odom_jump: must be a non-negative number, got {max_jump!r}")
        values = {k: v for k, v in values.items() if k.split(".")[0] not in _NODE_ONLY}
        params = params_from_dict(params_cls, values)
        odom_stamps, odom_poses, images = load_inputs(args.input)
        started = time.perf_counter()
        core = make_core(field, camera, params)
        startup = time.perf_counter() - started
        with BagWriter(args.out, overwrite=args.overwrite) as writer:
            writer.add_topic(f"/{method}/pose", "geometry_msgs/msg/PoseWithCovarianceStamped")
            writer.add_topic(f"/{method}/particles", "geometry_msgs/msg/PoseArray")
            writer.add_topic(f"/{method}/metrics", METRICS_TYPE)
            writer.set_metadata("method", method)
            writer.set_metadata("input", str(args.input))
            writer.set_metadata("map", field.name)
            writer.set_metadata("params", json.dumps(dataclasses.asdict(params), default=str))
            writer.set_metadata("startup_s", f"{startup:.4f}")

            def write_step(index: int, stamp: int, elapsed: float) -> None:
                estimate = core.estimate()
                writer.write(
                    f"/{method}/pose", stamp, conversions.pose_to_msg(estimate.pose, estimate.cov, stamp)
                )
                if args.max_particles > 0:
                    poses = core.particles(args.max_particles)
                    writer.write(f"/{method}/particles", stamp, conversions.poses_to_pose_array(poses, stamp))
                writer.write(
                    f"/{method}/metrics",
                    stamp,
                    conversions.metrics_to_status(method, elapsed, core.metrics()),
                )
                if not args.quiet and sys.stderr.isatty():
                    print(f"\r{method}: image {index + 1}/{len(images)}", end="", file=sys.stderr)

            times: list[float] = []
            try:
                run = localize(
                    core,
                    odom_stamps,
                    odom_poses,
                    images,
                    on_step=write_step,
                    colour_ids=field.colour_ids,
                    max_odom_jump=float(max_jump),
                    warn=lambda text: print(f"warning: {args.input}: {text}", file=sys.stderr),
                )
                times = list(run.compute_ms)
            except KeyboardInterrupt:
                interrupted = True
            if times:
                writer.set_metadata("median_compute_ms", f"{float(np.median(times)):.4f}")
            count = writer.count
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted before any estimate was written", file=sys.stderr)
        return 130
    if not args.quiet and sys.stderr.isatty():
        print(file=sys.stderr)
    if interrupted:
        print(f"{method}: interrupted; {args.out} holds the {count} messages written so far", file=sys.stderr)
        return 130
    print(
        f"{method}: {len(times)} images, step median {np.median(times):.2f} ms, "
        f"p90 {np.percentile(times, 90):.2f} ms, max {np.max(times):.2f} ms, start-up {startup:.2f} s -> {args.out}"
    )
    return 0
