"""Every algorithm core imports with rclpy and the message packages unavailable (style.md)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# Modules that must never need ROS. A core added later belongs here too.
CORE_MODULES = [
    "vizloc_msgs_py",
    "vizloc_msgs_py.camera",
    "vizloc_msgs_py.distance",
    "vizloc_msgs_py.map_model",
    "vizloc_msgs_py.geometry",
    "vizloc_msgs_py.noise",
    "vizloc_msgs_py.params",
    "vizloc_msgs_py.paths",
    "vizloc_msgs_py.localizer",
    "vizloc_msgs_py.topics",
    "vizloc_sim.simulator",
    "vizloc_bayes.grid",
    "vizloc_mcl.condensation",
]

BLOCKER = """
import sys
class Block:
    BLOCKED = ("rclpy", "sensor_msgs", "nav_msgs", "geometry_msgs", "std_msgs", "visualization_msgs",
               "builtin_interfaces", "rosgraph_msgs", "std_srvs", "rcl_interfaces", "diagnostic_msgs")
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.BLOCKED:
            raise ImportError(f"blocked for this test: {name}")
        return None
sys.meta_path.insert(0, Block())
import importlib
importlib.import_module(sys.argv[1])
import rclpy  # must fail: proves the blocker works
"""


@pytest.mark.parametrize("module", CORE_MODULES)
def test_core_imports_without_rclpy(module):
    result = subprocess.run(
        [sys.executable, "-c", BLOCKER, module], capture_output=True, text=True, timeout=60, check=False
    )
    # The module import must succeed; only the final `import rclpy` may fail.
    assert "blocked for this test: rclpy" in result.stderr, result.stderr[-2000:]
    assert result.stderr.count("blocked for this test") == 1, result.stderr[-2000:]
