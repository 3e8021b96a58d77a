"""Maps derived from the shipped ones: beacon subsets and supersets, scaled fields."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_sim.maps import build_map


def test_derived_maps():
    robocup, large = load_map("robocup"), load_map("large")
    nine = build_map("robocup:beacons=9")
    assert len(nine.beacons) == 9 and set(nine.beacons) <= set(robocup.beacons)
    more = build_map("robocup:beacons=24")
    xy = more.beacon_xy
    assert len(more.beacons) == 24 and len({tuple(p) for p in np.round(xy, 6)}) == 24
    on_border = (
        np.isclose(xy[:, 0], 0)
        | np.isclose(xy[:, 0], 2.9)
        | np.isclose(xy[:, 1], 0)
        | np.isclose(xy[:, 1], 2.4)
    )
    assert on_border.all()
    assert len({b.id for b in more.beacons}) == 24
    double = build_map("robocup:scale=2")
    assert (double.width, double.height) == pytest.approx((large.width, large.height))
    np.testing.assert_allclose(double.beacon_xy, large.beacon_xy)
    np.testing.assert_array_equal(double.beacon_colour_ids, large.beacon_colour_ids)
    for bad in ("robocup:beacons=0", "robocup:beacons=99", "robocup:scale=-1", "robocup:colour=2"):
        with pytest.raises(VizlocError):
            build_map(bad)
