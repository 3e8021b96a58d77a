"""``make demo-camera`` (``demo --world mujoco``): sim_node world:=mujoco, beacon_detector and the two best
localizers live, the demo's table. Skipped, saying why, where the MuJoCo world cannot render (no EGL)."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from vizloc_sim.live import demo


def _params(argv: list[str]) -> dict[str, str]:
    values = argv[1:]
    assert argv[0] == "--ros-args" and values[::2] == ["-p"] * (len(values) // 2)
    return dict(item.split(":=", 1) for item in values[1::2])


def test_the_mujoco_world_gets_no_cone_noise_parameters():
    args = argparse.Namespace(
        world="mujoco", map="robocup", scenario="random_walk", seed=1, steps=5, rate=2.0, sim_delay=1.0
    )
    args.motion_noise, args.p_offset, args.p_mutation, args.camera_rate = 0.3, 0.2, 0.001, 30.0
    params = _params(demo.sim_arguments(args))
    assert params["world"] == "mujoco" and params["steps"] == "5" and params["camera_rate"] == "30.0"
    assert not {k for k in params if "noise" in k}  # sim_node refuses them in the MuJoCo world
    args.camera_rate = 0.0  # the stepping mode: no camera_rate, sim_node's default
    assert "camera_rate" not in _params(demo.sim_arguments(args))
    args.world, args.camera_rate = "cone", 30.0
    params = _params(demo.sim_arguments(args))
    assert params["motion_noise_trans"] == "0.3" and "camera_rate" not in params


def test_the_demo_reads_what_record_wrote_from_its_summary_line(tmp_path):
    log = tmp_path / "record.log"
    log.write_text(
        "[INFO] recording /odom\nrecord: wrote /tmp/b: /ground_truth 54, /best/mcl/pose 41, /tf 232\n",
        encoding="utf-8",
    )
    assert demo.recorded_counts(log) == {"/ground_truth": 54, "/best/mcl/pose": 41, "/tf": 232}
    assert demo.recorded_counts(tmp_path / "none.log") == {}
    watcher = argparse.Namespace(truths=54, poses={"best/mcl": 54, "best/bayes": 54})
    short = demo.shortfall(watcher, demo.recorded_counts(log))
    assert short == "/best/mcl/pose 41 of 54, /best/bayes/pose 0 of 54"


def test_offline_is_the_cone_world_only(capsys):
    with pytest.raises(SystemExit) as exit_info:
        demo.main(["--offline", "--world", "mujoco"])
    assert exit_info.value.code == 2 and "cone world only" in capsys.readouterr().err


@pytest.mark.ros
@pytest.mark.slow
def test_the_camera_demo_runs_the_detector_and_both_best_localizers_live_at_30_hz(tmp_path):
    out = tmp_path / "out"
    argv = [sys.executable, "-m", "vizloc_sim.live.demo", "--world", "mujoco", "--out", str(out)]
    argv += ["--steps", "3", "--sim-delay", "2"]
    result = subprocess.run(argv, capture_output=True, text=True, timeout=240, check=False)
    if result.returncode != 0 and "MuJoCo world:" in result.stderr:  # sim_node's NoRendererError
        pytest.skip(f"the MuJoCo world cannot render here: {result.stderr.strip()[-500:]}")
    assert result.returncode == 0, (result.stdout[-3000:], result.stderr[-3000:])
    table, _, latency = result.stdout.partition("Latency of the chain image -> row -> pose")
    rows = [line.split() for line in table.splitlines() if line.startswith(("paper/", "best/"))]
    assert sorted(row[0] for row in rows) == ["best/bayes", "best/mcl"]
    assert "first image within the tolerance" in table
    figures = {line.split()[0]: line.split()[1:] for line in latency.splitlines()[2:5]}
    assert sorted(figures) == ["beacon_detector", "best/bayes", "best/mcl"]
    frames = int(figures["beacon_detector"][0])  # the frames sim_node sent: two commands at 30 Hz
    assert frames > 30 and all(int(f[0]) == frames for f in figures.values())
    for row in rows:  # a localizer that falls behind drops frames; the watcher counts what it heard of them
        # evaluate's count is the recording's: the recorder and the watcher hear every pose published (the
        # publishers keep 100 for a subscriber stalled on a loaded machine; 10 lost 1-13 of 54 there), and
        # the recorder writes what was delivered before SIGINT (ending at the signal lost 13 of 54 in CI)
        assert int(figures[row[0]][1]) == int(row[1]), result.stdout[-2500:]
    assert "the recording holds fewer" not in result.stdout, result.stdout[-2500:]
    assert all(float(f[3]) > 0 for f in figures.values())  # a p50 latency each
    detector_log = (out / "logs" / "beacon_detector.log").read_text(encoding="utf-8")
    assert "skipped" not in detector_log  # every image had its camera_info
    assert (out / "report" / "errors.png").stat().st_size > 1000
