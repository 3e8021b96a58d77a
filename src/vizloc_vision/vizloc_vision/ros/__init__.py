"""Where ROS begins for the camera front end: the offline tools over bags (``rosbags``, no rclpy).

- :mod:`~vizloc_vision.ros.detect_bag`: ``detect_bag IN --out OUT``, the row and the detections image;
- :mod:`~vizloc_vision.ros.calibrate_colours`: ``calibrate_colours BAG --out FILE``.
"""

from __future__ import annotations

__all__: list[str] = []
