"""The camera conditions: MuJoCo walks seen through the rendered camera, the beacon detector and
both best localizers on its rows (issue 30's goals). ROS-free, and ``vizloc_vision`` is imported
only where a bag is made or scored.

A camera condition (:class:`~vizloc_sim.experiments.conditions.CameraWorld`) records, per seed
``s`` and once for every job of that seed (:func:`camera_bag`, under a file lock in the run's work
directory), up to three bags:

- ``walk``: the MuJoCo walk of ``make_bag --world mujoco --map M --scenario random_walk --seed s
  --steps N`` (rendered images, wheel-encoder odometry, the physics' own motion noise), under the
  world's lighting, with its orange balls placed by ``numpy.random.default_rng(s + 7919)``;
- ``detector``: ``detect_bag walk --out detector``, the detector's 80-pixel rows beside everything
  of ``walk``, the row camera recorded as ``camera.*``;
- ``ideal``: :func:`vizloc_vision.ros.ideal_rows.ideal_bag` of ``detector``, each row replaced by
  the ideal row of the true pose; the same ``/odom``.

The localizers read the rows and ``/odom`` of ``detector`` or ``ideal`` with the camera those rows
obey, and are scored against the bag's ``/ground_truth`` (the runner's bag path); the ``detector``
method runs the detector over ``walk`` and scores it against the true bearings
(:func:`vizloc_vision.ros.score_bag.score_bag`: median bearing error, recall of the beacons in view,
false beacons). :data:`LIGHTING` names the worlds of the detector's goals; :func:`renderer_unavailable`
says in one line why these conditions cannot run on a machine.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import io
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments.conditions import CameraWorld, Condition

__all__ = [
    "BALL_SEED_OFFSET",
    "LIGHTING",
    "STAGES",
    "camera_bag",
    "renderer_unavailable",
    "score_detector",
]

#: The worlds of the detector's goals, by name: the default light, x0.5, x1.5, a warm tint, and
#: three orange balls on the floor (a beacon colour, not beacon-shaped).
LIGHTING: dict[str, CameraWorld] = {
    "default": CameraWorld(),
    "light x0.5": CameraWorld(light=0.5),
    "light x1.5": CameraWorld(light=1.5),
    "warm tint": CameraWorld(tint=(1.2, 1.0, 0.7)),
    "orange balls": CameraWorld(balls=3),
}

#: The balls of seed ``s`` come from ``numpy.random.default_rng(s + BALL_SEED_OFFSET)``.
BALL_SEED_OFFSET = 7919

#: The bags of a seed, each made from the one before.
STAGES = ("walk", "detector", "ideal")


def _mujoco_params(world: CameraWorld) -> Any:
    """The MuJoCo world's parameters under ``world``'s lighting (the defaults otherwise)."""
    from vizloc_sim.worlds.mujoco_world import MujocoParams

    base = MujocoParams()
    r, g, b = world.tint
    model = dataclasses.replace(base.model, light=world.light, tint_r=r, tint_g=g, tint_b=b)
    return dataclasses.replace(base, model=model)


def _balls(world: CameraWorld, map_spec: str, seed: int) -> tuple[Any, ...]:
    """The orange balls of seed ``seed``: uniform on the field, 30 cm from its edges."""
    from vizloc_msgs_py.map_model import load_map
    from vizloc_sim.worlds.mjcf import Ball

    if not world.balls:
        return ()
    field = load_map(map_spec)
    rng = np.random.default_rng(seed + BALL_SEED_OFFSET)
    return tuple(
        Ball(float(rng.uniform(0.3, field.width - 0.3)), float(rng.uniform(0.3, field.height - 0.3)))
        for _ in range(world.balls)
    )


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` (created) for the ``with`` block: one process records a seed."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _record(stage: str, condition: Condition, world: CameraWorld, seed: int, steps: int, base: Path) -> None:
    """Write the bag ``base/stage`` from the stage before it (see the module docstring)."""
    if stage == "walk":
        from vizloc_sim.tools.mujoco_bags import make_mujoco_bag

        make_mujoco_bag(
            base / "walk",
            condition.map_spec,
            condition.scenario,
            seed,
            steps,
            params=_mujoco_params(world),
            balls=_balls(world, condition.map_spec, seed),
            overwrite=True,
        )
    elif stage == "detector":
        import cv2

        from vizloc_vision.ros.detect_bag import detect_bag

        cv2.setNumThreads(1)
        result = detect_bag(base / "walk", base / "detector", overwrite=True)
        if not result.rows:
            raise VizlocError(f"{base / 'walk'}: the detector made no rows of its {result.images} images")
    else:
        from vizloc_vision.ros.ideal_rows import ideal_bag

        ideal_bag(base / "detector", base / "ideal")


def camera_bag(condition: Condition, seed: int, steps: int, workdir: str | Path, stage: str) -> Path:
    """The bag ``stage`` (:data:`STAGES`) of seed ``seed`` of a camera condition in ``workdir``,
    recorded (with the stages before it) by the first job that asks, read by the others."""
    world = condition.camera_world
    if world is None:
        raise VizlocError(f"condition {condition.name}: not a camera condition")
    if stage not in STAGES:
        raise VizlocError(f"camera bag: stage must be one of {', '.join(STAGES)}, got {stage!r}")
    base = Path(workdir) / world.bag_name(condition.map_spec, seed, steps)
    for step in STAGES[: STAGES.index(stage) + 1]:
        done = base / f"{step}.done"
        if done.exists():
            continue
        with _locked(base / f"{step}.lock"):
            if not done.exists():
                _record(step, condition, world, seed, steps, base)
                done.touch()
    return base / stage


def score_detector(bag: str | Path, colours: str | None = None) -> Any:
    """The detector over a camera bag's images, scored against its ground truth: a
    :class:`vizloc_vision.evaluation.DetectionScore`."""
    import cv2

    from vizloc_vision.ros.score_bag import score_bag

    cv2.setNumThreads(1)
    return score_bag(bag, colours)


def renderer_unavailable(map_spec: str = "robocup") -> str | None:
    """None where the camera conditions can run here, else why not, in one line (no vizloc_vision,
    no MuJoCo, no offscreen rendering: the MuJoCo world's own refusal, naming what to install)."""
    try:
        import vizloc_vision.ros.score_bag  # noqa: F401  (the detector and its bag tools)
    except ImportError as error:
        return f"the camera front end does not import ({error}): build the workspace with vizloc_vision"
    from vizloc_msgs_py.map_model import load_map
    from vizloc_sim.worlds.errors import NoRendererError
    from vizloc_sim.worlds.mujoco_world import MujocoWorld

    try:
        with contextlib.redirect_stderr(io.StringIO()):
            MujocoWorld(load_map(map_spec)).close()
    except NoRendererError as error:
        return str(error)
    return None
