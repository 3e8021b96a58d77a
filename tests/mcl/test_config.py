"""config/mcl.yaml and config/mcl_robust.yaml document every parameter and match the presets."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from vizloc_mcl.condensation import PAPER, ROBUST, McParams
from vizloc_msgs_py.localizer_node import DriverParams
from vizloc_msgs_py.params import flat_param_infos, param_infos, params_from_dict

CONFIG = Path(__file__).resolve().parents[2] / "config"
#: Keys of the node, not the core: the map, the camera and the shared driver's parameters.
NODE_ONLY = {"map", "camera"} | {info.name for info in param_infos(DriverParams)}


@pytest.mark.parametrize(("name", "preset"), [("mcl.yaml", PAPER), ("mcl_robust.yaml", ROBUST)])
def test_config_file_is_the_documented_preset(name: str, preset: McParams) -> None:
    text = (CONFIG / name).read_text(encoding="utf-8")
    values = yaml.safe_load(text)["mcl_node"]["ros__parameters"]
    core = {k: v for k, v in values.items() if k.split(".")[0] not in NODE_ONLY}
    assert params_from_dict(McParams, core) == preset
    lines = text.splitlines()
    assert set(core) == {name for name, _ in flat_param_infos(McParams)}
    for key, info in [*flat_param_infos(McParams), *flat_param_infos(DriverParams)]:
        index = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
        assert lines[index - 1].strip() == f"# {info.description}", key
