"""The live loop without ROS: images paired with the odometry of their stamp, parameter changes
between images, the core's life (a dead-reckoning core, a hand-moved clock)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import Defects, DriverParams
from vizloc_msgs_py.errors import ParameterError, VizlocError
from vizloc_msgs_py.live_loop import DEFAULT_INITIAL_COV, LiveLoop, Setup
from vizloc_msgs_py.map_model import load_map

S = 1_000_000_000


class Reconfigurable(DeadReckoning):
    """A core that keeps its pose through new parameters (``reconfigure`` says it did)."""

    def reconfigure(self, params: DeadReckoningParams) -> bool:
        self.start = np.array([params.start_x, 0.0, 0.0])
        return True


@pytest.fixture
def loop():
    now = [0.0]
    lines: list[str] = []
    setup = Setup(
        "robocup", load_map("robocup"), Camera(), DriverParams(odom_wait=0.5), DeadReckoningParams()
    )
    live = LiveLoop(setup, DeadReckoning, Defects(), lines.append, clock=lambda: now[0])
    live.build()
    return live, now, lines


def _image() -> np.ndarray:
    return np.zeros(80, dtype=np.int64)


def test_an_image_waits_for_the_odometry_of_its_stamp_then_steps_with_it(loop):
    live, _, _ = loop
    live.odometry.add(0, np.zeros(3))
    live.add_image(1 * S, _image())
    assert list(live.ready()) == [], "no odometry at or after its stamp yet: it waits"
    live.odometry.add(2 * S, np.array([0.4, 0.0, 0.0]))
    ((stamp, image),) = list(live.ready())
    assert stamp == 1 * S and not live.waiting
    live.step(0, image)  # the first image: the odometry reference
    estimate, elapsed, odom = live.step(stamp, image)
    assert odom == pytest.approx([0.2, 0.0, 0.0]), "interpolated at the image's stamp"
    assert estimate.pose == pytest.approx([0.2, 0.0, 0.0]) and elapsed >= 0.0


def test_an_image_goes_without_its_odometry_after_odom_wait(loop):
    live, now, _ = loop
    live.odometry.add(0, np.zeros(3))
    live.add_image(1 * S, _image())
    now[0] = 0.4
    assert list(live.ready()) == []
    now[0] = 0.5
    assert [stamp for stamp, _ in live.ready()] == [1 * S], "waited odom_wait: stepped as it is"


def test_new_core_parameters_apply_at_the_next_image_through_reconfigure_or_a_rebuild(loop):
    live, _, lines = loop
    live.core.pose = np.array([1.0, 0.0, 0.0])
    live.propose({"start_x": 2.0})
    assert live.core.pose[0] == 1.0, "pending until the next image"
    live.step(1 * S, _image())
    assert live.setup.core.start_x == 2.0 and live.core.pose[0] == 2.0, (
        "no reconfigure: rebuilt, at the start"
    )
    assert any("core rebuilt" in line for line in lines)
    live.core = live.driver.core = Reconfigurable(None, None, live.setup.core)
    live.core.pose = np.array([1.5, 0.0, 0.0])
    live.propose({"start_x": 3.0})
    live.step(2 * S, _image())
    assert live.core.pose[0] == 1.5 and lines[-1] == "new parameters applied, belief kept"


def test_a_new_camera_rebuilds_and_the_loops_own_parameters_apply_at_once(loop):
    live, _, lines = loop
    live.propose({"max_odom_jump": 0.05, "odom_wait": 0.2})
    assert live.driver.max_odom_jump == 0.05 and live.odometry.max_extrapolation == 0.2
    core = live.core
    live.propose({"camera.L": 3.0})
    live.step(1 * S, _image())
    assert live.core is not core and live.setup.camera.L == 3.0 and "camera changed" in lines[-1]


def test_an_inconsistent_set_is_refused_naming_the_parameter_and_changes_nothing(loop):
    live, _, _ = loop
    with pytest.raises(ParameterError, match=r"camera\.L"):
        live.propose({"camera.L": -1.0})
    assert live.pending is None
    with pytest.raises(VizlocError, match="no_such_map"):
        live.propose({"map": "no_such_map"})
    assert live.pending is None and live.setup.map_name == "robocup"


def test_initial_pose_outside_the_map_or_unconfigured_is_refused(loop):
    live, _, _ = loop
    assert "outside the map" in live.initial_pose(np.array([50.0, 0.0, 0.0]), np.zeros((3, 3)))
    assert live.initial_pose(np.array([0.5, 0.2, 0.0]), np.zeros((3, 3))) is None
    assert live.core.pose == pytest.approx([0.5, 0.2, 0.0])
    assert DEFAULT_INITIAL_COV[0, 0] == pytest.approx(0.01)
    live.free()
    assert (
        live.core is None
        and live.initial_pose(np.zeros(3), np.zeros((3, 3))) == "the localizer is not configured"
    )
    assert not live.reset()
    with pytest.raises(VizlocError, match="not configured"):
        live.step(1 * S, _image())
    live.build()
    assert live.reset() and dataclasses.is_dataclass(live.setup)
