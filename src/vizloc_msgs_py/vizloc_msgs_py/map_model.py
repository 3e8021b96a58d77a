"""The field map: extent, white lines and coloured beacons, and its YAML loader.

A map file (``config/maps/*.yaml``) looks like::

    name: robocup
    size: [2.90, 2.40]          # extent in metres: x in [0, 2.90], y in [0, 2.40]
    colours:                    # palette: name -> colour id (1-255, the pixel value) and RGB
      pink: {id: 1, rgb: [255, 105, 180]}
    lines:                      # white lines, for display only
      - {type: segment, from: [0.0, 0.0], to: [2.90, 0.0]}
      - {type: circle, centre: [1.45, 1.20], radius: 0.18}
      - {type: arc, centre: [0.0, 1.2], radius: 0.3, start_deg: -90, end_deg: 90}
    beacons:
      - {id: 1, position: [0.0, 0.0], colour: pink}
      - {id: 2, position: [2.90, 0.0], colour: pink, radius: 0.04, height: 0.25}
    beacon_radius: 0.05         # optional: every beacon's radius (default 0.05 m) ...
    beacon_height: 0.30         # ... and height (default 0.30 m), unless the beacon says otherwise

A physical beacon is a vertical cylinder of that radius and height standing on the floor at
its position, in its colour's RGB (the MuJoCo world builds it so; the cone camera model
needs only the position). Units are SI; the only keys in degrees end in ``_deg``.  Every refusal raises
:class:`~vizloc_msgs_py.errors.MapError` with a one-line message
``<file>: <key>: <problem>``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vizloc_msgs_py.errors import MapError
from vizloc_msgs_py.paths import resolve_named_yaml, shipped_dir

__all__ = [
    "BEACON_HEIGHT",
    "BEACON_RADIUS",
    "Arc",
    "Beacon",
    "Colour",
    "FieldMap",
    "Segment",
    "load_map",
    "map_from_dict",
    "maps_dir",
    "resolve_map_path",
]

#: Radius of a physical beacon (a vertical cylinder), metres, unless the map says otherwise.
BEACON_RADIUS = 0.05
#: Height of a physical beacon above the floor, metres, unless the map says otherwise.
BEACON_HEIGHT = 0.30


@dataclass(frozen=True)
class Colour:
    """A beacon colour: its name, the pixel value it takes in images, and RGB for display."""

    name: str
    id: int
    rgb: tuple[int, int, int]


@dataclass(frozen=True)
class Beacon:
    """A coloured beacon at a fixed position on the field (metres, map frame).

    Physically a vertical cylinder of ``radius`` and ``height`` (metres) standing on the floor.
    """

    id: int
    x: float
    y: float
    colour: Colour
    radius: float = BEACON_RADIUS
    height: float = BEACON_HEIGHT


@dataclass(frozen=True)
class Segment:
    """A straight white line from ``start`` to ``end`` (metres)."""

    start: tuple[float, float]
    end: tuple[float, float]


@dataclass(frozen=True)
class Arc:
    """A white arc of a circle, angles in radians counter-clockwise from +x.

    A full circle has ``start = 0`` and ``end = 2 pi``.
    """

    centre: tuple[float, float]
    radius: float
    start: float
    end: float


@dataclass(frozen=True)
class FieldMap:
    """A field: extent ``[0, width] x [0, height]``, white lines and beacons."""

    name: str
    width: float
    height: float
    colours: tuple[Colour, ...]
    lines: tuple[Segment | Arc, ...]
    beacons: tuple[Beacon, ...]

    @property
    def beacon_xy(self) -> np.ndarray:
        """Beacon positions, ``(B, 2) float64``."""
        return np.array([(b.x, b.y) for b in self.beacons], dtype=np.float64).reshape(-1, 2)

    @property
    def beacon_colour_ids(self) -> np.ndarray:
        """The pixel value of each beacon, ``(B,) uint8``."""
        return np.array([b.colour.id for b in self.beacons], dtype=np.uint8)

    @property
    def colour_ids(self) -> np.ndarray:
        """Every colour id of the palette, ``(C,) uint8``."""
        return np.array([c.id for c in self.colours], dtype=np.uint8)

    def colour_by_id(self, colour_id: int) -> Colour | None:
        """The palette colour with this id, or None."""
        for colour in self.colours:
            if colour.id == colour_id:
                return colour
        return None

    def contains(self, x: float, y: float) -> bool:
        """Whether the point lies inside the map's extent."""
        return 0.0 <= x <= self.width and 0.0 <= y <= self.height


def maps_dir() -> Path:
    """The directory holding the shipped maps.

    The installed share directory (``share/vizloc_msgs_py/maps``) when the package
    is installed in an ament prefix, else the source tree's ``config/maps``.
    """
    directory = shipped_dir("vizloc_msgs_py", "maps", "config/maps")
    if directory is None:
        raise MapError("no maps directory found: install vizloc_msgs_py or run from the source tree")
    return directory


def resolve_map_path(name_or_path: str | Path) -> Path:
    """A map given as a file path, or as the bare name of a shipped map (``robocup``)."""
    return resolve_named_yaml(name_or_path, maps_dir)


def load_map(name_or_path: str | Path) -> FieldMap:
    """Load and validate a map file; see the module docstring for the format."""
    path = resolve_map_path(name_or_path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise MapError(f"{path}: cannot read map file: {error.strerror or error}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise MapError(f"{path}: YAML does not parse{where}") from None
    return map_from_dict(data, source=str(path))


class _Checker:
    """Builds one-line ``<file>: <key>: <problem>`` errors while walking a map."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, problem: str) -> MapError:
        return MapError(f"{self.source}: {key}: {problem}")

    def get(self, mapping: dict[str, Any], key: str, where: str) -> Any:
        if key not in mapping:
            raise self.fail(f"{where}{key}", "missing key")
        return mapping[key]

    def number(self, value: Any, key: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(key, f"expected a number, got {value!r}")
        if not math.isfinite(value):
            raise self.fail(key, f"expected a finite number, got {value!r}")
        return float(value)

    def positive(self, value: Any, key: str) -> float:
        number = self.number(value, key)
        if number <= 0.0:
            raise self.fail(key, f"must be positive, got {number:g}")
        return number

    def point(self, value: Any, key: str) -> tuple[float, float]:
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            raise self.fail(key, f"expected [x, y], got {value!r}")
        return (self.number(value[0], f"{key}[0]"), self.number(value[1], f"{key}[1]"))

    def integer(self, value: Any, key: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"expected an integer, got {value!r}")
        return value

    def mapping(self, value: Any, key: str) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, f"expected a mapping, got {type(value).__name__}")
        return value

    def sequence(self, value: Any, key: str) -> list[Any]:
        if not isinstance(value, list):
            raise self.fail(key, f"expected a list, got {type(value).__name__}")
        return value


def map_from_dict(data: Any, source: str = "<map>") -> FieldMap:
    """Validate a parsed map file and build the :class:`FieldMap`."""
    check = _Checker(source)
    if data is None:
        raise check.fail("(file)", "empty map file")
    data = check.mapping(data, "(top level)")
    name = str(data.get("name", Path(source).stem))

    size = check.get(data, "size", "")
    if not isinstance(size, (list, tuple)) or len(size) != 2:
        raise check.fail("size", f"expected [width, height], got {size!r}")
    width = check.positive(size[0], "size[0]")
    height = check.positive(size[1], "size[1]")

    colours = _parse_colours(check, check.mapping(check.get(data, "colours", ""), "colours"))
    lines = tuple(
        _parse_line(check, check.mapping(line, f"lines[{i}]"), f"lines[{i}]")
        for i, line in enumerate(check.sequence(data.get("lines", []), "lines"))
    )
    shape = (
        check.positive(data.get("beacon_radius", BEACON_RADIUS), "beacon_radius"),
        check.positive(data.get("beacon_height", BEACON_HEIGHT), "beacon_height"),
    )
    beacons = _parse_beacons(
        check, check.sequence(check.get(data, "beacons", ""), "beacons"), colours, width, height, shape
    )
    return FieldMap(name, width, height, tuple(colours.values()), lines, beacons)


def _parse_colours(check: _Checker, raw: dict[str, Any]) -> dict[str, Colour]:
    colours: dict[str, Colour] = {}
    seen_ids: dict[int, str] = {}
    for name, spec in raw.items():
        key = f"colours.{name}"
        spec = check.mapping(spec, key)
        colour_id = check.integer(check.get(spec, "id", f"{key}."), f"{key}.id")
        if not 1 <= colour_id <= 255:
            problem = "0 is reserved for 'no beacon'" if colour_id == 0 else "must be in 1-255"
            raise check.fail(f"{key}.id", f"colour id {colour_id}: {problem}")
        if colour_id in seen_ids:
            raise check.fail(f"{key}.id", f"duplicate colour id {colour_id} (also {seen_ids[colour_id]})")
        seen_ids[colour_id] = str(name)
        rgb = check.get(spec, "rgb", f"{key}.")
        if (
            not isinstance(rgb, (list, tuple))
            or len(rgb) != 3
            or not all(isinstance(c, int) and not isinstance(c, bool) and 0 <= c <= 255 for c in rgb)
        ):
            raise check.fail(f"{key}.rgb", f"expected three integers 0-255, got {rgb!r}")
        colours[str(name)] = Colour(str(name), colour_id, (rgb[0], rgb[1], rgb[2]))
    if not colours:
        raise check.fail("colours", "the palette is empty")
    return colours


def _parse_line(check: _Checker, spec: dict[str, Any], key: str) -> Segment | Arc:
    kind = check.get(spec, "type", f"{key}.")
    if kind == "segment":
        return Segment(
            check.point(check.get(spec, "from", f"{key}."), f"{key}.from"),
            check.point(check.get(spec, "to", f"{key}."), f"{key}.to"),
        )
    if kind in ("circle", "arc"):
        centre = check.point(check.get(spec, "centre", f"{key}."), f"{key}.centre")
        radius = check.positive(check.get(spec, "radius", f"{key}."), f"{key}.radius")
        if kind == "circle":
            return Arc(centre, radius, 0.0, 2.0 * math.pi)
        start = check.number(check.get(spec, "start_deg", f"{key}."), f"{key}.start_deg")
        end = check.number(check.get(spec, "end_deg", f"{key}."), f"{key}.end_deg")
        return Arc(centre, radius, math.radians(start), math.radians(end))
    raise check.fail(f"{key}.type", f"unknown line type {kind!r} (segment, circle or arc)")


def _parse_beacons(
    check: _Checker,
    raw: list[Any],
    colours: dict[str, Colour],
    width: float,
    height: float,
    shape: tuple[float, float],
) -> tuple[Beacon, ...]:
    beacons: list[Beacon] = []
    seen: set[int] = set()
    for i, spec in enumerate(raw):
        key = f"beacons[{i}]"
        spec = check.mapping(spec, key)
        beacon_id = check.integer(check.get(spec, "id", f"{key}."), f"{key}.id")
        if beacon_id in seen:
            raise check.fail(f"{key}.id", f"duplicate beacon id {beacon_id}")
        seen.add(beacon_id)
        x, y = check.point(check.get(spec, "position", f"{key}."), f"{key}.position")
        if not (0.0 <= x <= width and 0.0 <= y <= height):
            raise check.fail(
                f"{key}.position",
                f"beacon {beacon_id} at ({x:g}, {y:g}) is outside the extent [0, {width:g}] x [0, {height:g}]",
            )
        colour_name = check.get(spec, "colour", f"{key}.")
        if colour_name not in colours:
            known = ", ".join(sorted(colours))
            raise check.fail(f"{key}.colour", f"unknown colour {colour_name!r} (palette: {known})")
        radius = check.positive(spec.get("radius", shape[0]), f"{key}.radius")
        tall = check.positive(spec.get("height", shape[1]), f"{key}.height")
        beacons.append(Beacon(beacon_id, x, y, colours[colour_name], radius, tall))
    if not beacons:
        raise check.fail("beacons", "no beacons")
    return tuple(beacons)
