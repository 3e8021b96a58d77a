"""Writing simulated runs as rosbag2 MCAP bags (the contract of ``bags/``).

:func:`write_simulation_bag` turns the :class:`~vizloc_sim.simulator.Step` list of a
cone-camera run into a bag with these topics, every message stamped (header and log time)
with the step's simulated stamp:

- ``/field_markers`` (``visualization_msgs/MarkerArray``, transient-local) and
  ``/tf_static`` (``tf2_msgs/TFMessage``, transient-local: the camera's mounting
  ``base_link -> camera``, :attr:`Frames.camera_height` above the robot's centre, looking
  ahead): once each, at the first stamp, before anything else;
- per step, in this order: ``/odom`` (``nav_msgs/Odometry``, frame ``odom``, child
  ``base_link``: the integrated commanded motion), ``/tf`` (``tf2_msgs/TFMessage``: that
  odometry pose as ``odom -> base_link``, and the true pose as ``map -> base_link_truth``
  for evaluation and viewers), ``/camera/image`` (``mono8``, 1 x 80, colour ids),
  ``/camera/image_color`` (``rgb8``), ``/ground_truth`` (``nav_msgs/Odometry``, frame
  ``map``, child ``base_link``: the true pose).

The bag's metadata (rosbag2 ``custom_data``) records how it was made: ``map`` (as
given, a shipped map's bare name or a path, so ``localize_bag`` can load it),
``camera.alpha``/``camera.L``/``camera.width``, ``scenario``, ``seed``, ``steps``,
``params`` (JSON of the :class:`~vizloc_sim.simulator.SimParams`), ``frames`` (JSON of the
:class:`Frames`) and ``generator``. The messages depend only on the steps and the frames, so
the same run gives the same bytes.

A world's run is a sequence of messages in bag order, ``(topic, log time, message)``
(:func:`cone_world_messages` for the paper's cone camera); :func:`write_run_bag` writes any
such sequence with its topics and metadata, so a second world needs only its own sequence.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable, Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.params import check_ranges, param
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_sim.simulator import SimParams, Step

__all__ = [
    "FRAME_TRUTH",
    "LATCHED_TOPICS",
    "SIM_TOPICS",
    "Frames",
    "cone_world_messages",
    "run_messages",
    "run_metadata",
    "static_tf",
    "step_messages",
    "write_run_bag",
    "write_simulation_bag",
]

#: The frame of the true pose on ``/tf`` (``map -> base_link_truth``): beside the estimate, never in
#: the robot's own tree.
FRAME_TRUTH = "base_link_truth"

#: The topics of a simulation bag, in the order they are declared.
SIM_TOPICS = (
    topics.FIELD_MARKERS,
    topics.TF_STATIC,
    topics.ODOM,
    topics.TF,
    topics.CAMERA_IMAGE,
    topics.CAMERA_IMAGE_COLOR,
    topics.GROUND_TRUTH,
)
#: The topics written (and published) transient-local: once, for late subscribers.
LATCHED_TOPICS = frozenset({topics.FIELD_MARKERS, topics.TF_STATIC})


@dataclasses.dataclass(frozen=True)
class Frames:
    """The TF frames of a simulated run (named as the localizers' and nav2_amcl's parameters where they have them)."""

    global_frame_id: str = param(
        topics.FRAME_MAP,
        "The map frame: of /ground_truth and /field_markers, parent of the true pose on /tf.",
    )
    odom_frame_id: str = param(topics.FRAME_ODOM, "The odometry frame: of /odom, parent of the base on /tf.")
    base_frame_id: str = param(
        topics.FRAME_BASE, "The robot's frame: child of /odom, /ground_truth and of the odometry on /tf."
    )
    camera_frame_id: str = param(
        topics.FRAME_CAMERA, "The camera's frame: of the images, child of the base on /tf_static."
    )
    truth_frame_id: str = param(
        FRAME_TRUTH, "The true pose's frame on /tf, child of the map frame (for viewers and evaluation)."
    )
    camera_height: float = param(0.2, "Height of the camera above the robot's centre, metres.", 0.0, 100.0)

    def __post_init__(self) -> None:
        names = [getattr(self, f.name) for f in dataclasses.fields(self) if f.name.endswith("_frame_id")]
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name.endswith("_frame_id") and (not value or value.startswith("/") or " " in value):
                raise ParameterError(
                    f"{f.name}: a TF frame name, not empty, no leading '/' or space, got {value!r}"
                )
        if len(set(names)) != len(names):
            raise ParameterError(f"frames: every frame needs its own name, got {', '.join(names)}")
        check_ranges(self)


def static_tf(stamp_ns: int, frames: Frames = Frames()) -> Any:
    """The ``/tf_static`` message: the camera at the robot's centre, ``camera_height`` up, looking ahead."""
    return messages.transforms_to_tf(
        [(stamp_ns, frames.base_frame_id, frames.camera_frame_id, np.zeros(3))], z=frames.camera_height
    )


def step_messages(
    step: Step, field_map: FieldMap, stamp_ns: int | None = None, frames: Frames = Frames()
) -> list[tuple[str, object]]:
    """The messages of one step, ``[(topic, message)]`` in publishing order (the node uses this too).

    ``stamp_ns`` overrides the step's simulated stamp (the live node on wall-clock time).
    """
    stamp = step.stamp_ns if stamp_ns is None else stamp_ns
    odom, base = frames.odom_frame_id, frames.base_frame_id
    tf = messages.transforms_to_tf(
        [(stamp, odom, base, step.odom), (stamp, frames.global_frame_id, frames.truth_frame_id, step.truth)]
    )
    return [
        (topics.ODOM, messages.pose_to_odometry(step.odom, stamp, odom, base)),
        (topics.TF, tf),
        (topics.CAMERA_IMAGE, messages.image_to_msg(step.image, stamp, frames.camera_frame_id)),
        (
            topics.CAMERA_IMAGE_COLOR,
            messages.image_to_color_msg(step.image, field_map, stamp, frames.camera_frame_id),
        ),
        (topics.GROUND_TRUTH, messages.pose_to_odometry(step.truth, stamp, frames.global_frame_id, base)),
    ]


def run_messages(
    steps: Sequence[Any],
    field_map: FieldMap,
    frames: Frames,
    messages_of: Callable[[Any], Iterable[tuple[str, object]]],
) -> Iterator[tuple[str, int, object]]:
    """The messages of any world's run in bag order, ``(topic, log time ns, message)``: the field markers
    and the camera's mounting once, then ``messages_of(step)`` for each step (each with a ``stamp_ns``)."""
    first = steps[0].stamp_ns
    yield topics.FIELD_MARKERS, first, messages.map_to_markers(field_map, first, frames.global_frame_id)
    yield topics.TF_STATIC, first, static_tf(first, frames)
    for step in steps:
        for topic, msg in messages_of(step):
            yield topic, step.stamp_ns, msg


def cone_world_messages(
    steps: Sequence[Step], field_map: FieldMap, frames: Frames = Frames()
) -> Iterator[tuple[str, int, object]]:
    """The messages of a cone-camera run in bag order, ``(topic, log time ns, message)``."""
    return run_messages(steps, field_map, frames, lambda step: step_messages(step, field_map, frames=frames))


def run_metadata(
    steps: Sequence[Step],
    field_map: FieldMap,
    *,
    map_ref: str | None = None,
    params: SimParams | None = None,
    scenario: str | None = None,
    seed: int | None = None,
    frames: Frames = Frames(),
) -> dict[str, str]:
    """The ``custom_data`` of a simulated run's bag (the keys of :mod:`vizloc_msgs_py.ros.bag_contract`)."""
    info = {"generator": "vizloc_sim", "map": map_ref or field_map.name, "steps": str(len(steps))}
    if scenario is not None:
        info["scenario"] = str(scenario)
    if seed is not None:
        info["seed"] = str(seed)
    if params is not None:
        info["camera.alpha"] = repr(float(params.camera.alpha))
        info["camera.L"] = repr(float(params.camera.L))
        info["camera.width"] = str(int(params.camera.width))
        info["params"] = json.dumps(dataclasses.asdict(params), sort_keys=True)
    info["frames"] = json.dumps(dataclasses.asdict(frames), sort_keys=True)
    kidnapped = [str(s.index) for s in steps if s.kidnapped]
    if kidnapped:
        info["kidnapped_steps"] = ",".join(kidnapped)
    return info


def write_run_bag(
    path: str | Path,
    bag_topics: Sequence[str],
    run: Iterable[tuple[str, int, object]],
    metadata: dict[str, str],
    *,
    overwrite: bool = False,
) -> Path:
    """Write a world's messages ``(topic, log time ns, message)`` as a rosbag2 MCAP bag at ``path``.

    bag_topics : the topics, declared in this order (those of :data:`LATCHED_TOPICS` transient-local)
    metadata : the ``custom_data`` strings
    overwrite : replace an existing bag (else :class:`~vizloc_msgs_py.errors.BagError`)
    """
    path = Path(path)
    with BagWriter(path, overwrite=overwrite) as writer:
        for topic in bag_topics:
            writer.add_topic(topic, topics.TOPIC_TYPES[topic], latched=topic in LATCHED_TOPICS)
        for topic, stamp_ns, msg in run:
            writer.write(topic, stamp_ns, msg)
        for key, value in metadata.items():
            writer.set_metadata(key, value)
    return path


def write_simulation_bag(
    path: str | Path,
    steps: Sequence[Step],
    field_map: FieldMap,
    *,
    map_ref: str | None = None,
    params: SimParams | None = None,
    scenario: str | None = None,
    seed: int | None = None,
    frames: Frames = Frames(),
    overwrite: bool = False,
    metadata: dict[str, str] | None = None,
) -> Path:
    """Write the cone-camera run ``steps`` as a rosbag2 MCAP bag directory at ``path``; returns the path.

    map_ref : how to load the map again (default: ``field_map.name``)
    params, scenario, seed : recorded in the metadata when given
    frames : the TF frames and the camera's height
    overwrite : replace an existing bag (else :class:`~vizloc_msgs_py.errors.BagError`)
    metadata : extra ``custom_data`` strings

    Raises :class:`~vizloc_msgs_py.errors.BagError` on an existing path or a write problem.
    """
    if not steps:
        raise ValueError("write_simulation_bag: no steps to write")
    info = run_metadata(
        steps, field_map, map_ref=map_ref, params=params, scenario=scenario, seed=seed, frames=frames
    )
    info.update(metadata or {})
    return write_run_bag(
        path, SIM_TOPICS, cone_world_messages(steps, field_map, frames), info, overwrite=overwrite
    )
