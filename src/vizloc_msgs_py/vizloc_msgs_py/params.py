"""Documented, range-checked parameter dataclasses (no ROS here).

Every core takes a frozen dataclass of parameters. Each field is declared with
:func:`param`, which records its one-line description and allowed range in the
field's metadata; :func:`check_ranges` refuses out-of-range values with a message
naming the parameter and the range, and the nodes declare ROS parameters from the
same metadata (:mod:`vizloc_msgs_py.ros.node`), so the sentence a user reads in
``ros2 param describe`` is the one in the code::

    @dataclass(frozen=True)
    class McParams:
        n_samples: int = param(1000, "Number of samples N.", lo=1, hi=1_000_000)

        def __post_init__(self) -> None:
            check_ranges(self)
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import yaml

from vizloc_msgs_py.errors import ParameterError

__all__ = [
    "ParamInfo",
    "check_ranges",
    "choose",
    "describe_params",
    "flat_param_infos",
    "node_values",
    "param",
    "param_infos",
    "params_from_dict",
    "params_from_file",
    "parse_assignments",
    "read_params_file",
    "updated",
]

#: Keys of a node parameter file that configure the node itself, not its core.
NODE_KEYS = ("map", "camera", "use_sim_time")


@dataclasses.dataclass(frozen=True)
class ParamInfo:
    """What a parameter field declares: name, default, description, range."""

    name: str
    default: Any
    description: str
    lo: float | None
    hi: float | None


def param(default: Any, description: str, lo: float | None = None, hi: float | None = None) -> Any:
    """A dataclass field with a description and an inclusive range ``[lo, hi]`` (None = open)."""
    return dataclasses.field(default=default, metadata={"description": description, "lo": lo, "hi": hi})


def param_infos(cls_or_instance: Any) -> list[ParamInfo]:
    """The documented parameters of a dataclass, in declaration order."""
    infos = []
    for f in dataclasses.fields(cls_or_instance):
        if "description" not in f.metadata:
            continue
        infos.append(
            ParamInfo(f.name, f.default, f.metadata["description"], f.metadata["lo"], f.metadata["hi"])
        )
    return infos


def flat_param_infos(cls_or_instance: Any, prefix: str = "") -> list[tuple[str, ParamInfo]]:
    """``(dotted name, ParamInfo)`` for every documented field, nested dataclasses flattened
    (``camera.alpha``). Defaults are the instance's (for a class, its field defaults); those of
    a nested field are its default instance's, which may differ from that class's own."""
    out: list[tuple[str, ParamInfo]] = []
    infos = {info.name: info for info in param_infos(cls_or_instance)}
    for f in dataclasses.fields(cls_or_instance):
        if isinstance(cls_or_instance, type):
            value = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        else:
            value = getattr(cls_or_instance, f.name)
        if dataclasses.is_dataclass(value):
            out.extend(flat_param_infos(value, f"{prefix}{f.name}."))
        elif f.name in infos:
            out.append((f"{prefix}{f.name}", dataclasses.replace(infos[f.name], default=value)))
    return out


def check_ranges(instance: Any) -> None:
    """Raise :class:`ParameterError` naming the first field outside its range (or not finite)."""
    for info in param_infos(instance):
        value = getattr(instance, info.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        if (
            not math.isfinite(value)
            or (info.lo is not None and value < info.lo)
            or (info.hi is not None and value > info.hi)
        ):
            lo = "-inf" if info.lo is None else f"{info.lo:g}"
            hi = "inf" if info.hi is None else f"{info.hi:g}"
            raise ParameterError(f"{info.name}: must be in [{lo}, {hi}], got {value:g}")


def params_from_dict(cls: type, values: dict[str, Any], prefix: str = "", base: Any = None) -> Any:
    """Build a (possibly nested) parameter dataclass from a flat or nested dict.

    Keys are field names; a nested dataclass field ``camera`` takes either a dict or
    dotted keys (``camera.alpha``), its missing keys keeping the values of the field's
    default instance. Fields missing from ``values`` keep those of ``base`` (else the
    class defaults). Unknown keys raise :class:`ParameterError`.
    """
    flat = _flatten(values)
    known: dict[str, Any] = {}
    used: set[str] = set()
    for f in dataclasses.fields(cls):
        name = f"{prefix}{f.name}"
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(default):
            sub = {k[len(name) + 1 :]: v for k, v in flat.items() if k.startswith(name + ".")}
            used.update(k for k in flat if k.startswith(name + "."))
            if base is not None:
                default = getattr(base, f.name)
            known[f.name] = params_from_dict(type(default), sub, f"{name}.", base=default) if sub else default
        elif f.name in flat:
            used.add(f.name)
            known[f.name] = _coerce(flat[f.name], default, name)
        elif base is not None:
            known[f.name] = getattr(base, f.name)
    unknown = sorted(set(flat) - used - {f.name for f in dataclasses.fields(cls) if f.name in flat})
    if unknown:
        raise ParameterError(f"{prefix}{unknown[0]}: unknown parameter")
    try:
        instance = cls(**known)
        check_ranges(instance)
    except ParameterError as error:  # name a nested parameter in full: camera.L, not L
        if prefix and not str(error).startswith(prefix):
            raise ParameterError(f"{prefix}{error}") from None
        raise
    return instance


def _flatten(values: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in values.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def _coerce(value: Any, default: Any, name: str) -> Any:
    """Accept an int for a float parameter; refuse other type mismatches."""
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ParameterError(f"{name}: expected true or false, got {value!r}")
        return value
    if isinstance(default, float) and isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if default is not None and not isinstance(value, type(default)):
        raise ParameterError(f"{name}: expected {type(default).__name__}, got {value!r}")
    return value


def choose(options: dict[str, Any], name: str, what: str = "preset") -> Any:
    """``options[name]``, or a :class:`ParameterError` listing the names there are."""
    try:
        return options[name]
    except KeyError:
        raise ParameterError(f"{what}: must be one of {', '.join(options)}, got {name!r}") from None


def read_params_file(path: str | Path, node: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``node`` (else of ``/**``, else of the only node) in a ROS 2
    parameter file, as a flat dict with dotted names (``camera.alpha``)."""
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8")) or {}
    except (OSError, yaml.YAMLError) as error:
        raise ParameterError(f"{path}: cannot read parameter file: {error}") from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a mapping of node names")
    entry = data.get(node, data.get("/**", next(iter(data.values()), {}) if len(data) == 1 else {}))
    values = entry.get("ros__parameters", entry) if isinstance(entry, dict) else {}
    if not isinstance(values, dict):
        raise ParameterError(f"{path}: {node}: expected a mapping of parameters")
    return _flatten(values)


def parse_assignments(pairs: list[str]) -> dict[str, Any]:
    """``name=value`` pairs (``-p`` options; ``name:=value`` as ``--ros-args -p`` writes it, too) as a
    dict, each value parsed as YAML (``0.3``, ``true``)."""
    values: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep:
            raise ParameterError(f"-p {pair}: expected name=value")
        values[key.removesuffix(":").strip()] = yaml.safe_load(text)
    return values


def node_values(
    values: dict[str, Any], driver_cls: type | tuple[type, ...]
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split a node's flat parameters into ``(those of driver_cls, those of the core)``; the keys of
    the node itself (:data:`NODE_KEYS`: map, camera.*, use_sim_time) are dropped. ``driver_cls``: one
    parameter class of the node's own, or several (their keys together in the first dict)."""
    classes = driver_cls if isinstance(driver_cls, tuple) else (driver_cls,)
    driver_names = {info.name for cls in classes for info in param_infos(cls)}
    driver: dict[str, Any] = {}
    core: dict[str, Any] = {}
    for key, value in values.items():
        head = key.split(".")[0]
        if head in NODE_KEYS:
            continue
        (driver if head in driver_names else core)[key] = value
    return driver, core


def params_from_file(
    cls: type, path: str | Path, node: str, driver_cls: type | tuple[type, ...] | None = None
) -> Any:
    """``cls`` built from the core parameters of ``node`` in a ROS 2 parameter file (node-only keys,
    and those of ``driver_cls``, one class or several, ignored)."""
    values = read_params_file(path, node)
    if driver_cls is not None:
        _, values = node_values(values, driver_cls)
    else:
        values = {k: v for k, v in values.items() if k.split(".")[0] not in NODE_KEYS}
    try:
        return params_from_dict(cls, values)
    except ParameterError as error:
        raise ParameterError(f"{path}: {error}") from None


def describe_params(defaults: Any, prefix: str = "") -> str:
    """One line per parameter of ``defaults`` (a parameter dataclass or an instance, whose values are
    then the defaults): name, default, description and range (for ``--help``)."""
    lines = []
    for name, info in flat_param_infos(defaults, prefix):
        rng = ""
        if info.lo is not None or info.hi is not None:
            lo = "-inf" if info.lo is None else f"{info.lo:g}"
            hi = "inf" if info.hi is None else f"{info.hi:g}"
            rng = f" [{lo}, {hi}]"
        lines.append(f"  {name} (default {info.default!r}){rng}: {info.description}")
    return "\n".join(lines)


def updated(value: Any, changes: dict[str, Any], prefix: str = "") -> Any:
    """``value`` (a parameter dataclass) with those of ``changes`` (flat, dotted names) that name one
    of its fields under ``prefix``, validated as a whole; ``value`` itself when none does.

    Raises :class:`ParameterError` naming the parameter (``camera.L: must be in ...``, or a rule
    between fields such as ``kld_min: must not exceed kld_max``)."""
    names = {name for name, _ in flat_param_infos(value, prefix)}
    mine = {name[len(prefix) :]: v for name, v in changes.items() if name in names}
    if not mine:
        return value
    try:
        return params_from_dict(type(value), mine, base=value)
    except ParameterError as error:
        text = str(error)
        raise ParameterError(text if not prefix or text.startswith(prefix) else f"{prefix}{text}") from None
