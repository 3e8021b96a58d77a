"""Synthetic camera bags for the detector's tests, rendered by :mod:`tests.vizloc_vision.render`:
``/camera/image_raw`` (rgb8), ``/camera/camera_info``, ``/ground_truth``, ``/odom`` and the camera
mount on ``/tf_static``, as the MuJoCo world's bags have them."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagWriter

from .render import Scene, render

T0 = 1_000_000_000
PERIOD = 100_000_000
IMAGE_RAW = "/camera/image_raw"
CAMERA_INFO = "/camera/camera_info"


def write_camera_bag(
    path: Path,
    scene: Scene,
    poses: Sequence[tuple[float, float, float]],
    *,
    edit: Callable[[int, Any, Any], tuple[Any, Any]] | None = None,
    tf_static: bool = True,
    metadata: dict[str, str] | None = None,
) -> list[int]:
    """Write the renders of ``poses`` as a camera bag at ``path``; returns the image stamps.

    ``edit(index, image_msg, info_msg) -> (image_msg, info_msg or None)`` changes a step's messages
    (bad input); a None camera_info is not written.
    """
    cam, mount = scene.camera, scene.mount
    stamps = []
    with BagWriter(path) as writer:
        for topic, msgtype in (
            (IMAGE_RAW, "sensor_msgs/msg/Image"),
            (CAMERA_INFO, "sensor_msgs/msg/CameraInfo"),
            (topics.GROUND_TRUTH, "nav_msgs/msg/Odometry"),
            (topics.ODOM, "nav_msgs/msg/Odometry"),
        ):
            writer.add_topic(topic, msgtype)
        if tf_static:
            writer.add_topic(topics.TF_STATIC, "tf2_msgs/msg/TFMessage", latched=True)
            tf = messages.transforms_to_tf([(T0, "base_link", "camera", np.zeros(3))], z=mount.height)
            writer.write(topics.TF_STATIC, T0, tf)
        for index, pose in enumerate(poses):
            stamp = T0 + index * PERIOD
            stamps.append(stamp)
            image = messages.rgb_to_image_raw(render(scene, pose), stamp, "camera")
            d = np.asarray(cam.d) if cam.d else None
            info = messages.camera_info_msg(cam.K, cam.width, cam.height, stamp, "camera", d, cam.model)
            if edit is not None:
                image, info = edit(index, image, info)
            writer.write(topics.ODOM, stamp, messages.pose_to_odometry(np.asarray(pose), stamp))
            writer.write(
                topics.GROUND_TRUTH, stamp, messages.pose_to_odometry(np.asarray(pose), stamp, "map")
            )
            writer.write(IMAGE_RAW, stamp, image)
            if info is not None:
                writer.write(CAMERA_INFO, stamp, info)
        writer.set_metadata("map", scene.field.name)
        for key, value in (metadata or {}).items():
            writer.set_metadata(key, value)
    return stamps
