"""Helpers of the node tests: start an installed executable, a probe node over DDS."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message

from vizloc_msgs_py.ros.messages import serialize
from vizloc_msgs_py.ros.node import message_class

LIB = Path(sys.prefix) / "lib"


def ros_msg(msg: Any) -> Any:
    """The rclpy message of a ``rosbags`` message object (what another ROS 2 node would publish);
    an rclpy message as it is."""
    if hasattr(msg, "__msgtype__"):
        return deserialize_message(serialize(msg), message_class(msg.__msgtype__))
    return msg


def wait_for(predicate: Callable[[], bool], timeout: float = 15.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return False


@contextlib.contextmanager
def executable(name: str, *args: str, package: str = "vizloc_sim") -> Iterator[subprocess.Popen]:
    """Run ``.venv/lib/<package>/<name> args``; always stopped (SIGTERM, then SIGKILL) on exit."""
    process = subprocess.Popen(
        [str(LIB / package / name), *args],
        env=dict(os.environ),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        yield process
    finally:
        if process.poll() is None:
            process.terminate()
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        process.stdout.close()


@contextlib.contextmanager
def probe_node(name: str) -> Iterator[rclpy.node.Node]:
    """An rclpy node in its own context, spun in a background thread."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        yield node
    finally:
        # the spin thread is out of the executor before the node's entities go: destroyed under a
        # thread still building its wait set, a guard condition is None there (an AttributeError in
        # rclpy's executor, seen on a loaded machine)
        executor.shutdown()
        thread.join(timeout=5)
        node.destroy_node()
        rclpy.try_shutdown(context=context)
