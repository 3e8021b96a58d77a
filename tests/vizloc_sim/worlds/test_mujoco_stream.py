"""The MuJoCo world streamed (:func:`~vizloc_sim.worlds.mujoco_world.stream`): an event per control
tick, frames at the camera rate, odometry and truth consistent with the physics, kidnaps flagged.
Short runs: each frame is a render."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from vizloc_msgs_py.geometry import relative_motion
from vizloc_msgs_py.map_model import load_map
from vizloc_sim.simulator import T0_NS
from vizloc_sim.worlds.base import WorldStep
from vizloc_sim.worlds.errors import WorldError
from vizloc_sim.worlds.mujoco_world import MujocoParams, OdometrySample, StreamParams, stream

pytest.importorskip("mujoco")  # MUJOCO_GL=egl: conftest.py


@pytest.fixture(scope="module")
def walk() -> list[OdometrySample | WorldStep]:
    """Three random-walk steps (the start and two commands) on robocup, streamed at 30 Hz."""
    return list(stream(load_map("robocup"), "random_walk", MujocoParams(), 3, 3))


def test_every_control_tick_is_an_event_and_the_frames_come_at_the_camera_rate(walk):
    stamps = [event.stamp_ns for event in walk]
    assert stamps[0] == T0_NS and all(b - a == 10_000_000 for a, b in itertools.pairwise(stamps))
    frames = [event for event in walk if isinstance(event, WorldStep)]
    assert [f.index for f in frames] == list(range(len(frames)))
    ticks = [(f.stamp_ns - T0_NS) // 10_000_000 for f in frames]
    assert ticks == [round(k * 100 / 30) for k in range(len(frames))]  # the tick nearest k / 30 s
    assert len(frames) > 30 and frames[0].image.shape == (240, 320, 3)
    assert frames[-1].image.std() > 10  # rendered, not blank


def test_the_robot_moves_while_the_camera_streams_and_the_odometry_follows_it(walk):
    frames = [event for event in walk if isinstance(event, WorldStep)]
    moves = [np.hypot(*(b.truth[:2] - a.truth[:2])) for a, b in itertools.pairwise(frames)]
    assert sum(m > 1e-3 for m in moves) > len(moves) // 2  # moving between most frames, no settle
    assert max(moves) < 0.35 / 30 * 1.5  # at most the top wheel speed's travel per frame, and slip
    # wheel odometry: the motion between two frames as the truth's, to slip (1 % of the distance)
    first, last = frames[0], frames[-1]
    by_odom = relative_motion(first.odom, last.odom)
    by_truth = relative_motion(first.truth, last.truth)
    travelled = float(np.hypot(*by_truth[:2]))
    assert travelled > 0.1
    assert np.hypot(*(by_odom[:2] - by_truth[:2])) < 0.05 * travelled
    assert abs(math.remainder(by_odom[2] - by_truth[2], math.tau)) < math.radians(3.0)


def test_a_kidnap_flags_the_next_frame_and_moves_only_the_truth():
    events = list(stream(load_map("robocup"), "kidnap", MujocoParams(), 5, 3, kidnap_step=2))
    frames = [event for event in events if isinstance(event, WorldStep)]
    kidnapped = [f for f in frames if f.kidnapped]
    assert len(kidnapped) == 1
    after = kidnapped[0]
    before = frames[after.index - 1]
    assert np.hypot(*(after.truth[:2] - before.truth[:2])) >= 1.0  # carried at least 1 m
    assert np.hypot(*(after.odom[:2] - before.odom[:2])) < 0.05  # the odometry does not see it


def test_a_camera_faster_than_the_controller_is_refused_in_one_line():
    with pytest.raises(WorldError, match=r"^camera_rate: at most one frame per control period \(100 Hz\)"):
        next(
            stream(
                load_map("robocup"), "random_walk", MujocoParams(), 3, 2, stream_params=StreamParams(150.0)
            )
        )
