"""``mcl_node``: the CONDENSATION localizer on ROS 2, the shared localizer node around :class:`Condensation`.

A managed (lifecycle) node, active at start-up with ``autostart`` (the default). Subscribes ``/odom``
and ``/camera/image``; publishes ``/mcl/pose``, ``/tf`` (``map -> odom``), ``/mcl/particles`` and
``/mcl/metrics``; ``/initialpose`` and ``/mcl/global_localization`` as in
:mod:`vizloc_msgs_py.ros.localizer_node`. Parameters: those of :class:`~vizloc_mcl.params.McParams`
(``config/mcl.yaml``, the default and best configuration; ``config/mcl_paper.yaml``, the paper's),
``camera.*``, ``map``, the frames and TF (:class:`~vizloc_msgs_py.ros.outputs.TfParams`, nav2_amcl's names),
``autostart``.
"""

from __future__ import annotations

from vizloc_mcl.condensation import make_condensation
from vizloc_mcl.params import BEST
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import DriverParams
from vizloc_msgs_py.ros.localizer_node import LocalizerNode
from vizloc_msgs_py.ros.managed_node import LifecycleParams
from vizloc_msgs_py.ros.node import run_node
from vizloc_msgs_py.ros.outputs import TfParams

__all__ = ["main"]


def main(args: list[str] | None = None) -> int:
    """Run ``mcl_node`` until Ctrl-C."""
    return run_node(
        lambda: LocalizerNode("mcl", BEST, make_condensation),
        "mcl_node: Monte Carlo (CONDENSATION) localization from /odom and /camera/image.",
        [(BEST, ""), (Camera, "camera."), (DriverParams, ""), (TfParams, ""), (LifecycleParams, "")],
        args,
    )


if __name__ == "__main__":
    raise SystemExit(main())
