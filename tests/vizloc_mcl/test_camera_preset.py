"""The camera robot's MCL preset (vizloc_mcl.params.CAMERA, config/mcl_camera.yaml): the best one with
the self-tuning noise's low level at the near-exact odometry's."""

from __future__ import annotations

from dataclasses import asdict

from vizloc_mcl.params import BEST, CAMERA


def test_the_camera_preset_is_the_best_one_with_a_lower_low_noise_level() -> None:
    best, camera = asdict(BEST), asdict(CAMERA)
    assert {k for k in best if best[k] != camera[k]} == {"adaptive_low"}
    assert 0.0 < CAMERA.adaptive_low < BEST.adaptive_low < BEST.random_movement
