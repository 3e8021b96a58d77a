"""The beacon detector's parameters (frozen dataclasses, each field with its one-line doc).

The defaults are the MuJoCo world's camera mount (20 cm above the floor, level, at the robot's
origin) and the cone camera's row (80 pixels, scope ``L = 2.5 m``); the field of view of the row
is the camera's own (from its camera_info), never a parameter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from vizloc_msgs_py.params import check_ranges, param

__all__ = ["DetectorParams", "Mount"]


@dataclass(frozen=True)
class Mount:
    """Where the camera sits on the robot (REP 103 body frame: x forward, y left, z up)."""

    height: float = param(0.2, "Camera height above the floor, m (/tf_static overrides it).", 0.0, 10.0)
    pitch: float = param(
        0.0, "Camera pitch, radians, positive looking down (/tf_static overrides it).", -1.2, 1.2
    )
    forward: float = param(0.0, "Camera position ahead of the robot's origin, m.", -5.0, 5.0)
    left: float = param(0.0, "Camera position left of the robot's origin, m.", -5.0, 5.0)
    yaw: float = param(0.0, "Camera yaw from the robot's heading, radians, positive left.", -math.pi, math.pi)

    def __post_init__(self) -> None:
        check_ranges(self)


@dataclass(frozen=True)
class DetectorParams:
    """The detector: blobs of the map's colours -> beacons that fit the cylinder model -> the row."""

    #: The camera's mounting on the robot (nested: ``mount.height``, ``mount.pitch``, ...).
    mount: Mount = field(default_factory=Mount)
    L: float = param(
        2.5,
        "Row scope, m: beacons whose estimated range is L or more are left out of the row "
        "(the row's camera.L, so the localizers' cone model expects what the row holds).",
        0.05,
        100.0,
    )
    width: int = param(80, "Row width in pixels (the paper's 80).", 1, 4096)
    min_blob_height: int = param(4, "Fewest pixel rows a blob must span to be a beacon candidate.", 1, 10_000)
    min_blob_width: int = param(
        3,
        "Fewest pixel columns a blob must span to be a beacon candidate (a beacon at 4 m is 7 columns "
        "of a 320-pixel, 60-degree image).",
        1,
        10_000,
    )
    min_blob_area: int = param(8, "Fewest pixels a blob must hold to be a beacon candidate.", 1, 1_000_000)
    height_tolerance: float = param(
        0.3,
        "Relative tolerance of the model check: the height of an upright object standing on the floor at "
        "the blob's range must be the beacon's within this fraction.",
        0.01,
        2.0,
    )
    width_tolerance: float = param(
        0.6,
        "Relative tolerance of the width check: the blob may be at most (1 + this) times the beacon's "
        "diameter wide at its range (narrower is allowed: another beacon may hide part of it).",
        0.01,
        5.0,
    )
    min_width_fraction: float = param(
        0.25, "Narrowest blob, as a fraction of the beacon's diameter at its range.", 0.0, 1.0
    )
    gate: float = param(
        16.0,
        "Squared Mahalanobis distance beyond which a colour belongs to no class (no beacon).",
        0.1,
        1000.0,
    )
    adapt_rate: float = param(
        0.5,
        "Weight of each image's carpet estimate in the illumination gains (1: each image on its own; "
        "0: fixed gains, no adaptation).",
        0.0,
        1.0,
    )
    min_carpet_fraction: float = param(
        0.3,
        "Least fraction of the floor band that must look like carpet for an image to update the gains.",
        0.0,
        1.0,
    )
    min_intensity: float = param(
        0.06, "Darkest colour (mean of R, G, B over 255, after the gains) that is classified.", 0.0, 1.0
    )

    def __post_init__(self) -> None:
        check_ranges(self)
