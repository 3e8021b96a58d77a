"""The streamed camera demo passes ``update_min_d`` and ``update_min_a`` to both localizers; the
stepped camera run and the cone world keep the parameter files' (every image updates)."""

from __future__ import annotations

import argparse
import math

import pytest
import yaml

from vizloc_sim.live import demo


@pytest.mark.parametrize(
    ("world", "rate", "expected"),
    [("mujoco", 30.0, (0.05, math.radians(5.0))), ("mujoco", 0.0, (0.0, 0.0)), ("cone", 30.0, (0.0, 0.0))],
)
def test_the_streamed_camera_run_updates_per_5_cm_or_5_degrees(tmp_path, world, rate, expected):
    args = argparse.Namespace(world=world, camera_rate=rate, map="robocup", seed=3)
    for name in demo.CAMERA_LOCALIZERS:
        path = demo.params_file(name, demo.LOCALIZERS[name], tmp_path, args)
        ((_, node),) = yaml.safe_load(path.read_text(encoding="utf-8")).items()
        values = node["ros__parameters"]
        assert (values["update_min_d"], values["update_min_a"]) == pytest.approx(expected)
