"""The MuJoCo world: a wheeled robot with a camera on a physical field, stepped and rendered.

ROS-free (numpy, :mod:`mujoco` imported lazily, only when a world is built: nothing else of vizloc
needs MuJoCo). The model is :func:`~vizloc_sim.worlds.mjcf.build_mjcf`'s; this module drives it.

A command ``(forward, rotation)`` is executed as a motor controller would: the two wheels'
position servos follow setpoints that turn both wheels ``forward / R`` (drive), then the wheels
``-/+ rotation b / (2 R)`` (turn in place), each phase a minimum-jerk profile
(``10 s^3 - 15 s^4 + 6 s^5``) as long as :attr:`MujocoParams.max_speed` and ``max_accel`` ask; the
profiles are sped up to fit the step's ``period`` less ``settle`` (the robot then stands still
until the image). The servos are torque-limited and the wheels' grip finite, so the robot's
motion is the physics': the wheels slip when accelerating and turning, the caster drags.

Odometry integrates the wheel joints' angles (the encoders) every ``control_period`` with the
nominal wheel radius and separation (:func:`~vizloc_sim.worlds.odometry.integrate_wheels`), so it
drifts as a real robot's does, by slip, not by a noise we choose. Ground truth is the physics'
pose of ``base_link`` (the robot body's frame: on the floor between the wheels). The image is
rendered offscreen (``MUJOCO_GL=egl`` unless set otherwise), ``(H, W, 3) uint8`` RGB, row 0 at
the top, from the camera ``camera_height`` above ``base_link``, level, looking ahead.

Determinism: MuJoCo's stepping and the renderer are deterministic on one machine and build; a
run depends on the seed only through the scenario's draws (start pose, commands), so the same
seed gives the same frames.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType, TracebackType
from typing import Any

import numpy as np

from vizloc_msgs_py.geometry import wrap_angle
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.params import check_ranges, param
from vizloc_msgs_py.pinhole import intrinsics
from vizloc_sim.simulator import T0_NS
from vizloc_sim.worlds.base import Observation, WorldStep, drive
from vizloc_sim.worlds.errors import NoRendererError, WorldError
from vizloc_sim.worlds.mjcf import Ball, WorldModel, build_mjcf
from vizloc_sim.worlds.odometry import integrate_wheels

__all__ = ["INSTALL_HINT", "MujocoParams", "MujocoWorld", "import_mujoco", "min_jerk", "run"]

#: What to install where offscreen rendering fails (the refusal's last words).
INSTALL_HINT = (
    "install EGL (Debian/Ubuntu: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) "
    "or set MUJOCO_GL to a backend this machine has"
)
_SETTLE_AT_RESET = 0.3  # seconds of physics letting the robot come to rest on the floor


@dataclass(frozen=True)
class MujocoParams:
    """Parameters of the MuJoCo world's runs: the model, and how commands are executed."""

    period: float = param(
        2.0, "Simulated time of one step (motion, then standing still, then the image), s.", 0.05, 3600.0
    )
    settle: float = param(0.3, "Time the robot stands still before each image, seconds.", 0.0, 10.0)
    max_speed: float = param(0.35, "Top wheel-rim speed of a motion's setpoint profile, m/s.", 0.01, 10.0)
    max_accel: float = param(
        1.0, "Top wheel-rim acceleration of a motion's setpoint profile, m/s^2.", 0.01, 100.0
    )
    control_period: float = param(
        0.01, "Period of the wheel controller and of the odometry, seconds.", 1e-4, 0.1
    )
    model: WorldModel = field(default_factory=WorldModel)

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.settle >= self.period:
            raise WorldError(f"settle: must be shorter than period {self.period:g} s, got {self.settle:g}")
        ticks = self.control_period / self.model.timestep
        if abs(ticks - round(ticks)) > 1e-6:
            raise WorldError(
                f"control_period: must be a whole number of model.timestep {self.model.timestep:g} s, "
                f"got {self.control_period:g}"
            )

    def camera_matrix(self) -> np.ndarray:
        """The camera matrix ``(3, 3)`` of the rendered images (principal point at the centre)."""
        return intrinsics(self.model.width, self.model.height, self.model.fov)


def _one_line(error: BaseException) -> str:
    text = " ".join(str(error).split())
    return f"{type(error).__name__}: {text[:160]}" if text else type(error).__name__


def import_mujoco() -> ModuleType:
    """The :mod:`mujoco` module, with ``MUJOCO_GL=egl`` unless set; :class:`NoRendererError`
    (one line) when it is not installed or its GL backend does not load."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import mujoco  # type: ignore[import-untyped]
    except ModuleNotFoundError:
        raise NoRendererError(
            "MuJoCo world: the mujoco package is not installed (pip install the mujoco of requirements.txt)"
        ) from None
    except Exception as error:  # mujoco's GL set-up raises RuntimeError or ImportError at import
        raise NoRendererError(
            f"MuJoCo world: mujoco does not load with MUJOCO_GL={os.environ['MUJOCO_GL']} "
            f"({_one_line(error)}); {INSTALL_HINT}"
        ) from None
    module: ModuleType = mujoco
    return module


def min_jerk(s: np.ndarray | float) -> np.ndarray:
    """The minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5`` of ``s`` clipped to [0, 1] (0 -> 0, 1 -> 1)."""
    s = np.clip(np.asarray(s, dtype=np.float64), 0.0, 1.0)
    out: np.ndarray = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    return out


def _profile_time(travel: float, params: MujocoParams) -> float:
    """The duration of a minimum-jerk move of ``travel`` metres of wheel rim within the speed and
    acceleration limits (peak speed ``1.875 d / T``, peak acceleration ``5.7735 d / T^2``)."""
    d = abs(travel)
    if d == 0.0:
        return 0.0
    return max(1.875 * d / params.max_speed, math.sqrt(5.7735 * d / params.max_accel))


class MujocoWorld:
    """The MuJoCo world on a map (a :class:`~vizloc_sim.worlds.base.World`); close it when done
    (or use it as a context manager), it holds an offscreen GL context.

    Raises :class:`NoRendererError` (one line, naming what to install) when this machine
    cannot render offscreen.
    """

    def __init__(
        self, field_map: FieldMap, params: MujocoParams = MujocoParams(), balls: Sequence[Ball] = ()
    ) -> None:
        self.field = field_map
        self.params = params
        self.mujoco = import_mujoco()
        mj = self.mujoco
        self.xml = build_mjcf(field_map, params.model, balls=balls)
        self.model = mj.MjModel.from_xml_string(self.xml)
        self.data = mj.MjData(self.model)
        try:
            self._renderer = mj.Renderer(self.model, params.model.height, params.model.width)
        except Exception as error:  # EGL/OSMesa/GLFW failures surface as several types
            raise NoRendererError(
                f"MuJoCo world: cannot render offscreen with MUJOCO_GL={os.environ.get('MUJOCO_GL')} "
                f"({_one_line(error)}); {INSTALL_HINT}"
            ) from None
        self._body = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, "robot")
        self._camera = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_CAMERA, "camera")
        joint = self.model.joint
        self._free = int(joint("robot").qposadr[0])
        self._free_v = int(joint("robot").dofadr[0])
        self._wheels = np.array([joint("wheel_left").qposadr[0], joint("wheel_right").qposadr[0]])
        self._nstep = round(params.control_period / params.model.timestep)
        self._setpoint = np.zeros(2)
        self._encoders = np.zeros(2)
        self._odom = np.zeros(3)

    # -- the World interface ----------------------------------------------------------------------

    def reset(self, start: np.ndarray, seed: int = 0) -> None:
        """Put the robot at rest at ``start``; odometry ``(0, 0, 0)``. ``seed`` is unused: the
        physics has no randomness of its own."""
        mj = self.mujoco
        mj.mj_resetData(self.model, self.data)
        self._place(np.asarray(start, dtype=np.float64))
        self._setpoint = self.data.qpos[self._wheels].copy()
        self.data.ctrl[:] = self._setpoint
        mj.mj_step(self.model, self.data, nstep=round(_SETTLE_AT_RESET / self.params.model.timestep))
        self._encoders = self.data.qpos[self._wheels].copy()
        self._odom = np.zeros(3)

    def step(self, command: tuple[float, float]) -> None:
        """Execute ``(forward metres, rotation radians)``, drive then turn, in ``period`` seconds."""
        p = self.params
        m = p.model
        forward, rotation = float(command[0]), float(command[1])
        turn_travel = rotation * m.wheel_separation / 2.0
        t_drive, t_turn = _profile_time(forward, p), _profile_time(turn_travel, p)
        moving = p.period - p.settle
        if t_drive + t_turn > moving:
            scale = moving / (t_drive + t_turn)
            t_drive, t_turn = t_drive * scale, t_turn * scale
        ticks = round(p.period / p.control_period)
        base = self._setpoint.copy()
        drive_angle = forward / m.wheel_radius
        turn_angle = turn_travel / m.wheel_radius
        for k in range(1, ticks + 1):
            t = k * p.control_period
            s_drive = 1.0 if t_drive == 0.0 else float(min_jerk(t / t_drive))
            s_turn = 1.0 if t_turn == 0.0 else float(min_jerk((t - t_drive) / t_turn))
            wheel = drive_angle * s_drive
            self._setpoint = base + np.array([wheel - turn_angle * s_turn, wheel + turn_angle * s_turn])
            self._tick()

    def teleport(self, pose: np.ndarray) -> None:
        """Carry the robot to ``pose`` at rest (the kidnap); the odometry does not see it."""
        self._place(np.asarray(pose, dtype=np.float64))
        self.mujoco.mj_forward(self.model, self.data)

    def observe(self) -> Observation:
        """Odometry, the physics' pose of ``base_link`` and the rendered image ``(H, W, 3) uint8``."""
        return Observation(self._odom.copy(), self.truth(), self.render())

    # -- sensors ----------------------------------------------------------------------------------

    def truth(self) -> np.ndarray:
        """The pose ``(x, y, theta)`` of ``base_link`` in the map frame, from the physics."""
        xpos = self.data.xpos[self._body]
        w, x, y, z = self.data.xquat[self._body]
        theta = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return np.array([float(xpos[0]), float(xpos[1]), float(wrap_angle(theta))])

    def render(self) -> np.ndarray:
        """The camera's image now, ``(H, W, 3) uint8`` RGB, row 0 at the top."""
        self._renderer.update_scene(self.data, camera=self._camera)
        image: np.ndarray = self._renderer.render().copy()
        return image

    # -- internals --------------------------------------------------------------------------------

    def _place(self, pose: np.ndarray) -> None:
        a = self._free
        self.data.qpos[a : a + 3] = (pose[0], pose[1], 0.0)
        half = 0.5 * float(pose[2])
        self.data.qpos[a + 3 : a + 7] = (math.cos(half), 0.0, 0.0, math.sin(half))
        self.data.qvel[self._free_v : self._free_v + 6] = 0.0

    def _tick(self) -> None:
        """One control period: the servos' setpoints, physics, then the encoders into the odometry."""
        self.data.ctrl[:] = self._setpoint
        self.mujoco.mj_step(self.model, self.data, nstep=self._nstep)
        encoders = self.data.qpos[self._wheels].copy()
        d_left, d_right = encoders - self._encoders
        self._encoders = encoders
        m = self.params.model
        self._odom = integrate_wheels(
            self._odom, float(d_left), float(d_right), m.wheel_radius, m.wheel_separation
        )

    def close(self) -> None:
        """Free the renderer's GL context (idempotent)."""
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            self._renderer = None

    def __enter__(self) -> MujocoWorld:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


def run(
    field_map: FieldMap,
    scenario: str | Path,
    params: MujocoParams,
    seed: int,
    steps: int | None = None,
    *,
    balls: Sequence[Ball] = (),
    t0_ns: int = T0_NS,
    **scenario_options: Any,
) -> Iterator[WorldStep]:
    """The steps of ``scenario`` in the MuJoCo world on ``field_map`` from ``seed`` (as
    :func:`vizloc_sim.simulator.run` for the cone world; the same scenarios and options)."""
    with MujocoWorld(field_map, params, balls) as world:
        yield from drive(
            world,
            field_map,
            scenario,
            seed,
            steps,
            period=params.period,
            t0_ns=t0_ns,
            **scenario_options,
        )
