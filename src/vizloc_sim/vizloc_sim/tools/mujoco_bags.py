"""Writing MuJoCo-world runs as rosbag2 MCAP bags (``make_bag --world mujoco``).

A run of :func:`vizloc_sim.worlds.mujoco_world.run` becomes a bag with, every message stamped
(header and log time) with the step's simulated stamp:

- once, at the first stamp, transient-local: ``/field_markers`` and ``/tf_static`` (the camera's
  mounting ``base_link -> camera``, ``camera_height`` up, level, looking ahead:
  :func:`vizloc_sim.tools.bags.static_tf`);
- per step, in this order: ``/odom`` (``nav_msgs/Odometry``, ``odom -> base_link``: the
  wheel-encoder odometry), ``/tf`` (that pose as ``odom -> base_link``, and the true pose as
  ``map -> base_link_truth``), ``/camera/image_raw`` (``rgb8``, ``H x W``, frame ``camera``),
  ``/camera/camera_info`` (``K`` of the field of view, principal point at the image centre,
  plumb-bob distortion of zeros, frame ``camera``), ``/ground_truth`` (``map -> base_link``: the
  physics' pose).

The metadata (rosbag2 ``custom_data``) records how it was made, as the cone bags' does: ``world``
(``mujoco``), ``map``, ``scenario``, ``seed``, ``steps``, ``generator``, ``kidnapped_steps``,
``frames`` (JSON), ``params`` (JSON of the :class:`~vizloc_sim.worlds.mujoco_world.MujocoParams`),
and the camera: ``camera.alpha`` (the horizontal field of view, radians: the field of view of the
80-pixel row a detector makes of these images, which ``localize_bag`` reads), ``camera.image_width``
and ``camera.image_height`` (pixels), ``camera.mount_height`` (metres above the floor) and
``camera.pitch`` (radians down; 0, level). ``camera.width`` and ``camera.L``, the row's, are left to
the detector. The same arguments and seed give the same messages, byte for byte, on one machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.params import flat_param_infos, params_from_dict
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_sim.simulator import SimParams
from vizloc_sim.tools.bags import LATCHED_TOPICS, Frames, run_messages
from vizloc_sim.worlds.base import WorldStep
from vizloc_sim.worlds.mjcf import Ball
from vizloc_sim.worlds.mujoco_world import MujocoParams, run

__all__ = [
    "CAMERA_IMAGE_RAW",
    "CAMERA_INFO",
    "MUJOCO_TOPICS",
    "REFERENCE_ARGUMENTS",
    "build_parser",
    "main",
    "make_mujoco_bag",
    "mujoco_metadata",
    "mujoco_odometry_messages",
    "mujoco_step_messages",
    "write_mujoco_bag",
    "write_mujoco_run",
    "write_reference_bag",
]

CAMERA_IMAGE_RAW = topics.CAMERA_IMAGE_RAW
CAMERA_INFO = topics.CAMERA_INFO
_TYPES = topics.TOPIC_TYPES

_FRAMES = Frames()  # the default frames

#: The topics of a MuJoCo bag, in the order they are declared.
MUJOCO_TOPICS = (
    topics.FIELD_MARKERS,
    topics.TF_STATIC,
    topics.ODOM,
    topics.TF,
    CAMERA_IMAGE_RAW,
    CAMERA_INFO,
    topics.GROUND_TRUTH,
)


def mujoco_step_messages(
    step: WorldStep, params: MujocoParams, stamp_ns: int | None = None, frames: Frames = _FRAMES
) -> list[tuple[str, object]]:
    """The messages of one step, ``[(topic, message)]`` in publishing order (a live node can use this).

    ``stamp_ns`` overrides the step's simulated stamp.
    """
    stamp = step.stamp_ns if stamp_ns is None else stamp_ns
    camera = frames.camera_frame_id
    m = params.model
    return [
        *mujoco_odometry_messages(step.odom, step.truth, stamp, frames),
        (CAMERA_IMAGE_RAW, messages.rgb_to_image_raw(step.image, stamp, camera)),
        (CAMERA_INFO, messages.camera_info_msg(params.camera_matrix(), m.width, m.height, stamp, camera)),
        (
            topics.GROUND_TRUTH,
            messages.pose_to_odometry(step.truth, stamp, frames.global_frame_id, frames.base_frame_id),
        ),
    ]


def mujoco_odometry_messages(
    odom: np.ndarray, truth: np.ndarray, stamp_ns: int, frames: Frames = _FRAMES
) -> list[tuple[str, object]]:
    """``/odom`` (``odom -> base_link``) and ``/tf`` (that pose, and the true pose as ``map ->
    base_link_truth``) at ``stamp_ns``: the first messages of a step, and all of a streamed control
    tick without a frame (:class:`~vizloc_sim.worlds.mujoco_world.OdometrySample`)."""
    odom_frame, base = frames.odom_frame_id, frames.base_frame_id
    tf = messages.transforms_to_tf(
        [(stamp_ns, odom_frame, base, odom), (stamp_ns, frames.global_frame_id, frames.truth_frame_id, truth)]
    )
    return [(topics.ODOM, messages.pose_to_odometry(odom, stamp_ns, odom_frame, base)), (topics.TF, tf)]


def mujoco_metadata(
    steps: Sequence[WorldStep],
    field_map: FieldMap,
    params: MujocoParams,
    *,
    map_ref: str | None = None,
    scenario: str | None = None,
    seed: int | None = None,
    frames: Frames = _FRAMES,
) -> dict[str, str]:
    """The ``custom_data`` of a MuJoCo run's bag (keys in the module docstring)."""
    m = params.model
    info = {
        "generator": "vizloc_sim",
        "world": "mujoco",
        "map": map_ref or field_map.name,
        "steps": str(len(steps)),
    }
    if scenario is not None:
        info["scenario"] = str(scenario)
    if seed is not None:
        info["seed"] = str(seed)
    info["camera.alpha"] = repr(float(m.fov))
    info["camera.image_width"] = str(int(m.width))
    info["camera.image_height"] = str(int(m.height))
    info["camera.mount_height"] = repr(float(m.camera_height))
    info["camera.pitch"] = repr(0.0)
    info["params"] = json.dumps(dataclasses.asdict(params), sort_keys=True)
    info["frames"] = json.dumps(dataclasses.asdict(frames), sort_keys=True)
    kidnapped = [str(s.index) for s in steps if s.kidnapped]
    if kidnapped:
        info["kidnapped_steps"] = ",".join(kidnapped)
    return info


def _check_mount(params: MujocoParams, frames: Frames) -> None:
    if abs(frames.camera_height - params.model.camera_height) > 1e-12:
        raise VizlocError(
            f"camera_height: the frames' {frames.camera_height:g} m is not the model's "
            f"{params.model.camera_height:g} m (the /tf_static mount must be where the images were taken)"
        )


def write_mujoco_bag(
    path: str | Path,
    steps: Sequence[WorldStep],
    field_map: FieldMap,
    params: MujocoParams,
    *,
    map_ref: str | None = None,
    scenario: str | None = None,
    seed: int | None = None,
    frames: Frames = _FRAMES,
    overwrite: bool = False,
) -> Path:
    """Write the MuJoCo run ``steps`` as a rosbag2 MCAP bag directory at ``path``; returns the path.

    Raises :class:`~vizloc_msgs_py.errors.BagError` on an existing path (unless ``overwrite``) or a
    write problem.
    """
    if not steps:
        raise ValueError("write_mujoco_bag: no steps to write")
    _check_mount(params, frames)
    info = mujoco_metadata(
        steps, field_map, params, map_ref=map_ref, scenario=scenario, seed=seed, frames=frames
    )
    path = Path(path)
    with BagWriter(path, overwrite=overwrite) as writer:
        for topic in MUJOCO_TOPICS:
            writer.add_topic(topic, _TYPES[topic], latched=topic in LATCHED_TOPICS)
        for topic, stamp_ns, msg in run_messages(
            steps, field_map, frames, lambda step: mujoco_step_messages(step, params, frames=frames)
        ):
            writer.write(topic, stamp_ns, msg)
        for key, value in info.items():
            writer.set_metadata(key, value)
    return path


def make_mujoco_bag(
    output: str | Path,
    map_ref: str,
    scenario: str,
    seed: int,
    steps: int | None = None,
    *,
    params: MujocoParams | None = None,
    frames: Frames = _FRAMES,
    balls: Sequence[Ball] = (),
    overwrite: bool = False,
    **scenario_options: Any,
) -> int:
    """Run ``scenario`` in the MuJoCo world on map ``map_ref`` from ``seed`` and write its bag at
    ``output``; returns the number of steps. The camera's height is ``frames.camera_height`` unless
    ``params`` is given (then the two must agree)."""
    if params is None:
        params = MujocoParams(
            model=dataclasses.replace(MujocoParams().model, camera_height=frames.camera_height)
        )
    _check_mount(params, frames)
    field_map = load_map(map_ref)
    run_steps = list(run(field_map, scenario, params, seed, steps, balls=balls, **scenario_options))
    write_mujoco_bag(
        output,
        run_steps,
        field_map,
        params,
        map_ref=str(map_ref),
        scenario=str(scenario),
        seed=seed,
        frames=frames,
        overwrite=overwrite,
    )
    return len(run_steps)


def write_mujoco_run(args: argparse.Namespace, field_map: FieldMap, params: SimParams, frames: Frames) -> int:
    """``make_bag --world mujoco`` (an entry of ``make_bag.WORLDS``): the run of ``args`` in the
    MuJoCo world, its bag written; returns its steps. The cone world's simulator parameters do not
    apply (the motion comes from the physics, the images from the renderer) and are refused."""
    if params != SimParams():
        raise VizlocError(
            "--world mujoco: the cone world's simulator parameters (noise, camera.*) do not apply; "
            "the MuJoCo world's motion comes from its physics"
        )
    options: dict[str, Any] = {}
    if args.start is not None:
        options["start"] = (args.start[0], args.start[1], math.radians(args.start[2]))
    if args.kidnap_step is not None:
        if args.scenario != "kidnap":
            raise VizlocError("--kidnap-step: only for --scenario kidnap")
        options["kidnap_step"] = args.kidnap_step
    return make_mujoco_bag(
        args.output,
        str(args.map),
        str(args.scenario),
        args.seed,
        args.steps,
        frames=frames,
        overwrite=args.overwrite,
        **options,
    )


#: The reference MuJoCo bag (``bags/mujoco_walk``): a short random walk on robocup (map, scenario, seed, steps).
_REFERENCE = ("robocup", "random_walk", 7, 12)
#: Its ``make_bag`` arguments after the output path (``make_bag OUT --world mujoco ...``).
REFERENCE_ARGUMENTS = (
    "--world",
    "mujoco",
    *(
        f"--{key}={value}"
        for key, value in zip(("map", "scenario", "seed", "steps"), _REFERENCE, strict=True)
    ),
)


def write_reference_bag(path: str | Path, *, overwrite: bool = True) -> int:
    """Write the reference MuJoCo bag (:data:`REFERENCE_ARGUMENTS`) at ``path``; returns its steps."""
    map_ref, scenario, seed, steps = _REFERENCE
    return make_mujoco_bag(path, map_ref, scenario, seed, steps, overwrite=overwrite)


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``python -m vizloc_sim.tools.mujoco_bags``: ``make_bag --world mujoco`` with every
    :class:`~vizloc_sim.worlds.mujoco_world.MujocoParams` field an option, and balls on the floor."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.tools.mujoco_bags",
        description="Run a scenario in the MuJoCo world and write its bag (/camera/image_raw, "
        "/camera/camera_info, /odom, /tf, /tf_static, /ground_truth, /field_markers); the same "
        "arguments and seed give the same bytes on one machine.",
    )
    parser.add_argument("output", type=Path, help="Bag directory to write (rosbag2 layout).")
    parser.add_argument("--map", default="robocup", help="Shipped map name or YAML path. Default robocup.")
    parser.add_argument(
        "--scenario", default="random_walk", help="Scenario (as make_bag). Default random_walk."
    )
    parser.add_argument("--seed", type=int, default=0, help="Seed of the scenario's draws. Default 0.")
    parser.add_argument(
        "--steps", type=int, default=None, help="Images (step 0 included). Default: the scenario's."
    )
    parser.add_argument(
        "--start",
        type=float,
        nargs=3,
        metavar=("X", "Y", "THETA_DEG"),
        default=None,
        help="Start pose: metres, metres, degrees.",
    )
    parser.add_argument("--kidnap-step", type=int, default=None, help="kidnap: the step of the kidnap.")
    parser.add_argument(
        "--ball",
        type=float,
        nargs=2,
        action="append",
        default=[],
        metavar=("X", "Y"),
        help="An orange ball (4 cm radius) lying at X, Y (a distractor); repeatable.",
    )
    parser.add_argument("--overwrite", action="store_true", help="Replace an existing bag at OUTPUT.")
    group = parser.add_argument_group("MuJoCo world parameters")
    for name, info in flat_param_infos(MujocoParams):
        kind = int if isinstance(info.default, int) and not isinstance(info.default, bool) else float
        group.add_argument(
            "--" + name.replace("_", "-"),
            dest=name,
            type=kind,
            default=None,
            metavar=kind.__name__.upper(),
            help=f"{info.description} Default {info.default:g}.".replace("%", "%%"),
        )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (1 with a one-line error on bad input)."""
    args = build_parser().parse_args(argv)
    try:
        if args.output.exists() and not args.overwrite:
            raise VizlocError(f"{args.output}: already exists (use --overwrite to replace it)")
        values = {name: getattr(args, name) for name, _ in flat_param_infos(MujocoParams)}
        params = params_from_dict(MujocoParams, {k: v for k, v in values.items() if v is not None})
        options: dict[str, Any] = {}
        if args.start is not None:
            options["start"] = (args.start[0], args.start[1], math.radians(args.start[2]))
        if args.kidnap_step is not None:
            options["kidnap_step"] = args.kidnap_step
        n = make_mujoco_bag(
            args.output,
            args.map,
            args.scenario,
            args.seed,
            args.steps,
            params=params,
            frames=Frames(camera_height=params.model.camera_height),
            balls=[Ball(x, y) for x, y in args.ball],
            overwrite=args.overwrite,
            **options,
        )
    except VizlocError as error:
        print(f"mujoco_bags: error: {error}", file=sys.stderr)
        return 1
    print(f"mujoco_bags: wrote {args.output} ({n} steps, {args.scenario} on {args.map}, seed {args.seed})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
