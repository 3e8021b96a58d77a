"""record and bag_player over real DDS: a SIGINT still gives a readable bag; playback in order."""

from __future__ import annotations

import signal
import threading
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image

from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import bag_topics, read_messages, read_raw
from vizloc_msgs_py.ros.node import SENSOR_QOS

pytestmark = pytest.mark.ros

BAGS = Path(__file__).resolve().parents[3] / "bags"


def _lines(process) -> list[str]:
    """Collect a subprocess's output lines in the background."""
    lines: list[str] = []

    def read() -> None:
        for line in process.stdout:
            lines.append(line)

    threading.Thread(target=read, daemon=True).start()
    return lines


def test_record_survives_sigint_with_a_readable_bag(tmp_path):
    out = tmp_path / "live"
    wanted = [topics.ODOM, topics.CAMERA_IMAGE, topics.FIELD_MARKERS]
    with (
        executable("sim_node", "--ros-args", "-p", "rate:=20.0", "-p", "loop:=true", "-p", "log_every:=0"),
        executable("record", str(out), *wanted) as recorder,
    ):
        lines = _lines(recorder)
        assert wait_for(lambda: sum("recording /" in line for line in lines) == 3, 20.0), lines
        # a second's worth of steps at 20 Hz, then Ctrl-C
        assert not wait_for(lambda: recorder.poll() is not None, 1.5)
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=15) == 0
    assert bag_topics(out) == {t: topics.TOPIC_TYPES[t] for t in wanted}
    counts = Counter()
    for message in read_messages(out):
        counts[message.topic] += 1
        if message.topic == topics.CAMERA_IMAGE:
            assert messages.msg_to_image(message.msg).shape == (80,)
    assert counts[topics.ODOM] >= 10 and counts[topics.CAMERA_IMAGE] >= 10
    assert counts[topics.FIELD_MARKERS] == 1  # sent before record started: transient-local
    (mcap_file,) = out.glob("*.mcap")
    with mcap_file.open("rb") as stream:
        assert sum(1 for _ in make_reader(stream, validate_crcs=True).iter_messages()) == sum(counts.values())


def test_bag_player_publishes_the_bag_in_order_with_clock():
    bag = BAGS / "fig2"
    expected = list(read_raw(bag, [topics.CAMERA_IMAGE]))
    with probe_node("player_probe") as probe:
        images: list[Image] = []
        odom: list[Odometry] = []
        clock: list[Clock] = []
        probe.create_subscription(Image, topics.CAMERA_IMAGE, images.append, SENSOR_QOS)
        probe.create_subscription(Odometry, topics.ODOM, odom.append, SENSOR_QOS)
        probe.create_subscription(Clock, topics.CLOCK, clock.append, 10)
        with executable("bag_player", str(bag), "--rate", "10", "--delay", "5") as player:
            output, _ = player.communicate(timeout=60)
            assert player.returncode == 0, output
            assert "done" in output
        wait_for(lambda: len(images) == len(expected), 5.0)  # the checks below allow a few lost to discovery
    received = [messages.stamp_to_ns(m.header.stamp) for m in images]
    # every image, in the recorded order; on a loaded machine discovery may miss the first few
    assert len(received) >= len(expected) - 3, (len(received), len(expected))
    tail = expected[len(expected) - len(received) :]
    assert received == [m.stamp_ns for m in tail]
    for msg, raw in zip(images, tail, strict=True):
        assert bytes(msg.data) == bytes(messages.msg_to_image(deserialize_message(raw.data, Image)).tobytes())
    assert len(odom) >= len(expected) - 3
    clock_ns = [messages.stamp_to_ns(c.clock) for c in clock]
    assert clock_ns == sorted(clock_ns) and clock_ns[-1] == received[-1]
