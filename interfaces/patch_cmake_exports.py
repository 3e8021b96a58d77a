"""Point the ROS 2 wheels' exported CMake targets at this venv's Python and numpy headers.

The PyPI ROS 2 Jazzy wheels were built under /opt/python/cpXY-cpXY (the build machine's Python):
their exported ``*__rosidl_generator_pyExport.cmake`` files name that interpreter's include
directory and its numpy's, which do not exist here, and CMake refuses an imported target with a
missing include directory. A package that generates messages depending on theirs (tf2_msgs on
geometry_msgs) needs them pointed at the interpreter that runs this script and its numpy.

Idempotent: a file already pointed here has nothing left to replace and is left as it is.
Usage: ``python interfaces/patch_cmake_exports.py PREFIX`` (the venv, the ament prefix).
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy as np

# The wheels' build interpreter: its headers, and its numpy's (numpy 2's _core or numpy 1's core).
_PYTHON_INCLUDE = re.compile(r"/opt/python/cp\d+-cp\d+/include/python\d+\.\d+")
_NUMPY_INCLUDE = re.compile(
    r"/opt/python/cp\d+-cp\d+/lib/python\d+\.\d+/site-packages/numpy/(?:_core|core)/include"
)


def patch_text(text: str, python_include: str, numpy_include: str) -> str:
    """The text with the build machine's Python and numpy include directories replaced."""
    text = _NUMPY_INCLUDE.sub(lambda _: numpy_include, text)
    return _PYTHON_INCLUDE.sub(lambda _: python_include, text)


def patch_prefix(prefix: Path, python_include: str, numpy_include: str) -> list[Path]:
    """Patch every exported CMake file under ``prefix/share/*/cmake``; the files that changed."""
    changed = []
    for path in sorted(prefix.glob("share/*/cmake/*.cmake")):
        text = path.read_text(encoding="utf-8")
        patched = patch_text(text, python_include, numpy_include)
        if patched != text:
            path.write_text(patched, encoding="utf-8")
            changed.append(path)
    return changed


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: patch_cmake_exports.py PREFIX", file=sys.stderr)
        return 2
    prefix = Path(argv[0])
    if not (prefix / "share").is_dir():
        print(f"patch_cmake_exports: {prefix} has no share/ directory", file=sys.stderr)
        return 1
    python_include = sysconfig.get_paths()["include"]
    numpy_include = np.get_include()
    changed = patch_prefix(prefix, python_include, numpy_include)
    print(f"patch_cmake_exports: {len(changed)} CMake files pointed at {python_include} and {numpy_include}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
