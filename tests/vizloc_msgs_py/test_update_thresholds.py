"""``update_min_d`` and ``update_min_a`` (nav2_amcl's): below them an image does not step the core
and its estimate is the last update's moved by the odometry since it; the driver, the offline
``localize``, ``localize_bag`` and the live loop (a dead-reckoning core that records its steps)."""

from __future__ import annotations

import numpy as np
import pytest

from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from tests.vizloc_msgs_py.ros.test_localize_bag import make_input
from vizloc_msgs_py import load_map
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import Defects, Driver, DriverParams, localize, moved_enough
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.geometry import compose, map_to_odom, relative_motion
from vizloc_msgs_py.live_loop import LiveLoop, Setup
from vizloc_msgs_py.ros.bagio import read_messages
from vizloc_msgs_py.ros.localize_bag import localize_bag_main
from vizloc_msgs_py.ros.messages import msg_to_pose, odometry_to_pose, stamp_to_ns, tf_to_transforms

S = 1_000_000_000
START = np.array([1.0, 2.0, 0.5])  # the core's estimate, away from the odometry's frame


def _driver(min_d: float = 0.05, min_a: float = 0.1) -> tuple[Driver, DeadReckoning]:
    core = DeadReckoning(load_map("robocup"), Camera(), DeadReckoningParams())
    driver = Driver(core, update_min_d=min_d, update_min_a=min_a)
    driver.initialize(START, np.eye(3))
    return driver, core


def _image(value: int = 0) -> np.ndarray:
    return np.full(80, value, np.uint8)


def test_moved_enough_at_either_threshold_and_always_at_zero():
    assert moved_enough(np.array([0.03, 0.04, 0.0]), 0.05, 0.1)  # 5 cm: at the threshold
    assert moved_enough(np.array([0.0, 0.0, -0.1]), 0.05, 0.1)
    assert not moved_enough(np.array([0.03, 0.03, 0.09]), 0.05, 0.1)
    assert moved_enough(np.zeros(3), 0.0, 0.0) and moved_enough(np.zeros(3), 0.0, 0.5)


def test_below_the_thresholds_no_step_and_the_last_estimate_moved_by_the_odometry():
    driver, core = _driver()
    update_odom = np.array([0.3, -0.2, 0.1])
    assert driver.step(1 * S, _image(1), update_odom) is not None and driver.updated
    update = driver.estimate()
    np.testing.assert_allclose(update.pose, START)  # the first image updates, with no motion
    for k, odom in enumerate([[0.32, -0.19, 0.12], [0.33, -0.17, 0.15]]):
        odom = np.array(odom)
        assert driver.step((2 + k) * S, _image(2 + k), odom) is not None
        assert not driver.updated and len(core.images) == 1, "the core was not stepped"
        expected = compose(update.pose, relative_motion(update_odom, odom))
        np.testing.assert_allclose(driver.estimate().pose, expected, atol=1e-12)
        np.testing.assert_array_equal(driver.estimate().cov, update.cov)
        pose, reference_odom = driver.reference() or (None, None)
        np.testing.assert_array_equal(pose, update.pose)
        np.testing.assert_array_equal(reference_odom, update_odom)
        np.testing.assert_allclose(  # map -> odom is the update's
            map_to_odom(driver.estimate().pose, odom), map_to_odom(update.pose, update_odom), atol=1e-12
        )
    assert driver.steps == 1 and driver.images == 3


def test_at_the_threshold_an_update_with_the_motion_since_the_last_update():
    driver, core = _driver(min_d=0.05, min_a=1.0)
    driver.step(1 * S, _image(), np.zeros(3))
    driver.step(2 * S, _image(), np.array([0.02, 0.0, 0.0]))
    driver.step(3 * S, _image(), np.array([0.04, 0.0, 0.0]))
    assert len(core.images) == 1
    driver.step(4 * S, _image(4), np.array([0.05, 0.0, 0.0]))  # 5 cm since the last update
    assert driver.updated and driver.reference() is None and len(core.images) == 2
    np.testing.assert_allclose(driver.estimate().pose, compose(START, np.array([0.05, 0.0, 0.0])))
    assert int(core.images[-1][0]) == 4, "the update observes its own image"
    driver.step(5 * S, _image(), np.array([0.05, 0.0, 0.99]))  # turned below update_min_a
    assert not driver.updated
    driver.step(6 * S, _image(), np.array([0.05, 0.0, -1.2]))  # turned beyond it
    assert driver.updated and len(core.images) == 3


@pytest.mark.parametrize("event", ["reset", "initialize", "update_due", "time_jump", "odom_jump"])
def test_the_first_image_and_one_after_a_reset_always_update(event):
    driver, core = _driver(min_d=100.0, min_a=7.0)
    driver.max_odom_jump = 2.0
    driver.step(5 * S, _image(), np.zeros(3))
    driver.step(6 * S, _image(), np.array([0.1, 0.0, 0.0]))
    assert len(core.images) == 1 and not driver.updated, "nothing short of 100 m updates"
    odom, stamp = np.array([0.2, 0.0, 0.0]), 7 * S
    if event == "reset":
        driver.reset()
    elif event == "initialize":
        driver.initialize(START, np.eye(3))
    elif event == "update_due":
        driver.update_due()
    elif event == "time_jump":
        stamp = 1 * S
    else:
        odom = np.array([3.0, 0.0, 0.0])
    driver.step(stamp, _image(), odom)
    assert driver.updated and driver.steps == 2
    driver.step(stamp + S, _image(), odom + np.array([0.1, 0.0, 0.0]))
    assert not driver.updated


def test_an_image_without_odometry_updates():
    driver, core = _driver()
    driver.step(1 * S, _image(), None)
    driver.step(2 * S, _image(), None)
    assert driver.updated and len(core.images) == 2


def _walk(count: int = 30) -> tuple[list[int], np.ndarray, list[tuple[int, np.ndarray]]]:
    odom = [np.zeros(3)]
    for _ in range(count - 1):
        odom.append(compose(odom[-1], np.array([0.012, 0.001, 0.02])))
    stamps = [S + i * S // 30 for i in range(count)]
    return stamps, np.array(odom), [(s, _image(i % 7)) for i, s in enumerate(stamps)]


def test_the_defaults_update_on_every_image_as_before():
    assert (DriverParams().update_min_d, DriverParams().update_min_a) == (0.0, 0.0)
    stamps, odom, images = _walk()
    core = DeadReckoning(load_map("robocup"), Camera(), DeadReckoningParams(start_x=0.5))
    run = localize(core, stamps, odom, images)
    assert run.updated.all() and len(core.images) == len(images)
    np.testing.assert_allclose(run.poses, compose(np.array([0.5, 0.0, 0.0]), odom), atol=1e-9)


def test_localize_with_thresholds_dead_reckons_between_updates():
    stamps, odom, images = _walk()
    core = DeadReckoning(load_map("robocup"), Camera(), DeadReckoningParams(start_x=0.5))
    records = []
    run = localize(core, stamps, odom, images, records.append, update_min_d=0.05, update_min_a=1.0)
    updates = np.flatnonzero(run.updated)
    assert updates[0] == 0 and 4 <= len(updates) <= 8 and len(core.images) == len(updates)
    assert [r.updated for r in records] == list(run.updated)
    last = 0
    for i in range(len(images)):
        if run.updated[i]:
            if i:
                assert np.hypot(*relative_motion(odom[last], odom[i])[:2]) >= 0.05
            last = i
            continue
        assert np.hypot(*relative_motion(odom[last], odom[i])[:2]) < 0.05
        np.testing.assert_allclose(
            run.poses[i], compose(run.poses[last], relative_motion(odom[last], odom[i]))
        )


def test_localize_bag_poses_dead_reckoned_and_map_to_odom_constant_between_updates(tmp_path, capsys):
    source = make_input(tmp_path / "in", steps=12)  # each image 10 cm and 0.2 rad after the last
    out = tmp_path / "out"
    argv = [str(source), "--out", str(out), "--quiet", "-p", "update_min_d:=0.25", "-p", "update_min_a:=6"]
    assert localize_bag_main("dr", DeadReckoningParams, DeadReckoning, argv) == 0
    assert "dr: 12 images (4 filter updates), step median" in capsys.readouterr().out
    odometry = {m.stamp_ns: odometry_to_pose(m.msg) for m in read_messages(source, ["/odom"])}
    poses, transforms, particles, metrics = {}, {}, [], []
    for m in read_messages(out):
        if m.topic == "/dr/pose":
            poses[stamp_to_ns(m.msg.header.stamp)] = msg_to_pose(m.msg)[0]
        elif m.topic == "/tf":
            ((_, parent, child, planar),) = tf_to_transforms(m.msg)
            assert (parent, child) == ("map", "odom")
            transforms[m.stamp_ns] = planar
        elif m.topic == "/dr/particles":
            particles.append(m.stamp_ns)
        elif m.topic == "/dr/metrics":
            values = {kv.key: float(kv.value) for kv in m.msg.values}
            metrics.append((m.stamp_ns, np.isfinite(values["compute_ms"]), values["images"]))
    stamps = sorted(odometry)
    assert sorted(poses) == sorted(transforms) == stamps, "a pose and a transform per image"
    updates = [stamps[i] for i in (0, 3, 6, 9)]  # 3 steps of 10 cm along the turning arc: >= 25 cm
    assert particles == updates, "particles on updates only"
    assert [s for s, _, _ in metrics] == stamps, "metrics per image"
    assert [s for s, finite, _ in metrics if finite] == updates, "compute_ms NaN between updates"
    assert [images for _, _, images in metrics] == [1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4]
    for stamp in stamps:
        last = max(u for u in updates if u <= stamp)
        expected = compose(poses[last], relative_motion(odometry[last], odometry[stamp]))
        np.testing.assert_allclose(poses[stamp], expected, atol=1e-9)
        np.testing.assert_array_equal(transforms[stamp], transforms[last])  # map -> odom held
        np.testing.assert_allclose(compose(transforms[stamp], odometry[stamp]), poses[stamp], atol=1e-9)


def test_localize_bag_refuses_a_negative_update_min_d(tmp_path, capsys):
    source = make_input(tmp_path / "in")
    argv = [str(source), "--out", str(tmp_path / "out"), "-p", "update_min_d:=-0.1"]
    assert localize_bag_main("dr", DeadReckoningParams, DeadReckoning, argv) == 1
    err = capsys.readouterr().err
    assert "update_min_d" in err and len(err.strip().splitlines()) == 1
    with pytest.raises(ParameterError, match="update_min_a"):
        DriverParams(update_min_a=-1.0)


def test_the_live_loop_updates_after_an_initial_pose_and_takes_new_thresholds_at_once():
    setup = Setup(
        "robocup",
        load_map("robocup"),
        Camera(),
        DriverParams(update_min_d=0.05, update_min_a=0.1),
        DeadReckoningParams(),
    )
    live = LiveLoop(setup, DeadReckoning, Defects(), lambda line: None)
    live.build()
    for i in range(4):
        live.odometry.add(i * S, np.array([0.01 * i, 0.0, 0.0]))
    live.step(0, _image())
    live.step(1 * S, _image())
    assert live.driver is not None and not live.driver.updated and len(live.core.images) == 1
    assert live.initial_pose(START, np.eye(3)) is None
    estimate, _, _ = live.step(2 * S, _image())
    assert live.driver.updated and len(live.core.images) == 2
    np.testing.assert_allclose(estimate.pose, compose(START, np.array([0.02, 0.0, 0.0])))
    live.propose({"update_min_a": 0.0})  # either at 0: every image updates
    live.step(3 * S, _image())
    assert live.driver.updated and len(live.core.images) == 3
