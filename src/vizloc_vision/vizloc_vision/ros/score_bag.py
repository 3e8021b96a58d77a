"""``python -m vizloc_vision.ros.score_bag BAG [BAG ...]``: the detector on camera bags with ground
truth, scored (:mod:`vizloc_vision.evaluation`): median bearing error, recall of the beacons in
view, false beacons per 100 images; one line per bag and one for all.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2

from vizloc_msgs_py import topics
from vizloc_msgs_py.driver import Defects, OdometryBuffer
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import read_messages
from vizloc_vision.colours import load_colours
from vizloc_vision.detector import Detector
from vizloc_vision.driver import DetectorDriver
from vizloc_vision.evaluation import DetectionScore, score_detections
from vizloc_vision.ros.camera_bag import bag_mount, camera_infos, messages_with_frames

__all__ = ["ground_truth", "main", "score_bag"]


def ground_truth(path: str | Path) -> OdometryBuffer:
    """The bag's ``/ground_truth`` poses by stamp."""
    truth = OdometryBuffer(max_extrapolation=0.0)
    for m in read_messages(path, [topics.GROUND_TRUTH]):
        truth.add(messages.stamp_to_ns(m.msg.header.stamp), messages.odometry_to_pose(m.msg))
    return truth


def score_bag(path: str | Path, colours: str | None = None, defects: Defects | None = None) -> DetectionScore:
    """Run the detector over a bag's images and score them against its ground truth."""
    field = load_map(contract_of(path).map_ref)
    detector = Detector(field, colours=load_colours(colours, field) if colours else None)
    driver = DetectorDriver(detector, defects, draw=False)
    truth = ground_truth(path)
    total = DetectionScore()
    mount_read = False
    for _, frame in messages_with_frames(path, camera_infos(path)):
        if frame is None:
            continue
        if not mount_read:
            mount_read = True
            mount = bag_mount(path, str(frame.image.header.frame_id))
            if mount is not None:
                driver.set_mount(mount)
        outputs = driver.step(frame.image, frame.info)
        pose = truth.at(messages.stamp_to_ns(frame.image.header.stamp))
        if outputs is None or pose is None or driver.intrinsics is None:
            continue
        total.add(score_detections(outputs.result.detections, field, pose, driver.intrinsics, detector.mount))
    return total


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m vizloc_vision.ros.score_bag", description=__doc__)
    parser.add_argument("bags", nargs="+", help="camera bags with /ground_truth")
    parser.add_argument("--colours", help="colour file (default: the map's palette)")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    total = DetectionScore()
    try:
        for bag in args.bags:
            score = score_bag(bag, args.colours)
            print(f"{bag}: {score.line()}")
            total.add(score)
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    if len(args.bags) > 1:
        print(f"all: {total.line()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
