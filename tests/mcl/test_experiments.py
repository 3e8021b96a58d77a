"""The experiment helpers: the exact image likelihood and the oracle bound of the robust-goal analysis."""

from __future__ import annotations

import math

import numpy as np

from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.mcl_experiments import exact_log_likelihood, oracle_bound


def test_oracle_bound_images_beat_motion_alone() -> None:
    # 2 seeds, 2000 draws: at 30 % motion noise the image-weighted oracle is outside on far fewer
    # steps than the motion alone (0.035 vs ~0.3 over 20 seeds); asserted with a wide margin.
    bound = oracle_bound(0.30, seeds=2, draws=2000)
    assert bound["steps"] == 2 * 49
    assert 0.0 <= bound["outside"] < 0.6 * bound["outside_motion_only"]
    assert bound["by_position"] + bound["by_heading"] <= bound["outside"] + 1e-12
    assert set(bound["stay_from"]) == {5, 9} and bound["stay_from"][5] <= bound["stay_from"][9]
    assert sum(n for n, _ in bound["outside_by_beacons"].values()) == bound["steps"]


def test_exact_likelihood_by_hand() -> None:
    noise = ImageNoise(p_offset=0.2, max_offset=2, p_mutation=0.01)
    ideal = np.zeros((3, 10), dtype=np.uint8)
    ideal[0, 4] = 1  # the real image itself
    ideal[1, 5] = 1  # the real image shifted by one pixel
    ideal[2, 4] = 2  # another colour at the same pixel: impossible under this noise
    real = np.zeros(10, dtype=np.uint8)
    real[4] = 1
    got = exact_log_likelihood(ideal, real, noise, n_colours=2)
    keep, flip = math.log(0.99), math.log(0.01)
    # identity: no shift and 10 kept pixels, or one of 4 shifts with a miss plus a false positive
    same = 0.8 * math.exp(10 * keep) + 0.05 * 4 * math.exp(8 * keep + flip + flip - math.log(2))
    # ideal 1 (beacon at 5): shift -1 brings it to 4 (0.05, all kept); else a miss and a false one
    # (no shift, or +1 / +2 / -2 that keep pixel 5's beacon in the image)
    shifted = 0.05 * math.exp(10 * keep) + 0.95 * math.exp(8 * keep + flip + flip - math.log(2))
    np.testing.assert_allclose(got[:2], [math.log(same), math.log(shifted)], rtol=1e-9)
    assert got[2] < math.log(shifted) - 5.0  # only shifts that move the colour-2 beacon away
