"""``localize_bag IN --out OUT``: grid Bayes localization over a bag, offline.

Writes ``/bayes/pose``, ``/bayes/particles`` (the most probable cells) and ``/bayes/metrics``
(``diagnostic_msgs/DiagnosticStatus`` per image: ``compute_ms`` = wall-clock milliseconds of
the step, ``max_probability``, ``mode_cells``, ``floor_fraction``, ``d_min``), stamped as the
input images; the output bag's metadata holds ``median_compute_ms`` and ``startup_s``. See
:mod:`vizloc_msgs_py.offline`. Core parameters from ``--params-file config/bayes.yaml`` and
``-p name=value``.
"""

from __future__ import annotations

from vizloc_bayes.grid import BayesGrid, BayesParams
from vizloc_msgs_py.offline import localize_bag_main

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    return localize_bag_main("bayes", BayesParams, BayesGrid, argv)


if __name__ == "__main__":
    raise SystemExit(main())
