"""Reading and writing rosbag2 bags (MCAP storage, CDR) for vizloc.

Bags are written with ``rosbags`` in rosbag2's MCAP layout (a directory with
``metadata.yaml`` and one ``.mcap`` file), readable by ``ros2 bag``, ``rosbags`` and
the ``mcap`` library. Messages are serialized with rclpy's own CDR serializer, so a
bag holds the bytes a ROS 2 publisher would send, and the same messages always give
the same bytes. Every problem with a bag raises :class:`~vizloc_msgs_py.errors.BagError`
with a one-line message naming the bag.
"""

from __future__ import annotations

import importlib
import shutil
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import yaml
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from vizloc_msgs_py.errors import BagError

__all__ = [
    "BagMessage",
    "BagWriter",
    "bag_metadata",
    "bag_topics",
    "message_class",
    "read_messages",
    "read_raw",
]

_TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_ZERO = QosTime(0, 0)
_INFINITE = QosTime(2147483647, 4294967295)


def _qos(latched: bool) -> Qos:
    return Qos(
        QosHistory.KEEP_LAST,
        1 if latched else 10,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE,
        _INFINITE,
        _INFINITE,
        QosLiveliness.AUTOMATIC,
        _INFINITE,
        False,
    )


def _canonical_cdr(data: bytes, msgtype: str) -> bytes:
    """CDR with zeroed alignment padding.

    rclpy's serializer leaves padding bytes uninitialised, so one message can give
    different bytes on two runs; re-encoding through rosbags' typestore zeroes them,
    which makes bags byte-for-byte reproducible.
    """
    if msgtype not in _TYPESTORE.fielddefs:
        return data
    return bytes(_TYPESTORE.serialize_cdr(_TYPESTORE.deserialize_cdr(data, msgtype), msgtype))


def message_class(msgtype: str) -> type:
    """The rclpy message class of a rosbag2 type name such as ``sensor_msgs/msg/Image``."""
    try:
        package, kind, name = msgtype.split("/")
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ValueError, ImportError, AttributeError):
        raise BagError(f"unknown message type {msgtype!r}") from None


@dataclass(frozen=True)
class BagMessage:
    """One message of a bag: topic, log time in nanoseconds, type name, and the message or its bytes."""

    topic: str
    stamp_ns: int
    msgtype: str
    msg: Any = None
    data: bytes = b""


class BagWriter:
    """Writes a rosbag2 MCAP bag; use as a context manager so the bag is finalised.

    ``BagWriter(path)`` refuses an existing path unless ``overwrite=True``.
    """

    def __init__(self, path: str | Path, *, overwrite: bool = False) -> None:
        self.path = Path(path)
        if self.path.exists():
            if not overwrite:
                raise BagError(f"{self.path}: already exists (pass overwrite to replace it)")
            if not (self.path / "metadata.yaml").exists() and any(self.path.iterdir()):
                raise BagError(f"{self.path}: exists and is not a bag; refusing to delete it")
            shutil.rmtree(self.path)
        if not self.path.parent.is_dir():
            raise BagError(f"{self.path}: parent directory does not exist")
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.count = 0

    def add_topic(
        self, topic: str, msgtype: str, *, latched: bool = False, msgdef: str | None = None
    ) -> None:
        """Declare a topic and its type (``sensor_msgs/msg/Image``) before writing to it."""
        if topic in self._connections:
            return
        kwargs: dict[str, Any] = {"offered_qos_profiles": [_qos(latched)]}
        if msgdef is not None:
            kwargs.update(msgdef=msgdef, rihs01="RIHS01_" + "0" * 64)
        elif msgtype in _TYPESTORE.fielddefs:
            kwargs["typestore"] = _TYPESTORE
        else:
            raise BagError(f"{self.path}: no message definition known for {msgtype!r} on {topic}")
        self._connections[topic] = self._writer.add_connection(topic, msgtype, **kwargs)

    def write(self, topic: str, stamp_ns: int, msg: Any) -> None:
        """Write an rclpy message (or its CDR bytes) on a declared topic at log time ``stamp_ns``."""
        connection = self._connections.get(topic)
        if connection is None:
            raise BagError(f"{self.path}: topic {topic} was not declared with add_topic")
        if isinstance(msg, (bytes, bytearray, memoryview)):
            data = bytes(msg)
        else:
            data = _canonical_cdr(serialize_message(msg), connection.msgtype)
        self._writer.write(connection, int(stamp_ns), data)
        self.count += 1

    def set_metadata(self, key: str, value: str) -> None:
        """Store a string in the bag's ``metadata.yaml`` (rosbag2 ``custom_data``)."""
        self._writer.set_custom_data(key, str(value))

    def close(self) -> None:
        """Finalise the bag (idempotent)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None  # type: ignore[assignment]

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def _open_reader(path: str | Path) -> Reader:
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    if path.is_dir() and not (path / "metadata.yaml").exists():
        raise BagError(f"{path}: not a rosbag2 directory (no metadata.yaml)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as error:  # rosbags raises several types for bad bags
        raise BagError(f"{path}: cannot open bag: {_first_line(error)}") from None
    return reader


def _first_line(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return text[0] if text else type(error).__name__


def bag_topics(path: str | Path) -> dict[str, str]:
    """The topics of a bag and their type names."""
    reader = _open_reader(path)
    try:
        return {c.topic: c.msgtype for c in reader.connections}
    finally:
        reader.close()


def bag_metadata(path: str | Path) -> dict[str, str]:
    """The ``custom_data`` strings stored in a bag's metadata."""
    _open_reader(path).close()
    try:
        info = yaml.safe_load((Path(path) / "metadata.yaml").read_text(encoding="utf-8"))
        return dict(info["rosbag2_bagfile_information"].get("custom_data") or {})
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        raise BagError(f"{path}: metadata.yaml is unreadable") from None


def read_raw(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """The messages of a bag in log-time order, as CDR bytes (``BagMessage.data``)."""
    reader = _open_reader(path)
    wanted = None if topics is None else set(topics)
    try:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        if not connections:
            return
        try:
            for connection, stamp, data in reader.messages(connections=connections):
                yield BagMessage(connection.topic, stamp, connection.msgtype, data=bytes(data))
        except BagError:
            raise
        except Exception as error:
            raise BagError(f"{path}: bag is truncated or corrupted: {_first_line(error)}") from None
    finally:
        reader.close()


def read_messages(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """The messages of a bag in log-time order, deserialized into rclpy messages (``BagMessage.msg``)."""
    classes: dict[str, type] = {}
    for raw in read_raw(path, topics):
        cls = classes.get(raw.msgtype)
        if cls is None:
            cls = classes[raw.msgtype] = message_class(raw.msgtype)
        try:
            msg = deserialize_message(raw.data, cls)
        except Exception as error:
            raise BagError(
                f"{path}: message on {raw.topic} at {raw.stamp_ns} does not deserialize: {_first_line(error)}"
            ) from None
        yield BagMessage(raw.topic, raw.stamp_ns, raw.msgtype, msg=msg)
