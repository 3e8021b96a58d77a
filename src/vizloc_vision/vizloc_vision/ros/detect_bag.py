"""``detect_bag IN --out OUT``: the beacon detector over a camera bag, offline (no rclpy).

Reads ``/camera/image_raw`` with ``/camera/camera_info`` (the camera_info of each image's stamp,
else the latest before it) and the camera's mount from ``/tf_static`` where the bag has it (else the
``mount.*`` parameters, whose defaults are the MuJoCo world's), runs the same loop as the
``beacon_detector`` node (:class:`vizloc_vision.driver.DetectorDriver`), and writes OUT: every
message of IN as it is, plus, stamped as each image, ``/camera/image`` (the 80-pixel row) and
``/camera/detections_image``. OUT's metadata is IN's with the row's camera, ``camera.alpha`` (the
camera's field of view), ``camera.L`` (the detector's scope: no beacon at or beyond it is in a row)
and ``camera.width``, so ``localize_bag OUT`` reads the rows with the cone model they obey, and
``detector.*`` (its parameters, colour file, median time). Unusable messages are skipped and
summarised, one line per kind of defect (:mod:`vizloc_vision.driver`). A bag that already has
``/camera/image`` is refused (its rows would be mixed with the detector's).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.driver import Defects
from vizloc_msgs_py.errors import BagError, VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.params import params_from_dict, parse_assignments, read_params_file
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import BagWriter
from vizloc_vision.colours import load_colours
from vizloc_vision.detector import Detector
from vizloc_vision.driver import DetectorDriver
from vizloc_vision.params import DetectorParams
from vizloc_vision.ros.camera_bag import (
    CAMERA_IMAGE_RAW,
    bag_mount,
    camera_infos,
    connections,
    messages_with_frames,
)
from vizloc_vision.ros.outputs import DETECTIONS_IMAGE, output_messages

__all__ = ["DetectBagResult", "detect_bag", "main"]


@dataclasses.dataclass
class DetectBagResult:
    """What a run wrote: images in, rows out, the detector's per-image times (ms), the defects."""

    images: int
    rows: int
    compute_ms: list[float]
    defects: Defects


def detect_bag(
    source: str | Path,
    out: str | Path,
    params: DetectorParams | None = None,
    *,
    map_ref: str | None = None,
    colours: str | Path | None = None,
    overwrite: bool = False,
    use_tf_static: bool = True,
    defects: Defects | None = None,
) -> DetectBagResult:
    """Run the detector over the bag ``source`` into the new bag ``out`` (see the module docstring)."""
    params = DetectorParams() if params is None else params
    defects = Defects() if defects is None else defects
    contract = contract_of(source)
    field = load_map(map_ref or contract.map_ref)
    model = load_colours(colours, field) if colours else None
    available = {c.topic: c for c in connections(source)}
    if CAMERA_IMAGE_RAW not in available:
        raise BagError(
            f"{source}: has no {CAMERA_IMAGE_RAW} topic (topics: {', '.join(sorted(available)) or 'none'})"
        )
    for produced in (topics.CAMERA_IMAGE, DETECTIONS_IMAGE):
        if produced in available:
            raise BagError(f"{source}: already has {produced}: the detector's output would be mixed with it")
    detector = Detector(field, params, model)
    driver = DetectorDriver(detector, defects)
    infos = camera_infos(source)
    mount_known = False
    images = rows = 0
    times: list[float] = []
    with BagWriter(out, overwrite=overwrite) as writer:
        for c in available.values():
            writer.add_topic(c.topic, c.msgtype, latched=c.latched, msgdef=c.msgdef)
        writer.add_topic(topics.CAMERA_IMAGE, "sensor_msgs/msg/Image")
        writer.add_topic(DETECTIONS_IMAGE, "sensor_msgs/msg/Image")
        for message, frame in messages_with_frames(source, infos):
            writer.write(message.topic, message.stamp_ns, message.data)
            if frame is None:
                continue
            images += 1
            if use_tf_static and not mount_known:
                mount_known = True
                try:
                    mount = bag_mount(source, str(frame.image.header.frame_id))
                except VizlocError as error:
                    defects.note("mount", message.stamp_ns, f"/tf_static camera mount not used: {error}")
                    mount = None
                if mount is not None:
                    driver.set_mount(mount)
            outputs = driver.step(frame.image, frame.info)
            if outputs is None:
                continue
            rows += 1
            times.append(outputs.compute_ms)
            for topic, msg in output_messages(outputs):
                writer.write(topic, message.stamp_ns, msg)
        for key, value in contract.metadata.items():
            writer.set_metadata(key, value)
        camera = driver.row_camera
        if camera is not None:
            writer.set_metadata("camera.alpha", repr(float(camera.alpha)))
            writer.set_metadata("camera.L", repr(float(camera.L)))
            writer.set_metadata("camera.width", str(int(camera.width)))
        writer.set_metadata("detector.input", str(source))
        writer.set_metadata("detector.params", json.dumps(dataclasses.asdict(detector.params), default=str))
        writer.set_metadata("detector.mount", json.dumps(dataclasses.asdict(detector.mount)))
        writer.set_metadata("detector.colours", str(colours) if colours else "palette")
        if times:
            writer.set_metadata("detector.median_compute_ms", f"{float(np.median(times)):.4f}")
    return DetectBagResult(images, rows, times, defects)


def main(argv: list[str] | None = None) -> int:
    """The ``detect_bag`` command line; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="detect_bag",
        description="Detect the beacons in a camera bag's /camera/image_raw and write a copy of it with "
        "/camera/image (the 80-pixel row the localizers read) and /camera/detections_image.",
    )
    parser.add_argument("input", help="input bag directory (needs /camera/image_raw and /camera/camera_info)")
    parser.add_argument(
        "--out", required=True, help="output bag directory (must not exist unless --overwrite)"
    )
    parser.add_argument("--overwrite", action="store_true", help="replace an existing output bag")
    parser.add_argument("--map", help="map name or YAML path (default: the one recorded in the input bag)")
    parser.add_argument("--colours", help="colour file from calibrate_colours (default: the map's palette)")
    parser.add_argument("--params-file", help="ROS parameter file with a beacon_detector section")
    parser.add_argument(
        "-p", "--param", action="append", default=[], metavar="NAME=VALUE", help="set a detector parameter"
    )
    parser.add_argument(
        "--no-tf-static", action="store_true", help="ignore /tf_static: the camera mount from the parameters"
    )
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    warn = lambda text: print(f"warning: {args.input}: {text}", file=sys.stderr)  # noqa: E731
    try:
        values: dict[str, Any] = (
            read_params_file(args.params_file, "beacon_detector") if args.params_file else {}
        )
        values.update(parse_assignments(args.param))
        params = params_from_dict(DetectorParams, values)
        result = detect_bag(
            args.input,
            args.out,
            params,
            map_ref=args.map,
            colours=args.colours,
            overwrite=args.overwrite,
            use_tf_static=not args.no_tf_static,
        )
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    for line in result.defects.summary():
        warn(line)
    if not result.rows:
        print(f"error: {args.input}: no usable {CAMERA_IMAGE_RAW} ({result.images} images)", file=sys.stderr)
        return 1
    times = np.asarray(result.compute_ms)
    print(
        f"detect_bag: {result.rows} rows of {result.images} images, detector median {np.median(times):.2f} ms, "
        f"p90 {np.percentile(times, 90):.2f} ms -> {args.out}"
    )
    return 0
