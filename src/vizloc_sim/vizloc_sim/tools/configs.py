"""The localizers' parameter files of ``config/``, written from the presets in code.

``python -m vizloc_sim.tools.configs --out config`` (re)writes ``bayes.yaml`` and ``mcl.yaml`` (the
nodes' defaults: the best configurations) and ``bayes_paper.yaml`` and ``mcl_paper.yaml`` (the
paper-faithful presets, the reproduction), each key under the one-line description that
``ros2 param describe`` shows. ``--check`` compares instead and exits 1 naming the first file that
differs (the tests run it), so a file and its preset never drift apart.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from vizloc_bayes import params as bayes
from vizloc_mcl import params as mcl
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import DriverParams
from vizloc_msgs_py.params import flat_param_infos
from vizloc_msgs_py.ros.outputs import TfParams

__all__ = ["CONFIGS", "ConfigFile", "main", "render"]


@dataclass(frozen=True)
class ConfigFile:
    """One parameter file: its name, node, header comment lines and core parameters."""

    name: str
    node: str
    header: tuple[str, ...]
    params: Any


_USE = "Use: {node} --ros-args --params-file config/{name}   (or localize_bag --params-file config/{name})."

#: The parameter files of config/, by name.
CONFIGS: dict[str, ConfigFile] = {
    c.name: c
    for c in (
        ConfigFile(
            "bayes.yaml",
            "bayes_node",
            (
                "bayes_node parameters: the best grid configuration we have, the node's default (beyond the",
                "paper; config/bayes_paper.yaml is the paper's). See vizloc_bayes.params.BEST.",
            ),
            bayes.BEST,
        ),
        ConfigFile(
            "bayes_camera.yaml",
            "bayes_node",
            (
                "bayes_node parameters: the best grid for rows from a camera through beacon_detector / detect_bag",
                "(config/bayes.yaml with adaptive_margin 1: no slack for image noise the detector's rows lack).",
                "See vizloc_bayes.params.CAMERA.",
            ),
            bayes.CAMERA,
        ),
        ConfigFile(
            "bayes_paper.yaml",
            "bayes_node",
            (
                "bayes_node parameters: the paper-faithful grid (section 2.1): 5 cm x 5 cm x 1 degree cells,",
                "p(position|obs) = exp(-d^2), cells and p clamped to [0.000001, 0.999999], motion by pure shift",
                "(no blur), cells entering the map at the prior 0.5. The reproduction: keep it as the paper has it.",
            ),
            bayes.PAPER,
        ),
        ConfigFile(
            "mcl.yaml",
            "mcl_node",
            (
                "mcl_node parameters: the best CONDENSATION configuration we have, the node's default (beyond",
                "the paper; config/mcl_paper.yaml is the paper's). See vizloc_mcl.params.BEST.",
            ),
            mcl.BEST,
        ),
        ConfigFile(
            "mcl_camera.yaml",
            "mcl_node",
            (
                "mcl_node parameters: the best CONDENSATION for a robot with near-exact odometry and rows from",
                "beacon_detector / detect_bag, as the MuJoCo robot (config/mcl.yaml with two noise levels, 0.27 and",
                "0.01, for its ladder of three).",
                "See vizloc_mcl.params.CAMERA.",
            ),
            mcl.CAMERA,
        ),
        ConfigFile(
            "mcl_paper.yaml",
            "mcl_node",
            (
                "mcl_node parameters: the paper-faithful CONDENSATION (section 2.2): 1000 samples, multinomial",
                "resampling every step, omega = exp(-d^2/256) clamped to [0.30, 0.95], 15% random movement, no",
                "injection, fixed N. The reproduction: keep it as the paper has it.",
            ),
            mcl.PAPER,
        ),
    )
}


def _value(value: Any) -> str:
    """A parameter value as YAML (``1.0e-06``, ``true``): what ``yaml.safe_load`` reads back equal."""
    return str(yaml.safe_dump(value, default_flow_style=True).splitlines()[0])


def render(config: ConfigFile) -> str:
    """The text of one parameter file."""
    lines = [f"# {line}" for line in config.header]
    lines.append(f"# {_USE.format(node=config.node, name=config.name)}")
    lines += [
        f"{config.node}:",
        "  ros__parameters:",
        "    # Map: a shipped map name or a YAML path.",
        "    map: robocup",
    ]
    sections: Sequence[tuple[Any, str]] = (
        (Camera(), "camera."),
        (DriverParams(), ""),
        (TfParams(), ""),
        (config.params, ""),
    )
    for instance, prefix in sections:
        for name, info in flat_param_infos(instance, prefix):
            lines.append(f"    # {info.description}")
            lines.append(f"    {name}: {_value(info.default)}")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Write (or ``--check``) the parameter files; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.tools.configs", description=__doc__.split("\n")[0]
    )
    parser.add_argument(
        "--out", type=Path, default=Path("config"), help="the config directory (default config)"
    )
    parser.add_argument(
        "--check", action="store_true", help="compare instead of writing; exit 1 on a difference"
    )
    args = parser.parse_args(argv)
    for config in CONFIGS.values():
        path = args.out / config.name
        text = render(config)
        if args.check:
            current = path.read_text(encoding="utf-8") if path.exists() else ""
            if current != text:
                print(
                    f"configs: {path} differs from its preset (python -m vizloc_sim.tools.configs)",
                    file=sys.stderr,
                )
                return 1
        else:
            path.write_text(text, encoding="utf-8")
            print(f"configs: wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
