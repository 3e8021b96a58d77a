"""Maps for experiments: the shipped ones by name, and maps derived from them (numpy only).

``NAME:beacons=N`` keeps ``N`` of the map's beacons, or adds beacons up to twice the count;
``NAME:scale=F`` scales the field and its beacons (``robocup:scale=2`` is ``large``).
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import Arc, Beacon, FieldMap, Segment, load_map

__all__ = ["build_map"]


def _scale_line(line: Segment | Arc, f: float) -> Segment | Arc:
    if isinstance(line, Arc):
        return Arc((line.centre[0] * f, line.centre[1] * f), line.radius * f, line.start, line.end)
    return Segment((line.start[0] * f, line.start[1] * f), (line.end[0] * f, line.end[1] * f))


@functools.lru_cache(maxsize=32)
def build_map(spec: str) -> FieldMap:
    """A shipped map by name, or a derived one: ``NAME:beacons=N`` or ``NAME:scale=F``.

    ``beacons=N`` below the map's count keeps ``N`` beacons evenly spread over the file's
    order (the border, going round); above it (at most twice the count) adds beacons at
    the midpoints between consecutive beacons (evenly chosen gaps), each taking the colour
    of the beacon half-way round the border from it. ``scale=F`` multiplies the extent,
    the lines and the beacon positions by ``F``.
    """
    name, _, option = spec.partition(":")
    base = load_map(name)
    if not option:
        return base
    key, _, text = option.partition("=")
    try:
        value = float(text)
    except ValueError:
        raise VizlocError(f"map {spec}: expected beacons=N or scale=F") from None
    if key == "scale" and value > 0:
        return replace(
            base,
            name=spec,
            width=base.width * value,
            height=base.height * value,
            lines=tuple(_scale_line(line, value) for line in base.lines),
            beacons=tuple(replace(b, x=b.x * value, y=b.y * value) for b in base.beacons),
        )
    count, total = round(value), len(base.beacons)
    if key != "beacons" or count != value or not 1 <= count <= 2 * total:
        raise VizlocError(f"map {spec}: expected beacons=N with 1 <= N <= {2 * total}, or scale=F > 0")
    if count <= total:
        keep = np.round(np.linspace(0, total, count, endpoint=False)).astype(int)
        return replace(base, name=spec, beacons=tuple(base.beacons[i] for i in keep))
    gaps = np.round(np.linspace(0, total, count - total, endpoint=False)).astype(int)
    beacons = list(base.beacons)
    next_id = max(b.id for b in base.beacons) + 1
    extra: dict[int, Beacon] = {}
    for n, i in enumerate(gaps):
        a, b = base.beacons[i], base.beacons[(i + 1) % total]
        colour = base.beacons[(i + total // 2) % total].colour
        extra[int(i)] = Beacon(next_id + n, (a.x + b.x) / 2, (a.y + b.y) / 2, colour)
    ordered: list[Beacon] = []
    for i, beacon in enumerate(beacons):
        ordered.append(beacon)
        if i in extra:
            ordered.append(extra[i])
    return replace(base, name=spec, beacons=tuple(ordered))
