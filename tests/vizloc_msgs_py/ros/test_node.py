"""Parameters declared on a real rclpy node from the documented dataclasses."""

from __future__ import annotations

import contextlib
import threading
import time
import tracemalloc
from collections.abc import Iterator

import pytest
import rclpy
from rclpy.parameter import Parameter

from tests.vizloc_msgs_py.test_params import Example, WideCamera
from vizloc_msgs_py import Camera, ParameterError
from vizloc_msgs_py.ros.node import declare_params


@pytest.fixture
def ros():
    rclpy.init()
    yield
    rclpy.try_shutdown()


def test_declared_ros_parameters_have_descriptors(ros):
    node = rclpy.create_node(
        "params_test", parameter_overrides=[Parameter("n", value=7), Parameter("camera.L", value=2.0)]
    )
    try:
        built = declare_params(node, Example)
        assert built.n == 7 and built.camera.L == 2.0
        wide = declare_params(node, WideCamera, prefix="wide.")
        assert wide.camera == Camera(L=4.0, width=120)  # declared with the default instance's values
        assert node.get_parameter("wide.camera.width").value == 120
        descriptor = node.describe_parameter("scale")
        assert descriptor.description == "A scale factor."
        assert descriptor.floating_point_range[0].to_value == 1.0
    finally:
        node.destroy_node()


def test_out_of_range_ros_parameter_is_one_line_error(ros):
    node = rclpy.create_node("params_test_bad", parameter_overrides=[Parameter("n", value=1000)])
    try:
        with pytest.raises(ParameterError, match="n: value outside its range"):
            declare_params(node, Example)
    finally:
        node.destroy_node()


def test_run_node_freezes_the_start_up_objects_while_it_spins():
    """``run_node``: what start-up built is out of the collector's full passes while the node spins
    (``gc.freeze``), and back in after it ends."""
    import gc

    from vizloc_msgs_py.ros.node import run_node

    seen: list[int] = []

    def make_node():
        node = rclpy.create_node("freeze_test")

        def once():
            seen.append(gc.get_freeze_count())
            raise KeyboardInterrupt  # the way Ctrl-C ends the spin

        node.create_timer(0.01, once)
        return node

    assert run_node(make_node, "a test node", args=[]) == 0
    assert seen and seen[0] > 1000, seen
    assert gc.get_freeze_count() == 0


@pytest.mark.parametrize("name", ["events", "single"])
def test_run_node_ends_cleanly_when_a_callback_runs_into_the_shutdown(monkeypatch, name):
    """Ctrl-C shuts the context down at once; a timer that then publishes on it fails ("publisher's
    context is invalid"), and the events executor raises that out of its spin. ``run_node`` ends
    with status 0 then, as at any shutdown; the same error while the context is up is raised."""
    from std_msgs.msg import Empty

    from vizloc_msgs_py.ros.node import EXECUTOR_ENV, run_node

    monkeypatch.setenv(EXECUTOR_ENV, name)

    def make_node(shut_down_first: bool):
        def make():
            node = rclpy.create_node(f"shutdown_race_{name}")
            publisher = node.create_publisher(Empty, "race", 1)

            def tick():
                if shut_down_first:
                    rclpy.shutdown()
                    publisher.publish(Empty())  # on the context just shut down
                else:
                    raise RuntimeError("a real failure")

            node.create_timer(0.01, tick)
            return node

        return make

    assert run_node(make_node(True), "a test node", args=[]) == 0
    with pytest.raises(RuntimeError, match="a real failure"):
        run_node(make_node(False), "a test node", args=[])


@pytest.mark.parametrize(
    ("name", "kind"), [("events", "EventsExecutor"), ("single", "SingleThreadedExecutor")]
)
def test_make_executor_by_name_and_from_the_environment(ros, monkeypatch, name, kind):
    from vizloc_msgs_py.ros.node import EXECUTOR_ENV, make_executor

    assert type(make_executor(name)).__name__ == kind
    monkeypatch.setenv(EXECUTOR_ENV, f" {name.upper()} ")
    assert type(make_executor()).__name__ == kind
    monkeypatch.delenv(EXECUTOR_ENV)
    assert type(make_executor()).__name__ == "EventsExecutor"  # the default
    monkeypatch.setenv(EXECUTOR_ENV, "bogus")
    with pytest.raises(ParameterError, match="VIZLOC_EXECUTOR: expected one of events, single, got 'bogus'"):
        make_executor()


@contextlib.contextmanager
def _spinning(node, name: str) -> Iterator[list[str]]:
    """``spin(node, make_executor(name))`` in a thread while the block runs, then shutdown; yields
    the list that gets how the spin ended ("returned", or "shutdown" as ``rclpy.spin`` ends, which
    ``run_node`` catches), and asserts that it did end."""
    from rclpy.executors import ExternalShutdownException

    from vizloc_msgs_py.ros.node import make_executor, spin

    ended: list[str] = []

    def run() -> None:
        try:
            spin(node, make_executor(name))
            ended.append("returned")
        except ExternalShutdownException:
            ended.append("shutdown")

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    try:
        yield ended
    finally:
        rclpy.shutdown()
        thread.join(timeout=10.0)
        node.destroy_node()
    assert not thread.is_alive() and ended, ended


@pytest.mark.parametrize("name", ["events", "single"])
def test_spin_blocks_while_the_node_is_idle_and_returns_at_shutdown(ros, name):
    """``spin`` waits without burning the CPU (the events executor's own ``spin()`` takes a whole
    core here), runs the node's callbacks, and returns once the context shuts down."""
    node = rclpy.create_node(f"spin_test_{name}")
    ticks: list[float] = []
    node.create_timer(0.2, lambda: ticks.append(time.monotonic()))
    with _spinning(node, name):
        time.sleep(0.5)
        cpu, wall = time.process_time(), time.monotonic()
        time.sleep(2.0)
        used = (time.process_time() - cpu) / (time.monotonic() - wall)
        assert used < 0.3, f"{used:.2f} of a core while idle"
        assert len(ticks) >= 5  # the timer's callbacks ran


@pytest.mark.parametrize("name", ["events", "single"])
def test_spin_keeps_no_memory_per_callback(ros, name):
    """Thousands of callbacks under ``spin`` leave rclpy's Python memory where it was: the
    single-threaded executor's ``spin_until_future_complete`` adds a done callback to its future
    at every callback it runs, which a node waiting on one future for its whole life keeps."""
    node = rclpy.create_node(f"spin_memory_test_{name}")
    ticks = [0]

    def tick() -> None:
        ticks[0] += 1

    node.create_timer(0.001, tick)

    def rclpy_bytes() -> int:
        snapshot = tracemalloc.take_snapshot().filter_traces([tracemalloc.Filter(True, "*rclpy*")])
        return sum(stat.size for stat in snapshot.statistics("filename"))

    tracemalloc.start()
    try:
        with _spinning(node, name):
            time.sleep(0.5)
            before, first = rclpy_bytes(), ticks[0]
            # two seconds of callbacks, longer on a loaded machine (tracemalloc slows each one)
            deadline = time.monotonic() + 15.0
            time.sleep(2.0)
            while ticks[0] - first < 1000 and time.monotonic() < deadline:
                time.sleep(0.1)
            after, last = rclpy_bytes(), ticks[0]
    finally:
        tracemalloc.stop()
    callbacks = last - first
    assert callbacks >= 200, callbacks
    assert (after - before) / callbacks < 20.0, f"{after - before} bytes over {callbacks} callbacks"
