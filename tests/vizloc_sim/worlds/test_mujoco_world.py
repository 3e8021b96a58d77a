"""The MuJoCo world: rendered geometry against the pinhole model, odometry against the physics'
truth, determinism, and the one-line refusal where offscreen rendering fails. Renders are few
and small where the test allows (CI has two cores)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from vizloc_msgs_py.geometry import relative_motion, wrap_angle
from vizloc_msgs_py.map_model import map_from_dict
from vizloc_msgs_py.pinhole import body_to_optical, intrinsics, project
from vizloc_sim.worlds.mjcf import WorldModel
from vizloc_sim.worlds.mujoco_world import MujocoParams, MujocoWorld, min_jerk, run

pytest.importorskip("mujoco")  # MUJOCO_GL=egl: conftest.py


def one_beacon(x: float, y: float) -> object:
    return map_from_dict(
        {
            "name": "one",
            "size": [4.0, 3.0],
            "colours": {"red": {"id": 1, "rgb": [255, 0, 0]}},
            "beacons": [{"id": 1, "position": [x, y], "colour": "red"}],
        },
        "one.yaml",
    )


def red_mask(image: np.ndarray) -> np.ndarray:
    rgb = image.astype(np.int16)
    return (rgb[..., 0] - np.maximum(rgb[..., 1], rgb[..., 2])) > 60


@pytest.fixture(scope="module")
def world():
    """A world on an empty 4 m x 3 m field but for one red beacon at (2.5, 1.5); default camera."""
    with MujocoWorld(one_beacon(2.5, 1.5)) as w:
        yield w


def silhouette_columns(distance: float, bearing: float, radius: float, K: np.ndarray) -> tuple[float, float]:
    """The image columns of a cylinder's two silhouette edges (tangent rays at the camera's height)."""
    half = math.asin(radius / distance)
    reach = math.sqrt(distance**2 - radius**2)
    points = np.array(
        [[reach * math.cos(b), reach * math.sin(b), 0.2] for b in (bearing + half, bearing - half)]
    )
    u = project(body_to_optical(points, height=0.2), K)[:, 0]
    return float(u[0]), float(u[1])


def test_a_beacon_straight_ahead_lands_on_the_centre_column(world):
    world.reset(np.array([1.5, 1.5, 0.0]))
    image = world.render()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    mask = red_mask(image)
    columns = np.flatnonzero(mask.any(axis=0))
    assert columns.size > 0
    centre = 0.5 * (columns.min() + columns.max())
    assert abs(centre - 159.5) <= 0.5  # the image centre, cx = (W - 1) / 2
    K = intrinsics(320, 240, math.radians(60.0))
    left, right = silhouette_columns(1.0, 0.0, 0.05, K)
    assert abs((columns.min() - 0.5) - left) <= 1.0 and abs((columns.max() + 0.5) - right) <= 1.0


def test_beacon_height_and_the_camera_height(world):
    world.reset(np.array([1.5, 1.5, 0.0]))
    rows = np.flatnonzero(red_mask(world.render()).any(axis=1))
    K = intrinsics(320, 240, math.radians(60.0))
    # the nearest points of the cylinder's top rim and foot, 0.95 m ahead, 0.1 m above and 0.2 m below the camera
    top, foot = project(body_to_optical(np.array([[0.95, 0.0, 0.30], [0.95, 0.0, 0.0]]), height=0.2), K)[:, 1]
    assert abs((rows.min() - 0.5) - top) <= 1.5
    assert abs((rows.max() + 0.5) - foot) <= 1.5


@pytest.mark.parametrize("bearing_deg", [15.0, -22.0])
def test_a_beacon_at_a_known_bearing_lands_where_the_pinhole_puts_it(world, bearing_deg):
    bearing = math.radians(bearing_deg)
    distance = 1.2
    # put the robot so that the beacon at (2.5, 1.5) is at that bearing and distance, heading 0.3 rad
    theta = 0.3
    x = 2.5 - distance * math.cos(theta + bearing)
    y = 1.5 - distance * math.sin(theta + bearing)
    world.reset(np.array([x, y, theta]))
    columns = np.flatnonzero(red_mask(world.render()).any(axis=0))
    left, right = silhouette_columns(distance, bearing, 0.05, intrinsics(320, 240, math.radians(60.0)))
    assert abs((columns.min() - 0.5) - left) <= 1.0, (columns.min(), left)
    assert abs((columns.max() + 0.5) - right) <= 1.0, (columns.max(), right)


def test_reset_puts_the_robot_at_rest_at_the_start_with_odometry_zero(world):
    world.reset(np.array([1.0, 1.2, 2.0]))
    seen = world.observe()
    assert seen.truth == pytest.approx([1.0, 1.2, 2.0], abs=1e-3)
    np.testing.assert_array_equal(seen.odom, np.zeros(3))


def test_straight_drive_odometry_equals_the_truth(world):
    """Driving straight, the wheels barely slip: the odometry's increment equals the true one within
    1% of the distance along and 1 mm across, 0.05 degrees of heading (0.6% measured)."""
    world.reset(np.array([1.0, 1.5, 0.0]))
    before = world.observe()
    for _ in range(3):
        world.step((0.3, 0.0))
    after = world.observe()
    odom = relative_motion(before.odom, after.odom)
    true = relative_motion(before.truth, after.truth)
    assert odom == pytest.approx([0.9, 0.0, 0.0], abs=1e-3)  # the encoders turned as commanded
    assert abs(true[0] - odom[0]) <= 0.01 * 0.9
    assert abs(true[1] - odom[1]) <= 1e-3
    assert abs(math.degrees(wrap_angle(true[2] - odom[2]))) <= 0.05


def test_turning_makes_the_odometry_drift(world):
    """Turning in place the caster drags and the wheels scrub: the robot turns less than its
    encoders say (about 1% measured: 0.9 degrees per quarter turn)."""
    world.reset(np.array([2.0, 1.5, 0.0]))
    before = world.observe()
    for _ in range(4):
        world.step((0.0, math.pi / 2))
    after = world.observe()
    odom_turn = math.degrees(wrap_angle(after.odom[2] - before.odom[2]))
    true_turn = math.degrees(wrap_angle(after.truth[2] - before.truth[2]))
    assert abs(odom_turn) <= 0.1  # the encoders say a full turn
    drift = abs(wrap_angle(math.radians(true_turn - odom_turn)))
    assert math.radians(1.0) <= drift <= math.radians(10.0)


def test_teleport_moves_the_truth_not_the_odometry(world):
    world.reset(np.array([1.0, 1.0, 0.0]))
    world.step((0.2, 0.0))
    odom = world.observe().odom
    world.teleport(np.array([3.0, 2.0, -1.0]))
    seen = world.observe()
    np.testing.assert_array_equal(seen.odom, odom)
    assert seen.truth == pytest.approx([3.0, 2.0, -1.0], abs=1e-6)


def test_min_jerk_profile():
    s = np.array([-1.0, 0.0, 0.25, 0.5, 1.0, 2.0])
    assert min_jerk(s) == pytest.approx([0.0, 0.0, 0.103515625, 0.5, 1.0, 1.0])


def test_same_seed_same_frames():
    """MuJoCo's physics and the EGL renderer are deterministic on one machine: two runs of one
    seed give equal truths, odometry and frames, bit for bit; another seed does not."""
    field = one_beacon(2.5, 1.5)
    params = MujocoParams(model=WorldModel(width=64, height=48))
    a = list(run(field, "random_walk", params, 5, 4))
    b = list(run(field, "random_walk", params, 5, 4))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.truth, y.truth)
        np.testing.assert_array_equal(x.odom, y.odom)
        np.testing.assert_array_equal(x.image, y.image)
    c = list(run(field, "random_walk", params, 6, 2))
    assert not np.array_equal(a[1].truth, c[1].truth)


_REFUSE = """
from vizloc_msgs_py.map_model import load_map
from vizloc_sim.worlds import NoRendererError
from vizloc_sim.worlds.mujoco_world import MujocoWorld
try:
    MujocoWorld(load_map("robocup")).close()
except NoRendererError as error:
    print("REFUSED", error)
else:
    print("RENDERED")
"""


@pytest.mark.parametrize(
    "env",
    [
        {
            "MUJOCO_GL": "egl",
            "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/50_mesa.json",
        },  # EGL finds no driver
        {"MUJOCO_GL": "osmesa"},
        {"MUJOCO_GL": "no-such-backend"},
    ],
    ids=["egl-without-driver", "osmesa", "unknown-backend"],
)
def test_no_renderer_is_refused_in_one_line_naming_what_to_install(env):
    done = subprocess.run(
        [sys.executable, "-c", _REFUSE],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, **env},
        check=False,
    )
    if done.stdout.startswith("RENDERED"):
        pytest.skip(f"{env} renders on this machine")
    lines = done.stdout.splitlines()
    assert len(lines) == 1 and lines[0].startswith("REFUSED MuJoCo world: "), done.stdout + done.stderr
    assert "install EGL" in lines[0] and f"MUJOCO_GL={env['MUJOCO_GL']}" in lines[0]


def test_light_scale_and_tint():
    """``light`` scales the lights (the detector's x0.5 / x1.5 conditions), ``tint_*`` colours them."""
    field = one_beacon(2.5, 1.5)
    start = np.array([1.5, 1.5, 0.0])
    means = {}
    for name, model in {
        "default": WorldModel(width=64, height=48),
        "dim": WorldModel(width=64, height=48, light=0.5),
        "warm": WorldModel(width=64, height=48, tint_r=1.2, tint_b=0.7),
    }.items():
        with MujocoWorld(field, MujocoParams(model=model)) as w:
            w.reset(start)
            means[name] = w.render()[24:].reshape(-1, 3).mean(axis=0)  # the floor: carpet and beacon
    assert means["dim"] == pytest.approx(0.5 * means["default"], rel=0.08)
    assert means["warm"][0] > 1.1 * means["default"][0] and means["warm"][2] < 0.8 * means["default"][2]
