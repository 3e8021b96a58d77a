"""Default topic, service and frame names of the vizloc interface (all remappable)."""

from __future__ import annotations

__all__ = [
    "BAYES_BELIEF",
    "BAYES_GLOBAL_LOCALIZATION",
    "BAYES_METRICS",
    "BAYES_PARTICLES",
    "BAYES_POSE",
    "CAMERA_DETECTIONS",
    "CAMERA_IMAGE",
    "CAMERA_IMAGE_COLOR",
    "CAMERA_IMAGE_RAW",
    "CAMERA_INFO",
    "CLOCK",
    "FIELD_MARKERS",
    "FRAME_BASE",
    "FRAME_CAMERA",
    "FRAME_MAP",
    "FRAME_ODOM",
    "GROUND_TRUTH",
    "INITIAL_POSE",
    "MCL_GLOBAL_LOCALIZATION",
    "MCL_METRICS",
    "MCL_PARTICLES",
    "MCL_POSE",
    "ODOM",
    "TF",
    "TF_STATIC",
    "TOPIC_TYPES",
]

ODOM = "/odom"
CAMERA_IMAGE = "/camera/image"
CAMERA_IMAGE_COLOR = "/camera/image_color"
#: A real (or rendered) camera's image (``rgb8``), its ``CameraInfo``, and the detector's drawing of it.
CAMERA_IMAGE_RAW = "/camera/image_raw"
CAMERA_INFO = "/camera/camera_info"
CAMERA_DETECTIONS = "/camera/detections_image"
GROUND_TRUTH = "/ground_truth"
FIELD_MARKERS = "/field_markers"
CLOCK = "/clock"
TF = "/tf"
TF_STATIC = "/tf_static"
INITIAL_POSE = "/initialpose"
BAYES_POSE = "/bayes/pose"
BAYES_PARTICLES = "/bayes/particles"
BAYES_BELIEF = "/bayes/belief"
BAYES_METRICS = "/bayes/metrics"
BAYES_GLOBAL_LOCALIZATION = "/bayes/global_localization"
MCL_POSE = "/mcl/pose"
MCL_PARTICLES = "/mcl/particles"
MCL_METRICS = "/mcl/metrics"
MCL_GLOBAL_LOCALIZATION = "/mcl/global_localization"

FRAME_MAP = "map"
FRAME_ODOM = "odom"
FRAME_BASE = "base_link"
FRAME_CAMERA = "camera"

#: The ROS type of each topic, as rosbag2 names it.
TOPIC_TYPES = {
    ODOM: "nav_msgs/msg/Odometry",
    CAMERA_IMAGE: "sensor_msgs/msg/Image",
    CAMERA_IMAGE_COLOR: "sensor_msgs/msg/Image",
    CAMERA_IMAGE_RAW: "sensor_msgs/msg/Image",
    CAMERA_INFO: "sensor_msgs/msg/CameraInfo",
    CAMERA_DETECTIONS: "sensor_msgs/msg/Image",
    GROUND_TRUTH: "nav_msgs/msg/Odometry",
    FIELD_MARKERS: "visualization_msgs/msg/MarkerArray",
    CLOCK: "rosgraph_msgs/msg/Clock",
    TF: "tf2_msgs/msg/TFMessage",
    TF_STATIC: "tf2_msgs/msg/TFMessage",
    INITIAL_POSE: "geometry_msgs/msg/PoseWithCovarianceStamped",
    BAYES_POSE: "geometry_msgs/msg/PoseWithCovarianceStamped",
    BAYES_PARTICLES: "geometry_msgs/msg/PoseArray",
    BAYES_BELIEF: "nav_msgs/msg/OccupancyGrid",
    BAYES_METRICS: "diagnostic_msgs/msg/DiagnosticStatus",
    MCL_POSE: "geometry_msgs/msg/PoseWithCovarianceStamped",
    MCL_PARTICLES: "geometry_msgs/msg/PoseArray",
    MCL_METRICS: "diagnostic_msgs/msg/DiagnosticStatus",
}
