"""Documented parameter dataclasses: ranges, nested building, and their ROS declaration."""

from __future__ import annotations

import dataclasses

import pytest
import rclpy
from rclpy.parameter import Parameter

from vizloc_msgs_py import Camera, ParameterError
from vizloc_msgs_py.params import check_ranges, flat_param_infos, param, param_infos, params_from_dict
from vizloc_msgs_py.ros_params import declare_params, describe_params


@dataclasses.dataclass(frozen=True)
class Example:
    n: int = param(10, "How many.", 1, 100)
    scale: float = param(0.5, "A scale factor.", 0.0, 1.0)
    camera: Camera = dataclasses.field(default_factory=Camera)

    def __post_init__(self) -> None:
        check_ranges(self)


def test_infos_carry_descriptions_and_ranges():
    infos = {i.name: i for i in param_infos(Example)}
    assert infos["n"].description == "How many." and (infos["n"].lo, infos["n"].hi) == (1, 100)


def test_out_of_range_names_the_parameter():
    with pytest.raises(ParameterError, match=r"scale: must be in \[0, 1\], got 2"):
        Example(scale=2.0)


def test_nested_from_dotted_and_nested_keys():
    a = params_from_dict(Example, {"n": 3, "camera.L": 3.0})
    b = params_from_dict(Example, {"n": 3, "camera": {"L": 3}})
    assert a == b and a.camera.L == 3.0 and a.n == 3


def test_unknown_and_mistyped_keys_refused():
    with pytest.raises(ParameterError, match="bogus: unknown parameter"):
        params_from_dict(Example, {"bogus": 1})
    with pytest.raises(ParameterError, match="n: expected int"):
        params_from_dict(Example, {"n": "ten"})


@dataclasses.dataclass(frozen=True)
class WideCamera:
    """A nested field whose default instance is not its class's defaults."""

    camera: Camera = dataclasses.field(default_factory=lambda: Camera(L=4.0, width=120))


def test_a_nested_default_instance_keeps_its_values():
    infos = dict(flat_param_infos(WideCamera))
    assert infos["camera.L"].default == 4.0 and infos["camera.width"].default == 120
    assert infos["camera.alpha"].default == Camera().alpha
    built = params_from_dict(WideCamera, {"camera.width": 200})
    assert (built.camera.L, built.camera.width) == (4.0, 200)  # L stays 4.0, not Camera's 2.5
    assert "camera.L (default 4.0)" in describe_params(WideCamera)


def test_a_bad_nested_value_is_named_in_full():
    with pytest.raises(ParameterError, match=r"^camera\.L: must be"):
        params_from_dict(Example, {"camera.L": -1.0})


def test_missing_fields_keep_those_of_base():
    base = Example(n=42, camera=Camera(L=1.0))
    built = params_from_dict(Example, {"scale": 0.25}, base=base)
    assert (built.n, built.scale, built.camera.L) == (42, 0.25, 1.0)


def test_help_lists_every_parameter():
    text = describe_params(Example)
    assert "n (default 10) [1, 100]: How many." in text and "camera.alpha" in text


@pytest.fixture
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def test_declared_ros_parameters_have_descriptors(ros):
    node = rclpy.create_node(
        "params_test", parameter_overrides=[Parameter("n", value=7), Parameter("camera.L", value=2.0)]
    )
    try:
        built = declare_params(node, Example)
        assert built.n == 7 and built.camera.L == 2.0
        wide = declare_params(node, WideCamera, prefix="wide.")
        assert wide.camera == Camera(L=4.0, width=120)  # declared with the default instance's values
        assert node.get_parameter("wide.camera.width").value == 120
        descriptor = node.describe_parameter("scale")
        assert descriptor.description == "A scale factor."
        assert descriptor.floating_point_range[0].to_value == 1.0
    finally:
        node.destroy_node()


def test_out_of_range_ros_parameter_is_one_line_error(ros):
    node = rclpy.create_node("params_test_bad", parameter_overrides=[Parameter("n", value=1000)])
    try:
        with pytest.raises(ParameterError, match="n: value outside its range"):
            declare_params(node, Example)
    finally:
        node.destroy_node()
