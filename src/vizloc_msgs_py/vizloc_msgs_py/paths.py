"""Where shipped data files (maps, scenarios, parameter files) live, installed or in the source tree."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

__all__ = ["resolve_named_yaml", "shipped_dir"]


def shipped_dir(package: str, share_subdir: str, source_subdir: str) -> Path | None:
    """``share/<package>/<share_subdir>`` of an installed package when it holds YAML files, else
    ``<source tree>/<source_subdir>`` (found above this file), else None.

    The share directory is looked up with ament_index_python when it is importable and
    AMENT_PREFIX_PATH is set; a plain source checkout works without either.
    """
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            shared = Path(get_package_share_directory(package)) / share_subdir
            if shared.is_dir() and any(shared.glob("*.yaml")):
                return shared
        except (PackageNotFoundError, OSError):  # OSError: AMENT_PREFIX_PATH unset
            pass
    except ImportError:
        pass
    for parent in Path(__file__).resolve().parents:
        candidate = parent / source_subdir
        if candidate.is_dir():
            return candidate
    return None


def resolve_named_yaml(name_or_path: str | Path, directory: Callable[[], Path]) -> Path:
    """A YAML file given as a path, or as the bare name of a file in ``directory()`` (``robocup``)."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.parent != Path("."):
        return path
    return directory() / f"{name_or_path}.yaml"
