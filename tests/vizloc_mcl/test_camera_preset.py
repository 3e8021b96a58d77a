"""The camera robot's MCL preset (vizloc_mcl.params.CAMERA, config/mcl_camera.yaml): the best one with
the self-tuning noise on two levels, the low one at the near-exact odometry's, where the best one has a
ladder of three."""

from __future__ import annotations

from dataclasses import asdict

from vizloc_mcl.params import BEST, CAMERA


def test_the_camera_preset_is_the_best_one_with_two_noise_levels_the_low_one_lower() -> None:
    best, camera = asdict(BEST), asdict(CAMERA)
    assert {k for k in best if best[k] != camera[k]} == {"adaptive_low", "adaptive_lowest", "adaptive_switch"}
    assert CAMERA.adaptive_lowest == 0.0 < CAMERA.adaptive_low < BEST.adaptive_lowest < BEST.adaptive_low
    assert BEST.adaptive_low < BEST.random_movement == CAMERA.random_movement
