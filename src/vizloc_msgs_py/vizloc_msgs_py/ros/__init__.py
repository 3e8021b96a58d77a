"""Where ROS begins: messages and bags through ``rosbags`` (no rclpy), and the nodes (rclpy).

- :mod:`~vizloc_msgs_py.ros.messages`: numpy <-> ROS messages and their CDR bytes;
- :mod:`~vizloc_msgs_py.ros.bagio`: rosbag2 MCAP bags, written and read, and their recovery;
- :mod:`~vizloc_msgs_py.ros.bag_contract`: what a bag's metadata says (map, camera, kidnaps);
- :mod:`~vizloc_msgs_py.ros.outputs`: a localizer's messages per image, for node and bag alike;
- :mod:`~vizloc_msgs_py.ros.localize_bag`: the offline ``localize_bag`` command;
- :mod:`~vizloc_msgs_py.ros.node` and :mod:`~vizloc_msgs_py.ros.localizer_node` (rclpy): QoS,
  parameters, ``main()``, and the localizer node both methods share.

Only the modules whose name ends in ``node`` import rclpy.
"""

from __future__ import annotations

__all__: list[str] = []
