"""Reading a camera bag for the detector's tools: the camera mount from ``/tf_static``, the
camera_info of each image, and the images in log-time order (``rosbags``, no rclpy).

The mount is the transform from the robot's base frame (``base_link``) to the image's frame,
composed along ``/tf_static``'s chain (``base_link -> camera_link -> camera_optical``, say); a frame
whose name ends in ``optical`` or ``optical_frame`` is taken as REP 103's optical frame (z forward),
any other as a body-like camera frame (x forward). A bag without it keeps the parameters' mount.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import BagError, VizlocError
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagMessage, read_raw
from vizloc_vision.camera_info import mount_of
from vizloc_vision.driver import stamp_ns
from vizloc_vision.params import Mount

__all__ = [
    "CAMERA_IMAGE_RAW",
    "CAMERA_INFO",
    "CameraFrame",
    "Connection",
    "bag_mount",
    "camera_infos",
    "connections",
    "messages_with_frames",
    "mount_from_tf_static",
]

CAMERA_IMAGE_RAW = topics.CAMERA_IMAGE_RAW
CAMERA_INFO = topics.CAMERA_INFO


def _matrix(translation: Any, rotation: Any) -> np.ndarray:
    x, y, z, w = rotation.x, rotation.y, rotation.z, rotation.w
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = [translation.x, translation.y, translation.z]
    return T


def _quaternion(R: np.ndarray) -> np.ndarray:
    """``(x, y, z, w)`` of a rotation matrix (Shepperd's method)."""
    t = float(np.trace(R))
    if t > 0.0:
        s = 2.0 * math.sqrt(t + 1.0)
        return np.array([(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s])
    i = int(np.argmax(np.diag(R)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
    q = np.zeros(4)
    q[i] = 0.25 * s
    q[j] = (R[j, i] + R[i, j]) / s
    q[k] = (R[k, i] + R[i, k]) / s
    q[3] = (R[k, j] - R[j, k]) / s
    return q


def mount_from_tf_static(
    tf_messages: list[Any], camera_frame: str, base_frame: str = topics.FRAME_BASE
) -> Mount | None:
    """The mount of ``camera_frame`` on ``base_frame`` from ``/tf_static`` messages, None when the
    chain is not there. CameraInfoError (a VizlocError) for a transform the mount cannot express."""
    parents: dict[str, tuple[str, np.ndarray]] = {}
    for msg in tf_messages:
        for t in msg.transforms:
            parents[str(t.child_frame_id).lstrip("/")] = (
                str(t.header.frame_id).lstrip("/"),
                _matrix(t.transform.translation, t.transform.rotation),
            )
    frame, T = camera_frame.lstrip("/"), np.eye(4)
    seen = set()
    while frame != base_frame:
        if frame in seen or frame not in parents:
            return None
        seen.add(frame)
        parent, step = parents[frame]
        T = step @ T
        frame = parent
    optical = camera_frame.rstrip("/").endswith(("optical", "optical_frame"))
    return mount_of(T[:3, 3], _quaternion(T[:3, :3]), optical)


@dataclass(frozen=True)
class Connection:
    """A topic of a bag as a copy needs it: type, message definition (for types the type store
    lacks) and whether it is latched (transient-local)."""

    topic: str
    msgtype: str
    msgdef: str | None
    latched: bool


def connections(path: str | Path) -> list[Connection]:
    """The topics of a bag, for copying them."""
    from rosbags.interfaces import QosDurability
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(Path(path))
        reader.open()
    except Exception as error:  # rosbags raises several types for bad bags
        raise BagError(f"{path}: cannot open bag: {error}") from None
    try:
        out = []
        for c in reader.connections:
            profiles = getattr(c.ext, "offered_qos_profiles", []) or []
            latched = any(getattr(p, "durability", None) == QosDurability.TRANSIENT_LOCAL for p in profiles)
            known = c.msgtype in messages.TYPESTORE.fielddefs
            out.append(Connection(c.topic, c.msgtype, None if known else c.msgdef.data, latched))
        return out
    finally:
        reader.close()


def _deserialize(path: str | Path, message: BagMessage) -> Any:
    try:
        return messages.deserialize(message.data, message.msgtype)
    except VizlocError as error:
        raise BagError(f"{path}: {message.topic} at {message.stamp_ns}: {error}") from None


def camera_infos(path: str | Path) -> dict[int, Any]:
    """The bag's camera_info messages by header stamp (ns)."""
    return {
        stamp_ns(msg.header.stamp): msg
        for msg in (_deserialize(path, m) for m in read_raw(path, [CAMERA_INFO]))
    }


def bag_mount(path: str | Path, camera_frame: str) -> Mount | None:
    """The mount of ``camera_frame`` from the bag's ``/tf_static`` (None: not there)."""
    tf = [_deserialize(path, m) for m in read_raw(path, [topics.TF_STATIC])]
    return mount_from_tf_static(tf, camera_frame) if tf else None


@dataclass(frozen=True)
class CameraFrame:
    """One ``/camera/image_raw`` message: the message and the camera_info of its stamp (else the
    latest before it in the bag; None before the first)."""

    image: Any
    info: Any | None


def messages_with_frames(
    path: str | Path, infos: dict[int, Any]
) -> Iterator[tuple[BagMessage, CameraFrame | None]]:
    """Every message of a bag in log-time order (CDR bytes), each image with its :class:`CameraFrame`
    (``infos`` from :func:`camera_infos`)."""
    latest: Any | None = None
    for message in read_raw(path):
        frame = None
        if message.topic == CAMERA_INFO:
            latest = _deserialize(path, message)
        elif message.topic == CAMERA_IMAGE_RAW:
            image = _deserialize(path, message)
            frame = CameraFrame(image, infos.get(stamp_ns(image.header.stamp), latest))
        yield message, frame
