"""Suite-wide set-up: each test run talks DDS on its own domain, on this machine only."""

from __future__ import annotations

import os

# One ROS domain per pytest process, so parallel runs (and other sessions) never hear
# each other; discovery stays on the loopback interface.
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("AMENT_PREFIX_PATH", os.path.join(os.path.dirname(__file__), "..", ".venv"))


def pytest_sessionstart(session: object) -> None:
    """Compile the particle filter's numba loops here, once, before any test starts a node: from a
    cold cache (a fresh clone, an edit) that takes some 8 s, which would otherwise fall inside the
    first node test's start-up wait. Later processes load the cached code."""
    from vizloc_mcl.condensation import warm_up

    warm_up()
