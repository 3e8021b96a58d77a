"""``sim_node``: the simulator, live over ROS 2.

Runs a scenario of :mod:`vizloc_sim.simulator` (all the math lives there) and, at
``rate`` Hz of wall-clock time, publishes one step: ``/odom``, ``/tf`` (the same odometry
pose as ``odom -> base_link``, and the true pose as ``map -> base_link_truth`` for viewers and
evaluation), ``/camera/image``, ``/camera/image_color``, ``/ground_truth`` (the same messages
as a bag from ``make_bag``), after ``/field_markers`` and ``/tf_static`` (the camera's mounting
``base_link -> camera``, ``camera_height`` up) once, transient-local, at start-up. The frame
names are parameters (:class:`~vizloc_sim.tools.bags.Frames`, the localizers' names).

With ``world:=mujoco`` the run is the MuJoCo world's (:mod:`vizloc_sim.worlds.mujoco_world`:
physics, wheel-encoder odometry, rendered camera images, offscreen through EGL) and each step is
``/camera/camera_info``, ``/odom``, ``/tf``, ``/camera/image_raw`` (``rgb8``) and ``/ground_truth``
(the messages of a ``make_bag --world mujoco`` bag: :func:`~vizloc_sim.tools.mujoco_bags.mujoco_step_messages`),
one step per ``period`` of the MuJoCo world (2 s); ``beacon_detector`` makes the 80-pixel rows
of them. The cone world's simulator parameters do not apply there and are refused.

With ``camera_rate`` above 0 the MuJoCo world streams instead, in real time
(:func:`~vizloc_sim.worlds.mujoco_world.stream`): the robot drives the scenario's commands one after
the other, ``/odom`` and ``/tf`` go out at every control tick (100 Hz), and at ``camera_rate`` frames
per second of simulated time ``/camera/camera_info``, ``/camera/image_raw`` and ``/ground_truth``
with them, each event published when the wall clock reaches its time (``rate`` does not apply;
``steps`` counts the scenario's commands, as in the stepping mode, not the frames). Where rendering
and physics cannot keep up, an event later than one control tick makes simulated time slip behind the
wall clock by as much (as a camera that misses frames sends no backlog; the wall-clock stamps slip
with it), and the log says so: every ``log_every`` frames their lateness, at the end the slip and the
real-time factor.

Time: with ``use_sim_time:=true`` the node publishes ``/clock`` itself, advancing by
the simulator's ``period`` per step, and stamps every message with that simulated time
(so a 10 Hz ``rate`` with ``period`` 1 s runs simulated time ten times faster than the
wall clock). Without it, messages carry the wall-clock time of publication (streaming: the
wall-clock time the event was due, the instant the frame or tick stands for).

At the scenario's end the node stops publishing and idles (the markers stay
available), or with ``loop:=true`` runs the scenario again: simulated time and the
odometry continue, the robot is back at the start pose, which a localizer sees as a
kidnap. It logs one line every ``log_every`` steps.

``rate``, ``loop`` and ``log_every`` apply at runtime (``ros2 param set``); the others are read-only,
their descriptions say why: the run is drawn from them at start-up.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import ParameterError, VizlocError
from vizloc_msgs_py.geometry import compose
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.params import check_ranges, flat_param_infos, param, updated
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.node import (
    LATCHED_QOS,
    SENSOR_PUB_QOS,
    TF_QOS,
    declare_params,
    message_class,
    parse_wait_for,
    run_node,
    unmatched,
)
from vizloc_sim.simulator import T0_NS, SimParams, Step, run
from vizloc_sim.tools.bags import Frames, static_tf, step_messages
from vizloc_sim.tools.mujoco_bags import mujoco_odometry_messages, mujoco_step_messages
from vizloc_sim.worlds.base import WorldStep
from vizloc_sim.worlds.mujoco_world import MujocoParams, OdometrySample, StreamParams

#: The worlds sim_node runs: the paper's cone camera, or the MuJoCo world (rendered images).
WORLDS = ("cone", "mujoco")

__all__ = ["SimNode", "SimNodeParams", "main"]


@dataclasses.dataclass(frozen=True)
class SimNodeParams:
    """Parameters of the node itself (the simulator's own are :class:`SimParams`)."""

    map: str = param(
        "robocup", "Map: a shipped map name (robocup, robocup_symmetric, robocup_few, large) or a path."
    )
    scenario: str = param(
        "random_walk", "Scenario: paper, random_walk, kidnap, or a scenario file (path or bare name)."
    )
    world: str = param(
        "cone", "World: cone (the paper's cone camera, 80-pixel images) or mujoco (physics, rgb8 renders)."
    )
    seed: int = param(0, "Seed of every random draw of the run.", 0, 2**31 - 1)
    steps: int = param(0, "Steps per run, step 0 included; 0 = the scenario's own length.", 0, 1_000_000)
    rate: float = param(2.0, "Steps published per second of wall-clock time, Hz.", 1e-3, 1000.0)
    loop: bool = param(False, "At the scenario's end, run it again instead of stopping.")
    log_every: int = param(10, "Log one line every this many steps (0 = never).", 0, 1_000_000)
    start_delay: float = param(
        0.0, "Seconds between start-up and the first step (time for subscribers to connect).", 0.0, 3600.0
    )
    wait_for: str = param(
        "",
        "Before the first step (after start_delay), wait until each of these outputs has at least this many "
        "subscriptions matched: comma-separated TOPIC:N, e.g. /ground_truth:1,/odom:2 (a recorder and "
        "localizers started beforehand then miss no message; empty: start at once).",
    )
    camera_rate: float = param(
        0.0,
        "MuJoCo world: 0 steps (one period per rate tick, as make_bag); above 0 streams in real time, "
        "the robot driving continuously and the camera at this many frames per second, Hz.",
        0.0,
        100.0,
    )
    render_samples: int = param(
        0,
        "MuJoCo stream: multisample anti-aliasing of the renders (0 is some 3x faster on a software "
        "renderer; the stepping mode renders with 4).",
        0,
        16,
    )

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.world not in WORLDS:
            raise ParameterError(f"world: must be one of {', '.join(WORLDS)}, got {self.world!r}")
        parse_wait_for(self.wait_for)
        if self.camera_rate > 0.0 and self.world != "mujoco":
            raise ParameterError(
                f"camera_rate: streams the MuJoCo world only (world:=mujoco), got world {self.world!r}"
            )


#: Why the parameters of the run cannot change while it runs.
_FIXED = (
    "the run is drawn from it at start-up (with map, scenario, seed, steps); restart sim_node to change it."
)
#: The parameters that apply at runtime; every other one is read-only.
RUNTIME = ("rate", "loop", "log_every")


def read_only() -> dict[str, str]:
    """Every parameter of the node but :data:`RUNTIME`, with why it is read-only."""
    names = [n for cls in (SimNodeParams, SimParams, Frames) for n, _ in flat_param_infos(cls)]
    why = {name: _FIXED for name in names if name not in RUNTIME}
    why["start_delay"] = "only the time before the first step; it has passed once the node runs."
    why["wait_for"] = why["start_delay"]
    for name, _ in flat_param_infos(Frames):
        why[name] = (
            "the frames are set at start-up (/tf_static goes out once); restart sim_node to change them."
        )
    return why


class SimNode(Node):
    """Publishes a simulated run step by step."""

    def __init__(self) -> None:
        super().__init__("sim_node")
        self.node_params: SimNodeParams = declare_params(self, SimNodeParams, read_only=read_only())
        self.sim_params: SimParams = declare_params(self, SimParams, read_only=read_only())
        self.frames: Frames = declare_params(self, Frames, read_only=read_only())
        self.field = load_map(self.node_params.map)
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.mujoco: MujocoParams | None = None
        per_step = (topics.ODOM, topics.CAMERA_IMAGE, topics.CAMERA_IMAGE_COLOR, topics.GROUND_TRUTH)
        if self.node_params.world == "mujoco":
            if self.sim_params != SimParams():
                raise ParameterError(
                    "world mujoco: the cone world's simulator parameters (noise, camera.*, period) do not "
                    "apply; the MuJoCo world's motion comes from its physics"
                )
            model = dataclasses.replace(MujocoParams().model, camera_height=self.frames.camera_height)
            self.mujoco = MujocoParams(model=model)
            per_step = (topics.ODOM, topics.CAMERA_IMAGE_RAW, topics.CAMERA_INFO, topics.GROUND_TRUTH)
        # fails here, at start-up, on a bad scenario (or, for mujoco, where it cannot render)
        self._lap_steps = self._lap(T0_NS)
        self._lap_odom = np.zeros(3)
        self._last: Step | WorldStep | OdometrySample | None = None
        self._count = 0
        self._pending: Step | WorldStep | OdometrySample | None = None  # streaming: the next event
        self._wall0_ns = 0  # streaming: the steady clock when the first event was due
        self._slip_ns = 0  # streaming: how far simulated time has fallen behind the wall clock
        self._sim0_ns = 0  # streaming: the first event's simulated stamp
        self._tick_ns = 0  # streaming: the control period, ns
        self._late_ms: list[float] = []  # streaming: how late the frames since the last log line went out
        self._late_all: list[float] = []  # streaming: how late every frame of the run went out

        self._outputs = {
            topic: self.create_publisher(message_class(topics.TOPIC_TYPES[topic]), topic, SENSOR_PUB_QOS)
            for topic in per_step
        }
        self._markers = self.create_publisher(
            message_class(topics.TOPIC_TYPES[topics.FIELD_MARKERS]), topics.FIELD_MARKERS, LATCHED_QOS
        )
        tf_class = message_class(topics.TOPIC_TYPES[topics.TF])
        self._outputs[topics.TF] = self.create_publisher(tf_class, topics.TF, TF_QOS)
        self._static_tf = self.create_publisher(tf_class, topics.TF_STATIC, LATCHED_QOS)
        self._clock_pub = (
            self.create_publisher(
                message_class(topics.TOPIC_TYPES[topics.CLOCK]),
                topics.CLOCK,
                QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE),
            )
            if self.sim_time
            else None
        )
        first_stamp = T0_NS if self.sim_time else self.get_clock().now().nanoseconds
        if self._clock_pub is not None:
            self._clock_pub.publish(messages.serialize(messages.clock_msg(first_stamp)))
        self._markers.publish(
            messages.serialize(messages.map_to_markers(self.field, first_stamp, self.frames.global_frame_id))
        )
        self._static_tf.publish(messages.serialize(static_tf(first_stamp, self.frames)))
        # the timer runs on the steady clock: with use_sim_time the ROS clock is the one we publish
        self._step_timer: Any = None
        self._wait_for = parse_wait_for(self.node_params.wait_for)
        unknown = sorted(set(self._wait_for) - set(self._outputs))
        if unknown:
            raise ParameterError(
                f"wait_for: {', '.join(unknown)} is not an output of the {self.node_params.world} world "
                f"(its outputs: {', '.join(self._outputs)})"
            )
        self._delay_timer: Any = None
        self._wait_timer: Any = None
        self._wait_logged = 0.0  # the steady time of the last "waiting for" line
        if self.node_params.start_delay > 0.0:
            self._delay_timer = self.create_timer(
                self.node_params.start_delay, self._start, clock=Clock(clock_type=ClockType.STEADY_TIME)
            )
        else:
            self._start()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        p = self.node_params
        pace = f"streaming, camera {p.camera_rate:g} Hz" if self.streaming else f"{p.rate:g} Hz"
        self.get_logger().info(
            f"simulating {p.scenario} on {self.field.name} in the {p.world} world, seed {p.seed}, {pace}, "
            f"{'simulated' if self.sim_time else 'wall-clock'} time{', looping' if p.loop else ''}"
        )

    @property
    def streaming(self) -> bool:
        """Whether the MuJoCo world streams in real time (``camera_rate`` above 0)."""
        return self.mujoco is not None and self.node_params.camera_rate > 0.0

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """``rate``, ``loop`` and ``log_every`` apply at once (the others are read-only)."""
        changes = {p.name: p.value for p in parameters if p.name in RUNTIME}
        try:
            params = updated(self.node_params, changes)
        except VizlocError as error:
            return SetParametersResult(successful=False, reason=str(error))
        rate_changed = params.rate != self.node_params.rate and not self.streaming
        self.node_params = params
        if rate_changed and self._step_timer is not None and not self._step_timer.is_canceled():
            self._step_timer.cancel()
            self._begin()
            self.get_logger().info(f"rate {params.rate:g} Hz")
        return SetParametersResult(successful=True)

    def _start(self) -> None:
        """After ``start_delay``: the first step once every ``wait_for`` output has its subscriptions
        matched (checked every 50 ms, a line every 10 s while it waits)."""
        if self._delay_timer is not None:
            self._delay_timer.cancel()
            self._delay_timer = None
        short = unmatched(self._outputs, self._wait_for)
        if short:
            if self._wait_timer is None:
                steady = Clock(clock_type=ClockType.STEADY_TIME)
                self._wait_timer = self.create_timer(0.05, self._start, clock=steady)
            if time.monotonic() - self._wait_logged >= 10.0:
                self.get_logger().info(f"waiting for subscribers: {', '.join(short)}")
                self._wait_logged = time.monotonic()
            return
        if self._wait_timer is not None:
            self._wait_timer.cancel()
            self._wait_timer = None
        self._begin()

    def _begin(self) -> None:
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.streaming:
            assert self.mujoco is not None
            self._wall0_ns = time.monotonic_ns()
            self._wall_stamp0_ns = self.get_clock().now().nanoseconds
            self._tick_ns = round(self.mujoco.control_period * 1e9)
            self._step_timer = self.create_timer(self.mujoco.control_period, self._stream_tick, clock=steady)
            self._stream_tick()
            return
        self._step_timer = self.create_timer(1.0 / self.node_params.rate, self._tick, clock=steady)

    @property
    def period(self) -> float:
        """Simulated seconds between two steps (the world's)."""
        return self.sim_params.period if self.mujoco is None else self.mujoco.period

    def _lap(self, t0_ns: int) -> Iterator[Step | WorldStep | OdometrySample]:
        p = self.node_params
        if self.mujoco is None:
            steps = list(run(self.field, p.scenario, self.sim_params, p.seed, p.steps or None, t0_ns=t0_ns))
            return iter(steps)
        from vizloc_sim.worlds import mujoco_world  # imports mujoco (EGL) only for this world

        # rendered step by step as published; the first now, so a missing renderer fails at start-up
        lap: Iterator[WorldStep | OdometrySample]
        if self.streaming:
            stream_params = StreamParams(camera_rate=p.camera_rate, samples=p.render_samples)
            lap = mujoco_world.stream(
                self.field,
                p.scenario,
                self.mujoco,
                p.seed,
                p.steps or None,
                stream_params=stream_params,
                t0_ns=t0_ns,
            )
        else:
            lap = mujoco_world.run(self.field, p.scenario, self.mujoco, p.seed, p.steps or None, t0_ns=t0_ns)
        return itertools.chain([next(lap)], lap)

    def _next_step(self) -> Step | WorldStep | OdometrySample | None:
        step = next(self._lap_steps, None)
        if step is None:
            if not self.node_params.loop or self._last is None:
                return None
            self._lap_odom = self._last.odom
            after = self.mujoco.control_period if self.streaming and self.mujoco else self.period
            self._lap_steps = self._lap(self._last.stamp_ns + round(after * 1e9))
            step = next(self._lap_steps)
        if self._lap_odom.any():  # odometry continues across laps
            step = dataclasses.replace(step, odom=compose(self._lap_odom, step.odom))
        return step

    def _stream_tick(self) -> None:
        """Streaming: publish the events whose time has come on the steady clock, in order, up to and
        including one frame (so a node that falls behind still returns to its executor)."""
        while True:
            if self._pending is None:
                self._pending = self._next_step()  # a render, often: Ctrl-C may shut the context meanwhile
                if not self.context.ok():
                    return
                if self._pending is None:
                    self._finish()
                    return
                if self._last is None:
                    self._sim0_ns = self._pending.stamp_ns
            event = self._pending
            due_ns = self._wall0_ns + (event.stamp_ns - self._sim0_ns) + self._slip_ns
            now_ns = time.monotonic_ns()
            if now_ns < due_ns:
                return
            late_ns = now_ns - due_ns
            if late_ns > self._tick_ns:  # behind: simulated time slips, a camera never sends a backlog
                self._slip_ns += late_ns
            self._pending = None
            self._last = event
            stamp = (
                event.stamp_ns
                if self.sim_time
                else self._wall_stamp0_ns + (event.stamp_ns - self._sim0_ns) + self._slip_ns
            )
            if self._clock_pub is not None:
                self._clock_pub.publish(messages.serialize(messages.clock_msg(stamp)))
            if isinstance(event, OdometrySample):
                for topic, msg in mujoco_odometry_messages(event.odom, event.truth, stamp, self.frames):
                    self._outputs[topic].publish(messages.serialize(msg))
                continue
            assert isinstance(event, WorldStep) and self.mujoco is not None
            self._late_ms.append(late_ns / 1e6)
            self._late_all.append(self._late_ms[-1])
            self._publish_step(event, stamp)
            return

    def _finish(self) -> None:
        if self._step_timer is not None:
            self._step_timer.cancel()
        late = ""
        if self._late_all:
            ms = np.array(self._late_all)
            assert self._last is not None
            simulated = (self._last.stamp_ns - self._sim0_ns) / 1e9
            late = (
                f" (frames late by median {np.median(ms):.1f}, p99 {np.percentile(ms, 99):.1f}, max "
                f"{ms.max():.1f} ms; simulated time slipped {self._slip_ns / 1e9:.2f} s behind the wall "
                f"clock over its {simulated:.1f} s: real-time factor {simulated / (simulated + self._slip_ns / 1e9):.2f})"
            )
        self.get_logger().info(f"scenario finished after {self._count} steps{late}; idling")

    def _tick(self) -> None:
        step = self._next_step()
        if step is None:
            self._finish()
            return
        assert not isinstance(step, OdometrySample)  # the stepping modes' steps only
        self._last = step
        stamp = step.stamp_ns if self.sim_time else self.get_clock().now().nanoseconds
        if self._clock_pub is not None:
            self._clock_pub.publish(messages.serialize(messages.clock_msg(stamp)))
        self._publish_step(step, stamp)

    def _publish_step(self, step: Step | WorldStep, stamp: int) -> None:
        """One step's (or streamed frame's) messages, and the log line every ``log_every``."""
        if isinstance(step, Step):  # the cone world's
            published = step_messages(step, self.field, stamp, self.frames)
            seen = f"{np.count_nonzero(step.image)} beacon pixels"
        else:
            assert self.mujoco is not None  # only the MuJoCo world makes WorldSteps
            published = mujoco_step_messages(step, self.mujoco, stamp, self.frames)
            # live, the camera_info goes out before its image: a subscriber pairing each image with
            # the latest camera_info (beacon_detector, image_transport's camera subscriber) has it
            published.sort(key=lambda item: item[0] != topics.CAMERA_INFO)
            seen = f"a {step.image.shape[1]} x {step.image.shape[0]} image"
        for topic, msg in published:
            self._outputs[topic].publish(messages.serialize(msg))
        self._count += 1
        every = self.node_params.log_every
        if every and (self._count == 1 or self._count % every == 0):
            x, y, theta = step.truth
            late = ""
            if self._late_ms:
                late = f"; {len(self._late_ms)} frames late by median {np.median(self._late_ms):.1f}, max {max(self._late_ms):.1f} ms"
                self._late_ms = []
            self.get_logger().info(
                f"step {self._count}: truth ({x:.2f}, {y:.2f}, {math.degrees(theta):.0f} deg), {seen}{late}"
            )


def main(args: list[str] | None = None) -> None:
    """Entry point of ``sim_node`` (``--help`` lists every parameter)."""
    sys.exit(
        run_node(
            SimNode,
            "sim_node: the vizloc simulator, live (odometry, TF, 80-pixel images or, world:=mujoco, rendered "
            "camera images, ground truth, field markers).",
            [(SimNodeParams, ""), (SimParams, ""), (Frames, "")],
            args,
        )
    )


if __name__ == "__main__":
    main()
