"""vizloc.launch.py's TF and simulated-time wiring, read without ``ros2 launch``.

The PyPI venv has no ``launch_ros``; the file is executed here against stand-ins of the few launch
classes it uses, which keep their arguments, and substitutions are resolved by a small evaluator
(launch configurations from a dict, ``PythonExpression`` by ``eval`` as launch does it).
"""

from __future__ import annotations

import sys
import types
from pathlib import Path
from typing import Any

import pytest

from vizloc_sim.tools.bags import SIM_TOPICS

LAUNCH = Path(__file__).resolve().parents[3] / "src" / "vizloc_sim" / "launch" / "vizloc.launch.py"


class _Kept:
    """A launch class's stand-in: keeps its positional and keyword arguments."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


def _fake(name: str) -> type:
    return type(name, (_Kept,), {})


NAMES = {
    "launch": ["LaunchDescription"],
    "launch.actions": ["DeclareLaunchArgument", "ExecuteProcess"],
    "launch.conditions": ["IfCondition"],
    "launch.substitutions": ["LaunchConfiguration", "PathJoinSubstitution", "PythonExpression"],
    "launch_ros.actions": ["Node"],
    "launch_ros.substitutions": ["FindPackagePrefix", "FindPackageShare"],
}


@pytest.fixture(scope="module")
def description() -> tuple[list[_Kept], dict[str, str]]:
    """The launch description's entities and its arguments' defaults."""
    saved = {name: sys.modules.get(name) for name in NAMES}
    try:
        for module, classes in NAMES.items():
            fake = types.ModuleType(module)
            for cls in classes:
                setattr(fake, cls, _fake(cls))
            sys.modules[module] = fake
        namespace: dict[str, Any] = {"__name__": "vizloc_launch"}
        exec(compile(LAUNCH.read_text(encoding="utf-8"), str(LAUNCH), "exec"), namespace)
        (entities,) = namespace["generate_launch_description"]().args
    finally:
        for name, module in saved.items():
            if module is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = module
    defaults = {
        e.args[0]: e.kwargs["default_value"] for e in entities if type(e).__name__ == "DeclareLaunchArgument"
    }
    return entities, defaults


def _resolve(value: Any, config: dict[str, str]) -> str:
    """A substitution (or a list of them) as launch would turn it into text."""
    if isinstance(value, str):
        return value
    if isinstance(value, list):
        return "".join(_resolve(v, config) for v in value)
    kind = type(value).__name__
    if kind == "LaunchConfiguration":
        return config[value.args[0]]
    if kind == "PythonExpression":
        return str(eval(_resolve(value.args[0], config)))
    return f"<{kind}>"


def _nodes(entities: list[_Kept]) -> dict[str, dict[str, Any]]:
    """executable -> its parameter dict (the last dict of ``parameters``)."""
    return {
        e.kwargs["executable"]: [p for p in e.kwargs["parameters"] if isinstance(p, dict)][-1]
        for e in entities
        if type(e).__name__ == "Node"
    }


@pytest.mark.parametrize(
    ("tf_from", "broadcasting"),
    [("mcl", {"mcl_node"}), ("bayes", {"bayes_node"}), ("both", {"bayes_node", "mcl_node"}), ("none", set())],
)
def test_one_localizer_publishes_map_to_odom_unless_told(description, tf_from, broadcasting):
    entities, defaults = description
    assert defaults["tf_from"] == "mcl"
    config = {**defaults, "tf_from": tf_from}
    nodes = _nodes(entities)
    got = {
        name for name in ("bayes_node", "mcl_node") if _resolve(nodes[name]["tf_broadcast"], config) == "True"
    }
    assert got == broadcasting
    assert "tf_broadcast" not in nodes["sim_node"]


@pytest.mark.parametrize("value", ["true", "false"])
def test_use_sim_time_reaches_every_node_and_the_recorder(description, value):
    entities, defaults = description
    assert defaults["use_sim_time"] == "false"
    config = {**defaults, "use_sim_time": value}
    for name, params in _nodes(entities).items():
        assert _resolve(params["use_sim_time"], config) == value, name
    (record,) = [e for e in entities if type(e).__name__ == "ExecuteProcess"]
    cmd = [_resolve(part, config) for part in record.kwargs["cmd"]]
    assert cmd[cmd.index("--ros-args") :] == ["--ros-args", "-p", f"use_sim_time:={value}"]


def test_the_recorder_records_every_topic_of_a_simulation_bag_tf_included(description):
    entities, defaults = description
    (record,) = [e for e in entities if type(e).__name__ == "ExecuteProcess"]
    cmd = [_resolve(part, defaults) for part in record.kwargs["cmd"]]
    assert set(SIM_TOPICS) <= set(cmd)
    assert {"/mcl/pose", "/bayes/pose"} <= set(cmd)
