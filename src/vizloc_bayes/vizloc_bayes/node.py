"""``bayes_node``: grid Bayes localization on ROS 2, a thin wrapper over the shared driver.

Subscribes ``/odom`` and ``/camera/image``; publishes ``/bayes/pose``, ``/bayes/particles``
(the most probable cells) and ``/bayes/belief`` (``nav_msgs/OccupancyGrid``: the cube's
slice at the estimated heading, scaled so its most probable cell is 100, as the greyscale
of the paper's Fig. 2; transient-local). ``/initialpose`` and ``/bayes/global_localization``
as in :mod:`vizloc_msgs_py.localizer_node`. Parameters: :class:`~vizloc_bayes.grid.BayesParams`
(``config/bayes.yaml``), ``camera.*``, ``map``.
"""

from __future__ import annotations

from nav_msgs.msg import OccupancyGrid

from vizloc_bayes.grid import BayesGrid, BayesParams
from vizloc_msgs_py import conversions, topics
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.localizer_node import DriverParams, LocalizerNode
from vizloc_msgs_py.motion import PoseEstimate
from vizloc_msgs_py.qos import LATCHED_QOS
from vizloc_msgs_py.ros_params import run_node

__all__ = ["BayesNode", "main"]


class BayesNode(LocalizerNode):
    """The shared localizer node around :class:`BayesGrid`, plus the belief slice."""

    def __init__(self) -> None:
        super().__init__("bayes", BayesParams, BayesGrid)
        self.belief_pub = self.create_publisher(OccupancyGrid, topics.BAYES_BELIEF, LATCHED_QOS)

    def on_estimate(self, stamp: int, estimate: PoseEstimate) -> None:
        """Publish the slice of the cube at the estimated heading."""
        belief = self.core.belief_slice(float(estimate.pose[2]))
        self.belief_pub.publish(conversions.belief_to_grid(belief, self.core.resolution, stamp))


def main(args: list[str] | None = None) -> int:
    """Run ``bayes_node`` until Ctrl-C."""
    return run_node(
        BayesNode,
        "bayes_node: grid Bayes localization (probability cube) from /odom and /camera/image.",
        [(BayesParams, ""), (Camera, "camera."), (DriverParams, "")],
        args,
    )


if __name__ == "__main__":
    raise SystemExit(main())
