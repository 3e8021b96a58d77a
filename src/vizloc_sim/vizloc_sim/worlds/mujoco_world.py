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

:func:`stream` runs a scenario continuously instead (a live camera's view): each command as soon
as the previous one ends, its profiles at the speed limits, the odometry at every control tick and
the camera's frames at :attr:`StreamParams.camera_rate` of simulated time while the robot moves.
The stepping mode (:func:`run`, :meth:`MujocoWorld.step`) is unchanged by it.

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
from vizloc_sim.simulator import T0_NS, SimParams, _check_on_field
from vizloc_sim.worlds.base import Observation, WorldStep, drive, start_scenario
from vizloc_sim.worlds.errors import NoRendererError, WorldError
from vizloc_sim.worlds.mjcf import Ball, WorldModel, build_mjcf
from vizloc_sim.worlds.odometry import integrate_wheels

__all__ = [
    "INSTALL_HINT",
    "MujocoParams",
    "MujocoWorld",
    "OdometrySample",
    "StreamParams",
    "import_mujoco",
    "min_jerk",
    "run",
    "stream",
]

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


@dataclass(frozen=True)
class StreamParams:
    """How the MuJoCo world streams (:func:`stream`): the robot drives its commands one after the
    other and the camera takes frames at a rate of its own while it moves."""

    camera_rate: float = param(30.0, "Camera frames per second of simulated time, Hz.", 0.01, 1000.0)
    samples: int = param(
        0,
        "Multisample anti-aliasing of the streamed renders (the stepping mode's model renders with 4; "
        "0 is some 3x faster on a software renderer).",
        0,
        16,
    )


@dataclass(frozen=True)
class OdometrySample:
    """A control tick of a streamed run without a frame: the wheel odometry ``(3,)`` and the
    physics' pose ``(3,)`` at ``stamp_ns``."""

    stamp_ns: int
    odom: np.ndarray
    truth: np.ndarray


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
        self,
        field_map: FieldMap,
        params: MujocoParams = MujocoParams(),
        balls: Sequence[Ball] = (),
        *,
        samples: int | None = None,
    ) -> None:
        """``samples``: the renderer's multisample anti-aliasing (None: the model's, 4)."""
        self.field = field_map
        self.params = params
        self.mujoco = import_mujoco()
        mj = self.mujoco
        self.xml = build_mjcf(field_map, params.model, balls=balls)
        self.model = mj.MjModel.from_xml_string(self.xml)
        if samples is not None:
            self.model.vis.quality.offsamples = int(samples)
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
        for _ in self.motion(command, p.period - p.settle, round(p.period / p.control_period)):
            pass

    def motion(
        self, command: tuple[float, float], moving: float | None = None, ticks: int | None = None
    ) -> Iterator[int]:
        """Execute ``command`` one control period at a time, yielding the tick's number (1, 2, ...)
        after each: the drive's, then the turn's minimum-jerk profile at the speed limits, sped up to
        fit ``moving`` seconds where given, over ``ticks`` control periods (default: until both
        profiles end, at least one). :meth:`step` is this with the step's ``period`` and ``settle``."""
        p = self.params
        m = p.model
        forward, rotation = float(command[0]), float(command[1])
        turn_travel = rotation * m.wheel_separation / 2.0
        t_drive, t_turn = _profile_time(forward, p), _profile_time(turn_travel, p)
        if moving is not None and t_drive + t_turn > moving:
            scale = moving / (t_drive + t_turn)
            t_drive, t_turn = t_drive * scale, t_turn * scale
        if ticks is None:
            ticks = max(1, math.ceil((t_drive + t_turn) / p.control_period - 1e-9))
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
            yield k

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


class _Streaming:
    """The events of a streamed run of ``world`` (see :func:`stream`): each control tick an
    :class:`OdometrySample`, or a frame (a :class:`WorldStep` of the frame's index) at the tick
    nearest each ``1 / camera_rate``."""

    def __init__(self, world: MujocoWorld, stream_params: StreamParams, t0_ns: int) -> None:
        self.world = world
        self.t0_ns = int(t0_ns)
        self.tick_ns = round(world.params.control_period * 1e9)
        self.ticks_per_frame = 1.0 / (stream_params.camera_rate * world.params.control_period)
        self.tick = 0
        self.frame = 0
        self.kidnapped = False
        self.command = (0.0, 0.0)

    def now(self) -> OdometrySample | WorldStep:
        """The event of the current tick: a frame where one is due, else an odometry sample."""
        stamp = self.t0_ns + self.tick * self.tick_ns
        odom, truth = self.world._odom.copy(), self.world.truth()
        if self.tick < round(self.frame * self.ticks_per_frame):
            return OdometrySample(stamp, odom, truth)
        image = self.world.render()
        event = WorldStep(self.frame, stamp, self.command, odom, truth, image, kidnapped=self.kidnapped)
        self.kidnapped = False
        self.frame += 1
        return event

    def execute(self, command: tuple[float, float]) -> Iterator[OdometrySample | WorldStep]:
        """Drive ``command`` to its end, one event per control tick."""
        self.command = (float(command[0]), float(command[1]))
        for _ in self.world.motion(command):
            self.tick += 1
            yield self.now()


def stream(
    field_map: FieldMap,
    scenario: str | Path,
    params: MujocoParams,
    seed: int,
    steps: int | None = None,
    *,
    stream_params: StreamParams = StreamParams(),
    balls: Sequence[Ball] = (),
    t0_ns: int = T0_NS,
    **scenario_options: Any,
) -> Iterator[OdometrySample | WorldStep]:
    """``scenario`` in the MuJoCo world, streamed: its ``steps`` (step 0 included: the start, then
    one command or kidnap each, as :func:`run`'s; the same seeding and scenarios) driven one after the
    other with no pause, each command taking as long as its profiles at ``max_speed`` and
    ``max_accel`` need (no ``period``, no ``settle``), and every control tick reported as it is
    simulated, stamped ``t0_ns + k control_period``: an :class:`OdometrySample`, or where the camera
    takes a frame a :class:`WorldStep` (``index`` the frame's, from 0; ``command`` the one being
    executed; ``kidnapped`` on the first frame after a kidnap) with the odometry, the truth and the
    render of that tick. Frames are taken at the control tick nearest each ``k / camera_rate``
    (within half a control period: at 30 Hz and 10 ms, 30 or 40 ms apart, 30 Hz on average).
    After a kidnap the robot stands still until the next frame. The scenario's policy sees the true pose at the end of each command."""
    if stream_params.camera_rate * params.control_period > 1.0 + 1e-9:
        raise WorldError(
            f"camera_rate: at most one frame per control period ({1.0 / params.control_period:g} Hz), "
            f"got {stream_params.camera_rate:g}"
        )
    sim_params = SimParams()
    policy, truth = start_scenario(field_map, scenario, seed, steps, sim_params, scenario_options)
    with MujocoWorld(field_map, params, balls, samples=stream_params.samples) as world:
        world.reset(truth, int(seed))
        streaming = _Streaming(world, stream_params, t0_ns)
        yield streaming.now()
        index = 0
        while True:  # drive()'s loop, each command's ticks streamed
            policy.observed(index, truth)
            index += 1
            if (steps is not None and index >= steps) or (steps is None and policy.finished(index - 1)):
                return
            carried = policy.teleport(index, truth)
            if carried is not None:
                _check_on_field(carried, field_map, sim_params.field_margin, "kidnap_pose")
                world.teleport(np.asarray(carried, dtype=np.float64))
                streaming.kidnapped = True
                while streaming.kidnapped:  # it stands still until the camera's next frame
                    yield from streaming.execute((0.0, 0.0))
            else:
                yield from streaming.execute(policy.command(index, truth))
            truth = world.truth()
