"""Bad parameters: refused by the parameter classes, the CLIs and the node executables, in one line."""

from __future__ import annotations

import math
import subprocess

import pytest

from tests.robustness.helpers import REFERENCE_BAG, one_line_refusal
from tests.rostools import LIB
from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.params import BayesParams
from vizloc_mcl.params import McParams
from vizloc_msgs_py import load_map
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.simulator import SimParams
from vizloc_sim.tools import make_bag


def test_negative_motion_noise_is_refused():
    with pytest.raises(ParameterError, match="motion_noise_trans"):
        SimParams(motion_noise_trans=-0.1)


def test_negative_image_noise_is_refused():
    with pytest.raises(ParameterError, match="p_offset"):
        ImageNoise(p_offset=-0.2)


def test_make_bag_negative_noise_is_one_line(tmp_path, capsys):
    one_line_refusal(make_bag.main, [str(tmp_path / "b"), "--motion-noise", "-0.3"], capsys, "motion_noise")


@pytest.mark.parametrize("degrees", [0.0, 361.0, -30.0])
def test_field_of_view_outside_0_360_is_refused(degrees):
    with pytest.raises(ParameterError, match=r"alpha.*\(0, 360\]"):
        Camera(alpha=math.radians(degrees))


def test_full_circle_field_of_view_is_allowed():
    assert Camera(alpha=2 * math.pi).alpha == pytest.approx(2 * math.pi)


@pytest.mark.parametrize("scope", [0.0, -1.0])
def test_non_positive_scope_is_refused(scope):
    with pytest.raises(ParameterError, match="L"):
        Camera(L=scope)


def test_make_bag_zero_scope_is_one_line(tmp_path, capsys):
    one_line_refusal(make_bag.main, [str(tmp_path / "b"), "--camera.L", "0"], capsys, "L")


@pytest.mark.parametrize("resolution", [0.0, -0.05, 5.0])
def test_cube_resolution_out_of_range_is_refused(resolution):
    with pytest.raises(ParameterError, match="resolution"):
        BayesParams(resolution=resolution)


def test_largest_resolution_on_a_map_smaller_than_a_cell_still_makes_cells():
    """A resolution above the map's size would make zero cells: the cube keeps at least one per axis."""
    robocup = load_map("robocup")
    tiny = FieldMap(**{**robocup.__dict__, "width": 0.5, "height": 0.4, "beacons": robocup.beacons[:0]})
    grid = BayesGrid(tiny, Camera(), BayesParams(resolution=1.0))
    assert grid.nx >= 1 and grid.ny >= 1 and grid.size > 0


@pytest.mark.parametrize("samples", [0, -5])
def test_zero_samples_is_refused(samples):
    with pytest.raises(ParameterError, match="n_samples"):
        McParams(n_samples=samples)


@pytest.mark.parametrize(
    ("method", "param", "value"),
    [("bayes", "resolution", "0.0"), ("mcl", "n_samples", "0")],
)
def test_localize_bag_bad_core_parameter_is_one_line(tmp_path, capsys, method, param, value):
    import importlib

    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    argv = [str(REFERENCE_BAG), "--out", str(tmp_path / "o"), "-p", f"{param}={value}", "--quiet"]
    one_line_refusal(main, argv, capsys, param)
    assert not (tmp_path / "o").exists()


@pytest.mark.ros
@pytest.mark.parametrize(
    ("method", "param", "value"),
    [
        ("bayes", "resolution", "0.0"),
        ("mcl", "n_samples", "0"),
        ("mcl", "camera.alpha", "7.0"),
        ("bayes", "camera.L", "-1.0"),
    ],
)
def test_node_executable_refuses_a_bad_parameter_in_one_line(method, param, value):
    result = subprocess.run(
        [str(LIB / f"vizloc_{method}" / f"{method}_node"), "--ros-args", "-p", f"{param}:={value}"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode != 0
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and param.split(".")[-1] in errors[0], result.stderr
    assert "Traceback" not in result.stderr + result.stdout
