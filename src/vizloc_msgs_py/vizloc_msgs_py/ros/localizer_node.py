"""The ROS 2 node shared by both localizers: guard -> convert -> ``core.step`` -> convert -> publish.

Subscribes ``/odom`` and ``/camera/image``; on each image it takes the odometry at the image's
stamp (waiting up to ``odom_wait`` for it when the image arrives first) and hands both to the
ROS-free :class:`vizloc_msgs_py.live_loop.LiveLoop` (which pairs them, applies parameter changes
between images, and steps :class:`vizloc_msgs_py.driver.Driver`, the same loop as
``localize_bag``, where the cases of a time jump, a duplicate image, unknown colours and an
odometry jump are decided). It publishes
what :class:`vizloc_msgs_py.ros.outputs.Outputs` builds: ``<method>/pose`` (transient-local),
``/tf`` (``map -> odom`` from the estimate and the odometry pose the image was stepped with,
future-dated by ``transform_tolerance``, as nav2_amcl), ``<method>/particles``,
``<method>/metrics`` and, for the grid, ``<method>/belief``, all stamped as the image; the pose
goes out first, as soon as the estimate is known, then the transform, then the rest. An image that
does not update the filter (``update_min_d``, ``update_min_a``: the robot has not moved enough since
the last update) gives its dead-reckoned pose, the last update's ``map -> odom`` and metrics (its
``compute_ms`` NaN), no particles and no belief.

A managed (lifecycle) node, as nav2_amcl is: ``configure`` builds the core, ``activate`` starts
processing images and publishing, ``deactivate`` stops both (every output; images that arrive
while inactive are dropped, as nav2_amcl drops scans, odometry is still buffered) and keeps the
belief, so the next ``activate`` continues from it with the motion since the last image;
``cleanup`` frees the core, ``shutdown`` frees it and shuts the node's context down (the
process exits). With ``autostart`` (default true) the node configures and activates itself at
start-up, so ``ros2 run`` alone brings it up; with ``autostart:=false`` it waits, unconfigured,
for a lifecycle manager (``/<node>/change_state``). A transition the current state does not
have is refused (``success: false``) and the node goes on (rclpy 7.1's own service would raise
and end the node's spin). ``/initialpose`` is taken only while active, as nav2_amcl's.
``/initialpose`` re-initialises around the given pose, ``<method>/global_localization`` resets to
"position unknown". Messages travel as serialized bytes, converted once by
:mod:`vizloc_msgs_py.ros.messages`. Bad messages are dropped and summarised, one warning per kind of
defect and then a count at most every ``_THROTTLE_S`` seconds; the node keeps running. Odometry in
another frame than its first message's is dropped, ``/initialpose`` in a frame other than
``global_frame_id``; odometry whose frames are not ``odom_frame_id -> base_frame_id`` is used and
noted once (the broadcast ``map -> odom`` names ``odom_frame_id``).

Every parameter applies at runtime (``ros2 param set``), as nav2_amcl's do. A set is checked as a
whole before it is accepted: a value out of range is refused by its descriptor, a set that makes
the parameters inconsistent (``kld_min`` above ``kld_max``, an unknown map) is refused with a reason
naming the parameter. An accepted change applies at the next image: a new map or camera rebuilds
the core ("position unknown", logged); new core parameters go to the core's ``reconfigure``, which
keeps the belief where the change allows it (a new ``n_samples`` resamples the current set) and says
whether it did (logged); a core without one is rebuilt. The node's own parameters (``max_particles``,
``odom_wait``, ``max_odom_jump``, ``update_min_d``, ``update_min_a``, ``blas_threads``, the frames and
TF ones) apply at once.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from std_srvs.srv import Empty

from vizloc_msgs_py import topics
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import (
    Defects,
    Driver,
    DriverParams,
    OdometryBuffer,
    StepRecord,
    limit_blas_threads,
)
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.live_loop import LiveLoop, Setup
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.params import updated
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.managed_node import ManagedNode
from vizloc_msgs_py.ros.node import (
    LATCHED_QOS,
    POSE_QOS,
    SENSOR_PUB_QOS,
    SENSOR_QOS,
    TF_QOS,
    declare_params,
    message_class,
)
from vizloc_msgs_py.ros.outputs import Outputs, OutputTopic, TfParams

__all__ = ["LocalizerNode"]

#: Seconds between two summary lines of one kind of defect while such messages keep coming.
_THROTTLE_S = 10.0


class LocalizerNode(ManagedNode):
    """A managed localizer node around any :class:`~vizloc_msgs_py.localizer.Localizer` core.

    Its subscriptions, publishers (lifecycle publishers: silent unless active), service and timer
    exist from the start (entities are not created while the events executor spins); the
    transitions build, guard and free the core (:class:`~vizloc_msgs_py.live_loop.LiveLoop`).
    """

    def __init__(
        self,
        method: str,
        defaults: Any,
        make_core: Callable[[FieldMap, Camera, Any], Localizer],
        node_name: str | None = None,
        *,
        belief: bool = False,
        **node_options: Any,
    ) -> None:
        """``defaults``: the core's parameter dataclass, or an instance of it whose values are the
        parameters' defaults (the best configuration); ``node_options`` go to rclpy's ``Node``
        (``context``, ``parameter_overrides``). With ``autostart`` the node is active on return;
        a core that cannot be built raises its error."""
        super().__init__(node_name or f"{method}_node", **node_options)
        self.method = method
        self.belief = belief
        map_name = self.declare_parameter(
            "map",
            "robocup",
            ParameterDescriptor(
                description="Map: a shipped map name or a YAML path (a new one: position unknown)."
            ),
        ).value
        setup = Setup(
            str(map_name),
            load_map(str(map_name)),
            declare_params(self, Camera, "camera."),
            declare_params(self, DriverParams),
            declare_params(self, defaults),
        )
        self.tf: TfParams = declare_params(self, TfParams)
        self.defects = Defects(self.get_logger().warning, throttle_s=_THROTTLE_S)
        self.loop = LiveLoop(
            setup, make_core, self.defects, lambda line: self.get_logger().info(f"{method}: {line}")
        )
        self.outputs = Outputs(
            method, setup.driver.max_particles, belief=belief, tf=self.tf, defects=self.defects
        )
        self.active = False
        #: The serialized-message handlers of the inputs, by topic (the subscriptions call them).
        self.inputs: dict[str, Callable[[bytes], None]] = {}
        #: What the last processed image gave (None before the first).
        self.last_record: StepRecord | None = None

        outputs = [self.outputs.pose, self.outputs.particles, self.outputs.metrics]
        outputs += [self.outputs.belief_topic] if belief else []
        self._output_pubs = {topic.name: self._publisher(topic) for topic in outputs}
        try:
            self._output_pubs[self.outputs.tf_topic.name] = self._publisher(self.outputs.tf_topic, TF_QOS)
        except VizlocError:  # no tf2_msgs for rclpy in this environment
            self.get_logger().warning("tf2_msgs is not installed: no map -> odom on /tf")
        self._subscribe(topics.ODOM, self._on_odom)
        self._subscribe(topics.CAMERA_IMAGE, self._on_image)
        self._subscribe(topics.INITIAL_POSE, self._on_initial_pose)
        self.create_service(Empty, f"{method}/global_localization", self._on_global_localization)
        self.create_timer(0.05, self._on_timer)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.start()

    # -- what the parameters set and the loop holds -----------------------------------------
    @property
    def setup(self) -> Setup:
        return self.loop.setup

    @property
    def field(self) -> FieldMap:
        return self.loop.setup.field

    @property
    def camera(self) -> Camera:
        return self.loop.setup.camera

    @property
    def params(self) -> Any:
        return self.loop.setup.core

    @property
    def core(self) -> Any:
        """The core: built by configure, None while unconfigured."""
        return self.loop.core

    @core.setter
    def core(self, core: Any) -> None:
        self.loop.core = core

    @property
    def driver(self) -> Driver | None:
        return self.loop.driver

    @property
    def odometry(self) -> OdometryBuffer:
        return self.loop.odometry

    def _publisher(self, topic: OutputTopic, qos: Any = None) -> Any:
        if qos is None:
            qos = (
                (POSE_QOS if topic is self.outputs.pose else LATCHED_QOS) if topic.latched else SENSOR_PUB_QOS
            )
        return self.create_lifecycle_publisher(message_class(topic.msgtype), topic.name, qos)

    # -- the lifecycle ----------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Build the core from the parameters (those set while unconfigured included)."""

        def configure() -> None:
            self._apply_node_params(self.loop.pending or self.setup)
            seconds = self.loop.build()
            self.get_logger().info(
                f"{self.method}: map {self.field.name} ({len(self.field.beacons)} beacons), ready in {seconds:.2f} s"
            )

        return self.transition("configure", configure)

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Process images and publish."""
        self.active = True
        self.get_logger().info(f"{self.method}: active")
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop processing and publishing; the belief is kept."""
        self.active = False
        self.loop.waiting.clear()
        self.get_logger().info(f"{self.method}: inactive (belief kept)")
        return super().on_deactivate(state)

    def free(self) -> None:
        self.active = False
        self.loop.free()
        self.last_record = None

    def _on_timer(self) -> None:
        if not self.exit_if_requested():
            self._flush_waiting()

    # -- parameters at runtime --------------------------------------------------------------
    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        """Accept a set only if the parameters stay consistent; it applies at the next image (the
        node's own parameters at once)."""
        changes = {p.name: p.value for p in parameters if p.name != "use_sim_time"}
        try:
            tf = updated(self.tf, changes)
            blas = (self.loop.pending or self.setup).driver.blas_threads
            upcoming = self.loop.propose(changes)
        except VizlocError as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.tf = tf
        if upcoming.driver.blas_threads != blas:
            limit_blas_threads(upcoming.driver.blas_threads)
        self._apply_node_params(upcoming, blas=False)
        return SetParametersResult(successful=True)

    def _apply_node_params(self, setup: Setup, blas: bool = True) -> None:
        """The node's own parameters (the published particles, the frames and TF): they apply at once."""
        if blas:
            limit_blas_threads(setup.driver.blas_threads)
        self.outputs.max_particles = setup.driver.max_particles
        self.outputs.tf = self.tf

    def _subscribe(self, topic: str, callback: Callable[[Any, int], None]) -> None:
        """A subscription to the serialized bytes of ``topic``; ``callback(msg, stamp_ns)`` gets the
        decoded message, a message that does not decode is a defect of its own."""
        msgtype = topics.TOPIC_TYPES[topic]

        def on_bytes(data: bytes) -> None:
            try:
                msg = messages.deserialize(data, msgtype)
            except VizlocError as error:
                self.defects.note(f"undecodable {topic}", 0, f"{topic}: {error} (dropped)")
                return
            callback(msg, messages.stamp_to_ns(msg.header.stamp))

        self.inputs[topic] = on_bytes
        self.create_subscription(message_class(msgtype), topic, on_bytes, SENSOR_QOS, raw=True)

    # -- callbacks ------------------------------------------------------------------------
    def _on_odom(self, msg: Any, stamp: int) -> None:
        try:
            pose = messages.odometry_to_pose(msg)
        except VizlocError as error:
            self.defects.note("bad /odom", stamp, f"bad /odom message: {error} (dropped)")
            return
        if not self.odometry.add(stamp, pose, msg.header.frame_id):
            self.defects.note(
                "odom frame",
                stamp,
                f"/odom in frame {msg.header.frame_id!r}, earlier ones in {self.odometry.frame!r} (dropped)",
            )
            return
        tf = self.tf
        if (msg.header.frame_id, msg.child_frame_id) != (tf.odom_frame_id, tf.base_frame_id):
            self.defects.note(
                "odom frames",
                stamp,
                f"/odom is {msg.header.frame_id!r} -> {msg.child_frame_id!r}, not odom_frame_id -> "
                f"base_frame_id ({tf.odom_frame_id!r} -> {tf.base_frame_id!r}): used as it is",
            )
        self._flush_waiting()

    def _on_image(self, msg: Any, stamp: int) -> None:
        if not self.active:  # inactive: dropped, as nav2_amcl drops scans
            return
        try:
            image = messages.msg_to_image(msg, self.camera.width)
        except VizlocError as error:
            self.defects.note("bad /camera/image", stamp, f"bad /camera/image message: {error} (dropped)")
            return
        self.loop.add_image(stamp, image)
        self._flush_waiting()

    def _flush_waiting(self) -> None:
        """Process waiting images whose odometry has arrived (or waited long enough)."""
        if self.active:
            for stamp, image in self.loop.ready():
                self._process(stamp, image)

    def _publish(self, topic: OutputTopic, data: bytes) -> None:
        publisher = self._output_pubs.get(topic.name)
        if publisher is not None:
            publisher.publish(data)

    def _process(self, stamp: int, image: np.ndarray) -> None:
        stepped = self.loop.step(stamp, image)
        if stepped is None or self.driver is None:
            return
        estimate, elapsed, odom = stepped
        # the pose first, before the metrics, particles and belief are computed: what a user waits for
        self._publish(self.outputs.pose, self.outputs.pose_message(estimate, stamp))
        record = self.loop.record(stamp, estimate, elapsed, odom)
        for topic, data in self.outputs.messages(self.core, record, pose=False):
            self._publish(topic, data)
        self.last_record = record
        if record.updated and self.driver.steps % 20 == 1:
            x, y, theta = record.estimate.pose
            self.get_logger().info(
                f"{self.method}: step {self.driver.steps}, pose ({x:.3f}, {y:.3f}, {np.degrees(theta):.1f} deg)"
            )

    def _on_initial_pose(self, msg: Any, stamp: int) -> None:
        if not self.active:
            self.get_logger().warning("/initialpose while not active (dropped)")
            return
        frame = self.tf.global_frame_id
        if msg.header.frame_id not in ("", frame):
            self.defects.note(
                "initialpose frame",
                stamp,
                f"/initialpose in frame {msg.header.frame_id!r}, expected {frame!r} (dropped)",
            )
            return
        try:
            pose, cov = messages.msg_to_pose(msg)
        except VizlocError as error:
            self.defects.note("bad /initialpose", stamp, f"bad /initialpose: {error} (dropped)")
            return
        refused = self.loop.initial_pose(pose, cov)
        if refused is not None:
            self.defects.note("initialpose outside", stamp, f"/initialpose {refused} (dropped)")
            return
        self.get_logger().info(f"re-initialised around ({pose[0]:.2f}, {pose[1]:.2f})")

    def _on_global_localization(self, request: Empty.Request, response: Empty.Response) -> Empty.Response:
        if not self.loop.reset():
            self.get_logger().warning("global localization while unconfigured: nothing to reset")
            return response
        self.get_logger().info("global localization: position unknown")
        return response
