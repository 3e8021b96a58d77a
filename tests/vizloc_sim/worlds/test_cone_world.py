"""The cone world behind the World interface: :func:`drive` over :class:`ConeWorld` is ``simulate``."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from vizloc_msgs_py.map_model import load_map
from vizloc_sim.simulator import SimParams, simulate
from vizloc_sim.worlds import drive
from vizloc_sim.worlds.cone import ConeWorld


@pytest.mark.parametrize(
    ("scenario", "seed", "steps", "options"),
    [
        ("random_walk", 3, 40, {}),
        ("kidnap", 6, 30, {"kidnap_step": 12}),
        ("paper", 1, None, {}),
        ("paper", 2, 12, {}),
        ("square", 4, None, {}),
    ],
)
def test_drive_gives_simulate_exactly(scenario, seed, steps, options):
    field = load_map("robocup")
    params = SimParams(motion_noise_trans=0.3, motion_noise_rot=0.3)
    expected = simulate(field, scenario, params, seed, steps, **options)
    got = list(
        drive(
            ConeWorld(field, params),
            field,
            scenario,
            seed,
            steps,
            period=params.period,
            sim_params=params,
            **options,
        )
    )
    assert len(got) == len(expected)
    for a, b in zip(got, expected, strict=True):
        assert (a.index, a.stamp_ns, a.command, a.kidnapped) == (b.index, b.stamp_ns, b.command, b.kidnapped)
        for name in ("odom", "truth", "image"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_worlds_import_no_mujoco():
    """Nothing of vizloc needs MuJoCo but a MuJoCo world being built: the modules import without it."""
    code = (
        "import sys, vizloc_sim.worlds, vizloc_sim.worlds.mujoco_world, vizloc_sim.tools.mujoco_bags, vizloc_sim.tools.make_bag, "
        "vizloc_sim.simulator; print('mujoco' in sys.modules)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert done.stdout.strip() == "False"
