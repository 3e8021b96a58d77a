"""What every vizloc node shares (rclpy): QoS profiles, parameters from dataclasses, ``main()``.

The QoS profiles of the vizloc topics (:data:`SENSOR_QOS`, :data:`SENSOR_PUB_QOS`, :data:`LATCHED_QOS`,
:data:`POSE_QOS`);
:func:`message_class`, the rclpy class of a type name (to create publishers and subscriptions
that carry the serialized bytes of :mod:`vizloc_msgs_py.ros.messages`).

:func:`declare_params` declares one ROS parameter per :func:`~vizloc_msgs_py.params.param`
field (nested dataclasses as ``camera.alpha``), each with its description and range,
so ``ros2 param describe`` shows the sentence from the code; the values read back
(from ``--params-file`` or ``-p``) build the dataclass, whose own check refuses bad
values. :func:`run_node` is the Jazzy ``main()`` every vizloc node shares: ``--help``
without starting ROS, a one-line error for bad parameters, clean shutdown on Ctrl-C; the
objects built at start-up are frozen out of the garbage collector's full passes (``gc.freeze``).
It spins the node on :func:`make_executor`'s executor: rclpy's events executor where this rclpy has
it (Jazzy 7.1.4 and later), whose wake-up costs a fraction of the single-threaded executor's, or the
one named by the ``VIZLOC_EXECUTOR`` environment variable (``events`` or ``single``).
"""

from __future__ import annotations

import gc
import importlib
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future

from vizloc_msgs_py.errors import BagError, ParameterError, VizlocError
from vizloc_msgs_py.params import describe_params, flat_param_infos, params_from_dict

__all__ = [
    "EXECUTOR_ENV",
    "LATCHED_QOS",
    "POSE_QOS",
    "SENSOR_PUB_QOS",
    "SENSOR_QOS",
    "TF_QOS",
    "declare_params",
    "make_executor",
    "message_class",
    "parse_wait_for",
    "run_node",
    "spin",
    "unmatched",
]

#: The environment variable that chooses the executor of a vizloc node process (:func:`make_executor`).
EXECUTOR_ENV = "VIZLOC_EXECUTOR"
_EXECUTORS = ("events", "single")
#: Seconds one wait of :func:`spin` lasts at most (it returns at once on shutdown).
_SPIN_SLICE_S = 60.0

#: Odometry, images and ground truth, as subscribed: reliable, so a localizer sees every image, and 10
#: deep, so one that falls behind drops old images rather than queueing them.
SENSOR_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: The same topics as published: 100 deep, as ``ros2 bag play`` publishes. A reliable writer resends
#: only what its history still holds, so this depth is what a subscriber stalled for a while (a recorder
#: on a busy machine) can catch up on: 3.3 s at 30 Hz. With 10 (0.33 s), a recorder stopped for 2 s
#: lost a third of a demo's ground truth and poses.
SENSOR_PUB_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

#: Field markers and other state a late subscriber still wants (transient-local).
LATCHED_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)

#: Pose estimates: transient-local like AMCL's ``amcl_pose``, so a late subscriber gets the
#: latest estimates; kept 100 deep (as :data:`SENSOR_PUB_QOS`) so a reliable subscriber that falls
#: behind for a while (a recorder, an evaluator under load) still receives every estimate.
POSE_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)


#: ``/tf``: as tf2's broadcasters publish it (``tf2_ros::DynamicBroadcasterQoS``): reliable, volatile,
#: 100 deep.
TF_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=100,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)


def message_class(msgtype: str) -> type:
    """The rclpy message class of a type name such as ``sensor_msgs/msg/Image``."""
    try:
        package, kind, name = msgtype.split("/")
        cls: type = getattr(importlib.import_module(f"{package}.{kind}"), name)
        return cls
    except (ValueError, ImportError, AttributeError):
        raise BagError(f"unknown message type {msgtype!r}") from None


_BIG = sys.float_info.max


def _descriptor(info: Any, read_only: str | None = None) -> ParameterDescriptor:
    description = info.description if read_only is None else f"{info.description} Read-only: {read_only}"
    descriptor = ParameterDescriptor(description=description, read_only=read_only is not None)
    if isinstance(info.default, bool) or (info.lo is None and info.hi is None):
        return descriptor
    if isinstance(info.default, int):
        lo_int = int(info.lo) if info.lo is not None else -(2**62)
        hi_int = int(info.hi) if info.hi is not None else 2**62
        descriptor.integer_range = [IntegerRange(from_value=lo_int, to_value=hi_int, step=1)]
    elif isinstance(info.default, float):
        lo = float(info.lo) if info.lo is not None else -_BIG
        hi = float(info.hi) if info.hi is not None else _BIG
        descriptor.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
    return descriptor


def declare_params(
    node: Node, defaults: Any, prefix: str = "", read_only: dict[str, str] | None = None
) -> Any:
    """Declare the documented fields of ``defaults`` (a parameter dataclass, or an instance of one
    whose values are the defaults) as ROS parameters and build the dataclass from their values.

    ``read_only`` maps the names of parameters that cannot change at runtime to why (the descriptor is
    read-only and its description says why: ``ros2 param set`` refuses them, ``describe`` tells why).
    """
    values: dict[str, Any] = {}
    reasons = read_only or {}
    cls = defaults if isinstance(defaults, type) else type(defaults)
    for name, info in flat_param_infos(defaults, prefix):
        try:
            parameter = node.declare_parameter(name, info.default, _descriptor(info, reasons.get(name)))
            values[name[len(prefix) :]] = parameter.value
        except InvalidParameterValueException:
            raise ParameterError(f"{name}: value outside its range (see --help)") from None
        except (InvalidParameterTypeException, ParameterUninitializedException):
            kind = type(info.default).__name__
            raise ParameterError(f"{name}: expected a {kind} (default {info.default!r})") from None
    return params_from_dict(cls, values)


def make_executor(choice: str | None = None) -> Executor:
    """The executor a vizloc node spins on: ``choice`` (default: ``$VIZLOC_EXECUTOR``, else
    ``events``) is ``events``, rclpy's experimental events executor (a single-threaded executor
    driven by the middleware's events, in C++; the single-threaded one where this rclpy lacks it),
    or ``single``, rclpy's ``SingleThreadedExecutor``. ParameterError for any other name.

    Measured here (two runs each, alternating, on an otherwise idle machine), a node with four
    subscriptions and a 20 Hz timer echoing 1,000 messages back in 14 s: 0.53-0.55 s of its
    process's CPU with the events executor, 2.3-2.4 s with the single-threaded one; round trip
    median 1.10-1.15 against 1.51-1.60 ms, p99 1.9-2.3 against 3.1-3.4 ms. Its limits in rclpy
    7.1.6: a subscription callback that takes the message info fails (SystemError), and creating
    entities while it spins is not safe, so the demo and soak observer (``vizloc_sim.live.probe``)
    and ``record_node`` keep the single-threaded one.
    """
    name = (os.environ.get(EXECUTOR_ENV, "events") if choice is None else choice).strip().lower()
    if name not in _EXECUTORS:
        raise ParameterError(f"{EXECUTOR_ENV}: expected one of {', '.join(_EXECUTORS)}, got {name!r}")
    if name == "events":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:  # rclpy before 7.1.4
            return SingleThreadedExecutor()
        return EventsExecutor()
    return SingleThreadedExecutor()


def spin(node: Node, executor: Executor) -> None:
    """``rclpy.spin(node, executor)``: run ``node``'s callbacks until its context shuts down.

    The events executor's own ``spin()`` (no timeout) busy-waits in this rclpy: a process spinning
    an idle node used a whole core (measured here, 7.1.6). Waiting in slices with a timeout blocks
    as it should (0.00-0.01 of a core while idle), so it waits a minute at a time. The
    single-threaded executor spins as ``rclpy.spin`` does: its ``spin_until_future_complete`` adds a
    done callback to the future at every callback it runs, so a node waiting on one future held
    them all (+9 % and +18 % RSS for the grid and MCL in a 30-minute soak, measured here).
    """
    executor.add_node(node)
    try:
        if isinstance(executor, SingleThreadedExecutor):
            executor.spin()
            return
        never = Future()  # nothing completes it: each wait ends at its timeout or at shutdown
        while rclpy.ok(context=node.context):
            executor.spin_until_future_complete(never, timeout_sec=_SPIN_SLICE_S)
    finally:
        executor.remove_node(node)


def run_node(
    make_node: Callable[[], Node],
    description: str,
    param_classes: Sequence[tuple[Any, str]] = (),
    args: list[str] | None = None,
) -> int:
    """The shared ``main()`` of vizloc nodes; returns the exit status.

    ``--help`` prints ``description`` and every parameter of ``param_classes``
    (``(cls, prefix)`` pairs) without starting ROS.
    """
    argv = sys.argv[1:] if args is None else args
    user_args = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "-h" in user_args or "--help" in user_args:
        print(description)
        print("\nParameters (set with --ros-args -p name:=value or --params-file FILE):")
        for cls, prefix in param_classes:
            print(describe_params(cls, prefix))
        return 0
    rclpy.init(args=argv)
    node = None
    try:
        executor = make_executor()
        node = make_node()
        # what start-up built (type stores, map, core: ~40k objects) leaves the cyclic collector's view:
        # a full collection then scans only what came later, not all of them (9-30 ms here, a latency
        # spike on the image it lands on)
        gc.collect()
        gc.freeze()
        spin(node, executor)
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A callback that ran into the shutdown (Ctrl-C shuts the context down at once, and the
        # events executor still runs a timer that publishes on it: "publisher's context is
        # invalid") ends the node as the shutdown does; any other error is raised.
        if rclpy.ok():
            raise
    finally:
        gc.unfreeze()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def parse_wait_for(text: str) -> dict[str, int]:
    """A ``wait_for`` list, ``TOPIC:N, ...`` (sim_node's parameter, bag_player's ``--wait-for``), as
    ``{topic: N}``; ParameterError naming a malformed entry."""
    wanted: dict[str, int] = {}
    for entry in filter(None, (e.strip() for e in text.split(","))):
        topic, _, count = entry.rpartition(":")
        if not topic.startswith("/") or not count.isdigit() or int(count) < 1:
            raise ParameterError(f"wait_for: {entry!r} is not TOPIC:N (a topic and a count of at least 1)")
        wanted[topic] = int(count)
    return wanted


def unmatched(publishers: dict[str, Any], wanted: dict[str, int]) -> list[str]:
    """The topics of ``wanted`` (:func:`parse_wait_for`) whose publisher has fewer subscriptions matched
    than wanted, as ``topic matched of wanted``: the publisher's own count, so a message published once
    it is empty reaches each of them."""
    counts = {topic: publishers[topic].get_subscription_count() for topic in wanted}
    return [f"{t} {counts[t]} of {n}" for t, n in wanted.items() if counts[t] < n]
