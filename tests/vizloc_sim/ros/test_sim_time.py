"""A graph on simulated time over real DDS: bag_player's /clock drives a localizer and the recorder.

``bag_player`` publishes a reference bag with ``/clock``; ``mcl_node`` and ``record`` run with
``use_sim_time:=true``. The localizer's outputs (``/mcl/pose``, its ``map -> odom`` on ``/tf``) carry the
bag's times, not the wall clock's, and so do the recorder's log times; a recorder on simulated time
still stops after ``--duration`` wall-clock seconds when no ``/clock`` comes at all.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from geometry_msgs.msg import PoseWithCovarianceStamped
from tf2_msgs.msg import TFMessage

from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import read_messages, read_raw
from vizloc_msgs_py.ros.node import POSE_QOS, TF_QOS

pytestmark = pytest.mark.ros

BAG = Path(__file__).resolve().parents[3] / "bags" / "fig2"
SIM_TIME = ["--ros-args", "-p", "use_sim_time:=true"]
#: The localizer's future-dating of map -> odom (nav2_amcl's transform_tolerance), set apart from its
#: default so the stamps show it was applied.
TOLERANCE_NS = 250_000_000
#: Images of the bag's 30 that discovery may miss at the start on a loaded machine (seen: 4 with the
#: player's --delay at 3 s and the load average at 7 on 2 cores).
LOST = 5


def _collect(node, msg_type, topic, qos) -> list:
    received: list = []
    lock = threading.Lock()

    def callback(msg) -> None:
        with lock:
            received.append(msg)

    node.create_subscription(msg_type, topic, callback, qos)
    return received


def test_a_graph_on_simulated_time_stamps_its_outputs_with_the_bags_times(tmp_path):
    images = [m.stamp_ns for m in read_raw(BAG, [topics.CAMERA_IMAGE])]
    out = tmp_path / "recorded"
    localizer_args = [*SIM_TIME, "-p", f"transform_tolerance:={TOLERANCE_NS / 1e9}", "-p", "log_every:=0"]
    with (
        probe_node("sim_time_probe") as probe,
        executable("mcl_node", *localizer_args, package="vizloc_mcl") as localizer,
        executable("record", str(out), topics.MCL_POSE, topics.TF, *SIM_TIME) as recorder,
    ):
        poses = _collect(probe, PoseWithCovarianceStamped, topics.MCL_POSE, POSE_QOS)
        tf = _collect(probe, TFMessage, topics.TF, TF_QOS)
        assert wait_for(lambda: probe.count_publishers(topics.MCL_POSE) > 0, 30.0), localizer.poll()
        wall_start = time.time_ns()
        with executable("bag_player", str(BAG), "--rate", "10", "--delay", "5") as player:
            output, _ = player.communicate(timeout=60)
            assert player.returncode == 0, output
        assert wait_for(lambda: len(poses) >= len(images) - LOST, 10.0), (len(poses), localizer.poll())
        time.sleep(0.5)
        recorder.terminate()
        assert recorder.wait(timeout=15) == 0
        assert localizer.poll() is None

    # the poses: one per image (discovery may miss the first few), stamped as the bag's images
    stamps = [messages.stamp_to_ns(p.header.stamp) for p in poses]
    assert stamps == images[len(images) - len(stamps) :], stamps
    assert max(stamps) < wall_start // 1000  # the bag's 1..30 s, nowhere near the wall clock

    # /tf: the player's odom -> base_link at the bag's times, the localizer's map -> odom future-dated
    transforms = [t for msg in tf for t in messages.tf_to_transforms(msg)]
    played = [s for s, parent, child, _ in transforms if (parent, child) == ("odom", "base_link")]
    assert set(played) <= set(images) and len(played) >= len(images) - LOST
    map_odom = [s for s, parent, child, _ in transforms if (parent, child) == ("map", "odom")]
    assert map_odom == [s + TOLERANCE_NS for s in stamps]

    # the recorder on the same clock: each message logged at or after its stamp, within the run
    recorded = list(read_messages(out, [topics.MCL_POSE]))
    assert len(recorded) >= len(images) - LOST
    for message in recorded:
        stamp = messages.stamp_to_ns(message.msg.header.stamp)
        assert stamp <= message.stamp_ns <= stamp + 2_000_000_000, (stamp, message.stamp_ns)


def test_record_on_simulated_time_stops_after_its_wall_clock_duration_without_a_clock(tmp_path):
    start = time.monotonic()
    with executable("record", str(tmp_path / "bag"), topics.ODOM, "--duration", "2", *SIM_TIME) as recorder:
        output, _ = recorder.communicate(timeout=30)
    assert recorder.returncode == 0, output
    assert 2.0 <= time.monotonic() - start < 20.0
    assert "record: wrote" in output
