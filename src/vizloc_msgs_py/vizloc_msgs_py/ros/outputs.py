"""What a localizer publishes for each image, built once from arrays and serialized once.

The node and ``localize_bag`` both take their messages from :class:`Outputs`, so a bag written
offline holds exactly what the node publishes live. Per image, stamped as the image:

- ``<method>/pose``: ``geometry_msgs/PoseWithCovarianceStamped`` (transient-local live);
- ``<method>/particles``: ``geometry_msgs/PoseArray``, at most ``max_particles`` poses (MCL: the
  samples; Bayes: the most probable cells), encoded straight from the array;
- ``<method>/metrics``: ``diagnostic_msgs/DiagnosticStatus`` (``compute_ms`` of the step and the
  core's metrics);
- ``<method>/belief`` (cores with a ``belief_slice``, the grid): ``nav_msgs/OccupancyGrid``, the
  cube's slice at the estimated heading (paper Fig. 2; transient-local live).

Topic names are relative (``bayes/pose``): a node started in a namespace (``__ns:=/paper``)
publishes ``/paper/bayes/pose``; ``localize_bag --namespace paper`` writes the same names.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from vizloc_msgs_py.driver import StepRecord
from vizloc_msgs_py.geometry import PoseEstimate
from vizloc_msgs_py.ros import messages

__all__ = ["OutputTopic", "Outputs"]


@dataclass(frozen=True)
class OutputTopic:
    """One output: relative topic name, ROS type, whether it is transient-local."""

    name: str
    msgtype: str
    latched: bool = False


class Outputs:
    """The output messages of one localizer (see the module docstring)."""

    def __init__(self, method: str, max_particles: int, *, belief: bool = False, namespace: str = "") -> None:
        self.method = method
        self.max_particles = int(max_particles)
        self.belief = belief
        prefix = f"{namespace.strip('/')}/" if namespace.strip("/") else ""
        self.base = f"{prefix}{method}"
        self.pose = OutputTopic(f"{self.base}/pose", "geometry_msgs/msg/PoseWithCovarianceStamped", True)
        self.particles = OutputTopic(f"{self.base}/particles", messages.POSE_ARRAY)
        self.metrics = OutputTopic(f"{self.base}/metrics", "diagnostic_msgs/msg/DiagnosticStatus")
        self.belief_topic = OutputTopic(f"{self.base}/belief", "nav_msgs/msg/OccupancyGrid", True)

    @property
    def topics(self) -> list[OutputTopic]:
        """Every output topic, in publishing order."""
        out = [self.pose]
        if self.max_particles > 0:
            out.append(self.particles)
        out.append(self.metrics)
        if self.belief:
            out.append(self.belief_topic)
        return out

    def pose_message(self, estimate: PoseEstimate, stamp: int) -> bytes:
        """The serialized ``<method>/pose`` of ``estimate`` at ``stamp`` (ns)."""
        return messages.encode_pose(estimate.pose, estimate.cov, stamp)

    def messages(
        self, core: Any, record: StepRecord, *, pose: bool = True
    ) -> list[tuple[OutputTopic, bytes]]:
        """The serialized messages of one step of ``core`` (``record``: what the driver made of it),
        in publishing order; without the pose with ``pose=False`` (the node sends it first, alone,
        as soon as the estimate is known: :meth:`pose_message`)."""
        stamp, estimate = record.stamp, record.estimate
        out = [(self.pose, self.pose_message(estimate, stamp))] if pose else []
        if self.max_particles > 0:
            poses = core.particles(self.max_particles)
            out.append((self.particles, messages.encode_pose_array(poses, stamp)))
        out.append((self.metrics, messages.encode_status(self.method, record.compute_ms, record.metrics)))
        if self.belief:
            grid = core.belief_slice(float(estimate.pose[2]))
            out.append((self.belief_topic, messages.encode_belief_grid(grid, core.resolution, stamp)))
        return out
