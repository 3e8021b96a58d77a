"""The per-image outputs: the pose alone (sent first live) and the rest are the offline messages; the
``map -> odom`` transform."""

from __future__ import annotations

import numpy as np

from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py.driver import StepRecord
from vizloc_msgs_py.geometry import PoseEstimate, compose, wrap_angle
from vizloc_msgs_py.ros.messages import deserialize, tf_to_transforms
from vizloc_msgs_py.ros.outputs import Outputs, TfParams


def test_the_pose_alone_and_the_rest_are_the_whole_list() -> None:
    core = DeadReckoning(None, None, DeadReckoningParams())
    core.step(np.array([0.3, 0.1, 0.2]), np.zeros(80, np.uint8))
    record = StepRecord(0, 1_500_000_000, core.estimate(), 1.25, core.metrics())
    outputs = Outputs("dr", 2)
    whole = outputs.messages(core, record)
    rest = outputs.messages(core, record, pose=False)
    assert [topic.name for topic, _ in whole] == ["dr/pose", "dr/particles", "dr/metrics"]
    assert whole[0] == (outputs.pose, outputs.pose_message(record.estimate, record.stamp))
    assert whole[1:] == rest


def _transform(data: bytes) -> tuple[int, str, str, np.ndarray, float]:
    msg = deserialize(data, "tf2_msgs/msg/TFMessage")
    (stamped,) = msg.transforms
    q = stamped.transform.rotation
    ((stamp, parent, child, planar),) = tf_to_transforms(msg)
    return stamp, parent, child, planar, float(np.sqrt(q.x**2 + q.y**2 + q.z**2 + q.w**2))


def test_map_to_odom_puts_the_odometry_at_the_estimate_future_dated() -> None:
    estimate = PoseEstimate(np.array([2.0, 1.0, 3.0]), np.eye(3) * 0.01)
    odom = np.array([0.5, -0.3, -2.9])
    outputs = Outputs("dr", 2, tf=TfParams(global_frame_id="world", odom_frame_id="wheels"))
    data = outputs.tf_message(estimate, odom, 1_500_000_000)
    assert data is not None
    stamp, parent, child, planar, norm = _transform(data)
    assert (stamp, parent, child) == (2_500_000_000, "world", "wheels")  # transform_tolerance 1 s
    assert abs(norm - 1.0) < 1e-12
    np.testing.assert_allclose(compose(planar, odom), [2.0, 1.0, float(wrap_angle(3.0))], atol=1e-12)
    tolerant = Outputs("dr", 2, tf=TfParams(transform_tolerance=0.25))
    assert _transform(tolerant.tf_message(estimate, odom, 1_500_000_000) or b"")[0] == 1_750_000_000


def test_no_transform_for_a_non_finite_estimate_or_without_odometry_noted_once_each() -> None:
    outputs = Outputs("dr", 2)
    nan = PoseEstimate(np.array([np.nan, 1.0, 0.0]), np.eye(3))
    finite = PoseEstimate(np.array([1.0, 1.0, 0.0]), np.eye(3))
    for stamp in (1, 2, 3):
        assert outputs.tf_message(nan, np.zeros(3), stamp) is None
    assert outputs.tf_message(finite, np.array([0.0, np.inf, 0.0]), 4) is None
    assert outputs.tf_message(finite, None, 5) is None
    assert outputs.defects.count("tf_not_finite") == 4 and outputs.defects.count("tf_no_odom") == 1
    assert outputs.tf_message(finite, np.zeros(3), 6) is not None
    assert Outputs("dr", 2, tf=TfParams(tf_broadcast=False)).tf_message(finite, np.zeros(3), 6) is None


def test_the_transform_follows_the_pose_in_the_list_and_frames_are_the_global_one() -> None:
    core = DeadReckoning(None, None, DeadReckoningParams())
    core.step(np.array([0.3, 0.1, 0.2]), np.zeros(80, np.uint8))
    record = StepRecord(0, 1_500_000_000, core.estimate(), 1.25, core.metrics(), np.zeros(3))
    outputs = Outputs("dr", 2, tf=TfParams(global_frame_id="world"))
    whole = outputs.messages(core, record)
    assert [topic.path for topic, _ in whole] == ["/dr/pose", "/tf", "/dr/particles", "/dr/metrics"]
    assert [topic.path for topic in outputs.topics] == ["/dr/pose", "/tf", "/dr/particles", "/dr/metrics"]
    assert deserialize(whole[0][1], "geometry_msgs/msg/PoseWithCovarianceStamped").header.frame_id == "world"
    assert deserialize(whole[2][1], "geometry_msgs/msg/PoseArray").header.frame_id == "world"
