"""``make_bag``: simulate a run and write it as a rosbag2 MCAP bag, without DDS.

The same arguments and seed always give the same messages, byte for byte. Every
simulator parameter (:class:`~vizloc_sim.simulator.SimParams`, nested camera and image
noise included) and every TF frame (:class:`~vizloc_sim.tools.bags.Frames`) is an option,
generated from the parameter's own description and range.

A world is a function of :data:`WORLDS`, ``(args, field map, SimParams, Frames) -> steps
written``, that simulates the run and writes its bag; the cone camera of the paper is
:func:`write_cone_run`.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.params import param_infos, params_from_dict
from vizloc_sim.simulator import BUILTIN_SCENARIOS, SimParams, simulate
from vizloc_sim.tools.bags import Frames, write_simulation_bag
from vizloc_sim.tools.mujoco_bags import write_mujoco_run

__all__ = ["WORLDS", "build_parser", "frames_from_args", "main", "params_from_args", "write_cone_run"]

_DESCRIPTION = """\
Simulate the robot of the paper (actuation noise on its commands, noisy 80-pixel images
from the cone camera) and write the run as a rosbag2 MCAP bag with /odom, /tf
(odom -> base_link and the true map -> base_link_truth), /camera/image, /camera/image_color,
/ground_truth, /field_markers and /tf_static (base_link -> camera), deterministically: the
same arguments and seed give the same messages byte for byte. Refuses to overwrite an
existing bag unless --overwrite is given."""

_EPILOG = """\
example:
  make_bag bags/walk --map robocup --scenario random_walk --seed 1 --steps 50 \\
      --motion-noise 0.3 --image-noise.p-offset 0.2 --image-noise.p-mutation 0.001
"""


def _sim_options() -> list[tuple[str, str, Any, str]]:
    """``(option, dotted parameter name, default, help)`` for every SimParams field."""
    options = []
    for f in dataclasses.fields(SimParams):
        default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(default):
            for info in param_infos(default):
                name = f"{f.name}.{info.name}"
                options.append((_option(name), name, info.default, _help(info)))
    for info in param_infos(SimParams):
        options.append((_option(info.name), info.name, info.default, _help(info)))
    return sorted(options, key=lambda option: option[0])


def _frame_options() -> list[tuple[str, str, Any, str]]:
    """``(option, parameter name, default, help)`` for every Frames field."""
    return [(_option(info.name), info.name, info.default, _help(info)) for info in param_infos(Frames)]


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def _help(info: Any) -> str:
    limits = ""
    if info.lo is not None or info.hi is not None:
        lo = "-inf" if info.lo is None else f"{info.lo:g}"
        hi = "inf" if info.hi is None else f"{info.hi:g}"
        limits = f" Range [{lo}, {hi}]."
    default = info.default if isinstance(info.default, str) else f"{info.default:g}"
    return f"{info.description}{limits} Default {default}.".replace("%", "%%")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``make_bag`` (every option documented in ``--help``)."""
    parser = argparse.ArgumentParser(
        prog="make_bag",
        description=_DESCRIPTION,
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("output", type=Path, help="Bag directory to write (rosbag2 layout).")
    parser.add_argument(
        "--map",
        default="robocup",
        help="Map: bare name of a shipped map (robocup, large, ...) or a YAML path.",
    )
    parser.add_argument(
        "--scenario",
        default="random_walk",
        help=f"Scenario: {', '.join(BUILTIN_SCENARIOS)}, or a scenario file (path, or bare name in "
        "config/scenarios). Default random_walk.",
    )
    parser.add_argument("--seed", type=int, default=0, help="Seed of every random draw. Default 0.")
    parser.add_argument(
        "--steps",
        type=int,
        default=None,
        help="Number of images (step 0 included). Default: the scenario's own length "
        "(paper: until the next beacon is seen; random_walk/kidnap: 50; a file: all its commands).",
    )
    parser.add_argument(
        "--motion-noise",
        type=float,
        default=None,
        help="Shorthand setting both --motion-noise-trans and --motion-noise-rot (0.30 = 30%%).",
    )
    parser.add_argument(
        "--start",
        type=float,
        nargs=3,
        metavar=("X", "Y", "THETA_DEG"),
        default=None,
        help="Start pose for paper/random_walk/kidnap: metres, metres, degrees.",
    )
    parser.add_argument(
        "--kidnap-step", type=int, default=None, help="kidnap: the step at which the robot is carried away."
    )
    parser.add_argument("--overwrite", action="store_true", help="Replace an existing bag at OUTPUT.")
    parser.add_argument(
        "--world",
        choices=("cone", "mujoco"),
        default="cone",
        help="cone: the paper's cone camera (default); mujoco: the MuJoCo world (physics, rendered "
        "/camera/image_raw and /camera/camera_info instead of the row; needs EGL).",
    )
    group = parser.add_argument_group("simulator parameters (the sim_node parameters of the same names)")
    for option, name, _default, text in _sim_options():
        kind = int if isinstance(_default, int) and not isinstance(_default, bool) else float
        group.add_argument(
            option, dest=name, type=kind, default=None, metavar=kind.__name__.upper(), help=text
        )
    frames = parser.add_argument_group("TF frames (the sim_node parameters of the same names)")
    for option, name, _default, text in _frame_options():
        metavar = "NAME" if isinstance(_default, str) else "FLOAT"
        frames.add_argument(
            option,
            dest=name,
            type=str if metavar == "NAME" else float,
            default=None,
            metavar=metavar,
            help=text,
        )
    return parser


def params_from_args(args: argparse.Namespace) -> SimParams:
    """The :class:`SimParams` of parsed arguments (unset options keep their defaults)."""
    values = {
        name: getattr(args, name) for _, name, _, _ in _sim_options() if getattr(args, name) is not None
    }
    if args.motion_noise is not None:
        values.setdefault("motion_noise_trans", args.motion_noise)
        values.setdefault("motion_noise_rot", args.motion_noise)
    return params_from_dict(SimParams, values)


def frames_from_args(args: argparse.Namespace) -> Frames:
    """The :class:`Frames` of parsed arguments (unset options keep their defaults)."""
    values = {
        name: getattr(args, name) for _, name, _, _ in _frame_options() if getattr(args, name) is not None
    }
    return params_from_dict(Frames, values)


def write_cone_run(args: argparse.Namespace, field_map: FieldMap, params: SimParams, frames: Frames) -> int:
    """The cone-camera world of the paper: simulate the run of ``args`` and write its bag; returns its steps."""
    options: dict[str, Any] = {}
    if args.start is not None:
        options["start"] = (args.start[0], args.start[1], math.radians(args.start[2]))
    if args.kidnap_step is not None:
        if args.scenario != "kidnap":
            raise VizlocError("--kidnap-step: only for --scenario kidnap")
        options["kidnap_step"] = args.kidnap_step
    steps = simulate(field_map, args.scenario, params, args.seed, args.steps, **options)
    write_simulation_bag(
        args.output,
        steps,
        field_map,
        map_ref=str(args.map),
        params=params,
        scenario=str(args.scenario),
        seed=args.seed,
        frames=frames,
        overwrite=args.overwrite,
    )
    return len(steps)


#: The worlds a bag can be simulated in: name -> the function that simulates and writes the run.
WORLDS: dict[str, Callable[[argparse.Namespace, FieldMap, SimParams, Frames], int]] = {
    "cone": write_cone_run,
    "mujoco": write_mujoco_run,
}


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status (1 with a one-line error on bad input)."""
    args = build_parser().parse_args(argv)
    try:
        if args.output.exists() and not args.overwrite:
            raise VizlocError(f"{args.output}: already exists (use --overwrite to replace it)")
        params = params_from_args(args)
        frames = frames_from_args(args)
        field_map = load_map(args.map)
        n_steps = WORLDS[args.world](args, field_map, params, frames)
    except VizlocError as error:
        print(f"make_bag: error: {error}", file=sys.stderr)
        return 1
    print(
        f"make_bag: wrote {args.output} ({n_steps} steps, {args.scenario} on {field_map.name}, seed {args.seed})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
