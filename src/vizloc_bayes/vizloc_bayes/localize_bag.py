"""``localize_bag IN --out OUT``: grid Bayes localization over a bag, offline (no rclpy).

Writes what ``bayes_node`` publishes: ``/bayes/pose``, ``/tf`` (``map -> odom``), ``/bayes/particles`` (the most probable
cells), ``/bayes/metrics`` (``diagnostic_msgs/DiagnosticStatus`` per image: ``compute_ms`` =
wall-clock milliseconds of the step, and the core's metrics) and ``/bayes/belief`` (the cube's
slice at the estimated heading, paper Fig. 2), stamped as the input images; the output bag's
metadata holds ``median_compute_ms`` and ``startup_s``. See :mod:`vizloc_msgs_py.ros.localize_bag`.
Core parameters: the best configuration (:data:`vizloc_bayes.params.BEST`, as ``bayes_node``), under
``--params-file`` (``config/bayes_paper.yaml``: the paper's) and ``-p name=value``.
"""

from __future__ import annotations

from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.params import BEST
from vizloc_msgs_py.ros.localize_bag import localize_bag_main

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    return localize_bag_main("bayes", BEST, BayesGrid, argv, belief=True)


if __name__ == "__main__":
    raise SystemExit(main())
