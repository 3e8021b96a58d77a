"""Wheel-encoder odometry (:func:`integrate_wheels`) on hand-computed motions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_sim.worlds.odometry import integrate_wheels

R, B = 0.03, 0.14


def test_straight_line():
    pose = integrate_wheels(np.array([1.0, 2.0, math.pi / 2]), 10.0, 10.0, R, B)
    assert pose == pytest.approx([1.0, 2.3, math.pi / 2])


def test_turn_in_place():
    # wheels -/+ theta b / (2 R): a quarter turn counter-clockwise, no translation
    angle = (math.pi / 2) * B / (2 * R)
    pose = integrate_wheels(np.zeros(3), -angle, angle, R, B)
    assert pose == pytest.approx([0.0, 0.0, math.pi / 2], abs=1e-12)


def test_arc_integrates_exactly_in_one_or_many_steps():
    # a half circle of radius 0.5 m counter-clockwise: centre (0, 0.5), end (0, 1.0), heading pi
    rho, phi = 0.5, math.pi
    d_left = (rho - B / 2) * phi / R
    d_right = (rho + B / 2) * phi / R
    once = integrate_wheels(np.zeros(3), d_left, d_right, R, B)
    assert once[:2] == pytest.approx([0.0, 1.0], abs=1e-12)
    assert abs(math.remainder(once[2] - math.pi, 2 * math.pi)) < 1e-12
    pose = np.zeros(3)
    for _ in range(100):
        pose = integrate_wheels(pose, d_left / 100, d_right / 100, R, B)
    assert pose[:2] == pytest.approx(once[:2], abs=1e-12)
