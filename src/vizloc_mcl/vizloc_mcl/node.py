"""``mcl_node``: the CONDENSATION localizer on ROS 2, a thin wrapper over the shared driver.

Subscribes ``/odom`` and ``/camera/image``; publishes ``/mcl/pose`` and ``/mcl/particles``;
``/initialpose`` and ``/mcl/global_localization`` as in :mod:`vizloc_msgs_py.localizer_node`.
Parameters: those of :class:`~vizloc_mcl.condensation.McParams` (``config/mcl.yaml``: the
paper's configuration; ``config/mcl_robust.yaml``: the robust one), ``camera.*``, ``map``.
"""

from __future__ import annotations

from vizloc_mcl.condensation import McParams, make_condensation
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.localizer_node import DriverParams, LocalizerNode
from vizloc_msgs_py.ros_params import run_node

__all__ = ["main"]


def main(args: list[str] | None = None) -> int:
    """Run ``mcl_node`` until Ctrl-C."""
    return run_node(
        lambda: LocalizerNode("mcl", McParams, make_condensation),
        "mcl_node: Monte Carlo (CONDENSATION) localization from /odom and /camera/image.",
        [(McParams, ""), (Camera, "camera."), (DriverParams, "")],
        args,
    )


if __name__ == "__main__":
    raise SystemExit(main())
