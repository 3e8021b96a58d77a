"""The experiment helpers: the localization counts and the oracle bound used in the robust-goal analysis."""

from __future__ import annotations

import math

import numpy as np

from vizloc_mcl.experiments import first_within, localized_at, oracle_bound


def test_localized_counts_from_the_last_excursion() -> None:
    pos = np.array([0.5, 0.05, 0.2, 0.05, 0.04, 0.03])
    ang = np.zeros(6)
    assert first_within(pos, ang) == 2
    assert localized_at(pos, ang) == 4  # from step 4 on it stays inside
    assert localized_at(np.array([0.05, 0.3]), np.zeros(2)) is None  # outside at the end
    assert localized_at(pos, np.full(6, math.radians(11.0))) is None  # the heading counts too


def test_oracle_bound_images_beat_motion_alone() -> None:
    # 2 seeds, 2000 draws: at 30 % motion noise the image-weighted oracle is outside on far fewer
    # steps than the motion alone (0.07-0.09 vs ~0.3 over 20 seeds); asserted with a wide margin.
    bound = oracle_bound(0.30, seeds=2, draws=2000)
    assert bound["steps"] >= 90
    assert 0.0 <= bound["outside"] < 0.6 * bound["outside_motion_only"]
    assert bound["p_stay"] == (1.0 - bound["outside"]) ** 42
    assert bound["by_position"] + bound["by_heading"] <= bound["outside"] + 1e-12
