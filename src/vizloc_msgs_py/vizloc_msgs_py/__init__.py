"""vizloc's shared contract, in pure Python (numpy and PyYAML only).

The map model, the cone camera (paper eq. 5/6), image noise, and the image distance
(paper eq. 4) are importable without ROS. The ROS-facing parts live in submodules
that import message packages and rclpy: :mod:`vizloc_msgs_py.conversions`,
:mod:`vizloc_msgs_py.qos` and :mod:`vizloc_msgs_py.bagio`.
"""

from __future__ import annotations

from vizloc_msgs_py.camera import (
    UNSEEN,
    Camera,
    ideal_image,
    ideal_pixel,
    ideal_pixels,
    render_images,
    wrap_angle,
)
from vizloc_msgs_py.distance import (
    DEFAULT_PENALTY,
    BeaconLikelihood,
    distances_to_image,
    image_beacons,
    image_distance,
    image_log_likelihood,
    log_likelihoods_to_image,
)
from vizloc_msgs_py.errors import BagError, ImageError, MapError, ParameterError, VizlocError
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

__all__ = [
    "DEFAULT_PENALTY",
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
    "ParameterError",
    "Segment",
    "VizlocError",
    "apply_noise",
    "distances_to_image",
    "ideal_image",
    "ideal_pixel",
    "ideal_pixels",
    "image_beacons",
    "image_distance",
    "image_log_likelihood",
    "load_map",
    "log_likelihoods_to_image",
    "maps_dir",
    "render_images",
    "resolve_map_path",
    "wrap_angle",
]
