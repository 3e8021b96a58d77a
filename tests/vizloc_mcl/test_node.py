"""mcl_node over real DDS (wiring only; the algorithm is tested in test_condensation.py)."""

from __future__ import annotations

import pytest

from tests.localizer_wiring import ROOT, check_bad_parameter, check_wiring
from tests.rostools import executable, probe_node

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("executor", ["events", "single"])
def test_images_in_poses_and_particles_out_and_initial_pose(executor, monkeypatch):
    """On either executor of ``VIZLOC_EXECUTOR`` (the events one is the default)."""
    monkeypatch.setenv("VIZLOC_EXECUTOR", executor)
    params = str(ROOT / "config" / "mcl.yaml")
    with (
        executable(
            "mcl_node", "--ros-args", "--params-file", params, "-p", "n_samples:=500", package="vizloc_mcl"
        ) as process,
        probe_node("mcl_probe") as probe,
    ):
        cov = check_wiring(probe, process, "mcl", max_particles=500)
    assert cov[0, 0] < 0.05**2


def test_bad_parameter_is_refused_in_one_line():
    check_bad_parameter("vizloc_mcl", "mcl_node", "resampling:=bogus")


def test_unknown_executor_is_refused_in_one_line(monkeypatch):
    monkeypatch.setenv("VIZLOC_EXECUTOR", "bogus")
    check_bad_parameter("vizloc_mcl", "mcl_node", "n_samples:=500", names="VIZLOC_EXECUTOR")
