"""numpy <-> ROS 2 messages, through ``rosbags`` only (no rclpy): one conversion per message type.

Messages are ``rosbags`` message objects of the ROS 2 Jazzy type store (:data:`TYPESTORE`), with
the same fields as rclpy's; :func:`serialize` turns one into the CDR bytes a ROS 2 publisher
sends (alignment padding zeroed, so the same message always gives the same bytes) and
:func:`deserialize` reads them back. Bags are written from these bytes, and the live nodes
publish and take the same bytes (rclpy publishes ``bytes`` as they are and gives them to a
subscription made with ``raw=True``), so every message type is converted in one place,
here, for bags and live topics alike. The particle array is encoded straight from its
``(N, 3)`` array (:func:`encode_pose_array`, :func:`decode_pose_array`), byte for byte what
the type store's serializer gives, without building ``N`` pose objects; so are the pose with its
covariance (:func:`encode_pose`) and a localizer's per-step figures (:func:`encode_status`).

REP 103: metres, radians, x forward, z up. Poses are ``(x, y, theta)``; a 3x3 covariance over
``(x, y, theta)`` maps onto the 6x6 row-major covariance of ``PoseWithCovariance`` at
rows/columns 0, 1 and 5 (x, y, yaw), the others zero. Images are ``(W,) uint8`` colour ids in
a ``mono8`` message of height 1. Stamps are integer nanoseconds. A message holding an
impossible value raises :class:`~vizloc_msgs_py.errors.MessageError` (an image of the wrong
shape or encoding :class:`~vizloc_msgs_py.errors.ImageError`) with a one-line message.
"""

from __future__ import annotations

import functools
import itertools
import math
import struct
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore

from vizloc_msgs_py.errors import ImageError, MessageError
from vizloc_msgs_py.map_model import Arc, FieldMap
from vizloc_msgs_py.topics import FRAME_BASE, FRAME_CAMERA, FRAME_MAP, FRAME_ODOM

__all__ = [
    "POSE_ARRAY",
    "TYPESTORE",
    "belief_to_grid",
    "camera_info_msg",
    "clock_msg",
    "decode_pose_array",
    "deserialize",
    "encode_belief_grid",
    "encode_pose",
    "encode_pose_array",
    "encode_status",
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
    "rgb_to_image_raw",
    "serialize",
    "stamp_to_ns",
    "status_to_metrics",
    "tf_to_transforms",
    "transforms_to_tf",
    "yaw_to_quaternion",
]

#: The ROS 2 Jazzy message types, as ``rosbags`` knows them.
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_T = TYPESTORE.types
Time = _T["builtin_interfaces/msg/Time"]
Header = _T["std_msgs/msg/Header"]
ColorRGBA = _T["std_msgs/msg/ColorRGBA"]
Point = _T["geometry_msgs/msg/Point"]
Quaternion = _T["geometry_msgs/msg/Quaternion"]
Vector3 = _T["geometry_msgs/msg/Vector3"]
Pose = _T["geometry_msgs/msg/Pose"]
PoseWithCovariance = _T["geometry_msgs/msg/PoseWithCovariance"]
PoseWithCovarianceStamped = _T["geometry_msgs/msg/PoseWithCovarianceStamped"]
PoseArray = _T["geometry_msgs/msg/PoseArray"]
Twist = _T["geometry_msgs/msg/Twist"]
TwistWithCovariance = _T["geometry_msgs/msg/TwistWithCovariance"]
Odometry = _T["nav_msgs/msg/Odometry"]
MapMetaData = _T["nav_msgs/msg/MapMetaData"]
OccupancyGrid = _T["nav_msgs/msg/OccupancyGrid"]
Image = _T["sensor_msgs/msg/Image"]
Marker = _T["visualization_msgs/msg/Marker"]
MarkerArray = _T["visualization_msgs/msg/MarkerArray"]
KeyValue = _T["diagnostic_msgs/msg/KeyValue"]
DiagnosticStatus = _T["diagnostic_msgs/msg/DiagnosticStatus"]
Clock = _T["rosgraph_msgs/msg/Clock"]
Duration = _T["builtin_interfaces/msg/Duration"]
Transform = _T["geometry_msgs/msg/Transform"]
TransformStamped = _T["geometry_msgs/msg/TransformStamped"]
TFMessage = _T["tf2_msgs/msg/TFMessage"]

POSE_ARRAY = "geometry_msgs/msg/PoseArray"

# Constants of the message definitions (visualization_msgs/Marker, diagnostic_msgs/DiagnosticStatus).
_ADD: int = getattr(Marker, "ADD")  # noqa: B009 - the type store's classes carry them untyped
_LINE_LIST: int = getattr(Marker, "LINE_LIST")  # noqa: B009
_CYLINDER: int = getattr(Marker, "CYLINDER")  # noqa: B009
_OK: int = getattr(DiagnosticStatus, "OK")  # noqa: B009

_POSE_AXES = (0, 1, 5)  # x, y, yaw in the 6x6 covariance
#: The flat indices of the 3x3 (x, y, yaw) block in the row-major 6x6 covariance.
_POSE_BLOCK = np.array([6 * i + j for i in _POSE_AXES for j in _POSE_AXES])
_QUATERNION_TOLERANCE = 1e-3
_CDR_LE = b"\x00\x01\x00\x00"  # CDR encapsulation header: plain CDR, little endian


def serialize(msg: Any) -> bytes:
    """The CDR bytes of a message object (its type from ``__msgtype__``)."""
    return bytes(TYPESTORE.serialize_cdr(msg, msg.__msgtype__))


def deserialize(data: bytes | memoryview, msgtype: str) -> Any:
    """The message object of CDR bytes of type ``msgtype`` (``sensor_msgs/msg/Image``).

    Raises :class:`MessageError` when the bytes do not decode as that type.
    """
    try:
        return TYPESTORE.deserialize_cdr(data, msgtype)
    except Exception as error:  # rosbags raises several types for bytes of the wrong shape
        raise MessageError(f"{msgtype}: bytes do not decode ({type(error).__name__})") from None


# -- stamps and angles ---------------------------------------------------------------------------


def stamp_to_ns(stamp: Any) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def ns_to_stamp(ns: int) -> Any:
    """Integer nanoseconds as a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def _header(stamp_ns: int, frame_id: str) -> Any:
    return Header(stamp=ns_to_stamp(stamp_ns), frame_id=frame_id)


def yaw_to_quaternion(theta: float) -> Any:
    """A rotation by ``theta`` about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2.0), w=math.cos(theta / 2.0))


def quaternion_to_yaw(q: Any, what: str = "orientation") -> float:
    """The yaw of a unit quaternion; refuses NaN/inf and non-unit quaternions."""
    values = (q.x, q.y, q.z, q.w)
    if not all(math.isfinite(v) for v in values):
        raise MessageError(f"{what}: quaternion holds NaN or inf")
    norm = math.sqrt(sum(v * v for v in values))
    if abs(norm - 1.0) > _QUATERNION_TOLERANCE:
        raise MessageError(f"{what}: quaternion is not unit length (norm {norm:.4g})")
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _pose(x: float, y: float, theta: float) -> Any:
    return Pose(position=Point(x=float(x), y=float(y), z=0.0), orientation=yaw_to_quaternion(float(theta)))


def _planar(pose: Any, what: str) -> np.ndarray:
    x, y = pose.position.x, pose.position.y
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(pose.position.z)):
        raise MessageError(f"{what}: position holds NaN or inf")
    return np.array([x, y, quaternion_to_yaw(pose.orientation, what)])


def _covariance36(cov: np.ndarray | None) -> np.ndarray:
    full = np.zeros(36)
    if cov is not None:
        full[_POSE_BLOCK] = np.asarray(cov, dtype=np.float64).reshape(9)
    return full


def clock_msg(stamp_ns: int) -> Any:
    """``rosgraph_msgs/Clock`` at ``stamp_ns``."""
    return Clock(clock=ns_to_stamp(stamp_ns))


# -- images ------------------------------------------------------------------------------------


def image_to_msg(image: np.ndarray, stamp_ns: int, frame_id: str = FRAME_CAMERA) -> Any:
    """An ``(W,) uint8`` image of colour ids as a ``mono8`` message of height 1."""
    image = np.ascontiguousarray(image, dtype=np.uint8).reshape(-1)
    return Image(
        header=_header(stamp_ns, frame_id),
        height=1,
        width=image.shape[0],
        encoding="mono8",
        is_bigendian=0,
        step=image.shape[0],
        data=image.copy(),
    )


def msg_to_image(msg: Any, width: int = 80) -> np.ndarray:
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
) -> Any:
    """The image as ``rgb8``, each beacon pixel in its colour (for people, not localizers)."""
    lut = np.zeros((256, 3), dtype=np.uint8)
    for colour in field.colours:
        lut[colour.id] = colour.rgb
    rgb = lut[np.asarray(image, dtype=np.uint8).reshape(-1)]
    return Image(
        header=_header(stamp_ns, frame_id),
        height=1,
        width=rgb.shape[0],
        encoding="rgb8",
        is_bigendian=0,
        step=3 * rgb.shape[0],
        data=rgb.reshape(-1).copy(),
    )


# -- poses ---------------------------------------------------------------------------------------


def pose_to_msg(pose: np.ndarray, cov: np.ndarray, stamp_ns: int, frame_id: str = FRAME_MAP) -> Any:
    """Pose ``(3,)`` and covariance ``(3, 3)`` over ``(x, y, theta)`` as a ``PoseWithCovarianceStamped``."""
    return PoseWithCovarianceStamped(
        header=_header(stamp_ns, frame_id),
        pose=PoseWithCovariance(pose=_pose(*pose), covariance=_covariance36(cov)),
    )


def msg_to_pose(msg: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(pose (3,), cov (3, 3))`` of a ``PoseWithCovarianceStamped``; refuses NaN/inf."""
    pose = _planar(msg.pose.pose, "pose")
    full = np.asarray(msg.pose.covariance, dtype=np.float64)
    if full.shape != (36,) or not np.all(np.isfinite(full)):
        raise MessageError("pose: covariance must be 36 finite numbers")
    return pose, full.reshape(6, 6)[np.ix_(_POSE_AXES, _POSE_AXES)].copy()


def pose_to_odometry(
    pose: np.ndarray,
    stamp_ns: int,
    frame_id: str = FRAME_ODOM,
    child_frame_id: str = FRAME_BASE,
    cov: np.ndarray | None = None,
) -> Any:
    """A planar pose as ``nav_msgs/Odometry`` (twist left zero)."""
    zero = Vector3(x=0.0, y=0.0, z=0.0)
    return Odometry(
        header=_header(stamp_ns, frame_id),
        child_frame_id=child_frame_id,
        pose=PoseWithCovariance(pose=_pose(*pose), covariance=_covariance36(cov)),
        twist=TwistWithCovariance(twist=Twist(linear=zero, angular=zero), covariance=np.zeros(36)),
    )


def odometry_to_pose(msg: Any) -> np.ndarray:
    """The planar pose ``(3,)`` of an ``Odometry``; refuses NaN/inf and non-unit quaternions."""
    return _planar(msg.pose.pose, "odometry")


def transforms_to_tf(transforms: list[tuple[int, str, str, np.ndarray]], z: float = 0.0) -> Any:
    """``tf2_msgs/TFMessage`` of planar transforms ``(stamp_ns, parent, child, (x, y, theta))``.

    ``z`` lifts every child frame (a camera's mounting height); refuses a transform holding NaN or
    inf (MessageError), so a ``/tf`` consumer never sees one.
    """
    stamped = []
    for stamp_ns, parent, child, pose in transforms:
        x, y, theta = (float(v) for v in pose)
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(theta)):
            raise MessageError(f"transform {parent} -> {child}: holds NaN or inf")
        transform = Transform(translation=Vector3(x=x, y=y, z=float(z)), rotation=yaw_to_quaternion(theta))
        stamped.append(
            TransformStamped(header=_header(stamp_ns, parent), child_frame_id=child, transform=transform)
        )
    return TFMessage(transforms=stamped)


def tf_to_transforms(msg: Any) -> list[tuple[int, str, str, np.ndarray]]:
    """The planar transforms ``(stamp_ns, parent, child, (x, y, theta))`` of a ``TFMessage``
    (z and any tilt left out); refuses NaN/inf and non-unit quaternions."""
    out = []
    for t in msg.transforms:
        v = t.transform.translation
        if not all(math.isfinite(c) for c in (v.x, v.y, v.z)):
            raise MessageError(f"transform {t.header.frame_id} -> {t.child_frame_id}: holds NaN or inf")
        theta = quaternion_to_yaw(
            t.transform.rotation, f"transform {t.header.frame_id} -> {t.child_frame_id}"
        )
        out.append(
            (stamp_to_ns(t.header.stamp), t.header.frame_id, t.child_frame_id, np.array([v.x, v.y, theta]))
        )
    return out


def poses_to_pose_array(poses: np.ndarray, stamp_ns: int, frame_id: str = FRAME_MAP) -> Any:
    """Poses ``(N, 3)`` as a ``PoseArray`` object (for bytes, :func:`encode_pose_array` is faster)."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    return PoseArray(header=_header(stamp_ns, frame_id), poses=[_pose(*p) for p in poses])


def pose_array_to_poses(msg: Any) -> np.ndarray:
    """The ``(N, 3)`` poses of a ``PoseArray`` object."""
    return np.array([_planar(p, "poses") for p in msg.poses]).reshape(-1, 3)


def _cdr_header(stamp_ns: int, frame_id: str) -> bytearray:
    """Encapsulation header and ``std_msgs/Header`` in CDR (offsets count from after the 4 header bytes)."""
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    name = frame_id.encode("utf-8") + b"\x00"
    return bytearray(_CDR_LE + struct.pack("<iiI", sec, nanosec, len(name)) + name)


def _pad(buffer: bytearray, alignment: int) -> None:
    buffer.extend(b"\x00" * (-(len(buffer) - 4) % alignment))


def encode_pose_array(poses: np.ndarray, stamp_ns: int, frame_id: str = FRAME_MAP) -> bytes:
    """The CDR bytes of the ``PoseArray`` of poses ``(N, 3)``, straight from the array.

    Equal, byte for byte, to ``serialize(poses_to_pose_array(poses, stamp_ns, frame_id))``.
    """
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    out = _cdr_header(stamp_ns, frame_id)
    _pad(out, 4)
    out.extend(struct.pack("<I", poses.shape[0]))
    if poses.shape[0]:
        _pad(out, 8)
        body = np.zeros((poses.shape[0], 7))
        body[:, 0:2] = poses[:, 0:2]
        half = 0.5 * poses[:, 2]
        body[:, 5] = np.sin(half)
        body[:, 6] = np.cos(half)
        out.extend(body.astype("<f8", copy=False).tobytes())  # a copy on big-endian machines only
    return bytes(out)


def encode_pose(pose: np.ndarray, cov: np.ndarray, stamp_ns: int, frame_id: str = FRAME_MAP) -> bytes:
    """The CDR bytes of the ``PoseWithCovarianceStamped`` of pose ``(3,)`` and covariance ``(3, 3)``,
    straight from the arrays. Equal, byte for byte, to ``serialize(pose_to_msg(pose, cov, stamp_ns, frame_id))``.
    """
    x, y, theta = (float(v) for v in np.asarray(pose, dtype=np.float64).reshape(3))
    out = _cdr_header(stamp_ns, frame_id)
    _pad(out, 8)
    out.extend(struct.pack("<7d", x, y, 0.0, 0.0, 0.0, math.sin(theta / 2.0), math.cos(theta / 2.0)))
    out.extend(_covariance36(cov).astype("<f8").tobytes())
    return bytes(out)


def decode_pose_array(data: bytes | memoryview) -> tuple[int, np.ndarray]:
    """``(stamp_ns, poses (N, 3))`` of the CDR bytes of a ``PoseArray``, straight into an array.

    Raises :class:`MessageError` on bytes too short for what they announce or on a pose that
    is not planar-finite (NaN/inf, a non-unit quaternion).
    """
    data = bytes(data)
    try:
        sec, nanosec, length = struct.unpack_from("<iiI", data, 4)
        at = 16 + length
        at += -(at - 4) % 4
        (count,) = struct.unpack_from("<I", data, at)
        at += 4
        if count:
            at += -(at - 4) % 8
        body = np.frombuffer(data, dtype="<f8", count=7 * count, offset=at).reshape(count, 7)
    except (struct.error, ValueError):
        raise MessageError("poses: PoseArray bytes are cut short") from None
    q = body[:, 3:7]
    if not (
        np.all(np.isfinite(body)) and np.all(np.abs(np.linalg.norm(q, axis=1) - 1.0) <= _QUATERNION_TOLERANCE)
    ):
        raise MessageError("poses: a pose holds NaN/inf or a non-unit quaternion")
    qx, qy, qz, qw = q.T
    yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return sec * 1_000_000_000 + nanosec, np.column_stack([body[:, 0], body[:, 1], yaw])


# -- the map, the belief, the metrics -------------------------------------------------------------


def _rgba(rgb: tuple[int, int, int], alpha: float = 1.0) -> Any:
    return ColorRGBA(r=rgb[0] / 255.0, g=rgb[1] / 255.0, b=rgb[2] / 255.0, a=alpha)


def _marker(ns: str, marker_id: int, kind: int, stamp_ns: int, frame_id: str, **fields: Any) -> Any:
    values: dict[str, Any] = {
        "header": _header(stamp_ns, frame_id),
        "ns": ns,
        "id": marker_id,
        "type": kind,
        "action": _ADD,
        "pose": _pose(0.0, 0.0, 0.0),
        "scale": Vector3(x=1.0, y=1.0, z=1.0),
        "color": _rgba((255, 255, 255)),
        "lifetime": Duration(sec=0, nanosec=0),
        "frame_locked": False,
        "points": [],
        "colors": [],
        "texture_resource": "",
        "texture": _T["sensor_msgs/msg/CompressedImage"](
            header=_header(0, ""), format="", data=np.zeros(0, dtype=np.uint8)
        ),
        "uv_coordinates": [],
        "text": "",
        "mesh_resource": "",
        "mesh_file": _T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8)),
        "mesh_use_embedded_materials": False,
    }
    values.update(fields)
    return Marker(**values)


def map_to_markers(field: FieldMap, stamp_ns: int = 0, frame_id: str = FRAME_MAP) -> Any:
    """The field as markers: the white lines (one LINE_LIST) and a coloured cylinder per beacon."""
    points = []
    for line in field.lines:
        if isinstance(line, Arc):
            angles = np.linspace(line.start, line.end, 49)
            xs = line.centre[0] + line.radius * np.cos(angles)
            ys = line.centre[1] + line.radius * np.sin(angles)
            pairs: Any = itertools.pairwise(zip(xs, ys, strict=True))
        else:
            pairs = [(line.start, line.end)]
        for a, b in pairs:
            points.append(Point(x=float(a[0]), y=float(a[1]), z=0.0))
            points.append(Point(x=float(b[0]), y=float(b[1]), z=0.0))
    lines = _marker(
        "field_lines",
        0,
        _LINE_LIST,
        stamp_ns,
        frame_id,
        scale=Vector3(x=0.02, y=0.0, z=0.0),
        points=points,
    )
    markers = [lines]
    for beacon in field.beacons:
        pose = _pose(beacon.x, beacon.y, 0.0)
        pose.position.z = 0.1
        markers.append(
            _marker(
                "beacons",
                beacon.id,
                _CYLINDER,
                stamp_ns,
                frame_id,
                pose=pose,
                scale=Vector3(x=0.08, y=0.08, z=0.2),
                color=_rgba(beacon.colour.rgb),
            )
        )
    return MarkerArray(markers=markers)


def belief_to_grid(
    prob: np.ndarray,
    resolution: float,
    stamp_ns: int,
    frame_id: str = FRAME_MAP,
    origin: tuple[float, float] = (0.0, 0.0),
) -> Any:
    """A belief slice ``prob : (NX, NY)`` in [0, 1] as an ``OccupancyGrid``.

    The slice is scaled by its maximum, so the most probable cell is 100 and the greyscale
    shows relative belief as in the paper's Fig. 2 (darker = less probable in RViz's map
    colour scheme). The grid is row-major with x fastest: index = y * width + x.
    """
    prob = np.asarray(prob, dtype=np.float64)
    stamp = ns_to_stamp(stamp_ns)
    info = MapMetaData(
        map_load_time=stamp,
        resolution=float(resolution),
        width=prob.shape[0],
        height=prob.shape[1],
        origin=_pose(origin[0], origin[1], 0.0),
    )
    return OccupancyGrid(header=Header(stamp=stamp, frame_id=frame_id), info=info, data=_grid_cells(prob))


def _grid_cells(prob: np.ndarray) -> np.ndarray:
    """The ``OccupancyGrid`` data of a belief slice ``(NX, NY)``: scaled so its maximum is 100, ``int8``,
    row-major with x fastest."""
    peak = float(prob.max()) if prob.size else 0.0
    scaled = np.zeros_like(prob) if peak <= 0.0 else prob / peak
    cells: np.ndarray = np.round(100.0 * scaled.T).astype(np.int8).reshape(-1)
    return cells


def encode_belief_grid(
    prob: np.ndarray,
    resolution: float,
    stamp_ns: int,
    frame_id: str = FRAME_MAP,
    origin: tuple[float, float] = (0.0, 0.0),
) -> bytes:
    """The CDR bytes of :func:`belief_to_grid`'s ``OccupancyGrid``, straight from the array; equal,
    byte for byte, to ``serialize(belief_to_grid(prob, resolution, stamp_ns, frame_id, origin))``."""
    prob = np.asarray(prob, dtype=np.float64)
    sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
    out = _cdr_header(stamp_ns, frame_id)
    _pad(out, 4)
    out.extend(struct.pack("<iifII", sec, nanosec, float(resolution), prob.shape[0], prob.shape[1]))
    _pad(out, 8)
    out.extend(struct.pack("<7d", float(origin[0]), float(origin[1]), 0.0, 0.0, 0.0, 0.0, 1.0))
    data = _grid_cells(prob)
    out.extend(struct.pack("<I", data.shape[0]))
    out.extend(data.tobytes())
    return bytes(out)


def grid_to_belief(msg: Any) -> tuple[np.ndarray, float]:
    """``(slice (NX, NY) in [0, 1], resolution)`` of an ``OccupancyGrid`` written by :func:`belief_to_grid`."""
    width, height = int(msg.info.width), int(msg.info.height)
    data = np.asarray(msg.data, dtype=np.int8)
    if data.shape[0] != width * height:
        raise MessageError(f"belief: {data.shape[0]} cells for a {width} x {height} grid")
    return data.reshape(height, width).T.astype(np.float64) / 100.0, float(msg.info.resolution)


def metrics_to_status(method: str, compute_ms: float, metrics: dict[str, float]) -> Any:
    """A localizer's per-step figures as ``diagnostic_msgs/DiagnosticStatus`` (``name`` = method).

    ``values`` holds ``compute_ms`` (wall-clock milliseconds of the step) and then the core's
    own metrics, as key/value strings (``repr`` of the float).
    """
    values = [KeyValue(key=k, value=v) for k, v in _status_values(compute_ms, metrics)]
    return DiagnosticStatus(level=_OK, name=method, message="", hardware_id="", values=values)


def _status_values(compute_ms: float, metrics: dict[str, float]) -> list[tuple[str, str]]:
    """The key/value strings of a localizer's status: ``compute_ms``, then ``repr`` of each figure."""
    return [("compute_ms", f"{compute_ms:.4f}"), *((k, repr(float(v))) for k, v in metrics.items())]


def _aligned_string(text: str) -> bytes:
    """A CDR string (length with the NUL, the bytes, the NUL) and the zeros that align what follows
    to 4: strings so padded can be joined without tracking the offset."""
    data = text.encode("utf-8")
    return struct.pack("<I", len(data) + 1) + data + b"\x00" * (4 - len(data) % 4)


#: :func:`_aligned_string` of the status keys, which repeat on every image.
_aligned_key = functools.lru_cache(maxsize=512)(_aligned_string)


def encode_status(method: str, compute_ms: float, metrics: dict[str, float]) -> bytes:
    """The CDR bytes of :func:`metrics_to_status`'s message, without building it.

    Equal, byte for byte, to ``serialize(metrics_to_status(method, compute_ms, metrics))``: the
    level byte and its padding, the three strings (name, message, hardware_id), the count, then
    each key and value. Every string is padded to 4, as the next field's alignment asks, but the
    last, after which the message ends.
    """
    values = _status_values(compute_ms, metrics)
    parts = [_CDR_LE, bytes((_OK, 0, 0, 0)), _aligned_key(method), _aligned_key(""), _aligned_key("")]
    parts.append(struct.pack("<I", len(values)))
    for key, value in values:
        parts.append(_aligned_key(key))
        parts.append(_aligned_string(value))
    last = parts[-1]
    if values:  # no padding after the last string
        parts[-1] = last[: 4 + struct.unpack_from("<I", last)[0]]
    return b"".join(parts)


def status_to_metrics(msg: Any) -> dict[str, float]:
    """The numeric key/values of a ``DiagnosticStatus`` (others skipped)."""
    values = {}
    for item in msg.values:
        try:
            values[item.key] = float(item.value)
        except ValueError:
            continue
    return values


# -- camera images (a real camera's or the MuJoCo world's) ------------------------------------------


def rgb_to_image_raw(image: np.ndarray, stamp_ns: int, frame_id: str = FRAME_CAMERA) -> Any:
    """An ``(H, W, 3) uint8`` RGB image as an ``rgb8`` ``sensor_msgs/Image`` (row 0 at the top)."""
    image = np.ascontiguousarray(image, dtype=np.uint8)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ImageError(f"image: an rgb8 image must be H x W x 3, got shape {image.shape}")
    height, width = image.shape[:2]
    return _T["sensor_msgs/msg/Image"](
        header=_header(stamp_ns, frame_id),
        height=height,
        width=width,
        encoding="rgb8",
        is_bigendian=0,
        step=3 * width,
        data=image.reshape(-1).copy(),
    )


def camera_info_msg(
    K: np.ndarray,
    width: int,
    height: int,
    stamp_ns: int,
    frame_id: str = FRAME_CAMERA,
    d: np.ndarray | None = None,
    distortion_model: str = "plumb_bob",
) -> Any:
    """``sensor_msgs/CameraInfo`` of a camera matrix ``K (3, 3)`` for ``width x height`` images:
    distortion ``d`` (default the five plumb-bob zeros), ``R`` identity, ``P = [K | 0]``, no binning,
    the full image as ROI."""
    K = np.asarray(K, dtype=np.float64).reshape(3, 3)
    if not np.all(np.isfinite(K)):
        raise MessageError("camera_info: K holds NaN or inf")
    coefficients = np.zeros(5) if d is None else np.asarray(d, dtype=np.float64).reshape(-1)
    P = np.zeros((3, 4))
    P[:, :3] = K
    return _T["sensor_msgs/msg/CameraInfo"](
        header=_header(stamp_ns, frame_id),
        height=int(height),
        width=int(width),
        distortion_model=distortion_model,
        d=coefficients.copy(),
        k=K.reshape(9).copy(),
        r=np.eye(3).reshape(9),
        p=P.reshape(12),
        binning_x=0,
        binning_y=0,
        roi=_T["sensor_msgs/msg/RegionOfInterest"](
            x_offset=0, y_offset=0, height=0, width=0, do_rectify=False
        ),
    )
