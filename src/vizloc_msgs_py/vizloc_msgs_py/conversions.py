"""numpy <-> ROS 2 message conversions (REP 103: metres, radians, x forward, z up).

Poses are ``(x, y, theta)``; a 3x3 covariance over ``(x, y, theta)`` maps onto the
6x6 row-major covariance of ``PoseWithCovariance`` at rows/columns 0, 1 and 5 (x, y,
yaw), the others zero. Images are ``(W,) uint8`` colour ids in a ``mono8`` message of
height 1. Stamps are integer nanoseconds. Problems with incoming messages raise
:class:`MessageError` (or :class:`~vizloc_msgs_py.errors.ImageError` for images) with
a one-line message.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, PoseArray, PoseWithCovarianceStamped, Quaternion
from nav_msgs.msg import OccupancyGrid, Odometry
from sensor_msgs.msg import Image
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from vizloc_msgs_py.errors import ImageError, VizlocError
from vizloc_msgs_py.map_model import Arc, FieldMap
from vizloc_msgs_py.topics import FRAME_BASE, FRAME_CAMERA, FRAME_MAP, FRAME_ODOM

__all__ = [
    "MessageError",
    "belief_to_grid",
    "image_to_color_msg",
    "image_to_msg",
    "map_to_markers",
    "metrics_to_status",
    "msg_to_image",
    "msg_to_pose",
    "ns_to_stamp",
    "odometry_to_pose",
    "pose_array_to_poses",
    "pose_to_msg",
    "pose_to_odometry",
    "poses_to_pose_array",
    "quaternion_to_yaw",
    "stamp_to_ns",
    "yaw_to_quaternion",
]

_POSE_AXES = (0, 1, 5)  # x, y, yaw in the 6x6 covariance
_QUATERNION_TOLERANCE = 1e-3


class MessageError(VizlocError):
    """An incoming message holds NaN/inf, a non-unit quaternion or another impossible value."""


def stamp_to_ns(stamp: Time) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def yaw_to_quaternion(theta: float) -> Quaternion:
    """A rotation by ``theta`` about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2.0), w=math.cos(theta / 2.0))


def quaternion_to_yaw(q: Quaternion, what: str = "orientation") -> float:
    """The yaw of a unit quaternion; refuses NaN/inf and non-unit quaternions."""
    values = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        raise MessageError(f"{what}: quaternion holds NaN or inf")
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > _QUATERNION_TOLERANCE:
        raise MessageError(f"{what}: quaternion is not unit length (norm {norm:.4g})")
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _pose(x: float, y: float, theta: float) -> Pose:
    return Pose(position=Point(x=float(x), y=float(y), z=0.0), orientation=yaw_to_quaternion(float(theta)))


def _planar(pose: Pose, what: str) -> np.ndarray:
    x, y = pose.position.x, pose.position.y
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(pose.position.z)):
        raise MessageError(f"{what}: position holds NaN or inf")
    return np.array([x, y, quaternion_to_yaw(pose.orientation, what)])


def image_to_msg(image: np.ndarray, stamp_ns: int, frame_id: str = FRAME_CAMERA) -> Image:
    """An ``(W,) uint8`` image of colour ids as a ``mono8`` message of height 1."""
    image = np.ascontiguousarray(image, dtype=np.uint8).reshape(-1)
    msg = Image(height=1, width=image.shape[0], encoding="mono8", is_bigendian=0, step=image.shape[0])
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.data = image.tobytes()
    return msg


def msg_to_image(msg: Image, width: int = 80) -> np.ndarray:
    """The ``(W,) uint8`` image of a ``mono8`` message; refuses any other shape or encoding."""
    if msg.encoding != "mono8":
        raise ImageError(f"image: encoding must be mono8, got {msg.encoding!r}")
    if msg.height != 1 or msg.width != width:
        raise ImageError(f"image: must be 1 x {width} pixels, got {msg.height} x {msg.width}")
    data = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    if data.shape[0] != width:
        raise ImageError(f"image: data holds {data.shape[0]} bytes, expected {width}")
    return data.copy()


def image_to_color_msg(
    image: np.ndarray, field: FieldMap, stamp_ns: int, frame_id: str = FRAME_CAMERA
) -> Image:
    """The image as ``rgb8``, each beacon pixel in its colour (for people, not localizers)."""
    lut = np.zeros((256, 3), dtype=np.uint8)
    for colour in field.colours:
        lut[colour.id] = colour.rgb
    rgb = lut[np.asarray(image, dtype=np.uint8).reshape(-1)]
    msg = Image(height=1, width=rgb.shape[0], encoding="rgb8", is_bigendian=0, step=3 * rgb.shape[0])
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.data = rgb.tobytes()
    return msg


def pose_to_msg(
    pose: np.ndarray, cov: np.ndarray, stamp_ns: int, frame_id: str = FRAME_MAP
) -> PoseWithCovarianceStamped:
    """Pose ``(3,)`` and covariance ``(3, 3)`` over ``(x, y, theta)`` as a ``PoseWithCovarianceStamped``."""
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.pose.pose = _pose(*pose)
    full = np.zeros((6, 6))
    full[np.ix_(_POSE_AXES, _POSE_AXES)] = np.asarray(cov, dtype=np.float64).reshape(3, 3)
    msg.pose.covariance = full.reshape(-1).tolist()
    return msg


def msg_to_pose(msg: PoseWithCovarianceStamped) -> tuple[np.ndarray, np.ndarray]:
    """``(pose (3,), cov (3, 3))`` of a ``PoseWithCovarianceStamped``; refuses NaN/inf."""
    pose = _planar(msg.pose.pose, "pose")
    full = np.asarray(msg.pose.covariance, dtype=np.float64)
    if full.shape != (36,) or not np.all(np.isfinite(full)):
        raise MessageError("pose: covariance must be 36 finite numbers")
    return pose, full.reshape(6, 6)[np.ix_(_POSE_AXES, _POSE_AXES)].copy()


def poses_to_pose_array(poses: np.ndarray, stamp_ns: int, frame_id: str = FRAME_MAP) -> PoseArray:
    """Poses ``(N, 3)`` as a ``PoseArray``."""
    msg = PoseArray()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    half = poses[:, 2] / 2.0
    columns = (poses[:, 0].tolist(), poses[:, 1].tolist(), np.sin(half).tolist(), np.cos(half).tolist())
    out = []
    for x, y, qz, qw in zip(*columns, strict=True):  # field by field: twice as fast as keyword construction
        pose = Pose()
        pose.position.x, pose.position.y = x, y
        pose.orientation.z, pose.orientation.w = qz, qw
        out.append(pose)
    msg.poses = out
    return msg


def pose_array_to_poses(msg: PoseArray) -> np.ndarray:
    """The ``(N, 3)`` poses of a ``PoseArray``."""
    return np.array([_planar(p, "poses") for p in msg.poses]).reshape(-1, 3)


def pose_to_odometry(
    pose: np.ndarray,
    stamp_ns: int,
    frame_id: str = FRAME_ODOM,
    child_frame_id: str = FRAME_BASE,
    cov: np.ndarray | None = None,
) -> Odometry:
    """A planar pose as ``nav_msgs/Odometry`` (twist left zero)."""
    msg = Odometry()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose = _pose(*pose)
    if cov is not None:
        full = np.zeros((6, 6))
        full[np.ix_(_POSE_AXES, _POSE_AXES)] = np.asarray(cov, dtype=np.float64).reshape(3, 3)
        msg.pose.covariance = full.reshape(-1).tolist()
    return msg


def odometry_to_pose(msg: Odometry) -> np.ndarray:
    """The planar pose ``(3,)`` of an ``Odometry``; refuses NaN/inf and non-unit quaternions."""
    return _planar(msg.pose.pose, "odometry")


def _rgba(rgb: tuple[int, int, int], alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=rgb[0] / 255.0, g=rgb[1] / 255.0, b=rgb[2] / 255.0, a=alpha)


def map_to_markers(field: FieldMap, stamp_ns: int = 0, frame_id: str = FRAME_MAP) -> MarkerArray:
    """The field as markers: the white lines (one LINE_LIST) and a coloured cylinder per beacon."""
    stamp = ns_to_stamp(stamp_ns)
    lines = Marker(ns="field_lines", id=0, type=Marker.LINE_LIST, action=Marker.ADD)
    lines.header.stamp = stamp
    lines.header.frame_id = frame_id
    lines.pose.orientation.w = 1.0
    lines.scale.x = 0.02
    lines.color = _rgba((255, 255, 255))
    for line in field.lines:
        if isinstance(line, Arc):
            angles = np.linspace(line.start, line.end, 49)
            xs = line.centre[0] + line.radius * np.cos(angles)
            ys = line.centre[1] + line.radius * np.sin(angles)
            pairs = itertools.pairwise(zip(xs, ys, strict=True))
        else:
            pairs = [(line.start, line.end)]
        for a, b in pairs:
            lines.points.append(Point(x=float(a[0]), y=float(a[1]), z=0.0))
            lines.points.append(Point(x=float(b[0]), y=float(b[1]), z=0.0))
    markers = MarkerArray(markers=[lines])
    for beacon in field.beacons:
        marker = Marker(ns="beacons", id=beacon.id, type=Marker.CYLINDER, action=Marker.ADD)
        marker.header.stamp = stamp
        marker.header.frame_id = frame_id
        marker.pose = _pose(beacon.x, beacon.y, 0.0)
        marker.pose.position.z = 0.1
        marker.scale.x = marker.scale.y = 0.08
        marker.scale.z = 0.2
        marker.color = _rgba(beacon.colour.rgb)
        markers.markers.append(marker)
    return markers


def belief_to_grid(
    prob: np.ndarray,
    resolution: float,
    stamp_ns: int,
    frame_id: str = FRAME_MAP,
    origin: tuple[float, float] = (0.0, 0.0),
) -> OccupancyGrid:
    """A belief slice ``prob : (NX, NY)`` in [0, 1] as an ``OccupancyGrid``.

    The slice is scaled by its maximum, so the most probable cell is 100 and the
    greyscale shows relative belief as in the paper's Fig. 2 (darker = less probable
    in RViz's map colour scheme).
    """
    prob = np.asarray(prob, dtype=np.float64)
    peak = float(prob.max()) if prob.size else 0.0
    scaled = np.zeros_like(prob) if peak <= 0.0 else prob / peak
    msg = OccupancyGrid()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.info.map_load_time = msg.header.stamp
    msg.info.resolution = float(resolution)
    msg.info.width = prob.shape[0]
    msg.info.height = prob.shape[1]
    msg.info.origin = _pose(origin[0], origin[1], 0.0)
    # OccupancyGrid is row-major with x fastest: index = y * width + x.
    msg.data = np.round(100.0 * scaled.T).astype(np.int8).reshape(-1).tolist()
    return msg


def metrics_to_status(method: str, compute_ms: float, metrics: dict[str, float]) -> DiagnosticStatus:
    """A localizer's per-step figures as ``diagnostic_msgs/DiagnosticStatus`` (``name`` = method).

    ``values`` holds ``compute_ms`` (wall-clock milliseconds of the step) and then the
    core's own metrics, as key/value strings (``repr`` of the float).
    """
    values = [KeyValue(key="compute_ms", value=f"{compute_ms:.4f}")]
    values += [KeyValue(key=k, value=repr(float(v))) for k, v in metrics.items()]
    return DiagnosticStatus(level=DiagnosticStatus.OK, name=method, message="", values=values)
