"""Writing simulated runs as rosbag2 MCAP bags (the contract of ``bags/``).

:func:`write_simulation_bag` turns the :class:`~vizloc_sim.simulator.Step` list of a
run into a bag with these topics, every message stamped (header and log time) with
the step's simulated stamp:

- ``/field_markers`` (``visualization_msgs/MarkerArray``, transient-local): once, at
  the first stamp, before anything else;
- per step, in this order: ``/odom`` (``nav_msgs/Odometry``, frame ``odom``, child
  ``base_link``: the integrated commanded motion), ``/camera/image`` (``mono8``, 1 x 80,
  colour ids), ``/camera/image_color`` (``rgb8``), ``/ground_truth``
  (``nav_msgs/Odometry``, frame ``map``, child ``base_link``: the true pose).

The bag's metadata (rosbag2 ``custom_data``) records how it was made: ``map`` (as
given, a shipped map's bare name or a path, so ``localize_bag`` can load it),
``camera.alpha``/``camera.L``/``camera.width``, ``scenario``, ``seed``, ``steps``,
``params`` (JSON of the :class:`~vizloc_sim.simulator.SimParams`) and ``generator``.
The messages depend only on the steps, so the same run gives the same bytes.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from pathlib import Path

from vizloc_msgs_py import topics
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_sim.simulator import SimParams, Step

__all__ = ["SIM_TOPICS", "step_messages", "write_simulation_bag"]

#: The topics of a simulation bag, in the order they are declared.
SIM_TOPICS = (
    topics.FIELD_MARKERS,
    topics.ODOM,
    topics.CAMERA_IMAGE,
    topics.CAMERA_IMAGE_COLOR,
    topics.GROUND_TRUTH,
)


def step_messages(step: Step, field_map: FieldMap, stamp_ns: int | None = None) -> list[tuple[str, object]]:
    """The messages of one step, ``[(topic, message)]`` in publishing order (the node uses this too).

    ``stamp_ns`` overrides the step's simulated stamp (the live node on wall-clock time).
    """
    stamp = step.stamp_ns if stamp_ns is None else stamp_ns
    return [
        (topics.ODOM, messages.pose_to_odometry(step.odom, stamp, topics.FRAME_ODOM, topics.FRAME_BASE)),
        (topics.CAMERA_IMAGE, messages.image_to_msg(step.image, stamp)),
        (topics.CAMERA_IMAGE_COLOR, messages.image_to_color_msg(step.image, field_map, stamp)),
        (
            topics.GROUND_TRUTH,
            messages.pose_to_odometry(step.truth, stamp, topics.FRAME_MAP, topics.FRAME_BASE),
        ),
    ]


def write_simulation_bag(
    path: str | Path,
    steps: Sequence[Step],
    field_map: FieldMap,
    *,
    map_ref: str | None = None,
    params: SimParams | None = None,
    scenario: str | None = None,
    seed: int | None = None,
    overwrite: bool = False,
    metadata: dict[str, str] | None = None,
) -> Path:
    """Write ``steps`` as a rosbag2 MCAP bag directory at ``path``; returns the path.

    map_ref : how to load the map again (default: ``field_map.name``)
    params, scenario, seed : recorded in the metadata when given
    overwrite : replace an existing bag (else :class:`~vizloc_msgs_py.errors.BagError`)
    metadata : extra ``custom_data`` strings

    Raises :class:`~vizloc_msgs_py.errors.BagError` on an existing path or a write problem.
    """
    if not steps:
        raise ValueError("write_simulation_bag: no steps to write")
    path = Path(path)
    with BagWriter(path, overwrite=overwrite) as writer:
        for topic in SIM_TOPICS:
            writer.add_topic(topic, topics.TOPIC_TYPES[topic], latched=topic == topics.FIELD_MARKERS)
        first = steps[0].stamp_ns
        writer.write(topics.FIELD_MARKERS, first, messages.map_to_markers(field_map, first))
        for step in steps:
            for topic, msg in step_messages(step, field_map):
                writer.write(topic, step.stamp_ns, msg)
        info = {
            "generator": "vizloc_sim",
            "map": map_ref or field_map.name,
            "steps": str(len(steps)),
        }
        if scenario is not None:
            info["scenario"] = str(scenario)
        if seed is not None:
            info["seed"] = str(seed)
        if params is not None:
            info["camera.alpha"] = repr(float(params.camera.alpha))
            info["camera.L"] = repr(float(params.camera.L))
            info["camera.width"] = str(int(params.camera.width))
            info["params"] = json.dumps(dataclasses.asdict(params), sort_keys=True)
        kidnapped = [str(s.index) for s in steps if s.kidnapped]
        if kidnapped:
            info["kidnapped_steps"] = ",".join(kidnapped)
        info.update(metadata or {})
        for key, value in info.items():
            writer.set_metadata(key, value)
    return path
