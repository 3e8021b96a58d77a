"""The MuJoCo world's parameters refuse what cannot run, in one line (no MuJoCo needed)."""

from __future__ import annotations

import math

import pytest

from vizloc_msgs_py.errors import ParameterError, VizlocError
from vizloc_msgs_py.pinhole import intrinsics
from vizloc_sim.worlds.mjcf import WorldModel
from vizloc_sim.worlds.mujoco_world import MujocoParams


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        (lambda: MujocoParams(period=1.0, settle=1.0), "settle: must be shorter than period 1 s, got 1"),
        (
            lambda: MujocoParams(control_period=0.005),
            "control_period: must be a whole number of model.timestep",
        ),
        (lambda: MujocoParams(max_speed=0.0), "max_speed: must be in [0.01, 10], got 0"),
        (lambda: WorldModel(camera_height=0.05), "camera_height: must be in [0.08, 2], got 0.05"),
        (lambda: WorldModel(fov=math.pi), "fov: must be in [0.01, 3], got 3.14159"),
    ],
)
def test_bad_parameters_refused(make, expected):
    with pytest.raises(VizlocError) as info:
        make()
    assert str(info.value).startswith(expected) and "\n" not in str(info.value)


def test_camera_matrix_is_the_pinhole_of_the_field_of_view():
    params = MujocoParams(model=WorldModel(width=640, height=480, fov=math.radians(56.9)))
    assert (params.camera_matrix() == intrinsics(640, 480, math.radians(56.9))).all()
    assert params.camera_matrix()[0, 2] == 319.5


def test_parameter_error_is_a_vizloc_error():
    with pytest.raises(ParameterError):
        WorldModel(width=4)
