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


def test_the_thresholds_are_options_and_refused_below_zero(tmp_path, capsys):
    args = argparse.Namespace(
        world="mujoco", camera_rate=30.0, map="robocup", seed=3, update_min_d=0.0, update_min_a=0.0
    )
    path = demo.params_file("best/bayes", demo.LOCALIZERS["best/bayes"], tmp_path, args)
    ((_, node),) = yaml.safe_load(path.read_text(encoding="utf-8")).items()
    assert (node["ros__parameters"]["update_min_d"], node["ros__parameters"]["update_min_a"]) == (0.0, 0.0)
    with pytest.raises(SystemExit) as exit_info:
        demo.main(["--world", "mujoco", "--update-min-d", "-0.1"])
    assert exit_info.value.code == 2 and "--update-min-d" in capsys.readouterr().err


def test_the_update_study_reads_seed_ranges_and_refuses_bad_thresholds(capsys):
    from vizloc_sim.live import update_study

    assert update_study._seeds("0-2,5") == [0, 1, 2, 5]
    with pytest.raises(SystemExit) as exit_info:
        update_study.main(["--thresholds", "0.05"])
    assert exit_info.value.code == 2 and "--thresholds" in capsys.readouterr().err
