"""``calibrate_colours BAG --out FILE``: learn the detector's colour classes from a camera bag with
ground truth (``/camera/image_raw``, ``/camera/camera_info``, ``/ground_truth``, and the camera's
mount from ``/tf_static`` where the bag has it), as :mod:`vizloc_vision.calibration` describes,
and write them as a colour file for ``detect_bag --colours FILE``. The map is the bag's (or
``--map``); ``--every N`` takes every N-th image, ``--max-images`` at most that many.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from vizloc_msgs_py.errors import BagError, VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_vision.calibration import calibrate
from vizloc_vision.camera_info import Intrinsics, intrinsics_of
from vizloc_vision.colours import ColourModel, save_colours
from vizloc_vision.images import to_rgb
from vizloc_vision.params import Mount
from vizloc_vision.ros.camera_bag import bag_mount, camera_infos, messages_with_frames
from vizloc_vision.ros.score_bag import ground_truth

__all__ = ["calibrate_bag", "main"]


def calibrate_bag(
    path: str | Path,
    *,
    map_ref: str | None = None,
    every: int = 1,
    max_images: int = 200,
    mount: Mount | None = None,
) -> tuple[ColourModel, int]:
    """The colour classes learnt from the bag at ``path`` and the number of images used."""
    field = load_map(map_ref or contract_of(path).map_ref)
    truth = ground_truth(path)
    if truth.newest() is None:
        raise BagError(f"{path}: no /ground_truth: calibration needs the true poses")
    infos = camera_infos(path)
    chosen: dict[str, Mount] = {}

    def frames() -> Iterator[tuple[np.ndarray, Intrinsics, np.ndarray]]:
        taken = 0
        for index, (_, frame) in enumerate(
            (m, f) for m, f in messages_with_frames(path, infos) if f is not None
        ):
            if index % every or frame is None or frame.info is None or taken >= max_images:
                continue
            if "mount" not in chosen:
                chosen["mount"] = mount or bag_mount(path, str(frame.image.header.frame_id)) or Mount()
            image, info = frame.image, frame.info
            pose = truth.at(messages.stamp_to_ns(image.header.stamp))
            try:
                rgb = to_rgb(
                    str(image.encoding), int(image.height), int(image.width), int(image.step), image.data
                )
                intrinsics = intrinsics_of(info)
            except VizlocError:
                continue
            if pose is None or (intrinsics.width, intrinsics.height) != (rgb.shape[1], rgb.shape[0]):
                continue
            taken += 1
            yield rgb, intrinsics, pose

    # the mount is known once the first image is read: calibrate() takes it per call, so read one first
    iterator = frames()
    first = next(iterator, None)
    if first is None:
        raise BagError(f"{path}: no usable /camera/image_raw with camera_info and ground truth")

    def all_frames() -> Iterator[tuple[np.ndarray, Intrinsics, np.ndarray]]:
        yield first
        yield from iterator

    model, samples = calibrate(all_frames(), field, chosen["mount"])
    return model, samples.images


def main(argv: list[str] | None = None) -> int:
    """The ``calibrate_colours`` command line; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="calibrate_colours",
        description="Learn the beacon detector's colour classes from a camera bag with ground truth "
        "and write a colour file (YAML) for detect_bag --colours.",
    )
    parser.add_argument("bag", help="bag with /camera/image_raw, /camera/camera_info and /ground_truth")
    parser.add_argument("--out", required=True, help="colour file to write (YAML)")
    parser.add_argument("--map", help="map name or YAML path (default: the one recorded in the bag)")
    parser.add_argument("--every", type=int, default=1, help="take every N-th image (default 1)")
    parser.add_argument("--max-images", type=int, default=200, help="at most this many images (default 200)")
    args = parser.parse_args(argv)
    if args.every < 1 or args.max_images < 1:
        print("error: --every and --max-images must be at least 1", file=sys.stderr)
        return 1
    try:
        model, used = calibrate_bag(args.bag, map_ref=args.map, every=args.every, max_images=args.max_images)
        save_colours(
            model,
            args.out,
            f"vizloc colour classes, learnt by calibrate_colours from {args.bag} ({used} images)",
        )
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    counts = ", ".join(f"{c.name} {c.samples}" for c in model.classes)
    print(f"calibrate_colours: {used} images; pixels per class: {counts} -> {args.out}")
    return 0
