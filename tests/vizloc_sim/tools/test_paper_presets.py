"""The paper presets of config/*_paper.yaml behave exactly as the cores' defaults did when those were the paper's.

``tests/fixtures/paper_presets.npz`` holds the estimates of ``BayesParams()`` and ``McParams()`` over
``bags/walk_noise10`` from the commit where the defaults were the paper presets
(``tests/fixtures/make_paper_presets.py``). ``localize_bag --params-file config/*_paper.yaml`` over
the same bag must give them again. One deliberate change since: the grid's covariance is floored at
a cell's spread (:func:`vizloc_bayes.estimation.cell_variance`) instead of having it added, so the
fixture's grid covariances are mapped to that definition (:func:`_floored`) before they are compared.
Equal to a micrometre (and a microradian): the grid's float32 sums round differently on different CPUs
(seen: 2.2e-9 m on one estimate between two machines of this workplace); a changed estimate moves by
a cell's fraction, millimetres at least.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.robustness.helpers import REFERENCE_BAG, REPO
from vizloc_bayes.estimation import cell_variance, marginal_floored_covariance
from vizloc_bayes.params import BayesParams
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import bag_metadata, read_messages

EXPECTED = np.load(Path(__file__).resolve().parents[2] / "fixtures" / "paper_presets.npz")


def _floored(covs: np.ndarray) -> np.ndarray:
    """The fixture's grid covariances ``(K, 3, 3)`` (window covariance + the cell's variance) with the
    cell's spread as a floor of the position and heading instead
    (:func:`vizloc_bayes.estimation.marginal_floored_covariance`; the paper preset's cells)."""
    paper = BayesParams()
    cell = cell_variance(paper.resolution, math.radians(paper.angle_resolution_deg))
    return np.array([marginal_floored_covariance(c - np.diag(cell), cell) for c in covs])


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_the_paper_preset_file_gives_the_old_defaults_estimates(tmp_path, method):
    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    out = tmp_path / "out"
    params = REPO / "config" / f"{method}_paper.yaml"
    assert main([str(REFERENCE_BAG), "--out", str(out), "--params-file", str(params), "--quiet"]) == 0
    poses, covs = zip(
        *(messages.msg_to_pose(m.msg) for m in read_messages(out, [f"/{method}/pose"])), strict=True
    )
    np.testing.assert_allclose(np.array(poses), EXPECTED[f"{method}_poses"], rtol=0, atol=1e-6)
    expected = EXPECTED[f"{method}_covs"]
    np.testing.assert_allclose(
        np.array(covs), _floored(expected) if method == "bayes" else expected, rtol=1e-6, atol=1e-12
    )


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_without_a_parameter_file_localize_bag_runs_the_best_configuration(tmp_path, method):
    """As the node: the defaults are the best preset (``config/<method>.yaml``), not the paper's."""
    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    best = importlib.import_module(f"vizloc_{method}.params").BEST
    runs = {}
    for name, extra in (("none", []), ("file", ["--params-file", str(REPO / "config" / f"{method}.yaml")])):
        out = tmp_path / name
        assert main([str(REFERENCE_BAG), "--out", str(out), "--quiet", *extra]) == 0
        recorded = json.loads(bag_metadata(out)["params"])
        assert recorded == json.loads(json.dumps(dataclasses.asdict(best), default=str))
        runs[name] = [messages.msg_to_pose(m.msg)[0] for m in read_messages(out, [f"/{method}/pose"])]
    np.testing.assert_array_equal(np.array(runs["none"]), np.array(runs["file"]))
