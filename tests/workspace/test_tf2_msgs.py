"""tf2_msgs in the venv: `make setup` generates it from interfaces/tf2_msgs where the wheels have none.

The generated TFMessage must be the official one, in its CDR layout on the wire and by its RIHS01 type
hash (what DDS peers of other ROS 2 Jazzy installs compare), as ``rosbags``' Jazzy type store has
it; ament must find it as ``ros2`` tools do; and /tf and /tf_static must carry it over real DDS.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore

from tests.rostools import probe_node, wait_for
from vizloc_msgs_py.ros.messages import deserialize, serialize, tf_to_transforms, transforms_to_tf
from vizloc_msgs_py.ros.node import message_class
from vizloc_msgs_py.topics import FRAME_BASE, FRAME_MAP, FRAME_ODOM, TF, TF_STATIC

ROOT = Path(__file__).resolve().parents[2]
INTERFACES = ROOT / "interfaces"
MSGTYPE = "tf2_msgs/msg/TFMessage"

#: tf2_ros::DynamicBroadcasterQoS and StaticBroadcasterQoS, what tf2's broadcasters and listeners use.
DYNAMIC_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
STATIC_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


def official_hash() -> str:
    """TFMessage's RIHS01 hash in ROS 2 Jazzy, as rosbags computes it from its own definitions."""
    return get_typestore(Stores.ROS2_JAZZY).hash_rihs01(MSGTYPE)


def sample_transforms() -> list[tuple[int, str, str, np.ndarray]]:
    return [
        (1_234_567_891_011, FRAME_MAP, FRAME_ODOM, np.array([1.5, -2.25, 0.7])),
        (1_234_567_891_011, FRAME_ODOM, FRAME_BASE, np.array([-0.125, 3.0, -2.9])),
    ]


def assert_same_transforms(got: list, expected: list) -> None:
    assert len(got) == len(expected)
    for (stamp, parent, child, pose), (e_stamp, e_parent, e_child, e_pose) in zip(got, expected, strict=True):
        assert (stamp, parent, child) == (e_stamp, e_parent, e_child)
        np.testing.assert_allclose(pose, e_pose, rtol=0, atol=1e-12)


def load_script(name: str):
    spec = importlib.util.spec_from_file_location(name, INTERFACES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_generated_type_hash_is_the_official_one():
    """The hash rosidl generated (share/tf2_msgs/msg/TFMessage.json, compiled into the type support)
    equals Jazzy's, so other installs' /tf peers match it."""
    share = Path(get_package_share_directory("tf2_msgs"))
    hashes = json.loads((share / "msg" / "TFMessage.json").read_text())["type_hashes"]
    by_name = {h["type_name"]: h["hash_string"] for h in hashes}
    assert by_name[MSGTYPE] == official_hash()
    assert official_hash().startswith("RIHS01_")


def test_ament_finds_tf2_msgs_as_ros2_tools_do():
    """What ``ros2 interface show`` and colcon's dependency checks read: the ament index lists the
    package and its interface, its share directory holds package.xml and the definition."""
    prefix = Path(get_package_prefix("tf2_msgs"))
    share = Path(get_package_share_directory("tf2_msgs"))
    assert (share / "package.xml").is_file()
    assert (share / "msg" / "TFMessage.msg").read_text().split() == [
        "geometry_msgs/TransformStamped[]",
        "transforms",
    ]
    index = prefix / "share" / "ament_index" / "resource_index"
    assert "msg/TFMessage.msg" in (index / "rosidl_interfaces" / "tf2_msgs").read_text().split()
    # the Python module is the one installed beside the package in the same prefix
    module = message_class(MSGTYPE).__module__
    assert Path(sys.modules[module].__file__).resolve().is_relative_to(prefix.resolve())


def test_rosbags_bytes_deserialize_in_rclpy_to_the_same_transforms():
    """A TFMessage serialized by the project's rosbags path (bags, the localizers' /tf) is read by
    rclpy's generated type to the same transforms, and rclpy's bytes back by rosbags."""
    expected = sample_transforms()
    data = serialize(transforms_to_tf(expected, z=0.25))
    msg = deserialize_message(data, message_class(MSGTYPE))
    assert len(msg.transforms) == 2
    first = msg.transforms[0]
    assert (first.header.frame_id, first.child_frame_id) == (FRAME_MAP, FRAME_ODOM)
    assert (first.header.stamp.sec, first.header.stamp.nanosec) == (1234, 567_891_011)
    assert (first.transform.translation.x, first.transform.translation.y) == (1.5, -2.25)
    assert first.transform.translation.z == 0.25
    back = serialize_message(msg)
    assert len(back) == len(data)  # the same layout (the CDR padding bytes themselves may differ)
    assert_same_transforms(tf_to_transforms(deserialize(back, MSGTYPE)), expected)


def test_patch_cmake_exports_is_idempotent_and_left_nothing_to_patch(tmp_path):
    patch = load_script("patch_cmake_exports")
    text = (
        'INTERFACE_INCLUDE_DIRECTORIES "/opt/python/cp311-cp311/include/python3.11;'
        '/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"'
    )
    once = patch.patch_text(text, "/py/include", "/np/include")
    assert once == 'INTERFACE_INCLUDE_DIRECTORIES "/py/include;/np/include"'
    assert patch.patch_text(once, "/py/include", "/np/include") == once
    export = tmp_path / "share" / "demo_msgs" / "cmake" / "export_demo_msgs__rosidl_generator_pyExport.cmake"
    export.parent.mkdir(parents=True)
    export.write_text(text)
    assert patch.patch_prefix(tmp_path, "/py/include", "/np/include") == [export]
    assert patch.patch_prefix(tmp_path, "/py/include", "/np/include") == []
    # make setup ran it over the venv: no exported CMake file names the wheels' build machine
    left = [p for p in Path(sys.prefix).glob("share/*/cmake/*.cmake") if "/opt/python/" in p.read_text()]
    assert left == []


def test_a_ros_install_providing_tf2_msgs_is_not_shadowed(tmp_path):
    """provided.py: a prefix of AMENT_PREFIX_PATH (not the venv) whose ament index lists tf2_msgs, or
    a Python path outside the venv that holds it, provides it (make setup then generates nothing);
    the venv's own copy does not count."""
    script = INTERFACES / "provided.py"
    ros = tmp_path / "opt_ros_jazzy"
    marker = ros / "share" / "ament_index" / "resource_index" / "packages" / "tf2_msgs"
    marker.parent.mkdir(parents=True)
    marker.write_text("")

    python_path = tmp_path / "site-packages"
    (python_path / "tf2_msgs").mkdir(parents=True)
    (python_path / "tf2_msgs" / "__init__.py").write_text("")

    def provided(prefix_path: str, **env: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [sys.executable, str(script), "tf2_msgs", "--venv", sys.prefix, "--prefix-path", prefix_path],
            capture_output=True,
            text=True,
            check=False,
            env={**os.environ, **env},
        )

    found = provided(f"{sys.prefix}:{ros}")
    assert found.returncode == 0 and str(ros) in found.stdout
    assert provided(sys.prefix).returncode == 1
    assert provided("").returncode == 1
    # a sourced install's Python packages (PYTHONPATH) provide it too
    on_path = provided("", PYTHONPATH=str(python_path))
    assert on_path.returncode == 0 and str(python_path) in on_path.stdout


@pytest.mark.ros
def test_rclpy_type_support_carries_the_official_hash():
    """The hash rclpy's type support announces on DDS for a /tf publisher (what ``ros2 topic info
    -v`` prints and other nodes match against) is Jazzy's."""
    with probe_node("tf2_msgs_hash_probe") as node:
        node.create_publisher(message_class(MSGTYPE), TF, DYNAMIC_QOS)
        assert wait_for(lambda: len(node.get_publishers_info_by_topic(TF)) == 1, timeout=5.0)
        (info,) = node.get_publishers_info_by_topic(TF)
        assert info.topic_type == MSGTYPE
        assert str(info.topic_type_hash) == official_hash()


@pytest.mark.ros
def test_tf_and_tf_static_over_dds():
    """/tf with tf2's dynamic QoS, and /tf_static with its latched QoS to a subscriber that joins
    after the one publication: both arrive with the transforms sent."""
    cls = message_class(MSGTYPE)
    expected = sample_transforms()
    msg = deserialize_message(serialize(transforms_to_tf(expected)), cls)
    with probe_node("tf2_msgs_publisher") as pub_node, probe_node("tf2_msgs_subscriber") as sub_node:
        received: dict[str, list] = {TF: [], TF_STATIC: []}
        sub_node.create_subscription(cls, TF, received[TF].append, DYNAMIC_QOS)
        dynamic = pub_node.create_publisher(cls, TF, DYNAMIC_QOS)
        static = pub_node.create_publisher(cls, TF_STATIC, STATIC_QOS)
        static.publish(msg)
        assert wait_for(lambda: dynamic.get_subscription_count() == 1)
        dynamic.publish(msg)
        assert wait_for(lambda: len(received[TF]) == 1)
        sub_node.create_subscription(cls, TF_STATIC, received[TF_STATIC].append, STATIC_QOS)
        assert wait_for(lambda: len(received[TF_STATIC]) == 1)
        for topic in (TF, TF_STATIC):
            got = tf_to_transforms(deserialize(serialize_message(received[topic][0]), MSGTYPE))
            assert_same_transforms(got, expected)
