"""The ROS-free simulator core: actuation noise, odometry, determinism, staying on the field."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from vizloc_msgs_py import ImageNoise, ideal_image, ideal_pixels, load_map, wrap_angle
from vizloc_msgs_py.geometry import compose, relative_motion
from vizloc_sim.simulator import ScenarioError, SimParams, load_scenario_file, simulate

ROBOCUP = load_map("robocup")


def _increments(steps):
    truth = np.array([s.truth for s in steps])
    return relative_motion(truth[:-1], truth[1:]), np.array([s.command for s in steps[1:]])


def _on_margin(steps, field_map, margin):
    truth = np.array([s.truth for s in steps])
    lo = np.isclose(truth[:, :2], margin, atol=1e-9)
    hi = np.isclose(truth[:, :2], [field_map.width - margin, field_map.height - margin], atol=1e-9)
    return (lo | hi).any(axis=1)


@pytest.mark.parametrize(("frac_trans", "frac_rot"), [(0.30, 0.10), (0.10, 0.30)])
def test_actuation_noise_matches_configured_fractions(frac_trans, frac_rot):
    # floors 0: the noise std is exactly the fraction of the command. 6 x 400 steps give ~1800
    # forward moves and ~2400 rotations; the std of z has a standard error of ~0.017, so 0.06 is >3 SE.
    params = SimParams(
        motion_noise_trans=frac_trans, motion_noise_rot=frac_rot, noise_floor_trans=0.0, noise_floor_rot=0.0
    )
    z_trans, z_rot = [], []
    for seed in range(6):
        steps = simulate(ROBOCUP, "random_walk", params, seed=seed, steps=400)
        inc, cmd = _increments(steps)
        free = ~_on_margin(steps, ROBOCUP, params.field_margin)[1:]  # not stopped by the edge
        assert free.mean() > 0.95
        assert np.allclose(inc[free, 1], 0.0, atol=1e-9)  # no lateral slip in the model
        moving = free & (cmd[:, 0] != 0.0)
        z_trans.append((inc[moving, 0] - cmd[moving, 0]) / (frac_trans * np.abs(cmd[moving, 0])))
        turning = free & (cmd[:, 1] != 0.0)
        dtheta = wrap_angle(inc[turning, 2] - cmd[turning, 1])
        z_rot.append(dtheta / (frac_rot * np.abs(cmd[turning, 1])))
    z_trans, z_rot = np.concatenate(z_trans), np.concatenate(z_rot)
    assert len(z_trans) > 1000
    assert len(z_rot) > 1000
    for z in (z_trans, z_rot):
        assert abs(z.mean()) < 0.08
        assert abs(z.std() - 1.0) < 0.06


def test_noise_floor_alone_sets_the_std_of_pure_turns(tmp_path):
    # only rotations: the translation noise is then the floor alone
    path = tmp_path / "spin.yaml"
    path.write_text("start: {x: 1.45, y: 1.2, theta_deg: 0}\ncommands:\n  - {turn_deg: 30}\n")
    params = SimParams(
        motion_noise_trans=0.0, motion_noise_rot=0.0, noise_floor_trans=0.0, noise_floor_rot=0.02
    )
    steps = simulate(ROBOCUP, path, params, seed=1, steps=1500)
    inc, cmd = _increments(steps)
    assert np.allclose(inc[:, 0], 0.0)
    err = wrap_angle(inc[:, 2] - cmd[:, 1])
    assert abs(err.std() / 0.02 - 1.0) < 0.06  # 1499 samples: SE of the std ratio ~0.018


def test_odometry_integrates_the_commands_from_zero():
    params = SimParams(motion_noise_trans=0.3, motion_noise_rot=0.3)
    for scenario in ("paper", "random_walk", "kidnap", "square"):
        steps = simulate(ROBOCUP, scenario, params, seed=7, steps=30)
        assert steps[0].command == (0.0, 0.0)
        assert np.array_equal(steps[0].odom, np.zeros(3))
        odom = np.zeros(3)
        for step in steps[1:]:
            odom = compose(odom, np.array([step.command[0], 0.0, step.command[1]]))
            assert np.allclose(step.odom, odom, atol=1e-12)
        # with 30 % noise the truth drifts away from the odometry seen from the true start
        start = steps[0].truth
        odom_in_map = compose(start, relative_motion(np.zeros(3), steps[-1].odom))
        assert np.hypot(*(odom_in_map[:2] - steps[-1].truth[:2])) > 1e-3


def test_same_seed_same_steps_other_seed_other_steps():
    params = SimParams(image_noise=ImageNoise(p_offset=0.2, p_mutation=0.01))
    a = simulate(ROBOCUP, "random_walk", params, seed=3, steps=40)
    b = simulate(ROBOCUP, "random_walk", params, seed=3, steps=40)
    c = simulate(ROBOCUP, "random_walk", params, seed=4, steps=40)
    for sa, sb in zip(a, b, strict=True):
        assert sa.stamp_ns == sb.stamp_ns and sa.command == sb.command
        assert np.array_equal(sa.truth, sb.truth) and np.array_equal(sa.odom, sb.odom)
        assert np.array_equal(sa.image, sb.image)
    assert not np.array_equal(np.array([s.truth for s in a]), np.array([s.truth for s in c]))


def test_image_noise_does_not_shift_the_motion():
    quiet = simulate(ROBOCUP, "random_walk", SimParams(), seed=11, steps=40)
    noisy = simulate(
        ROBOCUP,
        "random_walk",
        SimParams(image_noise=ImageNoise(p_offset=0.5, p_mutation=0.05)),
        seed=11,
        steps=40,
    )
    assert np.array_equal(np.array([s.truth for s in quiet]), np.array([s.truth for s in noisy]))
    assert any(not np.array_equal(q.image, n.image) for q, n in zip(quiet, noisy, strict=True))


def test_motion_noise_does_not_shift_the_start_or_image_noise_draws():
    # the scenario stream (start pose, random commands) is independent of the motion stream
    low = simulate(ROBOCUP, "random_walk", SimParams(), seed=5, steps=2)
    high = simulate(ROBOCUP, "random_walk", SimParams(motion_noise_trans=0.5), seed=5, steps=2)
    assert np.array_equal(low[0].truth, high[0].truth)
    assert low[1].command == high[1].command


def test_noise_free_images_are_the_ideal_images():
    steps = simulate(ROBOCUP, "random_walk", SimParams(), seed=2, steps=30)
    for step in steps:
        assert step.image.shape == (80,) and step.image.dtype == np.uint8
        assert np.array_equal(step.image, ideal_image(ROBOCUP, tuple(step.truth), SimParams().camera))
    assert sum(np.count_nonzero(s.image) for s in steps) > 0


def test_stamps_advance_by_the_period():
    steps = simulate(ROBOCUP, "square", SimParams(period=0.25), seed=0)
    assert len(steps) == len(load_scenario_file("square").commands) + 1
    stamps = np.array([s.stamp_ns for s in steps])
    assert stamps[0] > 0
    assert np.all(np.diff(stamps) == 250_000_000)


@pytest.mark.parametrize("map_name", ["robocup", "robocup_few", "large"])
def test_the_robot_never_leaves_the_field(map_name):
    field_map = load_map(map_name)
    params = SimParams(motion_noise_trans=0.5, motion_noise_rot=0.5)
    m = params.field_margin
    for seed in range(5):
        for scenario in ("random_walk", "kidnap", "paper"):
            truth = np.array([s.truth for s in simulate(field_map, scenario, params, seed=seed, steps=150)])
            assert np.all(truth[:, 0] >= m - 1e-9) and np.all(truth[:, 0] <= field_map.width - m + 1e-9)
            assert np.all(truth[:, 1] >= m - 1e-9) and np.all(truth[:, 1] <= field_map.height - m + 1e-9)


def test_driving_into_the_edge_stops_the_robot_but_not_the_odometry(tmp_path):
    path = tmp_path / "wall.yaml"
    path.write_text("start: {x: 2.0, y: 1.2, theta_deg: 0}\ncommands:\n  - {forward: 0.5}\n")
    steps = simulate(ROBOCUP, path, SimParams(), seed=0, steps=6)
    m = SimParams().field_margin
    assert steps[-1].truth[0] == pytest.approx(ROBOCUP.width - m)
    assert steps[-1].odom[0] == pytest.approx(2.5)


def test_kidnap_carries_the_robot_without_odometry():
    steps = simulate(ROBOCUP, "kidnap", SimParams(), seed=4, steps=20, kidnap_step=8)
    assert [s.index for s in steps if s.kidnapped] == [8]
    assert steps[8].command == (0.0, 0.0)
    assert np.array_equal(steps[8].odom, steps[7].odom)
    assert np.hypot(*(steps[8].truth[:2] - steps[7].truth[:2])) >= 1.0
    given = simulate(
        ROBOCUP, "kidnap", SimParams(), seed=4, steps=20, kidnap_step=8, kidnap_pose=(0.5, 0.5, 1.0)
    )
    assert np.allclose(given[8].truth, [0.5, 0.5, 1.0])


def test_paper_run_tells_the_story_of_fig2():
    # 20 seeds tried with the default noise: always observe, forward, one 45 degree turn
    camera = SimParams().camera
    for seed in range(20):
        steps = simulate(ROBOCUP, "paper", SimParams(), seed=seed)
        assert [s.command for s in steps] == [(0.0, 0.0), (0.5, 0.0), (0.0, math.radians(45.0))]
        first = np.flatnonzero(ideal_pixels(ROBOCUP.beacon_xy, steps[0].truth[None], camera)[0] >= 0)
        last = np.flatnonzero(ideal_pixels(ROBOCUP.beacon_xy, steps[-1].truth[None], camera)[0] >= 0)
        assert len(first) == 1
        assert set(last) - set(first)
    longer = simulate(ROBOCUP, "paper", SimParams(), seed=0, steps=30)
    assert len(longer) == 30
    assert [s.command for s in longer[:3]] == [
        s.command for s in simulate(ROBOCUP, "paper", SimParams(), seed=0)
    ]


def test_bad_scenarios_are_refused_with_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("start: {x: 1.0, y: 1.0}\ncommands:\n  - {forwrd: 0.5}\n")
    with pytest.raises(ScenarioError, match=r"bad\.yaml: commands\[0\]\.forwrd: unknown key"):
        simulate(ROBOCUP, bad, SimParams(), seed=0)
    off = tmp_path / "off.yaml"
    off.write_text("start: {x: 5.0, y: 1.0}\ncommands:\n  - {forward: 0.5}\n")
    with pytest.raises(ScenarioError, match="not on the field"):
        simulate(ROBOCUP, off, SimParams(), seed=0)
    with pytest.raises(ScenarioError, match="cannot read"):
        simulate(ROBOCUP, tmp_path / "missing.yaml", SimParams(), seed=0)
    with pytest.raises(ScenarioError, match="random_walk"):
        simulate(ROBOCUP, "random_walk", SimParams(), seed=0, not_an_option=1)
    with pytest.raises(ScenarioError, match="kidnap_step"):
        simulate(ROBOCUP, "kidnap", SimParams(), seed=0, steps=10, kidnap_step=10)
    with pytest.raises(ScenarioError, match="steps"):
        simulate(ROBOCUP, "random_walk", SimParams(), seed=0, steps=0)


def test_core_imports_without_ros():
    code = "import sys, vizloc_sim.simulator; assert not [m for m in sys.modules if m.startswith('rclpy')]"
    subprocess.run([sys.executable, "-c", code], check=True)
