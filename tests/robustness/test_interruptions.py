"""Interruptions: record and localize_bag stopped by SIGINT or SIGTERM leave a readable bag with
everything so far; after SIGKILL, ``bagio.recover`` rebuilds a readable bag from what reached the disk."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from nav_msgs.msg import Odometry

from tests.robustness.helpers import REFERENCE_BAG
from tests.rostools import LIB, executable, probe_node, ros_msg, wait_for
from vizloc_msgs_py.errors import BagError
from vizloc_msgs_py.ros.bagio import BagWriter, bag_metadata, bag_topics, read_messages, read_raw, recover
from vizloc_msgs_py.ros.messages import odometry_to_pose, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.ros.node import SENSOR_QOS
from vizloc_sim.tools import make_bag

pytestmark = pytest.mark.slow
TOPIC = "/robustness/odom"
COUNT = 30


def _record_then(tmp_path: Path, stop) -> tuple[Path, subprocess.Popen]:
    """Run record on TOPIC, publish COUNT messages, then ``stop(process)``."""
    bag = tmp_path / "rec"
    with (
        executable("record", str(bag), TOPIC) as process,
        probe_node("robustness_record_probe") as probe,
    ):
        pub = probe.create_publisher(Odometry, TOPIC, SENSOR_QOS)
        assert wait_for(lambda: pub.get_subscription_count() > 0, timeout=30), "record did not subscribe"
        for i in range(COUNT):
            pub.publish(ros_msg(pose_to_odometry(np.array([0.01 * i, 0.0, 0.0]), (i + 1) * 1_000_000_000)))
            time.sleep(0.01)
        time.sleep(1.5)  # delivered, and (record flushes every second) on disk
        stop(process)
        process.wait(timeout=20)
        out = process.stdout.read()
    return bag, process, out


def _check_all(bag: Path) -> None:
    messages = list(read_messages(bag, [TOPIC]))
    assert [stamp_to_ns(m.msg.header.stamp) for m in messages] == [
        (i + 1) * 1_000_000_000 for i in range(COUNT)
    ]
    assert odometry_to_pose(messages[-1].msg)[0] == pytest.approx(0.01 * (COUNT - 1))


@pytest.mark.ros
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_record_stopped_by_a_signal_keeps_every_message(tmp_path, sig):
    bag, process, out = _record_then(tmp_path, lambda p: p.send_signal(sig))
    assert process.returncode == 0, out
    assert f"{TOPIC} {COUNT}" in out
    _check_all(bag)


@pytest.mark.ros
def test_record_killed_is_recovered(tmp_path):
    bag, process, _ = _record_then(tmp_path, lambda p: p.kill())
    assert process.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists(), "a killed writer leaves no metadata"
    with pytest.raises(BagError):
        list(read_raw(bag))
    result = recover(bag, tmp_path / "recovered")
    assert result.per_topic == {TOPIC: COUNT} and result.skipped == 0
    assert "cut short" in result.stopped_at
    _check_all(tmp_path / "recovered")
    assert bag_metadata(tmp_path / "recovered")["recovered_from"] == str(bag)


def test_recover_of_a_truncated_bag_gives_a_prefix_of_the_original(tmp_path):
    """A bag flushed as it goes (one chunk per flush) cut at 70 %: the complete chunks come back."""
    original = list(read_raw(REFERENCE_BAG))
    damaged = tmp_path / "cut"
    with BagWriter(damaged, flush_period=0.0) as writer:
        for topic, msgtype in bag_topics(REFERENCE_BAG).items():
            writer.add_topic(topic, msgtype, latched=topic == "/field_markers")
        for message in original:
            writer.write(message.topic, message.stamp_ns, message.data)
    mcap = next(damaged.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: int(len(data) * 0.7)])
    result = recover(damaged, tmp_path / "fixed")
    got = list(read_raw(tmp_path / "fixed"))
    assert len(original) // 2 < len(got) < len(original)
    assert result.messages == len(got)
    key = lambda m: (m.stamp_ns, m.topic, m.data)  # noqa: E731
    assert set(map(key, got)) <= set(map(key, original)), "byte for byte"
    last = max(m.stamp_ns for m in got)
    assert {key(m) for m in original if m.stamp_ns < last} <= set(map(key, got)), "a prefix in time"


def test_recover_refuses_what_holds_nothing(bad_bags, tmp_path):
    with pytest.raises(BagError, match=r"expected one \.mcap|nothing recoverable"):
        recover(bad_bags["notabag"], tmp_path / "x")
    with pytest.raises(BagError, match="must not replace"):
        recover(REFERENCE_BAG, REFERENCE_BAG)


def test_recover_command_line(tmp_path):
    damaged = tmp_path / "cut"
    shutil.copytree(REFERENCE_BAG, damaged)
    mcap = next(damaged.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:-100])
    result = subprocess.run(
        [sys.executable, "-m", "vizloc_msgs_py.ros.bagio", "recover", str(damaged)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    assert len(list(read_raw(tmp_path / "cut_recovered"))) > 0
    again = subprocess.run(
        [sys.executable, "-m", "vizloc_msgs_py.ros.bagio", "recover", str(tmp_path / "nothing")],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert again.returncode == 1 and len(again.stderr.strip().splitlines()) == 1
    assert "Traceback" not in again.stderr


@pytest.fixture(scope="module")
def long_bag(tmp_path_factory) -> Path:
    bag = tmp_path_factory.mktemp("long") / "walk"
    assert make_bag.main([str(bag), "--scenario", "random_walk", "--seed", "4", "--steps", "500"]) == 0
    return bag


SLOW = {"bayes": [], "mcl": ["-p", "n_samples=20000"]}


@pytest.mark.parametrize(
    ("method", "sig"), [("bayes", signal.SIGINT), ("mcl", signal.SIGTERM), ("mcl", signal.SIGINT)]
)
def test_localize_bag_stopped_by_a_signal_keeps_every_estimate_so_far(long_bag, tmp_path, method, sig):
    out = tmp_path / "est"
    process = subprocess.Popen(
        [str(LIB / f"vizloc_{method}" / "localize_bag"), str(long_bag), "--out", str(out), *SLOW[method]],
        env=dict(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert wait_for(lambda: any(out.glob("*.mcap")) or process.poll() is not None, timeout=60)
        time.sleep(0.5)
        assert process.poll() is None, "finished before the signal: make the run longer"
        process.send_signal(sig)
        _stdout, stderr = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    images = [m.stamp_ns for m in read_raw(long_bag, ["/camera/image"])]
    poses = [stamp_to_ns(m.msg.header.stamp) for m in read_messages(out, [f"/{method}/pose"])]
    assert 0 < len(poses) < len(images)
    assert poses == images[: len(poses)], "every estimate so far, in order, stamped as its image"
    assert bag_metadata(out)["method"] == method


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_an_image_ends_localize_bag_after_that_image_is_written(tmp_path, monkeypatch, sig):
    """The signal lands inside the fifth image's work (here, as its outputs are made): the run ends once
    that image's estimate is written, 5 poses, status 130. Raised where it landed, it cut the image short
    (4 poses), and inside a compiled call it became numba's SystemError, a traceback."""
    from vizloc_mcl.localize_bag import main
    from vizloc_msgs_py.ros.outputs import Outputs

    made = Outputs.messages

    def messages(self, core, record):
        if record.index == 4:
            os.kill(os.getpid(), sig)
        return made(self, core, record)

    monkeypatch.setattr(Outputs, "messages", messages)
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        status = main([str(REFERENCE_BAG), "--out", str(tmp_path / "est"), "--quiet"])
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
    assert status == 130
    images = [m.stamp_ns for m in read_raw(REFERENCE_BAG, ["/camera/image"])]
    poses = [stamp_to_ns(m.msg.header.stamp) for m in read_messages(tmp_path / "est", ["/mcl/pose"])]
    assert poses == images[:5]


@pytest.mark.parametrize("damage", ["cut", "corrupted"])
def test_recover_reads_into_a_damaged_single_chunk(bad_bags, tmp_path, damage):
    """The reference bags are one MCAP chunk: the stream reader drops it whole, the salvage walk does not."""
    if damage == "cut":
        damaged = tmp_path / "cut"
        shutil.copytree(REFERENCE_BAG, damaged)
        mcap = next(damaged.glob("*.mcap"))
        mcap.write_bytes(mcap.read_bytes()[: int(mcap.stat().st_size * 0.7)])
    else:
        damaged = bad_bags["corrupted"]
    result = recover(damaged, tmp_path / "fixed")
    original = {(m.topic, m.stamp_ns, m.data) for m in read_raw(REFERENCE_BAG)}
    got = [(m.topic, m.stamp_ns, m.data) for m in read_raw(tmp_path / "fixed")]
    assert len(got) > len(original) // 4, result
    # rosbags writes no CRCs: a message hit by the damage that still deserializes cannot be told
    # from an intact one; at most the one the damage starts in is kept
    assert len(set(got) - original) <= (0 if damage == "cut" else 1)
    assert "/camera/image" in {topic for topic, _, _ in got}
