"""Colour classes: one Gaussian per beacon colour of the map's palette (and per background colour)
in a space that a global change of illumination barely moves, and the lookup table built from them.

The space: ``f = (r, g, i)`` with the chromaticities ``r = R / S``, ``g = G / S`` (``S = R + G + B``)
and the intensity ``i = S / (3 * 255)``, taken *after* the illumination gains
(:mod:`vizloc_vision.illumination`, which divide out the colour of the carpet). Chromaticity does
not change with brightness, and the gains take out a tint; the intensity keeps a green beacon
apart from a green carpet of another shade.

Without a colour file each palette colour is a class centred on its map RGB with wide spreads
(``PALETTE_SIGMA``); :func:`fit_class` learns a class from pixels (what ``calibrate_colours``
does), and :func:`save_colours` / :func:`load_colours` keep them in a YAML colour file. The
background classes (the carpet, white lines and walls) compete with the beacon classes: a pixel
belongs to the nearest class by Mahalanobis distance, if that is within the detector's ``gate``,
and is "no beacon" when the nearest is a background class.

:meth:`ColourModel.lut` tabulates that decision over RGB quantised to 5 bits a channel
(``32 x 32 x 32`` cells), so classifying an image is one table look-up per pixel.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vizloc_msgs_py.map_model import FieldMap
from vizloc_vision.errors import ColourFileError

__all__ = [
    "BITS",
    "CARPET",
    "DEFAULT_CARPET_RGB",
    "PALETTE_SIGMA",
    "ColourClass",
    "ColourModel",
    "features",
    "fit_class",
    "load_colours",
    "palette_model",
    "save_colours",
]

#: Bits kept per channel in the lookup table.
BITS = 5
#: The carpet's RGB assumed when no colour file says otherwise: the MuJoCo world's carpet
#: (``vizloc_sim.worlds.mjcf.CARPET_RGB``, a darker green than any shipped beacon's).
DEFAULT_CARPET_RGB = (34, 102, 46)
#: Name of the background class the illumination gains are taken from.
CARPET = "carpet"
#: Standard deviations ``(r, g, i)`` of a palette class without a colour file: the chromaticity
#: tight, the intensity wide (the shading of a lit cylinder spans a factor of two and more).
PALETTE_SIGMA = (0.035, 0.035, 0.3)
_BACKGROUND_SIGMA = {CARPET: (0.03, 0.03, 0.15), "white": (0.025, 0.025, 0.3)}
_BACKGROUND_RGB = {CARPET: DEFAULT_CARPET_RGB, "white": (210, 210, 210)}
# Floor of a fitted class's spread (a class learnt from few pixels, or of a flat colour): learnt from
# one MuJoCo walk (seed 1000, 26 images) the classes without it were too tight for light x1.5 on
# seeds 1001-1004 (recall 0.955; 1.000 with this floor).
_MIN_SIGMA = (0.02, 0.02, 0.12)


def features(rgb: np.ndarray) -> np.ndarray:
    """``(..., 3)`` RGB (0-255, any dtype) -> ``(..., 3) float64`` features ``(r, g, i)``."""
    rgb = np.asarray(rgb, dtype=np.float64)
    s = rgb.sum(axis=-1)
    safe = np.maximum(s, 1e-9)
    return np.stack([rgb[..., 0] / safe, rgb[..., 1] / safe, s / (3.0 * 255.0)], axis=-1)


@dataclass(frozen=True)
class ColourClass:
    """A colour class: a Gaussian over the features, ``id`` its pixel value (0: background)."""

    name: str
    id: int
    mean: tuple[float, float, float]
    cov: tuple[tuple[float, float, float], ...]
    samples: int = 0

    def mahalanobis2(self, f: np.ndarray) -> np.ndarray:
        """Squared Mahalanobis distance of features ``(..., 3)`` to the class: ``(...)``."""
        inv = np.linalg.inv(np.asarray(self.cov, dtype=np.float64))
        diff = np.asarray(f, dtype=np.float64) - np.asarray(self.mean)
        out: np.ndarray = np.einsum("...i,ij,...j->...", diff, inv, diff)
        return out


def _diag_class(
    name: str, colour_id: int, rgb: tuple[int, int, int], sigma: tuple[float, ...]
) -> ColourClass:
    mean = features(np.array(rgb))
    cov = np.diag(np.square(sigma))
    return ColourClass(name, colour_id, _vec(mean), _mat(cov))


def _vec(v: np.ndarray) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _mat(m: np.ndarray) -> tuple[tuple[float, float, float], ...]:
    return tuple(_vec(row) for row in np.asarray(m, dtype=np.float64))


@dataclass(frozen=True)
class ColourModel:
    """Beacon classes (ids of the map's palette), background classes, and the carpet's RGB that the
    illumination gains bring every image back to."""

    classes: tuple[ColourClass, ...]
    background: tuple[ColourClass, ...]
    carpet_rgb: tuple[float, float, float] = (
        float(DEFAULT_CARPET_RGB[0]),
        float(DEFAULT_CARPET_RGB[1]),
        float(DEFAULT_CARPET_RGB[2]),
    )
    source: str = field(default="palette", compare=False)

    def lut(self, gate: float, min_intensity: float) -> tuple[np.ndarray, np.ndarray]:
        """``(labels, carpet)``: for each cell ``(R >> 3) << 10 | (G >> 3) << 5 | B >> 3`` of gain-corrected
        RGB, its beacon colour id (0: background, unknown or too dark), and whether it is carpet;
        both ``(32768,)`` (uint8, bool)."""
        q = (np.arange(1 << BITS) + 0.5) * (256 >> BITS)
        r, g, b = np.meshgrid(q, q, q, indexing="ij")
        f = features(np.stack([r, g, b], axis=-1).reshape(-1, 3))
        everything = (*self.classes, *self.background)
        d2 = np.stack([c.mahalanobis2(f) for c in everything])
        nearest = np.argmin(d2, axis=0)
        ok = (np.min(d2, axis=0) <= gate) & (f[:, 2] >= min_intensity)
        ids = np.array(
            [c.id if i < len(self.classes) else 0 for i, c in enumerate(everything)], dtype=np.uint8
        )
        labels = np.where(ok, ids[nearest], 0).astype(np.uint8)
        carpet_index = [i for i, c in enumerate(everything) if c.name == CARPET and i >= len(self.classes)]
        carpet = ok & (nearest == carpet_index[0]) if carpet_index else np.zeros(labels.shape, dtype=bool)
        return labels, carpet


def palette_model(field_map: FieldMap, carpet_rgb: tuple[int, int, int] = DEFAULT_CARPET_RGB) -> ColourModel:
    """The classes of a map's palette without a colour file: each centred on its RGB (``PALETTE_SIGMA``)."""
    classes = tuple(_diag_class(c.name, c.id, c.rgb, PALETTE_SIGMA) for c in field_map.colours)
    background_rgb = dict(_BACKGROUND_RGB, **{CARPET: carpet_rgb})
    background = tuple(
        _diag_class(name, 0, rgb, _BACKGROUND_SIGMA[name]) for name, rgb in background_rgb.items()
    )
    return ColourModel(
        classes, background, (float(carpet_rgb[0]), float(carpet_rgb[1]), float(carpet_rgb[2]))
    )


def fit_class(name: str, colour_id: int, rgb: np.ndarray, inflate: float = 1.5) -> ColourClass:
    """A class fitted to pixels ``rgb : (N, 3)`` (already gain-corrected): their features' mean and
    covariance, the covariance scaled by ``inflate`` (room for what the samples did not show) and
    floored at ``_MIN_SIGMA``. Needs at least 10 pixels."""
    pixels = np.asarray(rgb, dtype=np.float64).reshape(-1, 3)
    if pixels.shape[0] < 10:
        raise ColourFileError(
            f"colour {name}: {pixels.shape[0]} pixels are too few to fit a class (10 or more)"
        )
    f = features(pixels)
    mean = f.mean(axis=0)
    cov = np.cov(f, rowvar=False) * inflate + np.diag(np.square(_MIN_SIGMA))
    return ColourClass(name, colour_id, _vec(mean), _mat(cov), int(pixels.shape[0]))


def _class_to_dict(c: ColourClass) -> dict[str, Any]:
    return {
        "id": c.id,
        "mean": [round(v, 6) for v in c.mean],
        "cov": [[float(f"{v:.6g}") for v in row] for row in c.cov],
        "samples": c.samples,
    }


def save_colours(model: ColourModel, path: str | Path, comment: str = "") -> None:
    """Write a colour file (YAML): the carpet RGB, the beacon and background classes."""
    data = {
        "space": "r = R/S, g = G/S, i = S/765 (S = R+G+B) after the carpet gains",
        "carpet_rgb": [round(v, 2) for v in model.carpet_rgb],
        "classes": {c.name: _class_to_dict(c) for c in model.classes},
        "background": {c.name: _class_to_dict(c) for c in model.background},
    }
    header = "".join(f"# {line}\n" for line in comment.splitlines())
    Path(path).write_text(header + yaml.safe_dump(data, sort_keys=False), encoding="utf-8")


def _parse_class(path: Path, name: str, spec: Any, colour_id: int) -> ColourClass:
    try:
        mean = np.asarray(spec["mean"], dtype=np.float64).reshape(3)
        cov = np.asarray(spec["cov"], dtype=np.float64).reshape(3, 3)
        samples = int(spec.get("samples", 0))
    except (KeyError, TypeError, ValueError):
        raise ColourFileError(f"{path}: {name}: needs mean (3 numbers) and cov (3 x 3)") from None
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
        raise ColourFileError(f"{path}: {name}: holds NaN or inf")
    if not np.allclose(cov, cov.T) or np.any(np.linalg.eigvalsh(cov) <= 0.0):
        raise ColourFileError(f"{path}: {name}: cov is not symmetric positive definite")
    return ColourClass(name, colour_id, _vec(mean), _mat(cov), samples)


def load_colours(path: str | Path, field_map: FieldMap) -> ColourModel:
    """Read a colour file for ``field_map``: a class per palette colour it names (the others keep the
    palette's defaults); a colour the palette lacks, or an id that disagrees, is refused."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise ColourFileError(f"{path}: cannot read: {error.strerror}") from None
    except yaml.YAMLError as error:
        raise ColourFileError(f"{path}: not YAML: {str(error).splitlines()[0]}") from None
    if not isinstance(data, dict) or not isinstance(data.get("classes"), dict):
        raise ColourFileError(f"{path}: expected a mapping with 'classes'")
    defaults = palette_model(field_map)
    palette = {c.name: c for c in field_map.colours}
    classes = {c.name: c for c in defaults.classes}
    for name, spec in data["classes"].items():
        colour = palette.get(name)
        if colour is None:
            raise ColourFileError(f"{path}: classes: {name}: not a colour of map {field_map.name}")
        if isinstance(spec, dict) and "id" in spec and spec["id"] != colour.id:
            raise ColourFileError(f"{path}: classes: {name}: id {spec['id']}, the map's is {colour.id}")
        classes[name] = _parse_class(path, name, spec, colour.id)
    background = {c.name: c for c in defaults.background}
    for name, spec in (data.get("background") or {}).items():
        background[name] = _parse_class(path, str(name), spec, 0)
    try:
        carpet = np.asarray(data.get("carpet_rgb", DEFAULT_CARPET_RGB), dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        raise ColourFileError(f"{path}: carpet_rgb: expected [R, G, B]") from None
    if not (np.all(np.isfinite(carpet)) and np.all(carpet > 0.0) and np.all(carpet <= 255.0)):
        raise ColourFileError(f"{path}: carpet_rgb: expected three numbers in (0, 255]")
    return ColourModel(
        tuple(classes[c.name] for c in field_map.colours), tuple(background.values()), _vec(carpet), str(path)
    )
