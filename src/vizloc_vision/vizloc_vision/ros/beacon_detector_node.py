"""``beacon_detector``: camera images -> the 80-pixel colour-id row both localizers read, live.

Thin over the ROS-free :class:`~vizloc_vision.driver.DetectorDriver` (the loop ``detect_bag`` runs):
each ``/camera/image_raw`` is paired with the latest ``/camera/camera_info`` (as image_transport's camera
subscriber pairs them; the latest image that comes before any camera_info, as the first of a stream
may, waits for the first one instead of being skipped), guarded, detected, and ``/camera/image`` (the row, ``mono8`` 1 x 80) and
``/camera/detections_image`` (``rgb8``, for people; drawn only while it has a subscriber) go out
stamped as the input image. The camera's mounting
comes from ``/tf_static`` (the chain from the image's frame to ``base_link``) where a robot publishes it,
else from the ``mount.*`` parameters, whose defaults are the MuJoCo world's (20 cm, level).

A managed node as the localizers are (:class:`~vizloc_msgs_py.ros.managed_node.ManagedNode`): configure
builds the detector, activate starts publishing, deactivate stops it (images are dropped), cleanup frees
it, shutdown exits; ``autostart`` (default true) brings it up alone. Parameters apply at runtime: an
accepted set rebuilds the detector at the next image (the illumination gains start again). Bad input is
summarised, one line per kind of defect (the driver's kinds); the node keeps running. Images and camera
info are taken best-effort (a camera's sensor-data QoS, which a reliable publisher also serves).
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.lifecycle import LifecycleState, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data

from vizloc_msgs_py import topics
from vizloc_msgs_py.driver import Defects
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.params import updated
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.managed_node import LifecycleParams, ManagedNode
from vizloc_msgs_py.ros.node import LATCHED_QOS, SENSOR_PUB_QOS, declare_params, message_class, run_node
from vizloc_vision.colours import load_colours
from vizloc_vision.detector import Detector
from vizloc_vision.driver import DetectorDriver
from vizloc_vision.params import DetectorParams
from vizloc_vision.ros.camera_bag import CAMERA_IMAGE_RAW, CAMERA_INFO, mount_from_tf_static
from vizloc_vision.ros.outputs import DETECTIONS_IMAGE, output_messages

__all__ = ["BeaconDetectorNode", "main"]

_IMAGE = "sensor_msgs/msg/Image"
_INFO = "sensor_msgs/msg/CameraInfo"
_TF = "tf2_msgs/msg/TFMessage"
#: Seconds between two summary lines of one kind of defect while such messages keep coming.
_THROTTLE_S = 10.0


class BeaconDetectorNode(ManagedNode):
    """The live beacon detector (see the module docstring)."""

    def __init__(self, node_name: str = "beacon_detector", **node_options: Any) -> None:
        super().__init__(node_name, **node_options)
        self.map_name = str(
            self.declare_parameter("map", "robocup", _text("Map: a shipped map name or a YAML path.")).value
        )
        self.colours = str(
            self.declare_parameter(
                "colours", "", _text("Colour file from calibrate_colours ('' : the map's palette).")
            ).value
        )
        self.params: DetectorParams = declare_params(self, DetectorParams)
        self.defects = Defects(self.get_logger().warning, throttle_s=_THROTTLE_S)
        self.driver: DetectorDriver | None = None
        self.active = False
        self._rebuild = False
        self._info: Any = None
        self._held: Any = None  # an image that came before any camera_info, waiting for one
        self._tf_static: list[Any] = []
        self._mount_frame: str | None = None
        self._row_pub = self.create_lifecycle_publisher(
            message_class(_IMAGE), topics.CAMERA_IMAGE, SENSOR_PUB_QOS
        )
        self._drawn_pub = self.create_lifecycle_publisher(
            message_class(_IMAGE), DETECTIONS_IMAGE, SENSOR_PUB_QOS
        )
        self._subscribe(CAMERA_INFO, _INFO, self._on_info, qos_profile_sensor_data)
        self._subscribe(CAMERA_IMAGE_RAW, _IMAGE, self._on_image, qos_profile_sensor_data)
        try:
            self._subscribe(topics.TF_STATIC, _TF, self._on_tf_static, LATCHED_QOS)
        except VizlocError:  # no tf2_msgs for rclpy here: the mount from the parameters
            self.get_logger().warning(
                "tf2_msgs is not installed: the camera mount from the mount.* parameters"
            )
        self.create_timer(0.1, self.exit_if_requested)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.start()

    def _subscribe(self, topic: str, msgtype: str, callback: Any, qos: Any) -> None:
        def on_bytes(data: bytes) -> None:
            try:
                msg = messages.deserialize(data, msgtype)
            except VizlocError as error:
                self.defects.note(f"undecodable {topic}", 0, f"{topic}: {error} (dropped)")
                return
            callback(msg)

        self.create_subscription(message_class(msgtype), topic, on_bytes, qos, raw=True)

    # -- lifecycle ----------------------------------------------------------------------------
    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Build the detector from the parameters."""
        return self.transition("configure", self._build)

    def _build(self) -> None:
        field = load_map(self.map_name)
        model = load_colours(self.colours, field) if self.colours else None
        self.driver = DetectorDriver(Detector(field, self.params, model), self.defects)
        self._mount_frame = None  # the /tf_static mount is looked up again for the new detector
        self.get_logger().info(f"beacon_detector: map {field.name}, colours {self.colours or 'the palette'}")

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Detect and publish."""
        self.active = True
        return super().on_activate(state)

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        """Stop detecting and publishing."""
        self.active = False
        return super().on_deactivate(state)

    def free(self) -> None:
        self.active = False
        self.driver = None

    # -- parameters at runtime ----------------------------------------------------------------
    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in parameters if p.name != "use_sim_time"}
        try:
            params = updated(self.params, changes)
            map_name = str(changes.get("map", self.map_name))
            if map_name != self.map_name:
                load_map(map_name)
        except VizlocError as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.params, self.map_name = params, map_name
        self.colours = str(changes.get("colours", self.colours))
        self._rebuild = True
        return SetParametersResult(successful=True)

    # -- callbacks ------------------------------------------------------------------------------
    def _on_info(self, msg: Any) -> None:
        self._info = msg
        held, self._held = self._held, None
        if held is not None:  # the image that came before the first one (a start-up race): detected now
            self._on_image(held)

    def _on_tf_static(self, msg: Any) -> None:
        self._tf_static.append(msg)
        self._mount_frame = None  # a new transform: look the mount up again

    def _on_image(self, msg: Any) -> None:
        if not self.active or self.driver is None:
            return
        if self._info is None:  # image and camera_info race at start-up: the latest image waits for it
            msg, self._held = self._held, msg
            if msg is None:
                return  # an older one, if any, goes on to be reported skipped
        if self._rebuild:
            self._rebuild = False
            if self.transition("parameters", self._build) != TransitionCallbackReturn.SUCCESS:
                return
        driver = self.driver
        assert driver is not None
        frame = str(msg.header.frame_id)
        if self._tf_static and self._mount_frame != frame:
            self._mount_frame = frame
            try:
                mount = mount_from_tf_static(self._tf_static, frame)
            except VizlocError as error:
                self.defects.note("mount", 0, f"/tf_static camera mount not used: {error}")
                mount = None
            if mount is not None:
                driver.set_mount(mount)
                self.get_logger().info(f"camera mount from /tf_static: {mount}")
        # the detections image only for someone who looks at it (as image_pipeline's lazy nodes)
        driver.draw = self._drawn_pub.get_subscription_count() > 0
        outputs = driver.step(msg, self._info)
        if outputs is None:
            return
        for topic, out in output_messages(outputs):
            (self._row_pub if topic == topics.CAMERA_IMAGE else self._drawn_pub).publish(
                messages.serialize(out)
            )


def _text(description: str) -> ParameterDescriptor:
    return ParameterDescriptor(description=description)


def main(args: list[str] | None = None) -> int:
    """Run ``beacon_detector`` until Ctrl-C."""
    return run_node(
        BeaconDetectorNode,
        "beacon_detector: beacons in /camera/image_raw (with /camera/camera_info) -> the 80-pixel row on "
        "/camera/image and /camera/detections_image.",
        [(DetectorParams, ""), (LifecycleParams, "")],
        args,
    )


if __name__ == "__main__":
    raise SystemExit(main())
