"""What a localizer publishes for each image, built once from arrays and serialized once.

The node and ``localize_bag`` both take their messages from :class:`Outputs`, so a bag written
offline holds exactly what the node publishes live. Per image, stamped as the image:

- ``<method>/pose``: ``geometry_msgs/PoseWithCovarianceStamped`` (transient-local live);
- ``<method>/particles``: ``geometry_msgs/PoseArray``, at most ``max_particles`` poses (MCL: the
  samples; Bayes: the most probable cells), encoded straight from the array;
- ``<method>/metrics``: ``diagnostic_msgs/DiagnosticStatus`` (``compute_ms`` of the step and the
  core's metrics);
- ``<method>/belief`` (cores with a ``belief_slice``, the grid): ``nav_msgs/OccupancyGrid``, the
  cube's slice at the estimated heading (paper Fig. 2; transient-local live);
- ``/tf``: ``tf2_msgs/TFMessage`` holding ``map -> odom`` as nav2_amcl broadcasts it
  (:class:`TfParams`, nav2_amcl's parameter names and defaults): the transform that puts the
  odometry pose the image was stepped with at the estimate (:func:`~vizloc_msgs_py.geometry.map_to_odom`),
  stamped ``transform_tolerance`` after the image ("future-dated", so a lookup at the current time
  finds it until the next image). An estimate that is not finite gives no transform (noted once as
  the defect kind ``tf_not_finite``), nor does an image stepped without odometry (``tf_no_odom``):
  a ``/tf`` consumer never sees NaN, and the quaternion is the unit one of the heading.

An image that did not update the filter (``update_min_d``, ``update_min_a``; its record's
``reference``) gives its pose (dead-reckoned), ``/tf`` (the last update's ``map -> odom``, stamped
for this image) and its metrics (the last update's, ``compute_ms`` NaN: no filter step; one per
pose, as ``evaluate`` pairs them with the poses in order live), no particles and no belief: they
would be the last update's again, costly to build (the grid's read the cube), and nav2_amcl too
publishes its particle cloud on updates only.

Topic names are relative (``bayes/pose``): a node started in a namespace (``__ns:=/paper``)
publishes ``/paper/bayes/pose``; ``localize_bag --namespace paper`` writes the same names. ``/tf``
is absolute, as tf2's broadcasters publish it (remap ``/tf:=tf`` to keep it in a namespace).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.driver import Defects, StepRecord
from vizloc_msgs_py.errors import MessageError
from vizloc_msgs_py.geometry import PoseEstimate, map_to_odom
from vizloc_msgs_py.params import check_ranges, param
from vizloc_msgs_py.ros import messages

__all__ = ["OutputTopic", "Outputs", "TfParams"]


@dataclass(frozen=True)
class TfParams:
    """The frames and the ``map -> odom`` broadcast, with nav2_amcl's parameter names and defaults."""

    global_frame_id: str = param(
        "map", "Frame of the map: the pose's, the particles' and the parent of the map -> odom transform."
    )
    odom_frame_id: str = param("odom", "Frame of the odometry: the child of the map -> odom transform.")
    base_frame_id: str = param(
        "base_link", "Frame of the robot's body: the child of the odometry (map -> odom -> base_link)."
    )
    tf_broadcast: bool = param(True, "Publish map -> odom on /tf for each processed image.")
    transform_tolerance: float = param(
        1.0, "Seconds the map -> odom transform is future-dated past its image's stamp, s.", 0.0, 3600.0
    )

    def __post_init__(self) -> None:
        check_ranges(self)


@dataclass(frozen=True)
class OutputTopic:
    """One output: topic name (relative, or absolute for ``/tf``), ROS type, whether it is transient-local."""

    name: str
    msgtype: str
    latched: bool = False

    @property
    def path(self) -> str:
        """The topic's absolute name (as a bag records it)."""
        return "/" + self.name.lstrip("/")


class Outputs:
    """The output messages of one localizer (see the module docstring)."""

    def __init__(
        self,
        method: str,
        max_particles: int,
        *,
        belief: bool = False,
        namespace: str = "",
        tf: TfParams | None = None,
        defects: Defects | None = None,
    ) -> None:
        self.method = method
        self.max_particles = int(max_particles)
        self.belief = belief
        self.tf = TfParams() if tf is None else tf
        self.defects = Defects() if defects is None else defects
        prefix = f"{namespace.strip('/')}/" if namespace.strip("/") else ""
        self.base = f"{prefix}{method}"
        self.pose = OutputTopic(f"{self.base}/pose", "geometry_msgs/msg/PoseWithCovarianceStamped", True)
        self.particles = OutputTopic(f"{self.base}/particles", messages.POSE_ARRAY)
        self.metrics = OutputTopic(f"{self.base}/metrics", "diagnostic_msgs/msg/DiagnosticStatus")
        self.belief_topic = OutputTopic(f"{self.base}/belief", "nav_msgs/msg/OccupancyGrid", True)
        self.tf_topic = OutputTopic(topics.TF, topics.TOPIC_TYPES[topics.TF])

    @property
    def topics(self) -> list[OutputTopic]:
        """Every output topic, in publishing order (``/tf`` with ``tf_broadcast``)."""
        out = [self.pose]
        if self.tf.tf_broadcast:
            out.append(self.tf_topic)
        if self.max_particles > 0:
            out.append(self.particles)
        out.append(self.metrics)
        if self.belief:
            out.append(self.belief_topic)
        return out

    def pose_message(self, estimate: PoseEstimate, stamp: int) -> bytes:
        """The serialized ``<method>/pose`` of ``estimate`` at ``stamp`` (ns)."""
        return messages.encode_pose(estimate.pose, estimate.cov, stamp, self.tf.global_frame_id)

    def tf_message(self, estimate: PoseEstimate, odom: np.ndarray | None, stamp: int) -> bytes | None:
        """The serialized ``/tf`` (``map -> odom``) of ``estimate`` for the image of ``stamp`` (ns)
        stepped with the odometry pose ``odom`` ``(3,)``; None without ``tf_broadcast``, without
        odometry or for an estimate that is not finite (the last two noted in ``defects``)."""
        if not self.tf.tf_broadcast:
            return None
        if odom is None:
            self.defects.note("tf_no_odom", stamp, "no odometry for the image yet: no map -> odom on /tf")
            return None
        try:
            if not (np.all(np.isfinite(estimate.pose)) and np.all(np.isfinite(odom))):
                raise MessageError("the estimate or the odometry is not finite")
            msg = messages.transforms_to_tf(
                [
                    (
                        stamp + round(self.tf.transform_tolerance * 1e9),
                        self.tf.global_frame_id,
                        self.tf.odom_frame_id,
                        map_to_odom(estimate.pose, odom),
                    )
                ]
            )
        except MessageError as error:
            self.defects.note("tf_not_finite", stamp, f"no map -> odom on /tf: {error}")
            return None
        return messages.serialize(msg)

    def messages(
        self, core: Any, record: StepRecord, *, pose: bool = True
    ) -> list[tuple[OutputTopic, bytes]]:
        """The serialized messages of one step of ``core`` (``record``: what the driver made of it, with
        the odometry pose it was stepped with), in publishing order; without the pose with
        ``pose=False`` (the node sends it first, alone, as soon as the estimate is known:
        :meth:`pose_message`)."""
        stamp, estimate = record.stamp, record.estimate
        frame = self.tf.global_frame_id
        out = [(self.pose, self.pose_message(estimate, stamp))] if pose else []
        if record.reference is not None:  # dead-reckoned: the last update's map -> odom and metrics
            update_pose, update_odom = record.reference
            transform = self.tf_message(PoseEstimate(update_pose, estimate.cov), update_odom, stamp)
            out += [(self.tf_topic, transform)] if transform is not None else []
            status = messages.encode_status(self.method, float("nan"), record.metrics)
            return [*out, (self.metrics, status)]
        transform = self.tf_message(estimate, record.odom, stamp)
        if transform is not None:
            out.append((self.tf_topic, transform))
        if self.max_particles > 0:
            poses = core.particles(self.max_particles)
            out.append((self.particles, messages.encode_pose_array(poses, stamp, frame)))
        out.append((self.metrics, messages.encode_status(self.method, record.compute_ms, record.metrics)))
        if self.belief:
            grid = core.belief_slice(float(estimate.pose[2]))
            out.append((self.belief_topic, messages.encode_belief_grid(grid, core.resolution, stamp, frame)))
        return out
