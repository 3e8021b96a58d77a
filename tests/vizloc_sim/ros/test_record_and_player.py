"""record and bag_player over real DDS: a SIGINT still gives a readable bag; playback in order."""

from __future__ import annotations

import signal
import threading
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from tf2_msgs.msg import TFMessage

from tests.rostools import executable, probe_node, ros_msg, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagWriter, bag_topics, read_messages, read_raw
from vizloc_msgs_py.ros.node import LATCHED_QOS, SENSOR_PUB_QOS, SENSOR_QOS, TF_QOS
from vizloc_sim.ros import bag_player_node as bag_player
from vizloc_sim.ros import record_node
from vizloc_sim.ros.bag_player_node import topic_classes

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
    started_ns = time.time_ns()
    wanted = [topics.ODOM, topics.TF, topics.CAMERA_IMAGE, topics.FIELD_MARKERS, topics.TF_STATIC]
    with (
        executable("sim_node", "--ros-args", "-p", "rate:=20.0", "-p", "loop:=true", "-p", "log_every:=0"),
        executable("record", str(out), *wanted) as recorder,
    ):
        lines = _lines(recorder)
        assert wait_for(lambda: sum("recording /" in line for line in lines) == len(wanted), 20.0), lines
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
    assert counts[topics.ODOM] >= 10 and counts[topics.CAMERA_IMAGE] >= 10 and counts[topics.TF] >= 10
    # sent before record started: transient-local
    assert counts[topics.FIELD_MARKERS] == counts[topics.TF_STATIC] == 1
    # sim_node on wall-clock time: /tf stamped as /odom, at the time of publication
    odom_stamps = {messages.stamp_to_ns(m.msg.header.stamp) for m in read_messages(out, [topics.ODOM])}
    tf_stamps = [
        {messages.stamp_to_ns(t.header.stamp) for t in m.msg.transforms}
        for m in read_messages(out, [topics.TF])
    ]
    assert all(len(s) == 1 and s <= odom_stamps for s in tf_stamps)
    assert all(started_ns <= stamp < time.time_ns() for stamp in odom_stamps)
    (mcap_file,) = out.glob("*.mcap")
    with mcap_file.open("rb") as stream:
        assert sum(1 for _ in make_reader(stream, validate_crcs=True).iter_messages()) == sum(counts.values())


def test_a_recorder_stalled_for_a_second_and_a_half_loses_no_message(tmp_path):
    """A reliable publisher of SENSOR_PUB_QOS holds 100 messages for a reader that has not taken them: a
    recorder stopped (SIGSTOP) for 1.5 s of a 50 Hz stream records every one (10 deep it lost most)."""
    out = tmp_path / "stalled"
    with probe_node("stall_publisher") as node, executable("record", str(out), topics.ODOM) as recorder:
        publisher = node.create_publisher(Odometry, topics.ODOM, SENSOR_PUB_QOS)
        lines = _lines(recorder)
        assert wait_for(lambda: any("recording /odom" in line for line in lines), 20.0), lines
        assert wait_for(lambda: publisher.get_subscription_count() >= 1, 10.0)
        sent = []
        for i in range(150):  # 3 s at 50 Hz; the recorder stands still from 0.6 s to 2.1 s
            if i == 30:
                recorder.send_signal(signal.SIGSTOP)
            if i == 105:
                recorder.send_signal(signal.SIGCONT)
            stamp = 1_000_000_000 + i * 20_000_000
            publisher.publish(ros_msg(messages.pose_to_odometry(np.zeros(3), stamp)))
            sent.append(stamp)
            time.sleep(0.02)
        time.sleep(1.0)
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(timeout=15) == 0
    recorded = [messages.stamp_to_ns(m.msg.header.stamp) for m in read_messages(out, [topics.ODOM])]
    assert recorded == sent


def test_a_recorder_behind_at_its_stop_still_writes_what_was_delivered(tmp_path):
    """A stop (a signal, --duration) ends the recording with everything delivered: 60 messages waiting in
    the recorder's subscription, not yet taken, are all written (ending at the stop wrote none; a recorder
    behind on a loaded machine lost the tail of a run so)."""
    out = tmp_path / "behind"
    context = rclpy.Context()
    rclpy.init(context=context)
    writer = BagWriter(out)
    recorder = record_node.Recorder(writer, [topics.ODOM], context=context)
    try:
        with probe_node("behind_publisher") as node:
            publisher = node.create_publisher(Odometry, topics.ODOM, SENSOR_PUB_QOS)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(recorder)  # its discovery timer, before any message exists
            assert wait_for(lambda: executor.spin_once(timeout_sec=0.05) or topics.ODOM in recorder.counts)
            executor.remove_node(recorder)
            assert wait_for(lambda: publisher.get_subscription_count() >= 1)
            sent = []
            for i in range(60):
                stamp = 1_000_000_000 + i * 20_000_000
                publisher.publish(ros_msg(messages.pose_to_odometry(np.zeros(3), stamp)))
                sent.append(stamp)
            time.sleep(1.0)  # delivered to the subscription; nothing takes them
            assert recorder.written == 0
            recorder.stopping.set()
            record_node.record_until_stopped(recorder)
    finally:
        writer.close()
        recorder.destroy_node()
        rclpy.try_shutdown(context=context)
    recorded = [messages.stamp_to_ns(m.msg.header.stamp) for m in read_messages(out, [topics.ODOM])]
    assert recorded == sent


def test_sigint_ends_a_recording_of_a_stream_that_goes_on(tmp_path):
    """The writing on after the signal is bounded: a 100 Hz stream that never pauses still ends it."""
    out = tmp_path / "stream"
    with probe_node("stream_publisher") as node, executable("record", str(out), topics.ODOM) as recorder:
        publisher = node.create_publisher(Odometry, topics.ODOM, SENSOR_PUB_QOS)
        lines = _lines(recorder)
        assert wait_for(lambda: any("recording /odom" in line for line in lines), 20.0), lines
        going = threading.Event()
        going.set()

        def stream() -> None:
            i = 0
            while going.is_set():
                publisher.publish(ros_msg(messages.pose_to_odometry(np.zeros(3), 1_000_000_000 + i)))
                i += 1
                time.sleep(0.01)

        thread = threading.Thread(target=stream, daemon=True)
        thread.start()
        try:
            time.sleep(0.5)
            recorder.send_signal(signal.SIGINT)
            assert recorder.wait(timeout=10) == 0  # (the SIGTERM and SIGKILL of a launcher come after 5 s)
        finally:
            going.clear()
            thread.join()
    assert sum(1 for _ in read_messages(out, [topics.ODOM])) > 20


def test_a_latched_topic_known_first_by_a_subscription_is_recorded_transient_local(tmp_path):
    """/tf_static seen first as a subscriber's topic (a detector's) is subscribed once its publisher comes,
    as that publisher offers it, so the one message sent before any match is recorded (subscribed volatile
    at the subscriber's sight, a live camera demo's bag held no /tf_static)."""
    out = tmp_path / "latched"
    with probe_node("latched_probe") as node:
        node.create_subscription(TFMessage, topics.TF_STATIC, lambda _: None, LATCHED_QOS)
        with executable("record", str(out), topics.TF_STATIC) as recorder:
            lines = _lines(recorder)
            time.sleep(1.5)  # record's discovery sees /tf_static, by the subscription only
            publisher = node.create_publisher(TFMessage, topics.TF_STATIC, LATCHED_QOS)
            publisher.publish(TFMessage())  # before any subscription can have matched
            assert wait_for(lambda: any("recording /tf_static" in line for line in lines), 20.0), lines
            assert any("recording /tf_static (tf2_msgs/msg/TFMessage, transient-local)" in x for x in lines)
            time.sleep(1.0)
            recorder.send_signal(signal.SIGINT)
            assert recorder.wait(timeout=15) == 0
    assert sum(1 for _ in read_messages(out, [topics.TF_STATIC])) == 1


def test_bag_player_publishes_the_bag_in_order_with_clock():
    """Also with use_sim_time (its pacing is its own, on the monotonic clock); /tf_static transient-local."""
    bag = BAGS / "fig2"
    expected = list(read_raw(bag, [topics.CAMERA_IMAGE]))
    expected_tf = {m.stamp_ns: m.data for m in read_raw(bag, [topics.TF])}
    with probe_node("player_probe") as probe:
        images: list[Image] = []
        odom: list[Odometry] = []
        clock: list[Clock] = []
        tf: list[TFMessage] = []
        static: list[TFMessage] = []
        probe.create_subscription(Image, topics.CAMERA_IMAGE, images.append, SENSOR_QOS)
        probe.create_subscription(Odometry, topics.ODOM, odom.append, SENSOR_QOS)
        probe.create_subscription(Clock, topics.CLOCK, clock.append, 10)
        probe.create_subscription(TFMessage, topics.TF, tf.append, TF_QOS)
        # transient-local: receives nothing unless the player offers it transient-local too
        probe.create_subscription(TFMessage, topics.TF_STATIC, static.append, LATCHED_QOS)
        args = ["--rate", "10", "--delay", "5", "--ros-args", "-p", "use_sim_time:=true"]
        with executable("bag_player", str(bag), *args) as player:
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
    assert len(tf) >= len(expected) - 3
    for msg in tf:
        stamp = messages.stamp_to_ns(msg.transforms[0].header.stamp)
        # rclpy's serializer leaves the CDR padding bytes as they were in memory: compare the messages
        # through rosbags' serializer, which zeroes them (every field's bytes are compared)
        received_tf = messages.deserialize(serialize_message(msg), topics.TOPIC_TYPES[topics.TF])
        assert messages.serialize(received_tf) == expected_tf[stamp]
    assert [(t.header.frame_id, t.child_frame_id) for m in static for t in m.transforms] == [
        ("base_link", "camera")
    ]


def _bag_with_a_foreign_type(path: Path) -> Path:
    """/odom and /blob, of a type no install has an rclpy class for (its definition only in the bag)."""
    with BagWriter(path) as writer:
        writer.add_topic(topics.ODOM, topics.TOPIC_TYPES[topics.ODOM])
        writer.add_topic("/blob", "vizloc_foreign_msgs/msg/Blob", msgdef="uint8[] data")
        writer.write(topics.ODOM, 1_000_000_000, messages.pose_to_odometry(np.zeros(3), 1_000_000_000))
        writer.write("/blob", 1_000_000_000, b"\x00\x01\x00\x00\x00\x00\x00\x00")
    return path


def test_bag_player_leaves_out_a_type_it_lacks_and_refuses_it_when_named(tmp_path, capsys):
    bag = _bag_with_a_foreign_type(tmp_path / "foreign")
    classes, skipped = topic_classes(bag_topics(bag), {topics.ODOM, "/blob"}, named=False)
    assert set(classes) == {topics.ODOM} and set(skipped) == {"/blob"}
    assert "vizloc_foreign_msgs/msg/Blob" in skipped["/blob"]
    assert bag_player.main([str(bag), "--topics", "/blob"]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("bag_player: error: /blob:") and "\n" not in err


def test_bag_player_waits_for_the_subscriptions_named_then_plays_every_image_to_each():
    """--wait-for /camera/image:2: nothing goes out while one subscription is matched; once a second one
    is, both get every image of the bag from the first (the playback test above allows 3 lost)."""
    bag = BAGS / "fig2"
    expected = [m.stamp_ns for m in read_raw(bag, [topics.CAMERA_IMAGE])]
    with probe_node("player_wait_probe") as probe:
        first: list[Image] = []
        probe.create_subscription(Image, topics.CAMERA_IMAGE, first.append, SENSOR_QOS)
        args = ["--rate", "20", "--delay", "0", "--no-clock", "--topics", topics.CAMERA_IMAGE]
        with executable("bag_player", str(bag), *args, "--wait-for", f"{topics.CAMERA_IMAGE}:2") as player:
            assert not wait_for(lambda: bool(first), 2.0)
            second: list[Image] = []
            probe.create_subscription(Image, topics.CAMERA_IMAGE, second.append, SENSOR_QOS)
            output, _ = player.communicate(timeout=60)
            assert player.returncode == 0 and "done" in output, output
        assert wait_for(lambda: len(first) == len(second) == len(expected), 10.0), (len(first), len(second))
    for got in (first, second):
        assert [messages.stamp_to_ns(m.header.stamp) for m in got] == expected


def test_bag_player_refuses_a_wait_for_topic_it_does_not_play():
    with executable("bag_player", str(BAGS / "fig2"), "--wait-for", "/no_such:1") as player:
        output, _ = player.communicate(timeout=60)
    assert player.returncode == 1
    assert output.strip().splitlines() == [
        "bag_player: error: --wait-for: /no_such is not a topic this playback publishes"
    ]
