"""vizloc_vision: the camera front end, beacons in camera images -> the paper's 80-pixel row.

ROS-free core (numpy and OpenCV):

- :mod:`~vizloc_vision.images`: ``sensor_msgs/Image`` bytes (rgb8, bgr8, yuv422 / yuyv) -> RGB;
- :mod:`~vizloc_vision.camera_info`: intrinsics from ``CameraInfo``, the camera mount from a transform;
- :mod:`~vizloc_vision.colours`, :mod:`~vizloc_vision.classify`, :mod:`~vizloc_vision.illumination`:
  colour classes from the map's palette or a colour file, per-pixel classes, the carpet gains;
- :mod:`~vizloc_vision.beacon_model`: the cylinder model check, bearing and range of a blob;
- :mod:`~vizloc_vision.detector`: :class:`~vizloc_vision.detector.Detector`, image -> row;
- :mod:`~vizloc_vision.driver`: the loop around it (camera_info pairing, bad input), for the node
  and ``detect_bag`` alike;
- :mod:`~vizloc_vision.calibration`: colour classes learnt from images with ground truth;
- :mod:`~vizloc_vision.draw`: the detections image.

:mod:`vizloc_vision.ros` holds the bag tools ``detect_bag`` and ``calibrate_colours``.
The submodules are imported by name; importing the package imports none of them.
"""

__all__: list[str] = []
