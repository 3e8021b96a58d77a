"""``localize_bag``: run a localizer core over a recorded bag, offline, for either method (no rclpy).

Reads ``/odom`` and ``/camera/image`` from the input bag; for each image, takes the odometry at
the image's stamp (interpolated between the odometry messages around it, as the node does),
applies the motion since the previous image and the observation
(:class:`vizloc_msgs_py.driver.Driver`, the node's loop: with ``-p update_min_d:=...`` or
``update_min_a``, an image before the robot has moved that far since the last update is
dead-reckoned, as live), and writes what the node publishes
(:class:`vizloc_msgs_py.ros.outputs.Outputs`), at the input image's stamp: ``/<method>/pose``,
``/tf`` (``map -> odom`` from the estimate and that odometry pose, future-dated by
``transform_tolerance`` as live; ``-p transform_tolerance:=0`` stamps it as the image, ``-p
tf_broadcast:=false`` leaves it out), ``/<method>/particles``, ``/<method>/metrics`` and, for the
grid, ``/<method>/belief``.

The map and camera default to those recorded in the input bag's metadata
(:mod:`vizloc_msgs_py.ros.bag_contract`); ``--map`` or ``-p map=...`` chooses another map (a
parameter file's ``map``, written for the node, does not), and the camera, the one the images were
taken with, cannot be set (``-p camera.*`` is refused). The output bag's metadata records the method, its
parameters and the median step time. Messages that cannot be used (a wrong-sized image, NaN
odometry) are skipped and summarised, one line per kind of defect with its count and first
stamp. Ctrl-C or SIGTERM stops early and still finalises the output bag with every estimate so
far.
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

from vizloc_msgs_py import topics
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import (
    Defects,
    DriverParams,
    StepRecord,
    limit_blas_threads,
    localize,
)
from vizloc_msgs_py.errors import BagError, ParameterError, VizlocError
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.params import node_values, params_from_dict, parse_assignments, read_params_file
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import BagWriter, bag_topics, read_messages
from vizloc_msgs_py.ros.outputs import Outputs, TfParams

__all__ = ["Inputs", "load_inputs", "localize_bag_main"]


@dataclasses.dataclass
class Inputs:
    """The localizer inputs of a bag, in stamp order: odometry ``(M,)`` stamps and ``(M, 3)`` poses,
    ``[(stamp, image)]``, and the defects met while reading them."""

    odom_stamps: np.ndarray
    odom_poses: np.ndarray
    images: list[tuple[int, np.ndarray]]
    defects: Defects


def load_inputs(path: str | Path, width: int = 80, defects: Defects | None = None) -> Inputs:
    """The ``/odom`` and ``/camera/image`` of a bag; unusable messages are skipped into ``defects``.

    Raises :class:`~vizloc_msgs_py.errors.BagError` when a topic is missing or no image is usable.
    """
    defects = Defects() if defects is None else defects
    available = bag_topics(path)
    for needed in (topics.ODOM, topics.CAMERA_IMAGE):
        if needed not in available:
            raise BagError(
                f"{path}: has no {needed} topic (topics: {', '.join(sorted(available)) or 'none'})"
            )
    odom: list[tuple[int, np.ndarray]] = []
    images: list[tuple[int, np.ndarray]] = []
    for message in read_messages(path, [topics.ODOM, topics.CAMERA_IMAGE]):
        stamp = messages.stamp_to_ns(message.msg.header.stamp)
        try:
            if message.topic == topics.ODOM:
                odom.append((stamp, messages.odometry_to_pose(message.msg)))
            else:
                images.append((stamp, messages.msg_to_image(message.msg, width)))
        except VizlocError as error:
            defects.note(f"bad {message.topic}", stamp, f"{message.topic} skipped: {error}")
    if not images:
        skipped = defects.count(f"bad {topics.CAMERA_IMAGE}")
        why = (
            f" ({skipped} skipped; the first: {defects.kinds[f'bad {topics.CAMERA_IMAGE}'].text})"
            if skipped
            else ""
        )
        raise BagError(f"{path}: no valid {topics.CAMERA_IMAGE} messages{why}")
    odom.sort(key=lambda item: item[0])
    images.sort(key=lambda item: item[0])
    return Inputs(
        np.array([s for s, _ in odom], dtype=np.int64),
        np.array([p for _, p in odom], dtype=np.float64).reshape(-1, 3),
        images,
        defects,
    )


def _map_choice(option: str | None, assigned: dict[str, Any]) -> str | None:
    """The map asked for by ``--map`` (``option``) or ``-p map=`` (in ``assigned``, taken out of it),
    None for the bag's own. ParameterError for both at once, or a ``-p camera.*``."""
    for key in assigned:
        if key.split(".")[0] == "camera":
            raise ParameterError(f"-p {key}: the camera is the input bag's (its images were taken with it)")
    chosen = assigned.pop("map", None)
    if chosen is not None and option is not None and str(chosen) != option:
        raise ParameterError(f"two maps given: --map {option} and -p map={chosen}")
    return option if chosen is None else str(chosen)


def localize_bag_main(
    method: str,
    defaults: Any,
    make_core: Callable[[FieldMap, Camera, Any], Localizer],
    argv: list[str] | None = None,
    *,
    belief: bool = False,
) -> int:
    """The ``localize_bag`` command line of a method; returns the exit status.

    ``defaults``: as the node's (:class:`~vizloc_msgs_py.ros.localizer_node.LocalizerNode`), the core's
    parameter dataclass or an instance of it whose values are the parameters' defaults (the best
    configuration), under ``--params-file`` and ``-p``. ``belief``: the core has ``belief_slice`` (the
    grid) and ``/<method>/belief`` is written.
    """
    params_cls, base = (defaults, None) if isinstance(defaults, type) else (type(defaults), defaults)
    parser = argparse.ArgumentParser(
        prog="localize_bag",
        description=f"Run the {method} localizer over a bag offline and write what {method}_node would publish "
        f"to a new bag (/{method}/pose, /{method}/particles, /{method}/metrics with per-step compute_ms"
        + (f", /{method}/belief" if belief else "")
        + ").",
    )
    parser.add_argument("input", help="input bag directory (needs /odom and /camera/image)")
    parser.add_argument(
        "--out", required=True, help="output bag directory (must not exist unless --overwrite)"
    )
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output bag")
    parser.add_argument("--map", help="map name or YAML path (default: the one recorded in the input bag)")
    parser.add_argument(
        "--params-file",
        help=f"ROS parameter file (config/{method}.yaml: the default, best configuration; "
        f"config/{method}_paper.yaml: the paper's)",
    )
    parser.add_argument(
        "-p",
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a parameter (NAME:=VALUE too; map as --map)",
    )
    parser.add_argument(
        "--max-particles",
        type=int,
        default=DriverParams.max_particles,
        help="most poses per PoseArray (default 500)",
    )
    parser.add_argument("--namespace", default="", help="write /<namespace>/<method>/... (default: none)")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)

    # While images are being processed, SIGINT and SIGTERM end the run after the image in progress is
    # written: raised wherever the signal lands, the interrupt could come inside a compiled call (numba's
    # dispatcher turns it into a SystemError and a traceback). Before that, they end start-up at once.
    running = [False]
    stopping = [False]

    def stop(signum: int, frame: Any) -> None:
        if not running[0]:
            raise KeyboardInterrupt
        stopping[0] = True

    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    interrupted = False
    warn = lambda text: print(f"warning: {args.input}: {text}", file=sys.stderr)  # noqa: E731
    try:
        contract = contract_of(args.input)
        assigned = parse_assignments(args.param)
        field = load_map(_map_choice(args.map, assigned) or contract.map_ref)
        values = read_params_file(args.params_file, f"{method}_node") if args.params_file else {}
        values.update(assigned)
        driver_values, rest = node_values(values, DriverParams)
        tf_values, core_values = node_values(rest, TfParams)
        driver = params_from_dict(DriverParams, driver_values)
        tf = params_from_dict(TfParams, tf_values)
        limit_blas_threads(driver.blas_threads)
        params = params_from_dict(params_cls, core_values, base=base)
        defects = Defects()
        inputs = load_inputs(args.input, contract.camera.width, defects)
        started = time.perf_counter()
        core = make_core(field, contract.camera, params)
        startup = time.perf_counter() - started
        outputs = Outputs(
            method, args.max_particles, belief=belief, namespace=args.namespace, tf=tf, defects=defects
        )
        with BagWriter(args.out, overwrite=args.overwrite) as writer:
            for topic in outputs.topics:
                writer.add_topic(topic.path, topic.msgtype, latched=topic.latched)
            writer.set_metadata("method", method)
            writer.set_metadata("input", str(args.input))
            writer.set_metadata("map", field.name)
            writer.set_metadata("params", json.dumps(dataclasses.asdict(params), default=str))
            writer.set_metadata("startup_s", f"{startup:.4f}")
            total = len(inputs.images)
            show = not args.quiet and sys.stderr.isatty()

            def write_step(record: StepRecord) -> None:
                for topic, data in outputs.messages(core, record):
                    writer.write(topic.path, record.stamp, data)
                if show:
                    print(f"\r{method}: image {record.index + 1}/{total}", end="", file=sys.stderr)
                if stopping[0]:
                    raise KeyboardInterrupt

            times: list[float] = []
            images = 0
            running[0] = True
            try:
                run = localize(
                    core,
                    inputs.odom_stamps,
                    inputs.odom_poses,
                    inputs.images,
                    on_step=write_step,
                    colour_ids=field.colour_ids,
                    max_odom_jump=driver.max_odom_jump,
                    odom_wait=driver.odom_wait,
                    defects=defects,
                    update_min_d=driver.update_min_d,
                    update_min_a=driver.update_min_a,
                )
                times = list(run.compute_ms[run.updated])
                images = len(run.stamps)
            except KeyboardInterrupt:
                interrupted = True
            finally:
                running[0] = False
            if times:
                writer.set_metadata("median_compute_ms", f"{float(np.median(times)):.4f}")
            count = writer.count
        if show:
            print(file=sys.stderr)
        for line in defects.summary():
            warn(line)
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted before any estimate was written", file=sys.stderr)
        return 130
    if interrupted:
        print(f"{method}: interrupted; {args.out} holds the {count} messages written so far", file=sys.stderr)
        return 130
    updates = f" ({len(times)} filter updates)" if len(times) < images else ""
    print(
        f"{method}: {images} images{updates}, step median {np.median(times):.2f} ms, "
        f"p90 {np.percentile(times, 90):.2f} ms, max {np.max(times):.2f} ms, start-up {startup:.2f} s -> {args.out}"
    )
    return 0
