"""config/bayes.yaml documents every parameter and holds the paper-faithful defaults."""

from __future__ import annotations

from pathlib import Path

import yaml

from vizloc_bayes.grid import BayesParams
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.params import param_infos, params_from_dict

CONFIG = Path(__file__).resolve().parents[2] / "config" / "bayes.yaml"


def test_config_file_documents_every_parameter_with_the_defaults() -> None:
    text = CONFIG.read_text(encoding="utf-8")
    values = yaml.safe_load(text)["bayes_node"]["ros__parameters"]
    core = {
        k: v
        for k, v in values.items()
        if k.split(".")[0] not in ("map", "camera", "max_particles", "odom_wait")
    }
    assert params_from_dict(BayesParams, core) == BayesParams()
    lines = text.splitlines()
    names = [info.name for info in param_infos(BayesParams)] + [
        f"camera.{i.name}" for i in param_infos(Camera)
    ]
    descriptions = [info.description for info in param_infos(BayesParams)] + [
        i.description for i in param_infos(Camera)
    ]
    for name, description in zip(names, descriptions, strict=True):
        index = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{name}:"))
        assert lines[index - 1].strip() == f"# {description}", name
