"""The loop around a core shared by the node and localize_bag, on a known-answer dead-reckoning core."""

from __future__ import annotations

import numpy as np
import pytest
import threadpoolctl

from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py import load_map, topics
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import (
    Defects,
    Driver,
    OdometryBuffer,
    guard_image,
    interpolate_pose,
    is_odom_jump,
    limit_blas_threads,
    localize,
)
from vizloc_msgs_py.geometry import compose, relative_motion, wrap_angle
from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_msgs_py.ros.localize_bag import load_inputs
from vizloc_msgs_py.ros.messages import image_to_msg, pose_to_odometry

S = 1_000_000_000
INCREMENT = np.array([0.1, 0.0, 0.2])


def _core() -> DeadReckoning:
    return DeadReckoning(load_map("robocup"), Camera(), DeadReckoningParams())


def test_localize_applies_the_odometry_between_images():
    odom = [np.zeros(3)]
    for _ in range(5):
        odom.append(compose(odom[-1], INCREMENT))
    stamps = [S + i * S // 10 for i in range(6)]
    images = [(s, np.full(80, i, np.uint8)) for i, s in enumerate(stamps)]
    records = []
    core = _core()
    run = localize(core, stamps, np.array(odom), images, on_step=records.append)
    np.testing.assert_allclose(run.poses, np.array(odom), atol=1e-9)
    assert list(run.stamps) == stamps and [r.index for r in records] == list(range(6))
    assert [int(im[0]) for im in core.images] == list(range(6))
    assert records[-1].metrics == {"images": 6.0} and records[-1].compute_ms >= 0.0


def test_an_image_before_any_odometry_is_observed_without_motion():
    core = _core()
    run = localize(
        core,
        [2 * S],
        np.array([[1.0, 0.0, 0.0]]),
        [(S, np.zeros(80, np.uint8)), (2 * S, np.zeros(80, np.uint8))],
    )
    np.testing.assert_allclose(
        run.poses, np.zeros((2, 3))
    )  # no odometry at or before 1 s; then the first pose


def test_duplicate_image_stamp_is_skipped_with_one_summary_line():
    defects = Defects()
    image = np.zeros(80, np.uint8)
    run = localize(
        _core(),
        [S, 2 * S],
        np.zeros((2, 3)),
        [(S, image), (S, image), (S, image), (2 * S, image)],
        defects=defects,
    )
    assert list(run.stamps) == [S, 2 * S]
    assert defects.count("duplicate") == 2
    (line,) = defects.summary()
    assert line.startswith("2 x duplicate, first at stamp 1000000000 ns")


def test_unknown_colour_is_no_beacon():
    core = _core()
    image = np.zeros(80, np.uint8)
    image[[3, 9]] = [1, 250]
    localize(core, [S], np.zeros((1, 3)), [(S, image)], colour_ids=load_map("robocup").colour_ids)
    assert core.images[0][3] == 1 and core.images[0][9] == 0
    cleaned, unknown = guard_image(image, load_map("robocup").colour_ids)
    assert unknown == [250] and cleaned[9] == 0 and image[9] == 250  # the input is not changed


def test_odometry_jump_resets_and_small_moves_do_not():
    odom = np.array([[0.0, 0, 0], [0.3, 0, 0], [5.3, 0, 0], [5.5, 0, 0]])
    stamps = [S, 2 * S, 3 * S, 4 * S]
    images = [(s, np.zeros(80, np.uint8)) for s in stamps]
    defects = Defects()
    run = localize(_core(), stamps, odom, images, max_odom_jump=2.0, defects=defects)
    assert run.poses[1, 0] == pytest.approx(0.3)
    assert run.poses[2, 0] == pytest.approx(0.0), "reset by the 5 m jump"
    assert run.poses[3, 0] == pytest.approx(0.2)
    assert defects.count("odom_jump") == 1 and "kidnap" in defects.kinds["odom_jump"].text
    same = localize(_core(), stamps, odom, images)  # max_odom_jump 0: never
    assert same.poses[3, 0] == pytest.approx(5.5)
    assert is_odom_jump(np.array([1.5, 1.5, 0.0]), 2.0) and not is_odom_jump(np.array([1.5, 1.5, 0.0]), 0.0)


def test_a_stamp_going_backwards_resets_the_core():
    core = _core()
    driver = Driver(core)
    image = np.zeros(80, np.uint8)
    driver.step(2 * S, image, np.zeros(3))
    driver.step(3 * S, image, np.array([1.0, 0.0, 0.0]))
    assert core.pose[0] == pytest.approx(1.0)
    driver.step(S, image, np.array([1.5, 0.0, 0.0]))  # a restart: reset, no motion from the old odometry
    assert core.pose[0] == pytest.approx(0.0) and driver.defects.count("time_jump") == 1


def test_defects_emit_the_first_of_a_kind_then_throttled_counts():
    lines: list[str] = []
    defects = Defects(lines.append, throttle_s=0.0)
    defects.note("bad", 5, "bad image")
    defects.note("bad", 6, "bad image")
    defects.note("other", 7, "other thing")
    assert lines[0].startswith("bad image (further ones")
    assert lines[1].startswith("1 more: bad image (2 in all since 5 ns)")
    assert lines[2].startswith("other thing")
    quiet = Defects(lines.append, throttle_s=None)
    for stamp in range(10):
        quiet.note("bad", stamp, "bad image")
    assert len(lines) == 4 and quiet.count("bad") == 10  # one line for ten


def test_odometry_buffer_frames_restarts_and_capacity():
    buffer = OdometryBuffer(capacity=3)
    assert buffer.at(5) is None and buffer.newest() is None
    for stamp in (1, 2, 3, 4):
        assert buffer.add(stamp, np.full(3, float(stamp)), "odom")
    assert buffer.stamps == [2, 3, 4]
    assert buffer.at(3)[0] == 3.0 and buffer.at(1) is None
    assert buffer.at(6)[0] == 6.0  # the last motion extrapolated (2 ns past the newest)
    assert not buffer.add(5, np.zeros(3), "other_odom")
    assert buffer.add(1, np.zeros(3), "odom") and buffer.stamps == [1]  # a restart clears it


def test_limit_blas_threads_sets_and_restores_the_process_limit() -> None:
    def blas() -> set[int]:
        return {i["num_threads"] for i in threadpoolctl.threadpool_info() if i["user_api"] == "blas"}

    limit_blas_threads(0)
    default = blas()
    assert default, "numpy's BLAS is loaded"
    try:
        limit_blas_threads(1)
        assert blas() == {1}
        limit_blas_threads(3)  # a new limit replaces the last, not on top of it
        assert blas() == {3}
        limit_blas_threads(0)
        assert blas() == default
    finally:
        limit_blas_threads(0)


def test_relative_motion_of_one_pair_is_that_of_the_pair_among_many() -> None:
    """The drivers' one-pair form (numpy scalars) gives the array form's increments bit for bit,
    across the +-pi seam and for turns of more than one revolution."""
    rng = np.random.default_rng(7)
    start = rng.uniform(-5.0, 5.0, (2000, 3))
    end = start + rng.normal(0.0, 0.3, (2000, 3))
    end[::3, 2] = rng.uniform(-20.0, 20.0, len(end[::3]))
    start[1::3, 2] = np.pi
    many = relative_motion(start, end)
    one = np.array([relative_motion(a, b) for a, b in zip(start, end, strict=True)])
    assert one.shape == (2000, 3)
    np.testing.assert_array_equal(one, many)
    assert np.all((-np.pi < many[:, 2]) & (many[:, 2] <= np.pi))


def _truth(t_ns: np.ndarray) -> np.ndarray:
    """A robot driving a straight line while it spins at 2 rad/s (heading through +-pi): linear in
    time in x, y and the unwrapped heading, so interpolating its samples gives it exactly."""
    t = (np.asarray(t_ns, dtype=np.float64) - 10 * S) / S
    return np.stack([0.3 + 0.4 * t, -0.2 + 0.25 * t, np.asarray(wrap_angle(3.0 + 2.0 * t))], axis=-1)


class _Increments(DeadReckoning):
    """Records the increments it is given."""

    def step(self, increment, image) -> None:
        self.increments.append(np.array(increment))
        super().step(increment, image)

    def reset(self) -> None:
        super().reset()
        self.increments: list[np.ndarray] = []


def _offset_streams() -> tuple[np.ndarray, np.ndarray]:
    """Odometry at 50 Hz and images at 30 Hz, the images 7 ms after the odometry's phase, 2 s long."""
    odom = 10 * S + np.arange(101, dtype=np.int64) * (S // 50)
    images = 10 * S + 7_000_000 + np.arange(59, dtype=np.int64) * (S // 30)
    return odom, images


def test_odometry_is_interpolated_at_the_image_stamps_of_unsynchronised_streams(tmp_path):
    odom_stamps, image_stamps = _offset_streams()
    path = tmp_path / "offset"
    with BagWriter(path) as writer:
        writer.add_topic(topics.ODOM, "nav_msgs/msg/Odometry")
        writer.add_topic(topics.CAMERA_IMAGE, "sensor_msgs/msg/Image")
        for stamp, pose in zip(odom_stamps, _truth(odom_stamps), strict=True):
            writer.write(topics.ODOM, int(stamp), pose_to_odometry(pose, int(stamp)))
        for stamp in image_stamps:
            writer.write(topics.CAMERA_IMAGE, int(stamp), image_to_msg(np.zeros(80, np.uint8), int(stamp)))
    inputs = load_inputs(path)
    core = _Increments(load_map("robocup"), Camera(), DeadReckoningParams())
    defects = Defects()
    localize(core, inputs.odom_stamps, inputs.odom_poses, inputs.images, defects=defects)
    truth = _truth(image_stamps)
    expected = relative_motion(truth[:-1], truth[1:])
    np.testing.assert_allclose(np.array(core.increments[1:]), expected, rtol=0.0, atol=1e-9)
    assert not defects.kinds
    # the latest pose at or before each image (what the buffer gave before) is off by up to 1.5 degrees
    latest = _truth(odom_stamps[np.searchsorted(odom_stamps, image_stamps, side="right") - 1])
    stale = relative_motion(latest[:-1], latest[1:])
    assert np.abs(stale[:, 2] - expected[:, 2]).max() > np.radians(1.0)


def test_odometry_is_extrapolated_at_most_odom_wait_then_the_newest_is_used_and_counted():
    odom_stamps = np.array([10 * S, 10 * S + S // 50])
    lines: list[str] = []
    defects = Defects(lines.append)
    buffer = OdometryBuffer(max_extrapolation=0.1, defects=defects)
    for stamp, pose in zip(odom_stamps, _truth(odom_stamps), strict=True):
        buffer.add(int(stamp), pose)
    ahead = 10 * S + S // 10  # 80 ms past the newest, within 0.1 s: the motion goes on
    np.testing.assert_allclose(buffer.at(ahead), _truth(np.array([ahead]))[0], atol=1e-12)
    assert not lines
    late = 10 * S + S // 2  # 480 ms past it: the newest pose as it is, one line
    np.testing.assert_array_equal(buffer.at(late), _truth(odom_stamps)[1])
    buffer.at(late + 1)
    assert defects.count("odom_stale") == 2 and len(lines) == 1 and "odom_wait" in lines[0]


def test_interpolated_heading_takes_the_shorter_way_round_the_circle():
    p0, p1 = np.array([0.0, 0.0, np.pi - 0.1]), np.array([1.0, 2.0, -np.pi + 0.1])
    middle = interpolate_pose(p0, p1, 0, 10, 5)
    np.testing.assert_allclose(middle[:2], [0.5, 1.0])
    assert abs(abs(middle[2]) - np.pi) < 1e-12  # through pi, not through 0
    np.testing.assert_allclose(interpolate_pose(p0, p1, 0, 10, 0), p0, atol=1e-15)
