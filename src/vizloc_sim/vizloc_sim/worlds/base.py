"""The small interface every world answers, and the one loop that drives a scenario through it.

A *world* holds a robot on a field: :meth:`World.reset` puts it at a start pose, :meth:`World.step`
executes one scenario command ``(forward metres, rotation radians)`` (drive, then turn; counter-
clockwise positive; :mod:`vizloc_sim.simulator`'s step model), :meth:`World.teleport` carries it
elsewhere unseen by its odometry (the kidnap), and :meth:`World.observe` gives what its sensors
say now: odometry, the true pose and the camera's image. The cone-camera world of the paper
(:class:`~vizloc_sim.worlds.cone.ConeWorld`, images ``(W,) uint8`` colour ids) and the MuJoCo
world (:class:`~vizloc_sim.worlds.mujoco_world.MujocoWorld`, images ``(H, W, 3) uint8`` RGB)
both do, so the tools and nodes choose a world by name and drive it with :func:`drive`.

:func:`drive` is :func:`vizloc_sim.simulator.run`'s loop with the world taken out: the same
scenarios (their policies look at the true pose the world reports), the same seeding (the
scenario's stream is ``SeedSequence(seed).spawn(3)[0]``; the world derives its own streams from
the seed on reset), the same stamps ``t0_ns + k period``. Driving the cone world gives
:func:`~vizloc_sim.simulator.simulate`'s steps exactly.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from vizloc_msgs_py.map_model import FieldMap
from vizloc_sim.simulator import (
    T0_NS,
    ScenarioError,
    SimParams,
    _check_on_field,
    _make_policy,
    _Policy,
)

__all__ = ["Observation", "Policy", "World", "WorldStep", "drive", "start_scenario"]

#: A scenario: its start pose, then one command (or a kidnap) per step given the true pose.
Policy = _Policy


@dataclass(frozen=True)
class Observation:
    """What a world's sensors say: odometry ``(3,)`` (``odom`` frame, from ``(0, 0, 0)`` at reset),
    the true pose ``(3,)`` (``map`` frame, theta in (-pi, pi]) and the image (world-specific)."""

    odom: np.ndarray
    truth: np.ndarray
    image: np.ndarray


class World(Protocol):
    """A robot on a field, driven by scenario commands (module docstring)."""

    def reset(self, start: np.ndarray, seed: int) -> None:
        """Put the robot at ``start (3,)``, odometry at ``(0, 0, 0)``; random streams from ``seed``."""

    def step(self, command: tuple[float, float]) -> None:
        """Execute ``(forward metres, rotation radians)``: drive, then turn."""

    def teleport(self, pose: np.ndarray) -> None:
        """Carry the robot to ``pose (3,)``; the odometry does not see it."""

    def observe(self) -> Observation:
        """The sensors now (call once per step: a world may draw its image noise here)."""


@dataclass(frozen=True)
class WorldStep:
    """One step of a driven world: the command executed before the image, and what was observed.

    The fields of :class:`vizloc_sim.simulator.Step`; ``image`` is the world's own kind.
    """

    index: int
    stamp_ns: int
    command: tuple[float, float]
    odom: np.ndarray
    truth: np.ndarray
    image: np.ndarray
    kidnapped: bool = False


def start_scenario(
    field_map: FieldMap,
    scenario: str | Path,
    seed: int,
    steps: int | None,
    sim_params: SimParams | None,
    scenario_options: dict[str, Any],
) -> tuple[Policy, np.ndarray]:
    """The scenario's policy from ``seed`` and its start pose ``(3,)``: :func:`drive`'s set-up (its
    checks and seeding), for a loop of another shape (the MuJoCo world's stream)."""
    sim_params = SimParams() if sim_params is None else sim_params
    if steps is not None and (isinstance(steps, bool) or int(steps) != steps or steps < 1):
        raise ScenarioError(f"steps: must be a positive integer, got {steps!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ScenarioError(f"seed: must be a non-negative integer, got {seed!r}")
    if 2 * sim_params.field_margin >= min(field_map.width, field_map.height):
        raise ScenarioError(
            f"field_margin: {sim_params.field_margin:g} m leaves no room on map {field_map.name}"
        )
    scenario_ss = np.random.SeedSequence(int(seed)).spawn(3)[0]
    rng_scenario = np.random.default_rng(scenario_ss)
    policy = _make_policy(
        field_map, scenario, sim_params, rng_scenario, steps=steps, options=scenario_options
    )
    truth = np.asarray(policy.start(), dtype=np.float64)
    _check_on_field(truth, field_map, sim_params.field_margin, f"scenario {scenario}: start pose")
    return policy, truth


def drive(
    world: World,
    field_map: FieldMap,
    scenario: str | Path,
    seed: int,
    steps: int | None = None,
    *,
    period: float,
    sim_params: SimParams | None = None,
    t0_ns: int = T0_NS,
    **scenario_options: Any,
) -> Iterator[WorldStep]:
    """Run ``scenario`` in ``world`` from ``seed``, one :class:`WorldStep` per image.

    steps : images including step 0; None = the scenario's natural length
    period : simulated seconds between two images (the stamps)
    sim_params : what the scenarios read of the cone simulator's parameters (``field_margin``, and
        the cone camera ``paper`` uses to decide when it has seen a new beacon); default ``SimParams()``

    Raises :class:`~vizloc_sim.simulator.ScenarioError` on a bad scenario, option or start pose.
    """
    sim_params = SimParams() if sim_params is None else sim_params
    policy, truth = start_scenario(field_map, scenario, seed, steps, sim_params, scenario_options)
    period_ns = round(period * 1e9)
    world.reset(truth, int(seed))
    index = 0
    while True:
        command = (0.0, 0.0)
        kidnapped = False
        if index > 0:
            carried = policy.teleport(index, truth)
            if carried is not None:
                _check_on_field(carried, field_map, sim_params.field_margin, "kidnap_pose")
                world.teleport(np.asarray(carried, dtype=np.float64))
                kidnapped = True
            else:
                command = policy.command(index, truth)
                world.step(command)
        seen = world.observe()
        truth = seen.truth
        policy.observed(index, truth)
        yield WorldStep(
            index=index,
            stamp_ns=int(t0_ns) + index * period_ns,
            command=(float(command[0]), float(command[1])),
            odom=seen.odom.copy(),
            truth=truth.copy(),
            image=seen.image,
            kidnapped=kidnapped,
        )
        index += 1
        if (steps is not None and index >= steps) or (steps is None and policy.finished(index - 1)):
            return
