"""config/*.yaml are the presets in code, every key under its description; the paper presets are the paper."""

from __future__ import annotations

import pytest
import yaml

from tests.robustness.helpers import REPO
from vizloc_bayes.params import PAPER as BAYES_PAPER
from vizloc_bayes.params import BayesParams
from vizloc_mcl.params import PAPER as MCL_PAPER
from vizloc_mcl.params import McParams
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import DriverParams
from vizloc_msgs_py.params import flat_param_infos, params_from_file
from vizloc_msgs_py.ros.outputs import TfParams
from vizloc_sim.tools import configs

CONFIG = REPO / "config"


def test_the_committed_files_are_the_rendered_presets(capsys):
    assert configs.main(["--out", str(CONFIG), "--check"]) == 0, capsys.readouterr().err


def test_check_names_a_file_that_drifted(tmp_path, capsys):
    assert configs.main(["--out", str(tmp_path)]) == 0
    path = tmp_path / "mcl_paper.yaml"
    path.write_text(
        path.read_text(encoding="utf-8").replace("n_samples: 1000", "n_samples: 999"), encoding="utf-8"
    )
    assert configs.main(["--out", str(tmp_path), "--check"]) == 1
    assert "mcl_paper.yaml differs from its preset" in capsys.readouterr().err


@pytest.mark.parametrize("name", sorted(configs.CONFIGS))
def test_each_file_reads_back_as_its_preset_and_documents_every_key(name):
    config = configs.CONFIGS[name]
    cls = BayesParams if config.node == "bayes_node" else McParams
    assert params_from_file(cls, CONFIG / name, config.node, (DriverParams, TfParams)) == config.params
    text = (CONFIG / name).read_text(encoding="utf-8")
    values = yaml.safe_load(text)[config.node]["ros__parameters"]
    documented = [
        *flat_param_infos(cls),
        *flat_param_infos(DriverParams),
        *flat_param_infos(TfParams),
        *flat_param_infos(Camera, "camera."),
    ]
    assert set(values) == {key for key, _ in documented} | {"map"}
    lines = text.splitlines()
    for key, info in documented:
        index = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
        assert lines[index - 1].strip() == f"# {info.description}", key


def test_the_paper_presets_are_the_paper():
    """Section 2.1 and 2.2 of the paper, value by value."""
    b = BAYES_PAPER
    assert (b.resolution, b.angle_resolution_deg, b.cube_p_min, b.cube_p_max) == (0.05, 1.0, 1e-6, 0.999999)
    assert (b.sensor.model, b.sensor.scale, b.sensor.p_min, b.sensor.p_max) == ("eq4", 1.0, 1e-6, 0.999999)
    assert (b.motion_blur, b.blur_floor_cells, b.blur_floor_deg, b.normalised) == (0.0, 0.0, 0.0, False)
    assert b.entering_probability == 0.5
    m = MCL_PAPER
    assert (m.n_samples, m.random_movement, m.resampling, m.ess_threshold) == (1000, 0.15, "multinomial", 0.0)
    assert (m.sensor.model, m.sensor.scale, m.sensor.p_min, m.sensor.p_max) == ("eq4", 256.0, 0.30, 0.95)
    assert (m.alpha_slow, m.kld, m.lateral_ratio) == (0.0, False, 1.0)
    assert Camera().width == 80  # the paper gives the 80 pixels; alpha and L are ours
