"""The worlds a scenario runs in, behind one small interface (:mod:`vizloc_sim.worlds.base`).

- ``cone`` (:mod:`~vizloc_sim.worlds.cone`): the paper's world, actuation noise and the cone
  camera's 80-pixel row (the default, :mod:`vizloc_sim.simulator` unchanged);
- ``mujoco`` (:mod:`~vizloc_sim.worlds.mujoco_world`): a physics engine's wheeled robot with a
  rendered camera on the map's physical field (:mod:`~vizloc_sim.worlds.mjcf`), wheel-encoder
  odometry (:mod:`~vizloc_sim.worlds.odometry`). MuJoCo is imported only when such a world is built.
"""

from __future__ import annotations

from vizloc_sim.worlds.base import Observation, World, WorldStep, drive
from vizloc_sim.worlds.errors import NoRendererError, WorldError

__all__ = ["WORLDS", "NoRendererError", "Observation", "World", "WorldError", "WorldStep", "drive"]

#: The worlds by name, the default first.
WORLDS = ("cone", "mujoco")
