"""The ROS 2 node shared by both localizers: guard -> convert -> ``core.step`` -> convert -> publish.

Subscribes ``/odom`` and ``/camera/image``; on each image it takes the odometry at
the image's stamp (waiting briefly for it when the image arrives first), applies the
motion since the previous image and the observation, and publishes
``/<method>/pose`` (transient-local), ``/<method>/particles`` and ``/<method>/metrics``
(``diagnostic_msgs/DiagnosticStatus``: ``compute_ms`` of the step and the core's metrics),
all stamped as (published after) the image.
``/initialpose`` re-initialises around the given pose, ``/<method>/global_localization``
resets to "position unknown". Bad messages are logged (once per kind of problem until a
good one arrives) and dropped; the node keeps running. The cases decided here (the same
in :mod:`vizloc_msgs_py.offline`, see :func:`guard_image` and :func:`is_odom_jump`):

- an image stamp earlier than the last one processed (a simulator or bag restart):
  the filter is reset (position unknown), as AMCL does on a time jump;
- an image with the same stamp as the last one processed (a duplicate delivery):
  dropped, no pose is published for it;
- pixels holding a colour id that is not in the map's palette: treated as "no beacon"
  (set to 0) and the rest of the image is used; an unknown colour can correspond to no
  beacon of the map, and eq. 4 would otherwise charge it the full penalty against
  every pose, biasing the belief toward poses that see many beacons;
- ``/odom`` in another frame than its first message's (two odometry sources mixed):
  dropped, as the increment between poses of two frames means nothing; ``/initialpose``
  in a frame other than ``map`` (or empty): dropped;
- an odometry translation between two images longer than ``max_odom_jump`` metres
  (odometry reset, wheel slip, a teleported robot): treated as a kidnap, the filter is
  reset (position unknown) and the image is observed without motion.
"""

from __future__ import annotations

import bisect
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_srvs.srv import Empty

from vizloc_msgs_py import conversions, topics
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.motion import PoseEstimate, relative_motion
from vizloc_msgs_py.params import param
from vizloc_msgs_py.qos import POSE_QOS, SENSOR_QOS
from vizloc_msgs_py.ros_params import declare_params

__all__ = ["DriverParams", "LocalizerNode", "guard_image", "is_odom_jump"]

#: Covariance used for an ``/initialpose`` that gives none: 10 cm, 10 degrees.
_DEFAULT_INITIAL_COV = np.diag([0.1**2, 0.1**2, np.radians(10.0) ** 2])
_ODOM_HISTORY = 200


@dataclass(frozen=True)
class DriverParams:
    """Parameters of the localizer node itself (the core has its own)."""

    max_particles: int = param(500, "Most poses published on <method>/particles.", 0, 1_000_000)
    odom_wait: float = param(
        0.5, "Seconds an image waits for the odometry of its stamp before the latest is used.", 0.0, 10.0
    )
    max_odom_jump: float = param(
        2.0,
        "Odometry translation between two images beyond which the filter resets (a kidnap), m; 0 = never.",
        0.0,
        1000.0,
    )


def guard_image(image: np.ndarray, colour_ids: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """``(image with unknown colour ids set to 0, sorted unknown ids)`` for an ``(W,) uint8`` image.

    ``colour_ids`` is the map's palette (``FieldMap.colour_ids``); 0 is "no beacon".
    """
    image = np.asarray(image, dtype=np.uint8)
    known = np.zeros(256, dtype=bool)
    known[0] = True
    known[np.asarray(colour_ids, dtype=np.int64)] = True
    unknown = ~known[image]
    if not unknown.any():
        return image, []
    ids = sorted(int(v) for v in np.unique(image[unknown]))
    cleaned = image.copy()
    cleaned[unknown] = 0
    return cleaned, ids


def is_odom_jump(increment: np.ndarray, max_jump: float) -> bool:
    """Whether a robot-frame increment ``(3,)`` moves farther than ``max_jump`` metres (0 = never)."""
    return max_jump > 0.0 and float(np.hypot(increment[0], increment[1])) > max_jump


class LocalizerNode(Node):
    """A localizer node around any :class:`~vizloc_msgs_py.localizer.Localizer` core."""

    def __init__(
        self,
        method: str,
        params_cls: type,
        make_core: Callable[[FieldMap, Camera, Any], Localizer],
        node_name: str | None = None,
    ) -> None:
        super().__init__(node_name or f"{method}_node")
        self.method = method
        map_name = self.declare_parameter(
            "map", "robocup", ParameterDescriptor(description="Map: a shipped map name or a YAML path.")
        ).value
        self.field = load_map(map_name)
        self.camera = declare_params(self, Camera, "camera.")
        self.driver = declare_params(self, DriverParams)
        self.params = declare_params(self, params_cls)
        started = time.perf_counter()
        self.core = make_core(self.field, self.camera, self.params)
        self.get_logger().info(
            f"{method}: map {self.field.name} ({len(self.field.beacons)} beacons), "
            f"ready in {time.perf_counter() - started:.2f} s"
        )

        self._odom_stamps: list[int] = []
        self._odom_poses: list[np.ndarray] = []
        self._pending: list[tuple[int, np.ndarray, float]] = []
        self._last_odom: np.ndarray | None = None
        self._odom_frame: str | None = None
        self._last_stamp: int | None = None
        self._warned: set[str] = set()
        self.steps = 0

        self.pose_pub = self.create_publisher(PoseWithCovarianceStamped, f"/{method}/pose", POSE_QOS)
        self.particles_pub = self.create_publisher(PoseArray, f"/{method}/particles", SENSOR_QOS)
        self.metrics_pub = self.create_publisher(DiagnosticStatus, f"/{method}/metrics", SENSOR_QOS)
        self.create_subscription(Odometry, topics.ODOM, self._on_odom, SENSOR_QOS)
        self.create_subscription(Image, topics.CAMERA_IMAGE, self._on_image, SENSOR_QOS)
        self.create_subscription(
            PoseWithCovarianceStamped, topics.INITIAL_POSE, self._on_initial_pose, SENSOR_QOS
        )
        self.create_service(Empty, f"/{method}/global_localization", self._on_global_localization)
        self.create_timer(0.05, self._flush_pending)

    # -- guards ---------------------------------------------------------------------------
    def _warn(self, kind: str, text: str) -> None:
        if kind not in self._warned:
            self._warned.add(kind)
            self.get_logger().warning(f"{text} (dropped; further ones are not logged)")

    def _warn_once(self, kind: str, text: str) -> None:
        if kind not in self._warned:
            self._warned.add(kind)
            self.get_logger().warning(f"{text} (further ones are not logged)")

    # -- callbacks ------------------------------------------------------------------------
    def _on_odom(self, msg: Odometry) -> None:
        try:
            pose = conversions.odometry_to_pose(msg)
        except VizlocError as error:
            self._warn("odom", f"bad /odom message: {error}")
            return
        if self._odom_frame is None:
            self._odom_frame = msg.header.frame_id
        elif msg.header.frame_id != self._odom_frame:
            self._warn(
                "odom_frame", f"/odom in frame {msg.header.frame_id!r}, earlier ones in {self._odom_frame!r}"
            )
            return
        self._warned.discard("odom")
        stamp = conversions.stamp_to_ns(msg.header.stamp)
        if self._odom_stamps and stamp < self._odom_stamps[-1]:
            self._odom_stamps.clear()
            self._odom_poses.clear()
        self._odom_stamps.append(stamp)
        self._odom_poses.append(pose)
        del self._odom_stamps[:-_ODOM_HISTORY], self._odom_poses[:-_ODOM_HISTORY]
        self._flush_pending()

    def _on_image(self, msg: Image) -> None:
        try:
            image = conversions.msg_to_image(msg, self.camera.width)
        except VizlocError as error:
            self._warn("image", f"bad /camera/image message: {error}")
            return
        image, unknown = guard_image(image, self.field.colour_ids)
        if unknown:
            self._warn_once(
                "colour",
                f"/camera/image holds colour ids {unknown} not in map {self.field.name}: treated as no beacon",
            )
        self._warned.discard("image")
        self._pending.append((conversions.stamp_to_ns(msg.header.stamp), image, time.monotonic()))
        self._flush_pending()

    def _flush_pending(self) -> None:
        """Process waiting images whose odometry has arrived (or waited long enough)."""
        while self._pending:
            stamp, image, arrived = self._pending[0]
            have_odom = bool(self._odom_stamps) and self._odom_stamps[-1] >= stamp
            if not have_odom and time.monotonic() - arrived < self.driver.odom_wait:
                return
            self._pending.pop(0)
            self._process(stamp, image)

    def _odom_at(self, stamp: int) -> np.ndarray | None:
        index = bisect.bisect_right(self._odom_stamps, stamp) - 1
        if index >= 0:
            return self._odom_poses[index]
        return self._odom_poses[-1] if self._odom_poses else None

    def _process(self, stamp: int, image: np.ndarray) -> None:
        if self._last_stamp is not None and stamp == self._last_stamp:
            self._warn("duplicate", f"/camera/image stamp {stamp} ns repeats the last one processed")
            return
        self._warned.discard("duplicate")
        if self._last_stamp is not None and stamp < self._last_stamp:
            self.get_logger().warning("image stamp went backwards: time jump, resetting the filter")
            self.core.reset()
            self._last_odom = None
        odom = self._odom_at(stamp)
        if odom is None or self._last_odom is None:
            increment = np.zeros(3)
        else:
            increment = relative_motion(self._last_odom, odom)
        if is_odom_jump(increment, self.driver.max_odom_jump):
            self.get_logger().warning(
                f"odometry jumped {np.hypot(increment[0], increment[1]):.2f} m between two images "
                f"(max_odom_jump {self.driver.max_odom_jump:g} m): treated as a kidnap, resetting the filter"
            )
            self.core.reset()
            increment = np.zeros(3)
        if odom is not None:
            self._last_odom = odom
        self._last_stamp = stamp
        started = time.perf_counter()
        self.core.step(increment, image)
        compute_ms = 1000.0 * (time.perf_counter() - started)
        self.steps += 1
        estimate = self.core.estimate()
        self.pose_pub.publish(conversions.pose_to_msg(estimate.pose, estimate.cov, stamp))
        if self.driver.max_particles > 0:
            poses = self.core.particles(self.driver.max_particles)
            self.particles_pub.publish(conversions.poses_to_pose_array(poses, stamp))
        self.metrics_pub.publish(conversions.metrics_to_status(self.method, compute_ms, self.core.metrics()))
        self.on_estimate(stamp, estimate)
        if self.steps % 20 == 1:
            x, y, theta = estimate.pose
            self.get_logger().info(
                f"{self.method}: step {self.steps}, pose ({x:.3f}, {y:.3f}, {np.degrees(theta):.1f} deg)"
            )

    def on_estimate(self, stamp: int, estimate: PoseEstimate) -> None:
        """Hook for method-specific outputs after each step (the Bayes belief grid)."""

    def _on_initial_pose(self, msg: PoseWithCovarianceStamped) -> None:
        if msg.header.frame_id not in ("", topics.FRAME_MAP):
            self._warn("initialpose", f"/initialpose in frame {msg.header.frame_id!r}, expected 'map'")
            return
        try:
            pose, cov = conversions.msg_to_pose(msg)
        except VizlocError as error:
            self._warn("initialpose", f"bad /initialpose: {error}")
            return
        if not self.field.contains(pose[0], pose[1]):
            self._warn("initialpose", f"/initialpose ({pose[0]:.2f}, {pose[1]:.2f}) is outside the map")
            return
        self._warned.discard("initialpose")
        if not np.any(np.diag(cov) > 0.0):
            cov = _DEFAULT_INITIAL_COV
        self.core.initialize(pose, cov)
        self.get_logger().info(f"re-initialised around ({pose[0]:.2f}, {pose[1]:.2f})")

    def _on_global_localization(self, request: Empty.Request, response: Empty.Response) -> Empty.Response:
        self.core.reset()
        self.get_logger().info("global localization: position unknown")
        return response
