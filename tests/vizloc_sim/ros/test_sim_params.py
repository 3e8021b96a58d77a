"""sim_node's parameters: config/sim.yaml documents each under its own description, no more; the frames are read-only."""

from __future__ import annotations

from pathlib import Path

import yaml

from vizloc_msgs_py.params import flat_param_infos
from vizloc_sim.ros.sim_node import RUNTIME, SimNodeParams, read_only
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


def test_the_frames_are_read_only_with_their_reason():
    why = read_only()
    for name, _ in flat_param_infos(Frames):
        assert "/tf_static goes out once" in why[name], name
    assert not set(RUNTIME) & set(why)
