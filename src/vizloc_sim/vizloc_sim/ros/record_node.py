"""``record``: record ROS 2 topics into a rosbag2 MCAP bag, without rosbag2.

Subscribes to the topics it is given as *serialized* messages of whatever type the graph reports
(so any standard message type works, localizer outputs included), and writes each message's
bytes as received, with the receive time (the node's clock, simulated with ``use_sim_time``: the
latest ``/clock``, 0 before the first one arrives) as log time. A topic that has no publisher
yet (even one the graph knows by its subscribers) is picked up as soon as a publisher appears, with the
publisher's reliability and durability. A topic published transient-local (``/field_markers``,
``/tf_static``, the localizers' poses) is subscribed transient-local, so its last message is
recorded even if it was sent before ``record`` started. SIGINT (Ctrl-C) or SIGTERM finalizes the
bag with everything received; so does ``--duration`` (wall-clock seconds, also with
``use_sim_time``). Everything received means also what DDS delivered but ``record`` had not yet
written when the signal came (a recorder that fell behind on a loaded machine): it writes on until
no message has come for 0.2 s, for at most 2 s. Messages reach the disk at least once a second, so
after a SIGKILL ``python -m vizloc_msgs_py.ros.bagio recover BAG`` rebuilds a readable bag from all
but the last second.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_msgs_py.ros.node import message_class

__all__ = ["Recorder", "main", "record_until_stopped"]

_DISCOVERY_PERIOD = 0.2
#: Seconds between writes of the pending MCAP chunk to disk: at most this much is lost to
#: a SIGKILL (then ``python -m vizloc_msgs_py.ros.bagio recover`` reads the rest).
_FLUSH_PERIOD = 1.0
#: After the stop signal: the messages already delivered are written until none has come for this long
#: (seconds), for at most :data:`_DRAIN_MAX_S`, so Ctrl-C on a stream that goes on still ends in 2 s
#: (a recorder behind its queue lost all of it at SIGINT).
_DRAIN_QUIET_S = 0.2
_DRAIN_MAX_S = 2.0


class Recorder(Node):
    """Subscribes (serialized) to the requested topics as they appear and writes a bag."""

    def __init__(
        self,
        writer: BagWriter,
        wanted: list[str],
        duration: float | None = None,
        stopping: threading.Event | None = None,
        context: rclpy.Context | None = None,
    ) -> None:
        super().__init__("vizloc_record", context=context)
        self.writer = writer
        self.wanted = [topic if topic.startswith("/") else "/" + topic for topic in wanted]
        self.counts: dict[str, int] = {}
        self._subs: dict[str, Any] = {}
        self._skipped: set[str] = set()
        # set by a signal or --duration: write what was delivered, then end
        self.stopping = stopping if stopping is not None else threading.Event()
        # discovery, flushing and --duration are the process's business: on the steady clock, so they
        # run the same with use_sim_time (whose ROS clock stands still until /clock arrives)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(_DISCOVERY_PERIOD, self._discover, clock=steady)
        self.create_timer(_FLUSH_PERIOD, self.writer.flush, clock=steady)  # also when messages stop coming
        if duration is not None:
            self.create_timer(duration, self._stop, clock=steady)
        self._discover()

    def _qos(self, topic: str) -> tuple[QoSProfile, bool]:
        publishers = self.get_publishers_info_by_topic(topic)
        latched = any(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
        best_effort = any(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for p in publishers)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=100,
            reliability=ReliabilityPolicy.BEST_EFFORT if best_effort else ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
        )
        return qos, latched

    def _discover(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for topic in self.wanted:
            if topic in self._subs or topic in self._skipped or topic not in types:
                continue
            if self.count_publishers(topic) == 0:
                # known only by a subscription: the QoS to offer comes from a publisher (a transient-local
                # /tf_static subscribed volatile beforehand missed its one message)
                continue
            msgtype = types[topic][0]
            try:
                msg_class = message_class(msgtype)
                qos, latched = self._qos(topic)
                self.writer.add_topic(topic, msgtype, latched=latched)
            except VizlocError as error:
                self.get_logger().warning(f"not recording {topic}: {error}")
                self._skipped.add(topic)
                continue
            self.counts[topic] = 0
            self._subs[topic] = self.create_subscription(
                msg_class, topic, lambda data, topic=topic: self._write(topic, data), qos, raw=True
            )
            self.get_logger().info(f"recording {topic} ({msgtype}{', transient-local' if latched else ''})")

    def _write(self, topic: str, data: bytes) -> None:
        self.writer.write(topic, self.get_clock().now().nanoseconds, data)
        self.counts[topic] += 1

    def _stop(self) -> None:
        self.stopping.set()

    @property
    def written(self) -> int:
        """Messages written so far, every topic."""
        return sum(self.counts.values())


def record_until_stopped(node: Recorder) -> None:
    """Spin until a stop signal or ``--duration``, then write what DDS had already delivered."""
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not node.stopping.is_set():
            executor.spin_once(timeout_sec=0.1)  # a signal handler runs between two waits
        end = time.monotonic() + _DRAIN_MAX_S
        quiet_since, written = time.monotonic(), node.written
        while time.monotonic() < end and time.monotonic() - quiet_since < _DRAIN_QUIET_S:
            executor.spin_once(timeout_sec=0.05)
            if node.written != written:
                quiet_since, written = time.monotonic(), node.written
    finally:
        executor.remove_node(node)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="record",
        description="Record ROS 2 topics (any type, serialized) into a rosbag2 MCAP bag. "
        "SIGINT or SIGTERM finalizes the bag with everything received.",
        epilog="example: record runs/live /odom /tf /tf_static /camera/image /ground_truth /mcl/pose /bayes/pose "
        "[--ros-args -p use_sim_time:=true]",
    )
    parser.add_argument("output", type=Path, help="Bag directory to write.")
    parser.add_argument("topics", nargs="+", help="Topics to record (types are discovered from the graph).")
    parser.add_argument("--overwrite", action="store_true", help="Replace an existing bag at OUTPUT.")
    parser.add_argument(
        "--duration",
        type=float,
        default=None,
        help="Stop after this many wall-clock seconds (default: until signalled).",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (1 with a one-line error on bad input)."""
    argv = sys.argv[1:] if argv is None else argv
    own = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    args = _parser().parse_args(own)
    if args.duration is not None and args.duration <= 0:
        print("record: error: --duration: must be positive", file=sys.stderr)
        return 1
    if args.output.exists() and not args.overwrite:
        print(
            f"record: error: {args.output}: already exists (use --overwrite to replace it)", file=sys.stderr
        )
        return 1
    try:
        writer = BagWriter(args.output, overwrite=args.overwrite, flush_period=_FLUSH_PERIOD)
    except VizlocError as error:
        print(f"record: error: {error}", file=sys.stderr)
        return 1
    # rclpy's own handlers would shut the context down at the signal, before the drain
    rclpy.init(args=["record", *argv], signal_handler_options=SignalHandlerOptions.NO)
    stopping = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stopping.set())
    node = None
    try:
        node = Recorder(writer, args.topics, args.duration, stopping)
        record_until_stopped(node)
    finally:
        writer.close()
        counts = dict(node.counts) if node is not None else {}
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    summary = ", ".join(f"{topic} {n}" for topic, n in counts.items()) or "nothing"
    print(f"record: wrote {args.output}: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
