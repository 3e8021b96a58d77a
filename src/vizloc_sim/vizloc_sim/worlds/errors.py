"""Errors of the worlds (one-line messages, as every vizloc error)."""

from __future__ import annotations

from vizloc_msgs_py.errors import VizlocError

__all__ = ["NoRendererError", "WorldError"]


class WorldError(VizlocError):
    """A world cannot be built or driven as asked."""


class NoRendererError(WorldError):
    """The MuJoCo world cannot render offscreen on this machine (no EGL, no mujoco); says what to install."""
