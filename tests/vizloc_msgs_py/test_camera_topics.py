"""The camera topics have one definition (topics.py), which the MuJoCo bags, the detector's bag reader
and its outputs use, and a type each."""

from __future__ import annotations

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_sim.tools import mujoco_bags
from vizloc_vision.ros import camera_bag, outputs


def test_the_camera_topics_are_those_of_topics_py():
    assert (topics.CAMERA_IMAGE_RAW, topics.CAMERA_INFO) == ("/camera/image_raw", "/camera/camera_info")
    assert topics.CAMERA_DETECTIONS == "/camera/detections_image"
    for module in (mujoco_bags, camera_bag):
        assert (module.CAMERA_IMAGE_RAW, module.CAMERA_INFO) == (topics.CAMERA_IMAGE_RAW, topics.CAMERA_INFO)
    assert outputs.DETECTIONS_IMAGE == topics.CAMERA_DETECTIONS
    assert topics.TOPIC_TYPES[topics.CAMERA_INFO] == "sensor_msgs/msg/CameraInfo"
    assert topics.TOPIC_TYPES[topics.CAMERA_IMAGE_RAW] == topics.TOPIC_TYPES[topics.CAMERA_DETECTIONS]
    assert {"rgb_to_image_raw", "camera_info_msg"} <= set(messages.__all__)
