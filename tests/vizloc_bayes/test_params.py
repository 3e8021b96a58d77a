"""The grid's parameters: refused values, the presets, the paper's defaults."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import pytest

from vizloc_bayes.params import BEST, PAPER, PAPER_SENSOR, PRESETS, ROBUST, BayesParams, preset
from vizloc_msgs_py.errors import ParameterError


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: BayesParams(angle_resolution_deg=7.0), "angle_resolution_deg"),
        (lambda: BayesParams(resolution=0.0), "resolution"),
        (lambda: BayesParams(cube_p_min=0.3, cube_p_max=0.2), "cube_p_max: must be in"),
        (lambda: BayesParams(cube_p_min=0.5, cube_p_max=0.5), "cube_p_min: must be below cube_p_max"),
        (lambda: BayesParams(sensor=replace(PAPER_SENSOR, scale=-1.0)), "scale: must be"),
        (
            lambda: BayesParams(sensor=replace(PAPER_SENSOR, model="gauss")),
            "model: must be one of eq4, beacons",
        ),
        (
            lambda: BayesParams(sensor=replace(PAPER_SENSOR, p_min=0.0)),
            "sensor.p_min: the grid needs it above 0",
        ),
        (
            lambda: BayesParams(sensor=replace(PAPER_SENSOR, p_max=1.0)),
            "sensor.p_max: the grid needs it below 1",
        ),
    ],
)
def test_bad_parameters_are_refused(make: Callable[[], BayesParams], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        make()


def test_paper_defaults_are_the_paper() -> None:
    """Section 2.1: p = e^{-d^2} clamped to [0.000001, 0.999999], the cube likewise, no blur, odds."""
    paper = BayesParams()
    sensor = paper.sensor
    assert (sensor.model, sensor.scale, sensor.d_tolerance, sensor.penalty) == ("eq4", 1.0, 0.0, 80.0)
    assert (sensor.p_min, sensor.p_max, paper.cube_p_min, paper.cube_p_max) == (
        1e-6,
        0.999999,
        1e-6,
        0.999999,
    )
    assert (paper.motion_blur, paper.blur_floor_cells, paper.blur_floor_deg, paper.normalised) == (
        0.0,
        0.0,
        0.0,
        False,
    )
    assert (paper.resolution, paper.angle_resolution_deg, paper.entering_probability) == (0.05, 1.0, 0.5)


def test_presets() -> None:
    assert preset("paper") == BayesParams() == PAPER and preset("robust") == ROBUST
    assert ROBUST.normalised and ROBUST.sensor.scale == 1.5**2 and ROBUST.sensor.p_min == 1e-3
    assert BEST.normalised and BEST.motion_model == "heading" and BEST.sensor.model == "beacons"
    assert set(PRESETS) == {"paper", "robust"}
    with pytest.raises(ParameterError, match="preset: must be one of paper, robust"):
        preset("fast")
