"""The shipped maps: what the foundation issue asks of each."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py import load_map


def colouring(field):
    return {(round(b.x, 6), round(b.y, 6)): b.colour.id for b in field.beacons}


def mirrored(field, fx, fy):
    out = {}
    for (x, y), colour in colouring(field).items():
        out[(round(fx(x), 6), round(fy(y), 6))] = colour
    return out


def test_robocup_is_the_papers_field_with_twelve_beacons():
    field = load_map("robocup")
    assert (field.width, field.height) == (2.90, 2.40)
    assert len(field.beacons) >= 12
    assert field.lines


def test_robocup_colouring_has_no_symmetry():
    field = load_map("robocup")
    w, h = field.width, field.height
    original = colouring(field)
    for fx, fy in [
        (lambda x: w - x, lambda y: y),
        (lambda x: x, lambda y: h - y),
        (lambda x: w - x, lambda y: h - y),
    ]:
        assert mirrored(field, fx, fy) != original


def test_symmetric_map_is_bottom_up_symmetric_with_same_layout():
    field = load_map("robocup_symmetric")
    original = colouring(field)
    assert mirrored(field, lambda x: x, lambda y: field.height - y) == original
    assert set(original) == set(colouring(load_map("robocup")))


def test_few_and_large():
    assert len(load_map("robocup_few").beacons) == 6
    large = load_map("large")
    assert (large.width, large.height) == (5.80, 4.80)
    np.testing.assert_allclose(large.beacon_xy, 2.0 * load_map("robocup").beacon_xy)


@pytest.mark.parametrize("name", ["robocup", "robocup_symmetric", "robocup_few", "large"])
def test_beacons_within_extent(name):
    field = load_map(name)
    assert all(field.contains(b.x, b.y) for b in field.beacons)
