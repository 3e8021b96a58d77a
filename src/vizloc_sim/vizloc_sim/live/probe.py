"""The demo's and the soak's own rclpy node: when each image, ground truth and pose arrives.

A :class:`Probe` subscribes (reliable, as a recorder would) to ``/camera/image``, ``/ground_truth``
and ``/<localizer>/pose`` of each localizer it is given, and keeps, by header stamp, the monotonic
arrival time (ns) of the first message of each stamp: counts, drops and image-to-pose latencies are
read from those. It never publishes: it is not in the data path. It installs no rclpy signal
handlers, so Ctrl-C raises KeyboardInterrupt in the tool and its graph is stopped.
"""

from __future__ import annotations

import time
from typing import Any

import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Image

from vizloc_msgs_py.ros.messages import stamp_to_ns
from vizloc_msgs_py.ros.node import SENSOR_QOS

__all__ = ["Probe"]


class Probe:
    """Arrival times by stamp of images, ground truth and each localizer's poses (see the module docstring)."""

    def __init__(self, name: str, localizers: list[str]) -> None:
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name)
        self.image_arrival: dict[int, int] = {}
        self.truth_arrival: dict[int, int] = {}
        self.pose_arrival: dict[str, dict[int, int]] = {n: {} for n in localizers}
        self._listen(Image, "/camera/image", self.image_arrival)
        self._listen(Odometry, "/ground_truth", self.truth_arrival)
        for localizer, arrivals in self.pose_arrival.items():
            self._listen(PoseWithCovarianceStamped, f"/{localizer}/pose", arrivals)

    def _listen(self, kind: Any, topic: str, arrivals: dict[int, int]) -> None:
        def on_message(msg: Any) -> None:
            arrivals.setdefault(stamp_to_ns(msg.header.stamp), time.monotonic_ns())

        self.node.create_subscription(kind, topic, on_message, SENSOR_QOS)

    @property
    def truths(self) -> int:
        """Ground-truth messages received."""
        return len(self.truth_arrival)

    @property
    def poses(self) -> dict[str, int]:
        """Poses received per localizer."""
        return {name: len(arrivals) for name, arrivals in self.pose_arrival.items()}

    def spin(self, seconds: float) -> None:
        rclpy.spin_once(self.node, timeout_sec=seconds)

    def subscribers(self, topic: str) -> int:
        return int(self.node.count_subscribers(topic))

    def publishers(self, topic: str) -> int:
        return int(self.node.count_publishers(topic))

    def close(self) -> None:
        self.node.destroy_node()
        rclpy.try_shutdown()
