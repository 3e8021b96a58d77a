"""The worlds' tests render offscreen through EGL: MuJoCo reads MUJOCO_GL when it is first imported,
so it is set before any test module imports it (the world sets the same default itself)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
