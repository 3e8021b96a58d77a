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


def symmetries(field):
    """The field's symmetries other than the identity: left-right, bottom-up, half turn."""
    w, h = field.width, field.height
    return [
        (lambda x: w - x, lambda y: y),
        (lambda x: x, lambda y: h - y),
        (lambda x: w - x, lambda y: h - y),
    ]


def renaming(original, image):
    """The colour renaming that turns ``original`` into ``image`` (same positions), or None."""
    rename = {}
    for position, colour in original.items():
        if rename.setdefault(colour, image[position]) != image[position]:
            return None
    return rename if len(set(rename.values())) == len(rename) else None


@pytest.mark.parametrize("name", ["robocup", "spl"])
def test_colouring_has_no_symmetry(name):
    field = load_map(name)
    original = colouring(field)
    for fx, fy in symmetries(field):
        image = mirrored(field, fx, fy)
        assert set(image) == set(original)  # the layout itself is symmetric: only colours break it
        assert image != original


def test_spl_colouring_has_no_symmetry_even_with_colours_renamed():
    field = load_map("spl")
    original = colouring(field)
    for fx, fy in symmetries(field):
        image = mirrored(field, fx, fy)
        assert renaming(original, image) is None
        assert sum(image[p] != c for p, c in original.items()) >= 18


def test_renaming_finds_a_colour_swap_and_refuses_a_merge():
    original = {(0, 0): 1, (1, 0): 2, (2, 0): 1}
    assert renaming(original, {(0, 0): 2, (1, 0): 1, (2, 0): 2}) == {1: 2, 2: 1}
    assert renaming(original, {(0, 0): 3, (1, 0): 3, (2, 0): 3}) is None
    assert renaming(original, {(0, 0): 1, (1, 0): 2, (2, 0): 2}) is None


def test_spl_is_todays_field_with_twenty_beacons_every_one_and_a_half_metres():
    field = load_map("spl")
    assert (field.width, field.height) == (9.0, 6.0)
    assert len(field.beacons) == 20
    xy = field.beacon_xy
    on_border = (
        np.isclose(xy[:, 0], 0.0)
        | np.isclose(xy[:, 0], 9.0)
        | np.isclose(xy[:, 1], 0.0)
        | np.isclose(xy[:, 1], 6.0)
    )
    assert on_border.all()
    gaps = np.linalg.norm(xy - np.roll(xy, -1, axis=0), axis=1)  # going round the border, back to the start
    np.testing.assert_allclose(gaps, 1.5)
    assert len({tuple(p) for p in np.round(xy, 6)}) == 20
    palette = {c.id for c in field.colours}
    assert set(field.beacon_colour_ids.tolist()) == palette
    counts = np.bincount(field.beacon_colour_ids)[sorted(palette)]
    assert counts.min() >= 3 and counts.max() <= 4
    assert field.lines


def test_spl_neighbours_differ_and_each_ordered_pair_of_them_occurs_once():
    ids = load_map("spl").beacon_colour_ids.tolist()
    pairs = list(zip(ids, ids[1:] + ids[:1], strict=True))
    assert all(a != b for a, b in pairs)
    assert len(set(pairs)) == len(pairs)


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


@pytest.mark.parametrize("name", ["robocup", "robocup_symmetric", "robocup_few", "large", "spl"])
def test_beacons_within_extent(name):
    field = load_map(name)
    assert all(field.contains(b.x, b.y) for b in field.beacons)
