"""The detector on the MuJoCo world's renders: a short walk's bag through detect_bag, scored against its
ground truth, and the rows read by localize_bag's loader (tuning seed 1000; the reporting seeds 0-19
are the study's, python -m vizloc_vision.ros.mujoco_study)."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import read_messages
from vizloc_msgs_py.ros.localize_bag import load_inputs
from vizloc_vision.ros.detect_bag import main
from vizloc_vision.ros.score_bag import score_bag


@pytest.fixture(scope="module")
def mujoco_bag(tmp_path_factory):
    from vizloc_sim.tools.mujoco_bags import make_mujoco_bag
    from vizloc_sim.worlds.errors import NoRendererError

    path = tmp_path_factory.mktemp("mujoco") / "walk"
    try:
        make_mujoco_bag(path, "robocup", "random_walk", 1000, 12)
    except NoRendererError as error:
        pytest.skip(str(error))
    return path


def test_detector_on_mujoco_renders(mujoco_bag):
    score = score_bag(mujoco_bag)
    assert score.images == 12 and score.in_view >= 15
    assert score.found / score.in_view >= 0.97
    assert score.false == 0
    assert float(np.median(np.abs(score.errors_deg))) <= 0.25


def test_detect_bag_on_a_mujoco_bag_feeds_localize_bag(mujoco_bag, tmp_path):
    out = tmp_path / "rows"
    assert main([str(mujoco_bag), "--out", str(out)]) == 0
    contract = contract_of(out)
    assert contract.camera.alpha == pytest.approx(float(contract_of(mujoco_bag).metadata["camera.alpha"]))
    assert contract.metadata["world"] == "mujoco" and contract.camera.L == 2.5
    assert contract.metadata["detector.mount"].startswith('{"height": 0.2')
    inputs = load_inputs(out, contract.camera.width)
    assert len(inputs.images) == 12 and not inputs.defects.kinds
    assert sum(int(np.count_nonzero(image)) for _, image in inputs.images) >= 10
    assert len(list(read_messages(out, [topics.GROUND_TRUTH]))) == 12
