"""config/sim.yaml documents every sim_node parameter, each under its own description, no more."""

from __future__ import annotations

from pathlib import Path

import yaml

from vizloc_msgs_py.params import flat_param_infos
from vizloc_sim.ros.sim_node import SimNodeParams
from vizloc_sim.simulator import SimParams
from vizloc_sim.tools.bags import Frames

SIM_YAML = Path(__file__).resolve().parents[3] / "config" / "sim.yaml"


def test_sim_yaml_has_every_parameter_at_its_default_under_its_description():
    text = SIM_YAML.read_text(encoding="utf-8")
    values = yaml.safe_load(text)["sim_node"]["ros__parameters"]
    infos = {name: info for cls in (SimNodeParams, SimParams, Frames) for name, info in flat_param_infos(cls)}
    assert set(values) == {*infos, "use_sim_time"}
    lines = text.splitlines()
    for name, info in infos.items():
        assert values[name] == info.default, name
        (at,) = [i for i, line in enumerate(lines) if line.strip().startswith(f"{name}:")]
        assert lines[at - 1].strip().startswith(f"# {info.description}"), name
