"""The ideal rows of a camera bag's true poses: the bag the detector's rows are read beside.

:func:`ideal_bag` copies a ``detect_bag`` output with every ``/camera/image`` replaced by the cone
camera's ideal image (:func:`vizloc_msgs_py.camera.ideal_image`) at the ``/ground_truth`` pose of its
stamp, in the row camera the detector recorded (``camera.*``), and without
``/camera/detections_image``; the same ``/odom``. Localizers on both bags then differ only by the
detector's share of the error.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.camera import ideal_image
from vizloc_msgs_py.errors import BagError
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import BagWriter, read_raw
from vizloc_vision.ros.camera_bag import connections
from vizloc_vision.ros.outputs import DETECTIONS_IMAGE

__all__ = ["ideal_bag"]


def ideal_bag(rows: str | Path, out: str | Path) -> int:
    """Write ``out``: the bag ``rows`` (a ``detect_bag`` output) with every ``/camera/image`` replaced by
    the ideal image at the ``/ground_truth`` pose of its stamp, in the row camera of ``rows``'s
    metadata, and without ``/camera/detections_image``; returns the images written."""
    contract = contract_of(rows)
    field, camera = load_map(contract.map_ref), contract.camera
    truth: dict[int, tuple[float, float, float]] = {}
    for message in read_raw(rows, [topics.GROUND_TRUTH]):
        msg = messages.deserialize(message.data, message.msgtype)
        x, y, theta = messages.odometry_to_pose(msg)
        truth[messages.stamp_to_ns(msg.header.stamp)] = (float(x), float(y), float(theta))
    if not truth:
        raise BagError(f"{rows}: has no {topics.GROUND_TRUTH}: no true poses for the ideal rows")
    stamps = np.array(sorted(truth), dtype=np.int64)
    written = 0
    with BagWriter(out, overwrite=True) as writer:
        for c in connections(rows):
            if c.topic != DETECTIONS_IMAGE:
                writer.add_topic(c.topic, c.msgtype, latched=c.latched, msgdef=c.msgdef)
        for message in read_raw(rows):
            if message.topic == DETECTIONS_IMAGE:
                continue
            if message.topic != topics.CAMERA_IMAGE:
                writer.write(message.topic, message.stamp_ns, message.data)
                continue
            msg = messages.deserialize(message.data, message.msgtype)
            stamp = messages.stamp_to_ns(msg.header.stamp)
            nearest = int(stamps[np.argmin(np.abs(stamps - stamp))])
            if abs(nearest - stamp) > 1_000_000:  # 1 ms: a true pose of another moment is no ideal row
                raise BagError(f"{rows}: no {topics.GROUND_TRUTH} at the image stamped {stamp} ns")
            image = ideal_image(field, truth[nearest], camera)
            ideal = messages.image_to_msg(image, stamp, str(msg.header.frame_id))
            writer.write(message.topic, message.stamp_ns, messages.serialize(ideal))
            written += 1
        for key, value in contract.metadata.items():
            writer.set_metadata(key, value)
        writer.set_metadata("ideal_rows_of", str(rows))
    return written
