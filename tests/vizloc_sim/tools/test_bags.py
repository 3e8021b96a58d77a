"""make_bag and the reference bags: determinism, the contract's topics and types, TF, readability."""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import bag_metadata, bag_topics, read_messages, read_raw
from vizloc_sim.simulator import SimParams
from vizloc_sim.tools import make_bag
from vizloc_sim.tools.bags import FRAME_TRUTH, SIM_TOPICS, Frames
from vizloc_sim.tools.mujoco_bags import MUJOCO_TOPICS
from vizloc_sim.tools.reference_bags import MUJOCO_BAGS, REFERENCE_BAGS

BAGS = Path(__file__).resolve().parents[3] / "bags"
ARGS = ["--scenario", "random_walk", "--seed", "9", "--steps", "12", "--motion-noise", "0.3"]
ARGS += ["--image-noise.p-offset", "0.2", "--image-noise.p-mutation", "0.01"]
TF_TOPICS = {topics.TF, topics.TF_STATIC}
#: The cone-camera world's reference bags (the MuJoCo one has its own topics: its tests below).
CONE_BAGS = sorted(set(REFERENCE_BAGS) - MUJOCO_BAGS)

#: The reference bags' messages on every topic but /tf and /tf_static, as they were before the TF
#: topics came (the bags of commit bedb1b3): (count, SHA-256 over each message's topic, log time and
#: bytes, in bag order). The cone-camera world stays byte for byte what it was.
BEFORE_TF = {
    "few_beacons": (201, "d18a6ee22ea254f62bb3badbcde53ff3d1580c06c37cf31736e9120893e82193"),
    "fig2": (121, "ebbd5a76c4eeaa50255d55ebfe63aaa440e5885da6a19e74a6968fe32808adb6"),
    "kidnap": (241, "7e911e6e4e9dcb5b03459761a1132f304f1a5f1eb0f9d3a155c6b4793475e4cf"),
    "large": (241, "739d49ae5a40f00ddb8c123549a15e9a125b70d87132658f5c98a2a8b4b8a8ae"),
    "symmetric": (201, "1c2392d6ebf5f979ae3baaa6a5bdaf1eefc6cf8894d9fe19d06242f5cb865dc5"),
    "walk_noise10": (201, "efcd4dcefe87bed136e9fec35b0118d3244befda6b8389ad301d65aaa4b6eb39"),
    "walk_noise30": (201, "99a4324aebe91abeb3bfb18d24706acc136732e4ffcf92dd7d0e5df0dc88bf52"),
}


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
        (["--camera-height", "-1"], "camera_height"),
        (["--odom-frame-id", "/odom"], "odom_frame_id"),
        (["--truth-frame-id", "base_link"], "its own name"),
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
    for f in dataclasses.fields(Frames):
        assert "--" + f.name.replace("_", "-") in text


@pytest.mark.parametrize("name", CONE_BAGS)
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
        if message.topic == topics.FIELD_MARKERS:
            headers = [marker.header for marker in message.msg.markers]
        elif message.topic in TF_TOPICS:
            headers = [transform.header for transform in message.msg.transforms]
        else:
            headers = [message.msg.header]
        assert {messages.stamp_to_ns(header.stamp) for header in headers} == {message.stamp_ns}
        if message.topic == topics.CAMERA_IMAGE:
            msg = message.msg
            assert (msg.height, msg.width, msg.encoding, msg.step) == (1, 80, "mono8", 80)
            assert messages.msg_to_image(msg).shape == (80,)
        elif message.topic == topics.ODOM:
            assert (message.msg.header.frame_id, message.msg.child_frame_id) == ("odom", "base_link")
        elif message.topic == topics.GROUND_TRUTH:
            assert message.msg.header.frame_id == "map"
    assert counts == {t: (1 if t in (topics.FIELD_MARKERS, topics.TF_STATIC) else steps) for t in SIM_TOPICS}
    # the mcap library reads the same file, checking every CRC
    with _mcap(bag).open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        schemas = {channel.topic for channel in reader.get_summary().channels.values()}
        n = sum(1 for _ in reader.iter_messages())
    assert schemas == set(SIM_TOPICS)
    assert n == 5 * steps + 2


@pytest.mark.parametrize("name", CONE_BAGS)
def test_reference_bag_topics_but_tf_are_byte_for_byte_as_before_tf(name):
    digest = hashlib.sha256()
    count = 0
    for m in read_raw(BAGS / name):
        if m.topic not in TF_TOPICS:
            digest.update(m.topic.encode() + b"\0" + str(m.stamp_ns).encode() + b"\0" + bytes(m.data))
            count += 1
    assert (count, digest.hexdigest()) == BEFORE_TF[name]


def _poses(bag: Path, topic: str) -> list[tuple[int, np.ndarray]]:
    return [(m.stamp_ns, messages.odometry_to_pose(m.msg)) for m in read_messages(bag, [topic])]


@pytest.mark.parametrize("name", ["fig2", "kidnap"])
def test_reference_bag_tf_is_the_odometry_the_truth_and_the_camera_mount(name):
    bag = BAGS / name
    odom, truth = _poses(bag, topics.ODOM), _poses(bag, topics.GROUND_TRUTH)
    tf = [messages.tf_to_transforms(m.msg) for m in read_messages(bag, [topics.TF])]
    assert len(tf) == len(odom) == len(truth) > 0
    for transforms, (odom_ns, odom_pose), (truth_ns, truth_pose) in zip(tf, odom, truth, strict=True):
        (s1, parent1, child1, t1), (s2, parent2, child2, t2) = transforms
        assert (s1, parent1, child1) == (odom_ns, "odom", "base_link")
        assert (s2, parent2, child2) == (truth_ns, "map", FRAME_TRUTH)
        np.testing.assert_allclose(t1, odom_pose, rtol=0, atol=1e-12)
        np.testing.assert_allclose(t2, truth_pose, rtol=0, atol=1e-12)
    (static,) = read_messages(bag, [topics.TF_STATIC])
    (mount,) = static.msg.transforms
    assert (mount.header.frame_id, mount.child_frame_id) == ("base_link", "camera")
    v, q = mount.transform.translation, mount.transform.rotation
    assert (v.x, v.y, v.z, q.x, q.y, q.z, q.w) == (0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 1.0)
    assert json.loads(bag_metadata(bag)["frames"]) == dataclasses.asdict(Frames())


def test_make_bag_frames_and_camera_height_are_options(tmp_path):
    frames = ["--odom-frame-id", "wheel_odom", "--base-frame-id", "robot", "--camera-height", "0.5"]
    assert make_bag.main([str(tmp_path / "default"), *ARGS]) == 0
    assert make_bag.main([str(tmp_path / "other"), *ARGS, *frames]) == 0
    (odom, *_) = read_messages(tmp_path / "other", [topics.ODOM])
    assert (odom.msg.header.frame_id, odom.msg.child_frame_id) == ("wheel_odom", "robot")
    (tf, *_) = read_messages(tmp_path / "other", [topics.TF])
    assert [(t.header.frame_id, t.child_frame_id) for t in tf.msg.transforms] == [
        ("wheel_odom", "robot"),
        ("map", FRAME_TRUTH),
    ]
    (static,) = read_messages(tmp_path / "other", [topics.TF_STATIC])
    assert static.msg.transforms[0].header.frame_id == "robot"
    assert static.msg.transforms[0].transform.translation.z == 0.5
    # the images and the truth do not name the odometry or base frame: the same bytes
    for topic in (topics.CAMERA_IMAGE, topics.FIELD_MARKERS):
        a = [m.data for m in read_raw(tmp_path / "default", [topic])]
        b = [m.data for m in read_raw(tmp_path / "other", [topic])]
        assert a == b and len(a) > 0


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


def test_the_reference_bags_are_the_cone_ones_and_mujoco_walk():
    assert sorted(BEFORE_TF) == CONE_BAGS
    assert sorted(MUJOCO_BAGS) == ["mujoco_walk"]
    assert sorted(p.name for p in BAGS.iterdir() if p.is_dir()) == sorted(REFERENCE_BAGS)


def test_the_mujoco_reference_bag_holds_its_contract():
    bag = BAGS / "mujoco_walk"
    meta = bag_metadata(bag)
    assert (meta["world"], meta["map"], meta["seed"], meta["steps"]) == ("mujoco", "robocup", "7", "12")
    assert list(bag_topics(bag)) == list(MUJOCO_TOPICS)
    counts = dict.fromkeys(MUJOCO_TOPICS, 0)
    for message in read_messages(bag):
        counts[message.topic] += 1
        if message.topic == "/camera/image_raw":
            msg = message.msg
            assert (msg.height, msg.width, msg.encoding, msg.step) == (240, 320, "rgb8", 960)
            assert msg.header.frame_id == "camera"
            assert np.frombuffer(bytes(msg.data), np.uint8).std() > 10  # a rendered scene, not a blank frame
        elif message.topic == "/camera/camera_info":
            assert (message.msg.height, message.msg.width) == (240, 320)
            # the principal point at the image centre, (W - 1) / 2 and (H - 1) / 2 in pixel-centre units
            assert (message.msg.k[2], message.msg.k[5]) == pytest.approx((159.5, 119.5))
            assert message.msg.k[0] == message.msg.k[4] > 0
    assert counts == {t: (1 if t in (topics.FIELD_MARKERS, topics.TF_STATIC) else 12) for t in MUJOCO_TOPICS}


def test_a_regenerated_mujoco_reference_bag_equals_the_committed_one(tmp_path):
    """MuJoCo's physics and its EGL renders are deterministic on one machine: the same bytes (also
    across processes: the reference bag is written by ``make bags``, in a process of its own)."""
    from vizloc_sim.tools.mujoco_bags import write_reference_bag
    from vizloc_sim.tools.reference_bags import main
    from vizloc_sim.worlds.errors import NoRendererError

    try:
        write_reference_bag(tmp_path / "direct")
    except NoRendererError as error:
        pytest.skip(str(error))
    assert main(["--out", str(tmp_path), "mujoco_walk"]) == 0  # what make bags runs
    committed = [(m.topic, m.stamp_ns, m.data) for m in read_raw(BAGS / "mujoco_walk")]
    assert len(committed) == 5 * 12 + 2
    for fresh in (tmp_path / "direct", tmp_path / "mujoco_walk"):
        assert [(m.topic, m.stamp_ns, m.data) for m in read_raw(fresh)] == committed
