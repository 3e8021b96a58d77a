"""The reference bags of ``bags/``: ``python -m vizloc_sim.tools.reference_bags --out bags`` (``make bags``).

Each entry of :data:`REFERENCE_BAGS` is the ``make_bag`` command line of one bag, so
``bags/README.md`` can print the exact command that regenerates each bag, and this module
runs them all. Regeneration is deterministic: the same messages, byte for byte.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.tools import make_bag
from vizloc_sim.tools.mujoco_bags import REFERENCE_ARGUMENTS

__all__ = ["MUJOCO_BAGS", "REFERENCE_BAGS", "command_line", "main"]

#: The paper's "realistic" sensor noise (section 4): P_offset = 0.2, P_mutation = 0.001.
_IMAGE_NOISE = "--image-noise.p-offset 0.2 --image-noise.p-mutation 0.001"

#: name -> (what it is, make_bag arguments after the output path)
REFERENCE_BAGS: dict[str, tuple[str, list[str]]] = {
    name: (what, shlex.split(arguments))
    for name, what, arguments in [
        (
            "fig2",
            "The paper's Fig. 2 run on robocup (observe, forward 0.50 m, 45 degree turn until the next "
            "beacon is seen: steps 0-2), continued in the same pattern to 30 steps; 10% motion noise, "
            "noise-free images",
            "--map robocup --scenario paper --seed 1 --steps 30 --motion-noise 0.1",
        ),
        (
            "walk_noise10",
            "Random walk on robocup, 10% motion noise (MCL's tolerated level), P_offset 0.2, P_mutation 0.001",
            f"--map robocup --scenario random_walk --seed 2 --steps 50 --motion-noise 0.1 {_IMAGE_NOISE}",
        ),
        (
            "walk_noise30",
            "Random walk on robocup, 30% motion noise (Bayes' tolerated level), P_offset 0.2, P_mutation 0.001",
            f"--map robocup --scenario random_walk --seed 2 --steps 50 --motion-noise 0.3 {_IMAGE_NOISE}",
        ),
        (
            "symmetric",
            "Random walk on robocup_symmetric (bottom-up symmetric colours), 10% motion noise, image noise",
            f"--map robocup_symmetric --scenario random_walk --seed 3 --steps 50 --motion-noise 0.1 {_IMAGE_NOISE}",
        ),
        (
            "few_beacons",
            "Random walk on robocup_few (6 beacons), 10% motion noise, image noise",
            f"--map robocup_few --scenario random_walk --seed 4 --steps 50 --motion-noise 0.1 {_IMAGE_NOISE}",
        ),
        (
            "large",
            "Random walk on the large 5.80 m x 4.80 m map, 10% motion noise, image noise",
            f"--map large --scenario random_walk --seed 5 --steps 60 --motion-noise 0.1 {_IMAGE_NOISE}",
        ),
        (
            "kidnap",
            "Random walk on robocup, the robot carried elsewhere at step 30 (odometry does not show it), "
            "10% motion noise, image noise",
            f"--map robocup --scenario kidnap --seed 6 --steps 60 --kidnap-step 30 --motion-noise 0.1 {_IMAGE_NOISE}",
        ),
    ]
}
REFERENCE_BAGS["mujoco_walk"] = (
    "The MuJoCo world (physics, rendered 320 x 240 rgb8 camera images with their camera_info): a "
    "12-step random walk on robocup; the wheel-encoder odometry and the physics' true pose",
    list(REFERENCE_ARGUMENTS),
)

#: The reference bags of the MuJoCo world (the others are the cone-camera world's).
MUJOCO_BAGS = frozenset(
    name for name, (_, arguments) in REFERENCE_BAGS.items() if arguments[:2] == ["--world", "mujoco"]
)


def command_line(name: str, out: str | Path = "bags") -> str:
    """The shell command that regenerates reference bag ``name`` under ``out``."""
    _, arguments = REFERENCE_BAGS[name]
    return shlex.join(["make_bag", str(Path(out) / name), *arguments, "--overwrite"])


def main(argv: list[str] | None = None) -> int:
    """Regenerate the reference bags (all, or those named) under ``--out``."""
    parser = argparse.ArgumentParser(prog="python -m vizloc_sim.tools.reference_bags", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("bags"), help="Directory to write the bags into.")
    parser.add_argument(
        "names", nargs="*", choices=[[], *REFERENCE_BAGS], help="Bags to write (default all)."
    )
    args = parser.parse_args(argv)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        print(f"reference_bags: error: {args.out}: {error.strerror}", file=sys.stderr)
        return 1
    for name in args.names or REFERENCE_BAGS:
        _, arguments = REFERENCE_BAGS[name]
        status = make_bag.main([str(args.out / name), *arguments, "--overwrite"])
        if status != 0:
            return status
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except VizlocError as error:  # pragma: no cover - make_bag reports its own errors
        print(f"reference_bags: error: {error}", file=sys.stderr)
        sys.exit(1)
