"""Suite-wide set-up: each test run talks DDS on its own domain, on this machine only."""

from __future__ import annotations

import os

# One ROS domain per pytest process, so parallel runs (and other sessions) never hear
# each other; discovery stays on the loopback interface.
os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("AMENT_PREFIX_PATH", os.path.join(os.path.dirname(__file__), "..", ".venv"))
