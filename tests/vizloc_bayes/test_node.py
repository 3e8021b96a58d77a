"""bayes_node over real DDS (wiring only; the algorithm is tested in test_grid.py)."""

from __future__ import annotations

import pytest
from nav_msgs.msg import OccupancyGrid

from tests.localizer_wiring import ROOT, check_bad_parameter, check_wiring
from tests.rostools import executable, probe_node, wait_for
from vizloc_msgs_py.ros.messages import stamp_to_ns
from vizloc_msgs_py.ros.node import LATCHED_QOS

pytestmark = pytest.mark.ros


def test_images_in_pose_particles_belief_out_initial_pose_and_reset():
    params = str(ROOT / "config" / "bayes.yaml")
    with (
        executable(
            "bayes_node", "--ros-args", "--params-file", params, "-p", "top_k:=200", package="vizloc_bayes"
        ) as process,
        probe_node("bayes_probe") as probe,
    ):
        beliefs: list[OccupancyGrid] = []
        probe.create_subscription(OccupancyGrid, "/bayes/belief", beliefs.append, LATCHED_QOS)
        check_wiring(probe, process, "bayes", max_particles=200)
        assert wait_for(lambda: len(beliefs) >= 1)
    grid = beliefs[-1]
    assert (grid.info.width, grid.info.height) == (58, 48)
    assert grid.info.resolution == pytest.approx(0.05)
    assert max(grid.data) == 100 and stamp_to_ns(grid.header.stamp) >= 3_000_000_000


def test_bad_parameter_is_refused_in_one_line():
    check_bad_parameter("vizloc_bayes", "bayes_node", "angle_resolution_deg:=7.0")
