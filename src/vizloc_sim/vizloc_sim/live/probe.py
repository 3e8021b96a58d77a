"""The demo's and the soak's own rclpy node: when each image, ground truth and pose arrives.

A :class:`Probe` subscribes (reliable, as a recorder would) to ``/camera/image``, ``/ground_truth``
and ``/<localizer>/pose`` of each localizer it is given, and keeps, by header stamp, the monotonic
arrival time (ns) of the first message of each stamp, taken when its callback runs: counts and drops
are read from those. It also keeps the middleware's own times (system clock, ns, from the message
info of each sample): when each image was published (``image_sent``) and when each pose reached this
node (``pose_received``), which do not include the time this process takes to run its callbacks;
image-to-pose latencies are read from those. With ``camera=True`` (the MuJoCo world's camera chain)
it also keeps, by stamp, when each ``/camera/image_raw`` was published and arrived (taken as raw bytes,
never decoded: only the header's stamp is read) and when each row reached it (``image_received``), so
the chain's latency runs from the rendered image sim_node published. It never publishes: it is not in the data path. It
installs no rclpy signal handlers, so Ctrl-C raises KeyboardInterrupt in the tool and its graph is
stopped.
"""

from __future__ import annotations

import struct
import time
from typing import Any

import rclpy
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Image

from vizloc_msgs_py.ros.messages import stamp_to_ns
from vizloc_msgs_py.ros.node import SENSOR_PUB_QOS

__all__ = ["Probe"]

#: The probe subscribes reliable and 100 deep, the publishers' own depth (``SENSOR_PUB_QOS``), so a
#: probe whose process stalls for a while (its tool busy on a loaded machine) still counts every message.


class Probe:
    """Arrival times by stamp of images, ground truth and each localizer's poses (see the module docstring)."""

    def __init__(self, name: str, localizers: list[str], *, camera: bool = False) -> None:
        rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
        self.node = rclpy.create_node(name)
        self._executor = SingleThreadedExecutor()  # one wait set for the probe's life
        self._executor.add_node(self.node)
        self.image_arrival: dict[int, int] = {}
        self.truth_arrival: dict[int, int] = {}
        self.pose_arrival: dict[str, dict[int, int]] = {n: {} for n in localizers}
        self.image_sent: dict[int, int] = {}
        self.pose_received: dict[str, dict[int, int]] = {n: {} for n in localizers}
        self.camera = camera
        self._heard = 0  # callbacks run
        self.image_received: dict[int, int] = {}
        self.raw_arrival: dict[int, int] = {}
        self.raw_sent: dict[int, int] = {}
        self._listen(
            Image,
            "/camera/image",
            self.image_arrival,
            self.image_sent,
            "source_timestamp",
            self.image_received,
        )
        if camera:
            self._listen_raw("/camera/image_raw", self.raw_arrival, self.raw_sent)
        self._listen(Odometry, "/ground_truth", self.truth_arrival)
        for localizer, arrivals in self.pose_arrival.items():
            self._listen(
                PoseWithCovarianceStamped,
                f"/{localizer}/pose",
                arrivals,
                self.pose_received[localizer],
                "received_timestamp",
            )

    def _listen(
        self,
        kind: Any,
        topic: str,
        arrivals: dict[int, int],
        middleware: dict[int, int] | None = None,
        which: str = "",
        received: dict[int, int] | None = None,
    ) -> None:
        """Record each stamp's callback time in ``arrivals``, the message info's ``which``
        time in ``middleware`` and its ``received_timestamp`` in ``received``."""

        def on_message(msg: Any, info: Any) -> None:
            self._heard += 1
            stamp = stamp_to_ns(msg.header.stamp)
            arrivals.setdefault(stamp, time.monotonic_ns())
            if middleware is not None:
                middleware.setdefault(stamp, int(info[which]))
            if received is not None:
                received.setdefault(stamp, int(info["received_timestamp"]))

        self.node.create_subscription(kind, topic, on_message, SENSOR_PUB_QOS)

    def _listen_raw(self, topic: str, arrivals: dict[int, int], sent: dict[int, int]) -> None:
        """As :meth:`_listen` (the publication time) for an ``Image`` taken as serialized bytes: the
        stamp from its CDR header (4 bytes of encapsulation, then ``int32 sec``, ``uint32 nanosec``,
        little-endian)."""

        def on_bytes(data: bytes, info: Any) -> None:
            self._heard += 1
            sec, nanosec = struct.unpack_from("<iI", data, 4)
            stamp = sec * 1_000_000_000 + nanosec
            arrivals.setdefault(stamp, time.monotonic_ns())
            sent.setdefault(stamp, int(info["source_timestamp"]))

        self.node.create_subscription(Image, topic, on_bytes, SENSOR_PUB_QOS, raw=True)

    @property
    def truths(self) -> int:
        """Ground-truth messages received."""
        return len(self.truth_arrival)

    @property
    def poses(self) -> dict[str, int]:
        """Poses received per localizer."""
        return {name: len(arrivals) for name, arrivals in self.pose_arrival.items()}

    def spin(self, seconds: float) -> None:
        """Run the callbacks that are ready, waiting at most ``seconds`` for the first, then every one
        that is ready after it (rclpy's ``spin_once`` runs one), so the probe keeps up with a busy graph."""
        self._executor.spin_once(timeout_sec=seconds)
        for _ in range(10_000):
            heard = self._heard
            self._executor.spin_once(timeout_sec=0.0)
            if self._heard == heard:
                return

    def subscribers(self, topic: str) -> int:
        return int(self.node.count_subscribers(topic))

    def publishers(self, topic: str) -> int:
        return int(self.node.count_publishers(topic))

    def close(self) -> None:
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()
