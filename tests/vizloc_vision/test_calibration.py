"""Colours learned, not hand-tuned: calibrate_colours on a synthetic bag with ground truth, the colour
file, and the detector with it where the palette's defaults fail."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_msgs_py import load_map
from vizloc_msgs_py.ros.bagio import read_messages
from vizloc_vision.colours import DEFAULT_CARPET_RGB, features, load_colours, palette_model, save_colours
from vizloc_vision.detector import Detector
from vizloc_vision.errors import ColourFileError
from vizloc_vision.ros.calibrate_colours import main

from .bags import write_camera_bag
from .render import Scene
from .test_detector import _check_bearings, _poses

FIELD = load_map("robocup")
# A field whose carpet is a yellower green than the one the defaults assume: the gains that bring it
# to the default carpet tint every beacon.
OTHER_CARPET = (80, 110, 40)


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    root = tmp_path_factory.mktemp("calibration")
    bag = root / "calibration_bag"
    write_camera_bag(bag, Scene(FIELD, carpet_rgb=OTHER_CARPET), _poses(24, 1003))
    out = root / "colours.yaml"
    assert main([str(bag), "--out", str(out)]) == 0
    return out


def test_calibrated_classes_are_the_rendered_colours(calibrated):
    model = load_colours(calibrated, FIELD)
    assert model.source == str(calibrated)
    # the carpet as rendered (exposure 0.8), the classes centred on their colours' chromaticity
    np.testing.assert_allclose(model.carpet_rgb, 0.8 * np.array(OTHER_CARPET), atol=1.5)
    for colour, learnt in zip(FIELD.colours, model.classes, strict=True):
        assert learnt.name == colour.name and learnt.id == colour.id and learnt.samples >= 100
        np.testing.assert_allclose(learnt.mean[:2], features(np.array(colour.rgb))[:2], atol=0.02)
    assert "learnt by calibrate_colours from" in calibrated.read_text().splitlines()[0]


def test_the_calibrated_detector_works_where_the_defaults_do_not(calibrated):
    scene = Scene(FIELD, carpet_rgb=OTHER_CARPET)
    with pytest.raises(AssertionError):
        _check_bearings(scene, _poses(10, 1004), Detector(FIELD))
    count, errors = _check_bearings(
        scene, _poses(10, 1004), Detector(FIELD, colours=load_colours(calibrated, FIELD))
    )
    assert count >= 10 and np.max(np.abs(errors)) <= 0.25
    # and under a warm light the calibrated classes still hold (the gains aim at the learnt carpet)
    warm = Scene(FIELD, carpet_rgb=OTHER_CARPET, light=(1.2, 1.0, 0.75))
    count, errors = _check_bearings(
        warm, _poses(10, 1004), Detector(FIELD, colours=load_colours(calibrated, FIELD))
    )
    assert count >= 10 and np.max(np.abs(errors)) <= 0.25


def test_calibration_needs_ground_truth(tmp_path, capsys):
    bag = tmp_path / "bag"
    write_camera_bag(bag, Scene(FIELD), _poses(2, 1005))
    assert next(iter(read_messages(bag, ["/ground_truth"]))) is not None
    from vizloc_msgs_py.ros.bagio import BagWriter, read_raw

    stripped = tmp_path / "no_truth"
    with BagWriter(stripped) as writer:
        writer.set_metadata("map", "robocup")
        for m in read_raw(bag):
            if m.topic != "/ground_truth":
                writer.add_topic(m.topic, m.msgtype)
                writer.write(m.topic, m.stamp_ns, m.data)
    assert main([str(stripped), "--out", str(tmp_path / "c.yaml")]) == 1
    assert "no /ground_truth" in capsys.readouterr().err


def test_colour_file_round_trip_and_refusals(tmp_path):
    model = palette_model(FIELD, DEFAULT_CARPET_RGB)
    path = tmp_path / "c.yaml"
    save_colours(model, path, "a comment")
    again = load_colours(path, FIELD)
    for a, b in zip(model.classes, again.classes, strict=True):
        np.testing.assert_allclose(a.mean, b.mean, atol=1e-6)
        np.testing.assert_allclose(a.cov, b.cov, rtol=1e-5)
    np.testing.assert_allclose(again.carpet_rgb, DEFAULT_CARPET_RGB)
    text = path.read_text()
    for bad, match in (
        (text.replace("pink:", "purple:"), "purple: not a colour of map robocup"),
        (text.replace("id: 1", "id: 9", 1), "id 9, the map's is 1"),
        ("[1, 2", "not YAML"),
        ("classes: 3", "expected a mapping with 'classes'"),
    ):
        path.write_text(bad)
        with pytest.raises(ColourFileError, match=match):
            load_colours(path, FIELD)
    with pytest.raises(ColourFileError, match="cannot read"):
        load_colours(tmp_path / "missing.yaml", FIELD)


def test_a_class_with_a_singular_covariance_is_refused(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(
        "classes:\n  pink: {id: 1, mean: [0.5, 0.2, 0.5], cov: [[0, 0, 0], [0, 1, 0], [0, 0, 1]]}\n"
    )
    with pytest.raises(ColourFileError, match="positive definite"):
        load_colours(path, FIELD)
