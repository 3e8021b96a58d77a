"""Whether a ROS 2 package is provided outside the venv (a real ROS install): exit 0 if so, else 1.

`make setup` generates the interface packages of interfaces/ into the venv only where the system
has none, so that a sourced ROS 2 install's own tf2_msgs is never shadowed. Provided means: in the
ament index of a prefix of the given prefix path other than the venv, or importable by this
interpreter from a directory outside the venv (a sourced install's PYTHONPATH).
Usage: ``python interfaces/provided.py PACKAGE --venv VENV --prefix-path PATH1:PATH2``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from pathlib import Path


def _inside(path: Path, root: Path) -> bool:
    """Whether ``path`` is ``root`` or lies under it."""
    return path.resolve().is_relative_to(root.resolve())


def in_ament_index(package: str, prefix_path: str, venv: Path) -> Path | None:
    """The first prefix of ``prefix_path`` (not the venv) whose ament index has ``package``."""
    for entry in prefix_path.split(os.pathsep):
        if not entry or not Path(entry).is_dir() or _inside(Path(entry), venv):
            continue
        if (Path(entry) / "share" / "ament_index" / "resource_index" / "packages" / package).is_file():
            return Path(entry)
    return None


def importable_outside(package: str, venv: Path) -> Path | None:
    """Where this interpreter would import ``package`` from, if that is outside the venv."""
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        return None
    origin = Path(spec.origin)
    return None if _inside(origin, venv) else origin


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("package")
    parser.add_argument("--venv", type=Path, required=True)
    parser.add_argument("--prefix-path", default="")
    args = parser.parse_args(argv)
    found = in_ament_index(args.package, args.prefix_path, args.venv) or importable_outside(
        args.package, args.venv
    )
    if found is None:
        return 1
    print(f"{args.package}: provided by {found}, not generated into {args.venv}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
