"""config/bayes.yaml (paper-faithful defaults) and config/bayes_robust.yaml (the robust preset)
document every parameter and hold exactly the preset's values."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from vizloc_bayes.grid import BayesParams, preset
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.localizer_node import DriverParams
from vizloc_msgs_py.params import flat_param_infos, param_infos, params_from_dict

CONFIG = Path(__file__).resolve().parents[2] / "config"
#: Keys of the node, not the core: the map, the camera and the shared driver's parameters.
NODE_ONLY = {"map", "camera"} | {info.name for info in param_infos(DriverParams)}


@pytest.mark.parametrize(("name", "file"), [("paper", "bayes.yaml"), ("robust", "bayes_robust.yaml")])
def test_config_file_documents_every_parameter_with_the_preset(name: str, file: str) -> None:
    text = (CONFIG / file).read_text(encoding="utf-8")
    values = yaml.safe_load(text)["bayes_node"]["ros__parameters"]
    core = {k: v for k, v in values.items() if k.split(".")[0] not in NODE_ONLY}
    assert params_from_dict(BayesParams, core) == preset(name)
    assert set(core) == {name for name, _ in flat_param_infos(BayesParams)}
    lines = text.splitlines()
    documented = [
        *flat_param_infos(BayesParams),
        *flat_param_infos(DriverParams),
        *flat_param_infos(Camera, "camera."),
    ]
    for key, info in documented:
        index = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
        assert lines[index - 1].strip() == f"# {info.description}", key


def test_paper_defaults_are_the_paper() -> None:
    paper = BayesParams()
    assert (paper.s, paper.p_min, paper.p_max, paper.motion_blur, paper.normalised) == (
        1.0,
        1e-6,
        0.999999,
        0.0,
        False,
    )
