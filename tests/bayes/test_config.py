"""config/bayes.yaml (paper-faithful defaults) and config/bayes_robust.yaml (the robust preset)
document every parameter and hold exactly the preset's values."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from vizloc_bayes.grid import BayesParams, preset
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.localizer_node import DriverParams
from vizloc_msgs_py.params import param_infos, params_from_dict

CONFIG = Path(__file__).resolve().parents[2] / "config"
#: Keys of the node, not the core: the map, the camera and the shared driver's parameters.
NODE_ONLY = {"map", "camera"} | {info.name for info in param_infos(DriverParams)}


@pytest.mark.parametrize(("name", "file"), [("paper", "bayes.yaml"), ("robust", "bayes_robust.yaml")])
def test_config_file_documents_every_parameter_with_the_preset(name: str, file: str) -> None:
    text = (CONFIG / file).read_text(encoding="utf-8")
    values = yaml.safe_load(text)["bayes_node"]["ros__parameters"]
    core = {k: v for k, v in values.items() if k.split(".")[0] not in NODE_ONLY}
    assert params_from_dict(BayesParams, core) == preset(name)
    assert set(core) == {info.name for info in param_infos(BayesParams)}
    lines = text.splitlines()
    documented = [*param_infos(BayesParams), *param_infos(DriverParams)]
    names = [info.name for info in documented] + [f"camera.{i.name}" for i in param_infos(Camera)]
    descriptions = [info.description for info in documented] + [i.description for i in param_infos(Camera)]
    for key, description in zip(names, descriptions, strict=True):
        index = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
        assert lines[index - 1].strip() == f"# {description}", key


def test_paper_defaults_are_the_paper() -> None:
    paper = BayesParams()
    assert (paper.s, paper.p_min, paper.p_max, paper.motion_blur, paper.normalised) == (
        1.0,
        1e-6,
        0.999999,
        0.0,
        False,
    )
