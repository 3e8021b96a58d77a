"""``localize_bag IN --out OUT``: the CONDENSATION localizer over a bag, offline (no rclpy).

Writes what ``mcl_node`` publishes: ``/mcl/pose``, ``/tf`` (``map -> odom``), ``/mcl/particles`` and ``/mcl/metrics``
(per-step ``compute_ms``, ``std_x``, ``std_y``, ``std_cos``, ``likely``, ``n_samples``, ``ess``,
...); see :mod:`vizloc_msgs_py.ros.localize_bag`. Core parameters: the best configuration
(:data:`vizloc_mcl.params.BEST`, as ``mcl_node``; ``config/mcl.yaml`` holds the same), under
``--params-file`` (``config/mcl_paper.yaml``: the paper's) and ``-p name=value``; the sampler's seed
is the parameter ``seed``.
"""

from __future__ import annotations

from vizloc_mcl.condensation import make_condensation
from vizloc_mcl.params import BEST
from vizloc_msgs_py.ros.localize_bag import localize_bag_main

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    return localize_bag_main("mcl", BEST, make_condensation, argv)


if __name__ == "__main__":
    raise SystemExit(main())
