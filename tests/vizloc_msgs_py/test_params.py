"""Documented parameter dataclasses: ranges, nested building, and their ROS declaration."""

from __future__ import annotations

import dataclasses

import pytest

from vizloc_msgs_py import Camera, ParameterError
from vizloc_msgs_py.params import (
    check_ranges,
    describe_params,
    flat_param_infos,
    node_values,
    param,
    param_infos,
    params_from_dict,
    params_from_file,
    parse_assignments,
    read_params_file,
    updated,
)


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


@dataclasses.dataclass(frozen=True)
class Loop:
    odom_wait: float = param(0.5, "Wait.", 0.0, 10.0)


def test_a_node_parameter_file_is_read_flat_and_split(tmp_path):
    path = tmp_path / "node.yaml"
    path.write_text(
        "other_node:\n  ros__parameters:\n    n: 99\n"
        "demo_node:\n  ros__parameters:\n    map: large\n    camera.L: 3.0\n    odom_wait: 0.2\n"
        "    n: 7\n    camera:\n      width: 40\n",
        encoding="utf-8",
    )
    values = read_params_file(path, "demo_node")
    assert values == {"map": "large", "camera.L": 3.0, "odom_wait": 0.2, "n": 7, "camera.width": 40}
    loop, core = node_values(values, Loop)
    assert loop == {"odom_wait": 0.2} and core == {"n": 7}  # map and camera.* belong to the node
    assert params_from_file(Example, path, "demo_node", Loop) == Example(n=7)


def test_a_bad_parameter_file_is_one_line_naming_it(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("demo_node: [1, 2\n", encoding="utf-8")
    with pytest.raises(ParameterError, match=r"bad\.yaml: cannot read parameter file"):
        read_params_file(path, "demo_node")
    path.write_text("demo_node:\n  ros__parameters:\n    n: 1000\n", encoding="utf-8")
    with pytest.raises(ParameterError, match=r"bad\.yaml: n: must be in \[1, 100\]"):
        params_from_file(Example, path, "demo_node")


def test_assignments_parse_as_yaml():
    assert parse_assignments(["n=3", "scale=0.25", "flag=true", "name=eq4"]) == {
        "n": 3,
        "scale": 0.25,
        "flag": True,
        "name": "eq4",
    }
    with pytest.raises(ParameterError, match="-p n3: expected name=value"):
        parse_assignments(["n3"])
    assert parse_assignments(["n:=3", "name:=eq4"]) == {"n": 3, "name": "eq4"}  # as --ros-args writes them


def test_updated_applies_only_its_own_fields_and_validates_the_whole():
    base = Example(n=42)
    assert updated(base, {"odom_wait": 0.1}) is base  # not one of its fields
    assert updated(base, {"n": 7, "other": 1}) == Example(n=7)
    camera = updated(Camera(), {"camera.L": 3.0, "n": 7}, "camera.")
    assert camera == Camera(L=3.0)
    with pytest.raises(ParameterError, match=r"^camera\.L: must be"):
        updated(Camera(), {"camera.L": -1.0}, "camera.")
    with pytest.raises(ParameterError, match=r"^scale: must be in"):
        updated(base, {"scale": 2.0})
