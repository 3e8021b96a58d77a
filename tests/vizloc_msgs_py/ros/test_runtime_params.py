"""Parameters at runtime over real DDS, with rclpy's parameter client (what ``ros2 param set`` uses)."""

from __future__ import annotations

import numpy as np
import pytest
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import Image

from tests.localizer_wiring import ROOT
from tests.rostools import executable, probe_node, ros_msg, wait_for
from vizloc_msgs_py.camera import Camera, ideal_image
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros.messages import image_to_msg, pose_to_odometry
from vizloc_msgs_py.ros.node import SENSOR_QOS

pytestmark = pytest.mark.ros


def _set(client: AsyncParameterClient, **values):
    future = client.set_parameters(
        [Parameter(name.replace("__", "."), value=v) for name, v in values.items()]
    )
    assert wait_for(future.done, 15.0), "no answer from the parameter service"
    return future.result().results


def _get(client: AsyncParameterClient, name: str):
    future = client.get_parameters([name])
    assert wait_for(future.done, 15.0)
    return future.result().values[0]


def test_mcl_node_applies_refuses_and_range_checks_at_runtime():
    params = str(ROOT / "config" / "mcl_paper.yaml")
    with (
        executable("mcl_node", "--ros-args", "--params-file", params, package="vizloc_mcl") as process,
        probe_node("param_probe") as probe,
    ):
        clouds: list[PoseArray] = []
        probe.create_subscription(PoseArray, "/mcl/particles", clouds.append, SENSOR_QOS)
        odom = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
        image = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
        client = AsyncParameterClient(probe, "mcl_node")
        assert client.wait_for_services(timeout_sec=20.0), f"no parameter services (exit {process.poll()})"
        assert wait_for(lambda: image.get_subscription_count() > 0)
        picture = ideal_image(load_map("robocup"), (1.2, 1.0, 0.3), Camera())

        def step(stamp: int) -> PoseArray:
            count = len(clouds)
            odom.publish(ros_msg(pose_to_odometry(np.zeros(3), stamp)))
            image.publish(ros_msg(image_to_msg(picture, stamp)))
            assert wait_for(lambda: len(clouds) > count, 20.0), f"no particles (exit {process.poll()})"
            return clouds[-1]

        assert len(step(1_000_000_000).poses) == 500  # 1000 samples, max_particles 500
        (result,) = _set(client, n_samples=321)
        assert result.successful, result.reason
        assert len(step(2_000_000_000).poses) == 321, "the new sample count applies at the next image"
        assert _get(client, "n_samples").integer_value == 321
        # a set that makes the parameters inconsistent is refused, naming the parameter
        (result,) = _set(client, kld_min=30_000)
        assert not result.successful and "kld_min" in result.reason and "kld_max" in result.reason
        assert _get(client, "kld_min").integer_value == 500
        # out of its range: refused by the descriptor
        (result,) = _set(client, n_samples=0)
        assert not result.successful
        assert _get(client, "n_samples").integer_value == 321
        # an unknown map is refused at once, the node goes on
        (result,) = _set(client, map="no_such_map")
        assert not result.successful and "no_such_map" in result.reason
        assert len(step(3_000_000_000).poses) == 321
        assert process.poll() is None


def test_sim_node_takes_its_rate_and_refuses_what_fixes_the_run():
    with (
        executable("sim_node", "--ros-args", "-p", "rate:=5.0", "-p", "log_every:=0") as process,
        probe_node("sim_param_probe") as probe,
    ):
        client = AsyncParameterClient(probe, "sim_node")
        assert client.wait_for_services(timeout_sec=20.0), f"no parameter services (exit {process.poll()})"
        (result,) = _set(client, rate=20.0)
        assert result.successful, result.reason
        assert _get(client, "rate").double_value == 20.0
        (result,) = _set(client, scenario="kidnap")
        assert not result.successful  # read-only: the run is drawn from it at start-up
        future = client.describe_parameters(["scenario", "image_noise.p_offset", "rate"])
        assert wait_for(future.done, 15.0)
        scenario, offset, rate = future.result().descriptors
        assert (
            scenario.read_only and "Read-only: the run is drawn from it at start-up" in scenario.description
        )
        assert offset.read_only and not rate.read_only
        assert process.poll() is None


def test_bayes_node_keeps_its_cube_through_a_new_parameter_and_refuses_an_inconsistent_one():
    """The default (best) grid: a new top_k applies at the next image with the belief kept; a motion
    model the normalised mode needs is refused with the reason; an out-of-range blur too."""
    from geometry_msgs.msg import PoseWithCovarianceStamped

    with (
        executable("bayes_node", package="vizloc_bayes") as process,
        probe_node("bayes_param_probe") as probe,
    ):
        clouds: list[PoseArray] = []
        poses: list[PoseWithCovarianceStamped] = []
        probe.create_subscription(PoseArray, "/bayes/particles", clouds.append, SENSOR_QOS)
        probe.create_subscription(PoseWithCovarianceStamped, "/bayes/pose", poses.append, SENSOR_QOS)
        odom = probe.create_publisher(Odometry, "/odom", SENSOR_QOS)
        image = probe.create_publisher(Image, "/camera/image", SENSOR_QOS)
        client = AsyncParameterClient(probe, "bayes_node")
        assert client.wait_for_services(timeout_sec=30.0), f"no parameter services (exit {process.poll()})"
        assert wait_for(lambda: image.get_subscription_count() > 0, 30.0)
        assert _get(client, "motion_model").string_value == "heading"  # the best configuration by default
        picture = ideal_image(load_map("robocup"), (1.2, 1.0, 0.3), Camera())

        def step(stamp: int) -> tuple[PoseArray, PoseWithCovarianceStamped]:
            count = len(clouds)
            odom.publish(ros_msg(pose_to_odometry(np.zeros(3), stamp)))
            image.publish(ros_msg(image_to_msg(picture, stamp)))
            assert wait_for(lambda: len(clouds) > count and len(poses) > count, 30.0), (
                f"exit {process.poll()}"
            )
            return clouds[-1], poses[-1]

        def spread(pose: PoseWithCovarianceStamped) -> float:  # x-y covariance trace
            cov = np.asarray(pose.pose.covariance).reshape(6, 6)
            return float(cov[0, 0] + cov[1, 1])

        traces = []
        for k in range(1, 5):
            cloud, pose = step(k * 1_000_000_000)
            traces.append(spread(pose))
        assert len(cloud.poses) == 500
        assert traces[3] < 0.95 * traces[0], traces  # the same image again and again: the belief sharpens
        (result,) = _set(client, top_k=50)
        assert result.successful, result.reason
        cloud, pose = step(5_000_000_000)
        assert len(cloud.poses) == 50, "the new top_k applies at the next image"
        # the belief was kept: still sharper than after one image (a reset would give the first trace again)
        assert spread(pose) < 0.95 * traces[0], (traces, spread(pose))
        (result,) = _set(client, normalised=False)
        assert not result.successful and "motion_model" in result.reason
        (result,) = _set(client, translation_blur=-1.0)
        assert not result.successful
        assert _get(client, "translation_blur").double_value == 0.3
        assert process.poll() is None
