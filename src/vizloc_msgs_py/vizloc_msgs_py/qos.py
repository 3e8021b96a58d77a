"""QoS profiles of the vizloc topics."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

__all__ = ["LATCHED_QOS", "POSE_QOS", "SENSOR_QOS"]

#: Odometry, images and ground truth: reliable, so a localizer sees every image.
SENSOR_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: Field markers and other state a late subscriber still wants (transient-local).
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Pose estimates: transient-local like AMCL's ``amcl_pose``, so a late subscriber gets the
#: latest estimates; kept 10 deep so a reliable subscriber that falls briefly behind (a
#: recorder, an evaluator under load) still receives every estimate.
POSE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
