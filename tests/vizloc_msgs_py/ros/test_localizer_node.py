"""The shared localizer node over real DDS, with a dead-reckoning core (wiring only)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import rclpy
import threadpoolctl
from geometry_msgs.msg import PoseWithCovarianceStamped
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from sensor_msgs.msg import Image
from std_srvs.srv import Empty

from tests.rostools import ros_msg, wait_for
from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py.ros.localizer_node import LocalizerNode
from vizloc_msgs_py.ros.messages import image_to_msg, msg_to_pose, pose_to_msg, pose_to_odometry, stamp_to_ns
from vizloc_msgs_py.ros.node import POSE_QOS, SENSOR_QOS
from vizloc_msgs_py.ros.outputs import TfParams

pytestmark = pytest.mark.ros


@pytest.fixture
def graph():
    rclpy.init()
    node = LocalizerNode("dr", DeadReckoningParams, DeadReckoning)
    probe = rclpy.create_node("probe")
    # one thread, as rclpy.spin in the real node: a multi-threaded executor may run two messages
    # of one subscription out of their order of arrival
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    executor.add_node(probe)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield node, probe
    finally:
        executor.shutdown()
        thread.join(timeout=5)  # out of the executor before the nodes' entities go
        probe.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown()


def test_image_in_pose_out_stamped_as_image(graph):
    _node, probe = graph
    poses: list[PoseWithCovarianceStamped] = []
    probe.create_subscription(PoseWithCovarianceStamped, "/dr/pose", poses.append, POSE_QOS)
    odom_pub = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
    image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    assert wait_for(lambda: image_pub.get_subscription_count() > 0 and odom_pub.get_subscription_count() > 0)

    for i, x in enumerate([0.0, 0.2, 0.5]):
        stamp = 1_000_000_000 * (i + 1)
        # image first: the node waits for its odometry
        image_pub.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), stamp)))
        odom_pub.publish(ros_msg(pose_to_odometry(np.array([x, 0.0, 0.0]), stamp)))
        assert wait_for(lambda n=i + 1: len(poses) >= n), f"no pose for image {i}"
    assert [stamp_to_ns(p.header.stamp) for p in poses] == [1_000_000_000, 2_000_000_000, 3_000_000_000]
    last, _ = msg_to_pose(poses[-1])
    assert last[0] == pytest.approx(0.5)
    assert poses[-1].header.frame_id == "map"


def test_bad_image_is_dropped_and_next_valid_one_still_gives_a_pose(graph):
    _node, probe = graph
    poses: list[PoseWithCovarianceStamped] = []
    probe.create_subscription(PoseWithCovarianceStamped, "/dr/pose", poses.append, POSE_QOS)
    image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    assert wait_for(lambda: image_pub.get_subscription_count() > 0)
    bad = image_to_msg(np.zeros(79, np.uint8), 1)
    image_pub.publish(ros_msg(bad))
    time.sleep(0.3)
    assert poses == []
    image_pub.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), 2)))
    assert wait_for(lambda: len(poses) == 1)


def test_initial_pose_and_global_localization(graph):
    node, probe = graph
    init_pub = probe.create_publisher(PoseWithCovarianceStamped, "/initialpose", SENSOR_QOS)
    assert wait_for(lambda: init_pub.get_subscription_count() > 0)
    init_pub.publish(ros_msg(pose_to_msg(np.array([1.0, 1.2, 0.3]), np.eye(3) * 0.01, 0)))
    assert wait_for(lambda: node.core.pose[0] == pytest.approx(1.0))
    outside = pose_to_msg(np.array([9.0, 9.0, 0.0]), np.eye(3), 0)
    init_pub.publish(ros_msg(outside))
    time.sleep(0.3)
    assert node.core.pose[0] == pytest.approx(1.0), "a pose outside the map must be refused"

    client = probe.create_client(Empty, "/dr/global_localization")
    assert client.wait_for_service(timeout_sec=10.0)
    future = client.call_async(Empty.Request())
    assert wait_for(future.done)
    assert node.core.pose[0] == pytest.approx(0.0)


def test_metrics_published_per_image(graph):
    from diagnostic_msgs.msg import DiagnosticStatus

    _node, probe = graph
    metrics: list[DiagnosticStatus] = []
    probe.create_subscription(DiagnosticStatus, "/dr/metrics", metrics.append, SENSOR_QOS)
    image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    assert wait_for(lambda: image_pub.get_subscription_count() > 0)
    image_pub.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), 5)))
    assert wait_for(lambda: len(metrics) == 1)
    values = {kv.key: float(kv.value) for kv in metrics[0].values}
    assert metrics[0].name == "dr" and values["images"] == 1.0 and values["compute_ms"] >= 0.0


class Reconfigurable(DeadReckoning):
    """The dead-reckoning core with the ``reconfigure`` of the real cores: it keeps its pose."""

    def reconfigure(self, params: DeadReckoningParams) -> bool:
        self.start = np.array([params.start_x, 0.0, 0.0])
        return True


def test_runtime_parameters_apply_at_the_next_image(graph):
    node, probe = graph
    wire_odom = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
    wire_image = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
    assert wait_for(lambda: wire_image.get_subscription_count() > 0)

    def step(stamp: int, x: float) -> None:
        steps = node.driver.steps
        wire_odom.publish(ros_msg(pose_to_odometry(np.array([x, 0.0, 0.0]), stamp)))
        assert wait_for(lambda: node.odometry.newest() == stamp)
        wire_image.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), stamp)))
        assert wait_for(lambda: node.driver.steps > steps)

    step(1_000_000_000, 0.0)
    step(2_000_000_000, 0.5)
    assert node.core.pose[0] == pytest.approx(0.5)
    # a core without reconfigure is rebuilt: position unknown (the new start)
    result = node.set_parameters([Parameter("start_x", value=2.0)])[0]
    assert result.successful, result.reason
    assert node.params.start_x == 0.0, "applies at the next image, not before"
    step(3_000_000_000, 0.6)
    assert node.params.start_x == 2.0 and node.core.pose[0] == pytest.approx(2.1)  # the new start, moved
    # a core with reconfigure keeps its belief
    node.core = node.driver.core = Reconfigurable(None, None, node.params)
    node.core.pose = np.array([1.0, 0.0, 0.0])
    node.set_parameters([Parameter("start_x", value=3.0)])
    step(4_000_000_000, 0.7)
    assert node.core.pose[0] == pytest.approx(1.1), "kept and moved, not reset"
    # the node's own parameters apply at once; a bad value is refused with its name
    assert node.set_parameters([Parameter("max_odom_jump", value=0.05)])[0].successful
    assert node.driver.max_odom_jump == 0.05
    refused = node.set_parameters([Parameter("start_x", value=500.0)])[0]
    assert not refused.successful and "start_x" in refused.reason
    # a new camera rebuilds the core
    assert node.set_parameters([Parameter("camera.L", value=3.0)])[0].successful
    step(5_000_000_000, 0.72)
    assert not isinstance(node.core, Reconfigurable) and node.camera.L == 3.0


def _blas_threads() -> list[int]:
    return [info["num_threads"] for info in threadpoolctl.threadpool_info() if info["user_api"] == "blas"]


def test_blas_threads_limit_the_process_at_start_and_at_runtime(graph):
    node, _probe = graph
    assert _blas_threads() and set(_blas_threads()) == {1}, "one BLAS thread by default"
    assert node.set_parameters([Parameter("blas_threads", value=2)])[0].successful
    assert set(_blas_threads()) == {2}, "applies at once"
    refused = node.set_parameters([Parameter("blas_threads", value=-1)])[0]
    assert not refused.successful and set(_blas_threads()) == {2}
    assert node.set_parameters([Parameter("blas_threads", value=1)])[0].successful
    assert set(_blas_threads()) == {1}


def test_an_instance_as_defaults_gives_the_parameters_its_values():
    """The localizer nodes pass their best preset as ``defaults``: an instance's values are the defaults."""
    rclpy.init()
    try:
        node = LocalizerNode("dr", DeadReckoningParams(start_x=2.5), DeadReckoning)
        try:
            assert node.get_parameter("start_x").value == 2.5
            assert node.params == DeadReckoningParams(start_x=2.5)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()


@pytest.mark.parametrize(
    ("module", "lines"),
    [
        ("vizloc_mcl.node", ["n_samples (default 10000)", "kidnap_prior (default 0.01)"]),
        ("vizloc_bayes.node", ["motion_model (default 'heading')", "normalised (default True)"]),
    ],
)
def test_the_nodes_default_to_the_best_configuration(module, lines, capsys):
    """``--help`` lists the defaults the node declares: the best presets', not the paper's."""
    import importlib

    assert importlib.import_module(module).main(["--help"]) == 0
    out = capsys.readouterr().out
    for line in lines:
        assert line in out


def test_frames_and_tf_parameters_apply_at_once_and_are_range_checked():
    rclpy.init()
    try:
        node = LocalizerNode("dr", DeadReckoningParams, DeadReckoning)
        try:
            assert node.outputs.tf == TfParams()  # nav2_amcl's defaults
            changes = [Parameter("global_frame_id", value="world"), Parameter("tf_broadcast", value=False)]
            assert all(r.successful for r in node.set_parameters(changes))
            assert node.outputs.tf == TfParams(global_frame_id="world", tf_broadcast=False)
            refused = node.set_parameters([Parameter("transform_tolerance", value=-1.0)])[0]
            assert not refused.successful and node.outputs.tf.transform_tolerance == 1.0
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()


class SlowMetrics(DeadReckoning):
    """Dead reckoning whose metrics take half a second (as a large cube's would, scaled up)."""

    def metrics(self) -> dict[str, float]:
        time.sleep(0.5)
        return super().metrics()


def test_the_pose_goes_out_before_the_metrics_are_computed():
    from diagnostic_msgs.msg import DiagnosticStatus

    rclpy.init()
    node = LocalizerNode("dr", DeadReckoningParams, SlowMetrics)
    probe = rclpy.create_node("probe")
    executors = [SingleThreadedExecutor(), SingleThreadedExecutor()]  # the probe listens while the node works
    executors[0].add_node(node)
    executors[1].add_node(probe)
    threads = [threading.Thread(target=executor.spin, daemon=True) for executor in executors]
    for thread in threads:
        thread.start()
    try:
        arrivals: dict[str, float] = {}
        probe.create_subscription(
            PoseWithCovarianceStamped,
            "/dr/pose",
            lambda _m: arrivals.setdefault("pose", time.monotonic()),
            POSE_QOS,
        )
        probe.create_subscription(
            DiagnosticStatus,
            "/dr/metrics",
            lambda _m: arrivals.setdefault("metrics", time.monotonic()),
            SENSOR_QOS,
        )
        image_pub = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
        assert wait_for(lambda: image_pub.get_subscription_count() > 0)
        image_pub.publish(ros_msg(image_to_msg(np.zeros(80, np.uint8), 7)))
        assert wait_for(lambda: len(arrivals) == 2)
        # published before the half-second metrics: the pose arrives while the node still computes them
        assert arrivals["metrics"] - arrivals["pose"] > 0.3
    finally:
        for executor, thread in zip(executors, threads, strict=True):
            executor.shutdown()
            thread.join(timeout=5)
        probe.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown()
