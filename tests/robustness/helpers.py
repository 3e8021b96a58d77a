"""Shared pieces of the robustness tests: one-line CLI refusals and the bad bags."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_msgs_py.ros.messages import pose_to_odometry

REPO = Path(__file__).resolve().parents[2]
REFERENCE_BAG = REPO / "bags" / "walk_noise10"


def one_line_refusal(main: Callable[[list[str]], int], argv: list[str], capsys, *words: str) -> str:
    """Run a CLI ``main(argv)``: it must return non-zero with one stderr line holding every word."""
    code = main(argv)
    captured = capsys.readouterr()
    assert code != 0, captured
    lines = [line for line in captured.err.splitlines() if line.strip() and not line.startswith("warning:")]
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err + captured.out
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def make_bad_bags(root: Path) -> dict[str, Path]:
    """The bag catalogue: empty, declared-but-empty, no needed topics, truncated, corrupted, not a bag."""
    root.mkdir(parents=True, exist_ok=True)
    bags = {
        name: root / name for name in ("empty", "declared", "unrelated", "truncated", "corrupted", "notabag")
    }
    with BagWriter(bags["empty"]):
        pass
    with BagWriter(bags["declared"]) as writer:
        for topic, msgtype in (
            ("/odom", "nav_msgs/msg/Odometry"),
            ("/camera/image", "sensor_msgs/msg/Image"),
            ("/ground_truth", "nav_msgs/msg/Odometry"),
        ):
            writer.add_topic(topic, msgtype)
    with BagWriter(bags["unrelated"]) as writer:
        writer.add_topic("/chatter", "nav_msgs/msg/Odometry")
        writer.write("/chatter", 1, pose_to_odometry(np.zeros(3), 1))
    for name in ("truncated", "corrupted"):
        shutil.copytree(REFERENCE_BAG, bags[name])
    mcap = next(bags["truncated"].glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) // 2])
    mcap = next(bags["corrupted"].glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    start = len(data) // 3
    data[start : start + 4000] = bytes((37 * i + 11) % 256 for i in range(4000))
    mcap.write_bytes(bytes(data))
    bags["notabag"].mkdir()
    (bags["notabag"] / "notes.txt").write_text("not a bag\n", encoding="utf-8")
    return bags


@pytest.fixture(scope="session")
def bad_bags(tmp_path_factory) -> dict[str, Path]:
    return make_bad_bags(tmp_path_factory.mktemp("bad_bags"))
