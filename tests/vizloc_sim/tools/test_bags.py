"""make_bag and the reference bags: determinism, the contract's topics and types, readability."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import bag_metadata, bag_topics, read_messages, read_raw
from vizloc_sim.simulator import SimParams
from vizloc_sim.tools import make_bag
from vizloc_sim.tools.bags import SIM_TOPICS
from vizloc_sim.tools.reference_bags import REFERENCE_BAGS

BAGS = Path(__file__).resolve().parents[3] / "bags"
ARGS = ["--scenario", "random_walk", "--seed", "9", "--steps", "12", "--motion-noise", "0.3"]
ARGS += ["--image-noise.p-offset", "0.2", "--image-noise.p-mutation", "0.01"]


def _mcap(bag: Path) -> Path:
    (path,) = bag.glob("*.mcap")
    return path


def test_make_bag_is_byte_for_byte_deterministic(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    assert make_bag.main([str(tmp_path / "a" / "run"), *ARGS]) == 0
    assert make_bag.main([str(tmp_path / "b" / "run"), *ARGS]) == 0
    assert _mcap(tmp_path / "a" / "run").read_bytes() == _mcap(tmp_path / "b" / "run").read_bytes()
    assert make_bag.main([str(tmp_path / "c"), *ARGS[:-2], "--seed", "10"]) == 0
    a = [m.data for m in read_raw(tmp_path / "a" / "run", [topics.GROUND_TRUTH])]
    c = [m.data for m in read_raw(tmp_path / "c", [topics.GROUND_TRUTH])]
    assert a != c


def test_make_bag_refuses_to_overwrite_unless_told(tmp_path, capsys):
    out = tmp_path / "run"
    assert make_bag.main([str(out), *ARGS]) == 0
    before = _mcap(out).read_bytes()
    assert make_bag.main([str(out), *ARGS, "--seed", "1"]) == 1
    err = capsys.readouterr().err.strip()
    assert "already exists" in err and "\n" not in err and "Traceback" not in err
    assert _mcap(out).read_bytes() == before
    assert make_bag.main([str(out), *ARGS, "--seed", "1", "--overwrite"]) == 0
    assert _mcap(out).read_bytes() != before


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--map", "no_such_map"], "no_such_map"),
        (["--scenario", "no_such_scenario"], "no_such_scenario"),
        (["--camera.alpha", "-1"], "alpha"),
        (["--motion-noise-trans", "5"], "motion_noise_trans"),
        (["--steps", "0"], "steps"),
        (["--start", "10", "10", "0"], "not on the field"),
    ],
)
def test_make_bag_bad_input_is_one_line(tmp_path, capsys, extra, words):
    assert make_bag.main([str(tmp_path / "bad"), "--steps", "3", *extra]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith("make_bag: error:") and words in err and "\n" not in err
    assert not (tmp_path / "bad").exists()


def test_make_bag_help_documents_every_parameter(capsys):
    with pytest.raises(SystemExit) as exit_info:
        make_bag.main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for f in dataclasses.fields(SimParams):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else None
        names = [f"{f.name}.{g.name}" for g in dataclasses.fields(default)] if default else [f.name]
        for name in names:
            assert "--" + name.replace("_", "-") in text
    for option in (
        "--map",
        "--scenario",
        "--seed",
        "--steps",
        "--overwrite",
        "--motion-noise",
        "--kidnap-step",
    ):
        assert option in text


@pytest.mark.parametrize("name", sorted(REFERENCE_BAGS))
def test_reference_bag_holds_the_contract(name):
    bag = BAGS / name
    assert sum(p.stat().st_size for p in bag.iterdir()) < 1_000_000
    assert bag_topics(bag) == {t: topics.TOPIC_TYPES[t] for t in SIM_TOPICS}
    steps = int(bag_metadata(bag)["steps"])
    counts = dict.fromkeys(SIM_TOPICS, 0)
    last = 0
    for message in read_messages(bag):
        counts[message.topic] += 1
        assert message.stamp_ns >= last
        last = message.stamp_ns
        header = (
            message.msg.markers[0].header if message.topic == topics.FIELD_MARKERS else message.msg.header
        )
        assert messages.stamp_to_ns(header.stamp) == message.stamp_ns
        if message.topic == topics.CAMERA_IMAGE:
            msg = message.msg
            assert (msg.height, msg.width, msg.encoding, msg.step) == (1, 80, "mono8", 80)
            assert messages.msg_to_image(msg).shape == (80,)
        elif message.topic == topics.ODOM:
            assert (message.msg.header.frame_id, message.msg.child_frame_id) == ("odom", "base_link")
        elif message.topic == topics.GROUND_TRUTH:
            assert message.msg.header.frame_id == "map"
    assert counts == {t: (1 if t == topics.FIELD_MARKERS else steps) for t in SIM_TOPICS}
    # the mcap library reads the same file, checking every CRC
    with _mcap(bag).open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        schemas = {channel.topic for channel in reader.get_summary().channels.values()}
        n = sum(1 for _ in reader.iter_messages())
    assert schemas == set(SIM_TOPICS)
    assert n == 4 * steps + 1


def test_reference_bag_metadata_lets_localize_bag_rebuild_map_and_camera():
    recorded = bag_metadata(BAGS / "large")
    assert recorded["map"] == "large"
    assert float(recorded["camera.alpha"]) == pytest.approx(np.radians(60.0))
    assert float(recorded["camera.L"]) == 2.5 and recorded["camera.width"] == "80"


def test_a_regenerated_reference_bag_equals_the_committed_one(tmp_path):
    from vizloc_sim.tools.reference_bags import main

    assert main(["--out", str(tmp_path), "walk_noise30"]) == 0
    fresh = list(read_raw(tmp_path / "walk_noise30"))
    committed = list(read_raw(BAGS / "walk_noise30"))
    assert len(fresh) == len(committed) > 100
    for a, b in zip(fresh, committed, strict=True):
        assert (a.topic, a.stamp_ns, a.msgtype) == (b.topic, b.stamp_ns, b.msgtype)
        assert a.data == b.data
