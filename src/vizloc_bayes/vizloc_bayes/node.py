"""``bayes_node``: grid Bayes localization on ROS 2, the shared localizer node around :class:`BayesGrid`.

A managed (lifecycle) node, active at start-up with ``autostart`` (the default). Subscribes ``/odom``
and ``/camera/image``; publishes ``/bayes/pose``, ``/tf`` (``map -> odom``), ``/bayes/particles`` (the
most probable cells), ``/bayes/metrics`` and ``/bayes/belief`` (``nav_msgs/OccupancyGrid``: the
cube's slice at the estimated heading, scaled so its most probable cell is 100, as the greyscale
of the paper's Fig. 2; transient-local). ``/initialpose`` and ``/bayes/global_localization`` as in
:mod:`vizloc_msgs_py.ros.localizer_node`. Parameters: :class:`~vizloc_bayes.params.BayesParams`
(``config/bayes.yaml``, the default and best configuration; ``config/bayes_paper.yaml``, the
paper's), ``camera.*``, ``map``, the frames and TF (:class:`~vizloc_msgs_py.ros.outputs.TfParams`, nav2_amcl's
names), ``autostart``.
"""

from __future__ import annotations

from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.params import BEST
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import DriverParams
from vizloc_msgs_py.ros.localizer_node import LocalizerNode
from vizloc_msgs_py.ros.managed_node import LifecycleParams
from vizloc_msgs_py.ros.node import run_node
from vizloc_msgs_py.ros.outputs import TfParams

__all__ = ["main"]


def main(args: list[str] | None = None) -> int:
    """Run ``bayes_node`` until Ctrl-C."""
    return run_node(
        lambda: LocalizerNode("bayes", BEST, BayesGrid, belief=True),
        "bayes_node: grid Bayes localization (probability cube) from /odom and /camera/image.",
        [(BEST, ""), (Camera, "camera."), (DriverParams, ""), (TfParams, ""), (LifecycleParams, "")],
        args,
    )


if __name__ == "__main__":
    raise SystemExit(main())
