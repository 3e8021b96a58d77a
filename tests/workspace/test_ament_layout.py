"""What ``ros2 run`` relies on, checked without ros2cli: the ament index, lib/<pkg>/<exe>, share/ files.

``make`` builds the workspace into .venv (the ament prefix). For each package the ament
index must list it, its share directory must hold package.xml, and every console script
its setup.py declares must exist as an executable in ``lib/<pkg>/`` and answer ``--help``.
"""

from __future__ import annotations

import ast
import os
import subprocess
from pathlib import Path

import pytest
from ament_index_python.packages import (
    get_package_prefix,
    get_package_share_directory,
    get_packages_with_prefixes,
)

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ["vizloc_msgs_py", "vizloc_sim", "vizloc_bayes", "vizloc_mcl"]


def console_scripts(package: str) -> list[str]:
    """The executable names declared in a package's setup.py."""
    tree = ast.parse((ROOT / "src" / package / "setup.py").read_text())
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and " = " in node.value:
            if ":" in node.value and "." in node.value.split("=")[1]:
                names.append(node.value.split("=")[0].strip())
    return names


@pytest.mark.parametrize("package", PACKAGES)
def test_package_is_in_the_ament_index(package):
    assert package in get_packages_with_prefixes()
    share = Path(get_package_share_directory(package))
    assert (share / "package.xml").is_file()


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_is_format_3_ament_python_with_valid_maintainer(package):
    import xml.etree.ElementTree as ET

    root = ET.parse(ROOT / "src" / package / "package.xml").getroot()
    assert root.get("format") == "3"
    assert root.findtext("export/build_type") == "ament_python"
    email = root.find("maintainer").get("email")
    assert "@" in email and "." in email.split("@")[1]
    assert (ROOT / "src" / package / "resource" / package).is_file()
    cfg = (ROOT / "src" / package / "setup.cfg").read_text()
    assert f"script_dir=$base/lib/{package}" in cfg and f"install_scripts=$base/lib/{package}" in cfg


def executables():
    return [(pkg, exe) for pkg in PACKAGES for exe in console_scripts(pkg)]


def test_every_runnable_package_declares_executables():
    declared = {pkg for pkg, _ in executables()}
    assert declared == {"vizloc_sim", "vizloc_bayes", "vizloc_mcl"}


@pytest.mark.parametrize(("package", "executable"), executables())
def test_executable_exists_and_answers_help(package, executable):
    path = Path(get_package_prefix(package)) / "lib" / package / executable
    assert path.is_file(), f"{path} missing: ros2 run {package} {executable} would fail"
    assert os.access(path, os.X_OK)
    result = subprocess.run([str(path), "--help"], capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip(), "--help printed nothing"


def test_maps_are_installed_in_share():
    share = Path(get_package_share_directory("vizloc_msgs_py")) / "maps"
    shipped = sorted(p.name for p in (ROOT / "config" / "maps").glob("*.yaml"))
    assert sorted(p.name for p in share.glob("*.yaml")) == shipped


@pytest.mark.parametrize(
    ("package", "files"),
    [
        ("vizloc_sim", ["config/sim.yaml", "config/vizloc.rviz", "config/foxglove/vizloc_layout.json"]),
        ("vizloc_bayes", ["config/bayes.yaml", "config/bayes_paper.yaml"]),
        ("vizloc_mcl", ["config/mcl.yaml", "config/mcl_paper.yaml"]),
    ],
)
def test_parameter_files_and_viewer_configurations_are_installed_in_share(package, files):
    share = Path(get_package_share_directory(package))
    for name in files:
        installed = share / name
        assert installed.is_file(), f"{installed} missing"
        assert installed.read_bytes() == (ROOT / name).read_bytes(), f"{installed} is stale"
