"""vizloc's shared contract, in pure Python (numpy and PyYAML only).

The map model, the cone camera (paper eq. 5/6), image noise, the sensor models (paper
eq. 4 and the per-beacon likelihood, :mod:`vizloc_msgs_py.sensor`), pose algebra and the
ROS-free localizer driver import without ROS. :mod:`vizloc_msgs_py.ros` speaks ROS: the
messages and bags through ``rosbags`` (no rclpy), and the nodes (``*node`` modules, rclpy).
"""

from __future__ import annotations

from vizloc_msgs_py.camera import (
    UNSEEN,
    Camera,
    ideal_image,
    ideal_pixel,
    ideal_pixels,
    render_images,
)
from vizloc_msgs_py.errors import BagError, ImageError, MapError, MessageError, ParameterError, VizlocError
from vizloc_msgs_py.geometry import PoseEstimate, compose, relative_motion, wrap_angle
from vizloc_msgs_py.map_model import (
    Arc,
    Beacon,
    Colour,
    FieldMap,
    Segment,
    load_map,
    maps_dir,
    resolve_map_path,
)
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.sensor import BeaconLikelihood, SensorModel, image_distance, image_log_likelihood

__all__ = [
    "UNSEEN",
    "Arc",
    "BagError",
    "Beacon",
    "BeaconLikelihood",
    "Camera",
    "Colour",
    "FieldMap",
    "ImageError",
    "ImageNoise",
    "MapError",
    "MessageError",
    "ParameterError",
    "PoseEstimate",
    "Segment",
    "SensorModel",
    "VizlocError",
    "apply_noise",
    "compose",
    "ideal_image",
    "ideal_pixel",
    "ideal_pixels",
    "image_distance",
    "image_log_likelihood",
    "load_map",
    "maps_dir",
    "relative_motion",
    "render_images",
    "resolve_map_path",
    "wrap_angle",
]
