"""Reading and writing rosbag2 bags (MCAP storage, CDR) for vizloc.

Bags are written with ``rosbags`` in rosbag2's MCAP layout (a directory with
``metadata.yaml`` and one ``.mcap`` file), readable by ``ros2 bag``, ``rosbags`` and
the ``mcap`` library. Messages are the ``rosbags`` objects of :mod:`vizloc_msgs_py.ros.messages`
(or their CDR bytes), serialized as a ROS 2 publisher sends them, the same messages always
giving the same bytes; no rclpy is needed. Every problem with a bag raises
:class:`~vizloc_msgs_py.errors.BagError` with a one-line message naming the bag.

rosbags keeps the pending MCAP chunk (up to 1 MiB) in memory until it is full or the
bag is closed, so a process killed with SIGKILL would leave an empty file: a writer
made with ``flush_period`` (``record`` uses 1 s) writes the pending chunk to disk at
least that often (:meth:`BagWriter.flush`). Such a bag has no summary, footer or
``metadata.yaml``; :func:`recover` (``python -m vizloc_msgs_py.ros.bagio recover BAG``)
reads every complete record with the ``mcap`` stream reader and writes them into a new,
finalised bag.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import yaml
from rosbags.interfaces import (
    MessageDefinitionFormat,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg

from vizloc_msgs_py.errors import BagError, MessageError
from vizloc_msgs_py.ros.messages import TYPESTORE, deserialize, serialize

__all__ = [
    "BagMessage",
    "BagWriter",
    "bag_metadata",
    "bag_topics",
    "read_messages",
    "read_raw",
    "recover",
]

_TYPESTORE = TYPESTORE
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


@dataclass(frozen=True)
class BagMessage:
    """One message of a bag: topic, log time in nanoseconds, type name, and the message (a ``rosbags``
    object) or its CDR bytes."""

    topic: str
    stamp_ns: int
    msgtype: str
    msg: Any = None
    data: bytes = b""


class BagWriter:
    """Writes a rosbag2 MCAP bag; use as a context manager so the bag is finalised.

    ``BagWriter(path)`` refuses an existing path unless ``overwrite=True``.
    """

    def __init__(
        self, path: str | Path, *, overwrite: bool = False, flush_period: float | None = None
    ) -> None:
        self.path = Path(path)
        self.flush_period = flush_period
        self._last_flush = time.monotonic()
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
        """Write a message object (or its CDR bytes) on a declared topic at log time ``stamp_ns``."""
        connection = self._connections.get(topic)
        if connection is None:
            raise BagError(f"{self.path}: topic {topic} was not declared with add_topic")
        data = bytes(msg) if isinstance(msg, (bytes, bytearray, memoryview)) else serialize(msg)
        self._writer.write(connection, int(stamp_ns), data)
        self.count += 1
        if self.flush_period is not None and time.monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        """Write the messages so far to disk as a complete MCAP chunk (what a SIGKILL cannot take back).

        Relies on rosbags' MCAP storage internals (``storage.chunk``, ``close_chunk``, ``bio``);
        without them it does nothing (the bag is still written on :meth:`close`).
        """
        self._last_flush = time.monotonic()
        storage = getattr(self._writer, "storage", None)
        chunk = getattr(storage, "chunk", None)
        if storage is None or chunk is None or not hasattr(storage, "close_chunk"):
            return
        if chunk.msgs:
            storage.close_chunk()
        storage.bio.flush()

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
        raise BagError(f"{path}: cannot open bag: {_first_line(error)}{_RECOVER_HINT}") from None
    return reader


_RECOVER_HINT = " (python -m vizloc_msgs_py.ros.bagio recover BAG rebuilds what is readable)"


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
        count = 0
        try:
            for connection, stamp, data in reader.messages(connections=connections):
                count += 1
                yield BagMessage(connection.topic, stamp, connection.msgtype, data=bytes(data))
        except BagError:
            raise
        except Exception as error:
            raise BagError(
                f"{path}: bag is truncated or corrupted: {_first_line(error)}{_RECOVER_HINT}"
            ) from None
        # MCAP chunks written without CRCs: a damaged one can end the walk early without an error
        expected = sum(c.msgcount for c in connections)
        if count < expected:
            raise BagError(
                f"{path}: bag is truncated or corrupted: read {count} of its {expected} messages{_RECOVER_HINT}"
            )
    finally:
        reader.close()


def read_messages(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """The messages of a bag in log-time order, deserialized into ``rosbags`` objects (``BagMessage.msg``).

    Types the ROS 2 Jazzy type store lacks are learnt from the bag's own message definitions.
    """
    _learn_types(path)
    for raw in read_raw(path, topics):
        try:
            msg = deserialize(raw.data, raw.msgtype)
        except MessageError as error:
            raise BagError(
                f"{path}: message on {raw.topic} at {raw.stamp_ns} does not deserialize: {error}"
            ) from None
        yield BagMessage(raw.topic, raw.stamp_ns, raw.msgtype, msg=msg)


def _learn_types(path: str | Path) -> None:
    """Register in the type store the ``msg`` definitions a bag carries for types it does not know."""
    reader = _open_reader(path)
    try:
        for connection in reader.connections:
            if (
                connection.msgtype in _TYPESTORE.fielddefs
                or connection.msgdef.format != MessageDefinitionFormat.MSG
            ):
                continue
            try:
                _TYPESTORE.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
            except Exception as error:  # a definition rosbags cannot parse
                raise BagError(
                    f"{path}: {connection.topic}: unreadable type {connection.msgtype}: {_first_line(error)}"
                ) from None
    finally:
        reader.close()


@dataclass(frozen=True)
class Recovery:
    """What :func:`recover` found: messages written, per topic, and the records it could not use."""

    out: Path
    messages: int
    per_topic: dict[str, int]
    skipped: int  # messages of unknown channels or that do not deserialize
    stopped_at: str  # "end of file" or why the stream reader stopped


def _mcap_file(path: Path) -> Path:
    if path.is_file():
        return path
    if path.is_dir():
        files = sorted(path.glob("*.mcap"))
        if len(files) == 1:
            return files[0]
        raise BagError(f"{path}: expected one .mcap file in the directory, found {len(files)}")
    raise BagError(f"{path}: no such bag")


def _latched(metadata: dict[str, str]) -> bool:
    try:
        profiles = yaml.safe_load(metadata.get("offered_qos_profiles", "") or "[]") or []
        return any(int(p.get("durability", 0)) == 1 for p in profiles if isinstance(p, dict))
    except (yaml.YAMLError, TypeError, ValueError, AttributeError):
        return False


_MAGIC = b"\x89MCAP0\r\n"


def _salvage(data: bytes) -> tuple[dict, dict, list, str]:
    """Schemas, channels, ``(channel id, log time, data)`` messages and why it stopped, from raw MCAP bytes.

    Walks the records like the stream reader but also reads the complete records inside a
    chunk that is cut short (uncompressed chunks only, as rosbags writes them).
    """
    import struct

    from mcap.records import Channel, Schema

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[tuple[int, int, bytes]] = []

    def string(buf: bytes, pos: int) -> tuple[str, int]:
        (n,) = struct.unpack_from("<I", buf, pos)
        if pos + 4 + n > len(buf):
            raise ValueError("string past the end")
        return buf[pos + 4 : pos + 4 + n].decode("utf-8"), pos + 4 + n

    def walk(start: int, end: int) -> str | None:
        pos = start
        while pos + 9 <= end:
            opcode = data[pos]
            (length,) = struct.unpack_from("<Q", data, pos + 1)
            body, body_end = pos + 9, pos + 9 + length
            if opcode == 0x06:  # chunk: header, then its records
                compression, at = string(data, body + 28)
                (records_len,) = struct.unpack_from("<Q", data, at)
                if compression:
                    return f"compressed chunk ({compression})"
                reason = walk(at + 8, min(at + 8 + records_len, end))
                if reason is not None or body_end > end:
                    return reason or "file cut short inside a chunk"
            elif body_end > end:
                return "file cut short"
            elif opcode == 0x03:
                (sid,) = struct.unpack_from("<H", data, body)
                name, at = string(data, body + 2)
                encoding, at = string(data, at)
                (n,) = struct.unpack_from("<I", data, at)
                schemas[sid] = Schema(id=sid, name=name, encoding=encoding, data=data[at + 4 : at + 4 + n])
            elif opcode == 0x04:
                cid, schema_id = struct.unpack_from("<HH", data, body)
                topic, at = string(data, body + 4)
                encoding, at = string(data, at)
                (n,) = struct.unpack_from("<I", data, at)
                meta, at, stop = {}, at + 4, at + 4 + n
                while at < stop:
                    key, at = string(data, at)
                    meta[key], at = string(data, at)
                channels[cid] = Channel(
                    id=cid, topic=topic, message_encoding=encoding, metadata=meta, schema_id=schema_id
                )
            elif opcode == 0x05:
                (cid,) = struct.unpack_from("<H", data, body)
                (log_time,) = struct.unpack_from("<Q", data, body + 6)
                messages.append((cid, log_time, bytes(data[body + 22 : body_end])))
            pos = body_end
        return None if pos == end else "file cut short"

    if not data.startswith(_MAGIC):
        return schemas, channels, messages, "not an MCAP file"
    try:
        reason = walk(len(_MAGIC), len(data))
    except (struct.error, ValueError, UnicodeDecodeError) as error:
        reason = f"unreadable record ({_first_line(error)})"
    return schemas, channels, messages, reason or "end of file"


def recover(path: str | Path, out: str | Path, *, overwrite: bool = False) -> Recovery:
    """Rewrite what can be read of a damaged bag (killed writer, truncated or corrupted file) as a new bag.

    ``path`` is a bag directory or its ``.mcap`` file; ``out`` the new bag directory. Every
    complete record up to the first unreadable one is read with the ``mcap`` stream reader
    (no summary, footer or ``metadata.yaml`` needed); when it stops early, the records are
    walked again by :func:`_salvage`, which also reads the complete messages of a chunk
    that is cut short, and the larger harvest is kept. Messages whose bytes do not
    deserialize into their type are skipped. The new bag's metadata records
    ``recovered_from`` and ``recovery_stopped_at``. BagError when nothing can be read.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    source = _mcap_file(Path(path))
    if Path(out).resolve() in (source.parent.resolve(), source.resolve()):
        raise BagError(f"{out}: the recovered bag must not replace the damaged one")
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[tuple[int, int, bytes]] = []  # (channel id, log time, data)
    stopped_at = "end of file"
    try:
        with open(source, "rb") as stream:
            for record in StreamReader(stream, record_size_limit=1 << 30).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append((record.channel_id, record.log_time, bytes(record.data)))
    except OSError as error:
        raise BagError(f"{source}: cannot read: {error.strerror}") from None
    except Exception as error:  # the stream reader's errors for a cut or damaged file vary
        if type(error).__name__ == "EndOfFile":
            stopped_at = "file cut short (no footer)"
        else:
            stopped_at = f"unreadable record ({type(error).__name__}: {_first_line(error)})"
    if stopped_at != "end of file":
        # the stream reader drops a cut chunk whole: walk the records ourselves, into the cut chunk
        salvaged = _salvage(source.read_bytes())
        if len(salvaged[2]) > len(messages):
            schemas, channels, messages, stopped_at = salvaged
    if not channels:
        raise BagError(f"{source}: nothing recoverable (no complete channel record; {stopped_at})")
    per_topic: dict[str, int] = {}
    skipped = 0
    with BagWriter(out, overwrite=overwrite) as writer:
        for channel in channels.values():
            schema = schemas.get(channel.schema_id)
            if schema is None:
                continue
            msgdef = None if schema.name in _TYPESTORE.fielddefs else schema.data.decode("utf-8", "replace")
            writer.add_topic(channel.topic, schema.name, latched=_latched(channel.metadata), msgdef=msgdef)
            per_topic[channel.topic] = 0
        for channel_id, log_time, data in messages:
            channel = channels.get(channel_id)
            if channel is None or channel.topic not in per_topic:
                skipped += 1
                continue
            msgtype = schemas[channel.schema_id].name
            if msgtype in _TYPESTORE.fielddefs:
                try:
                    deserialize(data, msgtype)
                except MessageError:
                    skipped += 1
                    continue
            writer.write(channel.topic, log_time, data)
            per_topic[channel.topic] += 1
        writer.set_metadata("recovered_from", str(path))
        writer.set_metadata("recovery_stopped_at", stopped_at)
    return Recovery(Path(out), sum(per_topic.values()), per_topic, skipped, stopped_at)


def main(argv: list[str] | None = None) -> int:
    """``python -m vizloc_msgs_py.ros.bagio recover BAG [--out OUT]``; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_msgs_py.ros.bagio", description="vizloc bag tools"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("recover", help="rewrite what can be read of a damaged bag into a new bag")
    rec.add_argument("bag", type=Path, help="damaged bag directory or .mcap file")
    rec.add_argument("--out", type=Path, help="new bag directory (default: BAG_recovered)")
    rec.add_argument("--overwrite", action="store_true", help="replace an existing OUT")
    args = parser.parse_args(argv)
    bag = args.bag.parent if args.bag.is_file() else args.bag
    out = args.out or bag.with_name(bag.name + "_recovered")
    try:
        result = recover(args.bag, out, overwrite=args.overwrite)
    except BagError as error:
        print(f"recover: error: {error}", file=sys.stderr)
        return 1
    topics = ", ".join(f"{t} {n}" for t, n in result.per_topic.items()) or "none"
    print(
        f"recover: wrote {out}: {result.messages} messages ({topics}); skipped {result.skipped}; "
        f"stopped at: {result.stopped_at}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
