"""``localize_bag IN --out OUT``: the CONDENSATION localizer over a bag, offline.

Writes ``/mcl/pose``, ``/mcl/particles`` and ``/mcl/metrics`` (per-step ``compute_ms``,
``std_x``, ``std_y``, ``std_cos``, ``likely``, ``n_samples``, ``ess``, ...); see
:mod:`vizloc_msgs_py.offline`. Core parameters from ``--params-file config/mcl.yaml`` (or
``config/mcl_robust.yaml``) and ``-p name=value``.
"""

from __future__ import annotations

from vizloc_mcl.condensation import McParams, make_condensation
from vizloc_msgs_py.offline import localize_bag_main

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    return localize_bag_main("mcl", McParams, make_condensation, argv)


if __name__ == "__main__":
    raise SystemExit(main())
