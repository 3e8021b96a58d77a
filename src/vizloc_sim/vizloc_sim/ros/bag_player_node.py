"""``bag_player``: publish a rosbag2 bag's topics over ROS 2, without rosbag2.

Plays any rosbag2 bag ``rosbags`` reads (``make_bag``'s, ``record``'s, or one from
``ros2 bag record``) with the recorded timing (log time) scaled by ``--rate``, the
serialized messages published as they are stored. Before each message it publishes
``/clock`` with the message's log time (unless ``--no-clock``; a ``/clock`` topic in
the bag is then not replayed), so nodes with ``use_sim_time:=true`` follow the bag.
Topics recorded transient-local (``/field_markers``, ``/tf_static``) are published
transient-local. A topic whose message type this install has no rclpy class for is left out
with a warning (refused when named with ``--topics``). The player's own timing runs on the
monotonic clock, so it plays the same with ``use_sim_time:=true``.
``--loop`` plays again from the start (the clock jumps back, as with ``ros2 bag play
--loop``); otherwise it exits when done. ``--wait-for TOPIC:N,...`` holds the first message
until each named topic has that many subscriptions matched (as sim_node's ``wait_for``), so
localizers started beside the player miss none of the bag to discovery.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability
from rosbags.rosbag2 import Reader

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.ros.bagio import BagMessage, bag_topics, read_raw
from vizloc_msgs_py.ros.messages import clock_msg, serialize
from vizloc_msgs_py.ros.node import message_class, parse_wait_for, unmatched

__all__ = ["latched_topics", "main", "play", "topic_classes"]

_SLEEP_SLICE = 0.05


def latched_topics(path: str | Path) -> set[str]:
    """The topics a bag records as offered transient-local (``bag_topics`` must have opened it)."""
    latched = set()
    try:
        with Reader(Path(path)) as reader:
            for connection in reader.connections:
                profiles = getattr(connection.ext, "offered_qos_profiles", []) or []
                if any(getattr(q, "durability", None) == QosDurability.TRANSIENT_LOCAL for q in profiles):
                    latched.add(connection.topic)
    except Exception:  # an older bag without readable QoS: fall back to the known latched topic
        pass
    return latched or ({topics.FIELD_MARKERS, topics.TF_STATIC} & set(bag_topics(path)))


def _qos(latched: bool) -> QoSProfile:
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1 if latched else 100,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _sleep_until(deadline: float, context: rclpy.Context) -> bool:
    """Sleep until ``deadline`` (monotonic); False if ROS shut down meanwhile (Ctrl-C, SIGTERM)."""
    while rclpy.ok(context=context):
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return True
        time.sleep(min(remaining, _SLEEP_SLICE))
    return False


def play(
    node: Node,
    messages: list[BagMessage],
    publishers: dict,
    clock: Any,
    rate: float,
) -> bool:
    """Publish ``messages`` once with their timing scaled by ``rate``; False if interrupted."""
    if not messages:
        return True
    first = messages[0].stamp_ns
    start = time.monotonic()
    for message in messages:
        if not _sleep_until(start + (message.stamp_ns - first) / 1e9 / rate, node.context):
            return False
        if clock is not None:
            clock.publish(serialize(clock_msg(message.stamp_ns)))
        publishers[message.topic].publish(message.data)
    return True


def topic_classes(
    available: dict[str, str], wanted: set[str], named: bool
) -> tuple[dict[str, type], dict[str, str]]:
    """The rclpy class of each wanted topic's type, and the topics whose type this install lacks with
    why (a topic ``named`` on the command line is refused instead, BagError)."""
    classes: dict[str, type] = {}
    skipped: dict[str, str] = {}
    for topic in sorted(wanted):
        try:
            classes[topic] = message_class(available[topic])
        except VizlocError as error:
            if named:
                raise VizlocError(f"{topic}: {error}") from None
            skipped[topic] = str(error)
    return classes, skipped


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bag_player",
        description="Publish a rosbag2 bag's topics with their recorded timing, and /clock.",
        epilog="example: bag_player bags/fig2 --rate 5   (localizers with -p use_sim_time:=true follow it)",
    )
    parser.add_argument("bag", type=Path, help="The bag directory (rosbag2, MCAP or SQLite 3).")
    parser.add_argument(
        "--rate", type=float, default=1.0, help="Playback speed factor: 2 = twice as fast. Default 1."
    )
    parser.add_argument("--loop", action="store_true", help="Play again from the start when done, forever.")
    parser.add_argument("--topics", nargs="+", default=None, help="Play only these topics (default: all).")
    parser.add_argument("--no-clock", action="store_true", help="Do not publish /clock.")
    parser.add_argument(
        "--delay",
        type=float,
        default=1.0,
        help="Seconds to wait after creating the publishers, so subscribers are discovered. Default 1.",
    )
    parser.add_argument(
        "--wait-for",
        default="",
        metavar="TOPIC:N,...",
        help="After --delay, wait until each of these topics has at least N subscriptions matched (e.g. "
        "/odom:2,/camera/image:2 for two localizers), so none misses the first messages.",
    )
    return parser


def _wait_for_subscribers(node: Node, publishers: dict, wanted: dict[str, int]) -> bool:
    """Until every ``wanted`` topic has its subscriptions matched (a line every 10 s); False if ROS shut
    down meanwhile."""
    logged = 0.0
    while rclpy.ok(context=node.context):
        short = unmatched(publishers, wanted)
        if not short:
            return True
        if time.monotonic() - logged >= 10.0:
            node.get_logger().info(f"waiting for subscribers: {', '.join(short)}")
            logged = time.monotonic()
        time.sleep(0.05)
    return False


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (1 with a one-line error on a bad bag or argument)."""
    argv = sys.argv[1:] if argv is None else argv
    own = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    args = _parser().parse_args(own)
    if not args.rate > 0 or args.delay < 0:
        print("bag_player: error: --rate must be positive and --delay not negative", file=sys.stderr)
        return 1
    try:
        available = bag_topics(args.bag)
        wanted = set(available) if args.topics is None else set(args.topics)
        missing = wanted - set(available)
        if missing:
            raise VizlocError(
                f"{args.bag}: has no topic {sorted(missing)[0]} (topics: {', '.join(sorted(available))})"
            )
        if not args.no_clock:
            wanted.discard(topics.CLOCK)
        classes, skipped = topic_classes(available, wanted, named=args.topics is not None)
        for topic, error in skipped.items():
            print(f"bag_player: warning: not playing {topic}: {error}", file=sys.stderr)
        wanted = set(classes)
        messages = list(read_raw(args.bag, wanted))
        if not messages:
            raise VizlocError(
                f"{args.bag}: holds no messages to play (topics: {', '.join(sorted(wanted)) or 'none'})"
            )
        latched = latched_topics(args.bag)
        wait_for = parse_wait_for(args.wait_for)
        not_played = sorted(set(wait_for) - wanted)
        if not_played:
            raise VizlocError(f"--wait-for: {not_played[0]} is not a topic this playback publishes")
    except VizlocError as error:
        print(f"bag_player: error: {error}", file=sys.stderr)
        return 1

    context = rclpy.Context()
    rclpy.init(args=["bag_player", *argv], context=context)
    node = rclpy.create_node("vizloc_bag_player", context=context)
    completed = True
    try:
        publishers = {
            topic: node.create_publisher(cls, topic, _qos(topic in latched)) for topic, cls in classes.items()
        }
        clock = (
            None
            if args.no_clock
            else node.create_publisher(
                message_class(topics.TOPIC_TYPES[topics.CLOCK]), topics.CLOCK, _qos(False)
            )
        )
        node.get_logger().info(
            f"playing {args.bag}: {len(messages)} messages on {len(publishers)} topics at rate {args.rate:g}"
        )
        completed = _sleep_until(time.monotonic() + args.delay, context)
        completed = completed and _wait_for_subscribers(node, publishers, wait_for)
        while completed:
            completed = play(node, messages, publishers, clock, args.rate)
            if not args.loop:
                break
        if completed:
            time.sleep(0.2)  # let the last messages leave before the publishers go away
    except KeyboardInterrupt:
        completed = False
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    print(f"bag_player: {'done' if completed else 'interrupted'}: {args.bag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
