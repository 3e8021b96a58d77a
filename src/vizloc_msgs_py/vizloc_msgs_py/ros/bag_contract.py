"""What a vizloc bag's metadata says about how it was made (rosbag2 ``custom_data``).

``make_bag`` (and the experiment runner's bags) record, as strings: ``map`` (a shipped map's
bare name or a path), ``camera.alpha`` / ``camera.L`` / ``camera.width``, ``scenario``,
``seed``, ``steps``, ``params`` (JSON of the simulator parameters), ``frames`` (``make_bag``:
JSON of the TF frame names and the camera's height above ``base_link``), ``kidnapped_steps``
(comma-separated step indices, 0-based, of the images right after the robot was carried
away) and ``generator``. ``localize_bag`` records ``method``, ``input``, ``params`` (JSON of
the core's parameters), ``startup_s`` and ``median_compute_ms``. This module reads them back
in one place for every tool.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import BagError, ParameterError
from vizloc_msgs_py.ros.bagio import bag_metadata

__all__ = ["BagContract", "camera_of", "contract_of", "kidnaps_of"]


def camera_of(metadata: dict[str, str]) -> Camera:
    """The camera recorded in a bag's metadata (``camera.*`` keys; missing ones keep the defaults)."""
    values: dict[str, Any] = {}
    try:
        for key, kind in (("alpha", float), ("L", float), ("width", int)):
            if f"camera.{key}" in metadata:
                values[key] = kind(metadata[f"camera.{key}"])
        return Camera(**values)
    except (ValueError, ParameterError) as error:
        raise BagError(f"metadata: camera: {error}") from None


def kidnaps_of(metadata: dict[str, str]) -> tuple[int, ...]:
    """The 0-based indices of the images taken right after a kidnap (empty when there was none)."""
    text = metadata.get("kidnapped_steps", "")
    try:
        return tuple(sorted(int(v) for v in text.split(",") if v.strip()))
    except ValueError:
        raise BagError(
            f"metadata: kidnapped_steps: expected comma-separated integers, got {text!r}"
        ) from None


@dataclass(frozen=True)
class BagContract:
    """A bag's metadata, read: the map reference, camera, kidnaps, and the raw strings."""

    map_ref: str
    camera: Camera
    kidnaps: tuple[int, ...]
    metadata: dict[str, str]

    @property
    def seed(self) -> int | None:
        """The seed it was made from, if recorded."""
        text = self.metadata.get("seed")
        return int(text) if text is not None and text.lstrip("-").isdigit() else None


def contract_of(path: str | Path, default_map: str = "robocup") -> BagContract:
    """Read the metadata of the bag at ``path``; BagError on an unreadable bag or metadata."""
    metadata = bag_metadata(path)
    try:
        return BagContract(
            metadata.get("map", default_map), camera_of(metadata), kidnaps_of(metadata), metadata
        )
    except BagError as error:
        raise BagError(f"{path}: {error}") from None
