"""The MuJoCo world as data: one function, :func:`build_mjcf`, writes the MJCF model of a map.

Pure Python (no MuJoCo import): the XML is a string, tested as such. What it holds, in the
map frame (x, y on the floor, z up, metres):

- **field**: a green carpet (:data:`CARPET_RGB`) over the field and a ``border`` around it, a
  plane at ``z = 0``; the map's white lines, ``line_width`` wide, as thin flat boxes just above it
  (an arc or circle as a chain of chords, at most :data:`ARC_CHORD` = 2 mm from the true arc); no
  collision for the lines;
- **background**: a flat grey skybox beyond the wall, scaled and tinted as the lights are;
- **wall**: a low wall (``wall_height``, :data:`WALL_RGB`) standing on the carpet's edge, ``border``
  outside the field on every side;
- **beacons**: per map beacon a vertical cylinder of the beacon's ``radius`` and ``height``
  standing on the floor at its position, in its colour's RGB (matte), named ``beacon_<id>``;
- **robot** ``robot`` (a free body): a differential drive. ``base_link`` is the body frame: on
  the floor, midway between the two driven wheels (spheres of ``wheel_radius``,
  ``wheel_separation`` apart, hinge joints ``wheel_left`` / ``wheel_right`` about the body's y
  axis), x forward; a ball caster (a low-friction sphere) behind; a box chassis; and the camera
  ``camera`` at ``(0, 0, camera_height)`` looking along x, level, ``fovy`` the vertical field of
  view of the ``width x height`` image whose horizontal one is ``fov`` (square pixels). Each wheel
  has a position servo (``wheel_left`` / ``wheel_right`` actuators, stiffness ``servo_kp``,
  damping ``servo_kv``, torque limited to ``motor_torque``): the world drives it along a
  setpoint, as a motor controller with encoders does.

Lights: a headlight and a directional light from above, no shadows, scaled by ``light`` and
coloured by ``tint_*`` (the detector's illumination conditions).

Physics: time step ``timestep``, the implicit-in-velocity integrator; the wheels' and the caster's
own friction (``wheel_friction``, ``caster_friction``; ``priority`` 1 so they, not the carpet's,
hold in their contacts) and a stiff wheel contact (``solref`` 0.004 s: the wheels sink 6 um,
so the rolling radius is the nominal one); everything else MuJoCo's defaults.
"""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass

from vizloc_msgs_py.map_model import Arc, FieldMap
from vizloc_msgs_py.params import check_ranges, param

__all__ = ["ARC_CHORD", "CARPET_RGB", "LINE_RGB", "WALL_RGB", "Ball", "WorldModel", "build_mjcf", "fovy"]

#: The carpet's colour (a darker green than any shipped beacon's), 0-255.
CARPET_RGB = (34, 102, 46)
#: The field lines' colour, 0-255.
LINE_RGB = (245, 245, 245)
#: The wall's colour, 0-255.
WALL_RGB = (200, 200, 205)
#: The largest distance (metres) between an arc and the chords drawing it.
ARC_CHORD = 0.002
_SKY_RGB = (150, 160, 175)


@dataclass(frozen=True)
class WorldModel:
    """The physical parameters of the MuJoCo world: field, robot, camera mount and physics."""

    width: int = param(320, "Camera image width, pixels.", 8, 4096)
    height: int = param(240, "Camera image height, pixels.", 8, 4096)
    fov: float = param(math.radians(60.0), "Camera horizontal field of view, radians.", 0.01, 3.0)
    camera_height: float = param(0.20, "Height of the camera above the floor, metres.", 0.08, 2.0)
    border: float = param(0.30, "Carpet around the field, out to the wall, metres.", 0.1, 5.0)
    wall_height: float = param(0.10, "Height of the wall around the field, metres.", 0.01, 2.0)
    line_width: float = param(0.02, "Width of the white field lines, metres.", 0.001, 0.5)
    wheel_radius: float = param(0.03, "Radius of the two driven wheels, metres.", 0.01, 0.2)
    wheel_separation: float = param(0.14, "Distance between the two driven wheels, metres.", 0.05, 1.0)
    wheel_friction: float = param(0.7, "Sliding friction coefficient of the wheels on the carpet.", 0.05, 5.0)
    caster_friction: float = param(0.3, "Sliding friction coefficient of the caster on the carpet.", 0.0, 5.0)
    mass: float = param(1.2, "Mass of the chassis, kilograms (the wheels add 0.1 each).", 0.1, 100.0)
    motor_torque: float = param(0.1, "Torque limit of each wheel motor, newton metres.", 0.001, 100.0)
    servo_kp: float = param(2.0, "Stiffness of the wheel position servo, N m per radian.", 0.01, 1e4)
    servo_kv: float = param(0.08, "Damping of the wheel position servo, N m s per radian.", 0.0, 1e3)
    armature: float = param(2e-4, "Rotor inertia of each wheel motor through its gears, kg m^2.", 0.0, 1.0)
    timestep: float = param(0.002, "Physics time step, seconds.", 1e-4, 0.01)
    light: float = param(1.0, "Scale of the lights' brightness (1 = the default lighting).", 0.0, 5.0)
    tint_r: float = param(1.0, "Red factor of the lights' colour (a tint; 1 = white light).", 0.0, 2.0)
    tint_g: float = param(1.0, "Green factor of the lights' colour.", 0.0, 2.0)
    tint_b: float = param(1.0, "Blue factor of the lights' colour.", 0.0, 2.0)

    def __post_init__(self) -> None:
        check_ranges(self)

    @property
    def tint(self) -> tuple[float, float, float]:
        """The lights' colour factors ``(r, g, b)``."""
        return (self.tint_r, self.tint_g, self.tint_b)


@dataclass(frozen=True)
class Ball:
    """A ball lying on the floor (a distractor for the detector): centre ``(x, y)``, radius, RGB."""

    x: float
    y: float
    radius: float = 0.04
    rgb: tuple[int, int, int] = (255, 140, 0)


def fovy(fov: float, width: int, height: int) -> float:
    """The vertical field of view (radians) of a ``width x height`` image of horizontal ``fov``,
    square pixels: ``2 atan(tan(fov / 2) height / width)``."""
    return 2.0 * math.atan(math.tan(fov / 2.0) * height / width)


def _num(value: float) -> str:
    text = f"{value:.9g}"
    return "0" if text == "-0" else text


def _vec(*values: float) -> str:
    return " ".join(_num(v) for v in values)


def _rgba(rgb: Sequence[int], alpha: float = 1.0) -> str:
    return _vec(*(c / 255.0 for c in rgb), alpha)


def _sub(parent: ET.Element, tag: str, **attributes: str) -> ET.Element:
    return ET.SubElement(parent, tag, {k.rstrip("_"): v for k, v in attributes.items()})


def _segments(field_map: FieldMap) -> list[tuple[float, float, float, float]]:
    """The white lines as straight pieces ``(x0, y0, x1, y1)``; arcs as chords."""
    pieces: list[tuple[float, float, float, float]] = []
    for line in field_map.lines:
        if isinstance(line, Arc):
            span = line.end - line.start
            # a chord of angle a lies r (1 - cos(a / 2)) from its arc
            step = 2.0 * math.acos(max(-1.0, 1.0 - ARC_CHORD / line.radius))
            n = max(4, math.ceil(abs(span) / step))
            angles = [line.start + span * k / n for k in range(n + 1)]
            points = [
                (line.centre[0] + line.radius * math.cos(a), line.centre[1] + line.radius * math.sin(a))
                for a in angles
            ]
            pieces.extend((*a, *b) for a, b in itertools.pairwise(points))
        else:
            pieces.append((*line.start, *line.end))
    return pieces


def build_mjcf(
    field_map: FieldMap,
    model: WorldModel = WorldModel(),
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    balls: Sequence[Ball] = (),
) -> str:
    """The MJCF XML of the MuJoCo world on ``field_map`` (contents in the module docstring).

    start : the robot's pose ``(x, y, theta)`` in the model's initial state (the world moves it
        on reset)
    balls : balls lying on the floor (distractors)
    """
    root = ET.Element("mujoco", model=f"vizloc_{field_map.name}")
    _sub(root, "compiler", angle="radian", autolimits="true")
    _sub(root, "option", timestep=_num(model.timestep), integrator="implicitfast")
    visual = _sub(root, "visual")
    _sub(visual, "global", offwidth=str(model.width), offheight=str(model.height))
    _sub(visual, "quality", shadowsize="0")
    tint = model.tint
    _sub(
        visual,
        "headlight",
        ambient=_vec(*(0.4 * model.light * t for t in tint)),
        diffuse=_vec(*(0.45 * model.light * t for t in tint)),
        specular="0 0 0",
    )
    asset = _sub(root, "asset")
    # the background (the room beyond the wall) is not lit by MuJoCo: it takes the lights' scale and tint
    sky = _vec(*(min(1.0, c / 255.0 * model.light * t) for c, t in zip(_SKY_RGB, tint, strict=True)))
    _sub(
        asset,
        "texture",
        name="sky",
        type="skybox",
        builtin="flat",
        rgb1=sky,
        rgb2=sky,
        width="8",
        height="8",
    )
    _sub(asset, "material", name="carpet", rgba=_rgba(CARPET_RGB), specular="0", shininess="0")
    _sub(asset, "material", name="line", rgba=_rgba(LINE_RGB), specular="0", shininess="0")
    _sub(asset, "material", name="wall", rgba=_rgba(WALL_RGB), specular="0", shininess="0")
    colours = sorted({b.colour.name: b.colour for b in field_map.beacons}.items())
    for name, colour in colours:
        _sub(
            asset, "material", name=f"beacon_{name}", rgba=_rgba(colour.rgb), specular="0.1", shininess="0.1"
        )

    world = _sub(root, "worldbody")
    _sub(
        world,
        "light",
        name="top",
        directional="true",
        pos=_vec(field_map.width / 2, field_map.height / 2, 4.0),
        dir="0 0 -1",
        diffuse=_vec(*(0.4 * model.light * t for t in tint)),
        specular="0 0 0",
        castshadow="false",
    )
    b = model.border
    cx, cy = field_map.width / 2, field_map.height / 2
    half_x, half_y = cx + b, cy + b
    _sub(
        world,
        "geom",
        name="carpet",
        type="plane",
        pos=_vec(cx, cy, 0),
        size=_vec(half_x, half_y, 0.1),
        material="carpet",
        friction="1 0.005 0.0001",
    )
    for i, (x0, y0, x1, y1) in enumerate(_segments(field_map)):
        length = math.hypot(x1 - x0, y1 - y0)
        if length == 0.0:
            continue
        _sub(
            world,
            "geom",
            name=f"line_{i}",
            type="box",
            pos=_vec((x0 + x1) / 2, (y0 + y1) / 2, 0.0005),
            euler=_vec(0, 0, math.atan2(y1 - y0, x1 - x0)),
            size=_vec(length / 2 + model.line_width / 2, model.line_width / 2, 0.0005),
            material="line",
            contype="0",
            conaffinity="0",
        )
    t = 0.025  # wall half-thickness
    h = model.wall_height / 2
    for name, pos, size in (
        ("wall_south", (cx, -b - t, h), (half_x + 2 * t, t, h)),
        ("wall_north", (cx, field_map.height + b + t, h), (half_x + 2 * t, t, h)),
        ("wall_west", (-b - t, cy, h), (t, half_y, h)),
        ("wall_east", (field_map.width + b + t, cy, h), (t, half_y, h)),
    ):
        _sub(world, "geom", name=name, type="box", pos=_vec(*pos), size=_vec(*size), material="wall")
    for beacon in field_map.beacons:
        _sub(
            world,
            "geom",
            name=f"beacon_{beacon.id}",
            type="cylinder",
            pos=_vec(beacon.x, beacon.y, beacon.height / 2),
            size=_vec(beacon.radius, beacon.height / 2),
            material=f"beacon_{beacon.colour.name}",
        )
    for i, ball in enumerate(balls):
        _sub(
            world,
            "geom",
            name=f"ball_{i}",
            type="sphere",
            pos=_vec(ball.x, ball.y, ball.radius),
            size=_num(ball.radius),
            rgba=_rgba(ball.rgb),
            contype="0",
            conaffinity="0",
        )
    _robot(world, model, start)

    actuators = _sub(root, "actuator")
    for side in ("left", "right"):
        _sub(
            actuators,
            "position",
            name=f"wheel_{side}",
            joint=f"wheel_{side}",
            kp=_num(model.servo_kp),
            kv=_num(model.servo_kv),
            forcerange=_vec(-model.motor_torque, model.motor_torque),
        )
    _sub(_sub(root, "sensor"), "framepos", name="base_pos", objtype="body", objname="robot")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _robot(world: ET.Element, model: WorldModel, start: tuple[float, float, float]) -> None:
    x, y, theta = start
    robot = _sub(world, "body", name="robot", pos=_vec(x, y, 0), euler=_vec(0, 0, theta))
    _sub(robot, "freejoint", name="robot")
    r = model.wheel_radius
    caster = 0.6 * r
    chassis_z = r + 0.02
    _sub(
        robot,
        "geom",
        name="chassis",
        type="box",
        pos=_vec(-0.03, 0, chassis_z),
        size="0.08 0.055 0.02",
        mass=_num(model.mass),
        rgba="0.15 0.15 0.17 1",
    )
    _sub(
        robot,
        "geom",
        name="mast",
        type="cylinder",
        pos=_vec(0, 0, (chassis_z + model.camera_height) / 2),
        size=_vec(0.008, (model.camera_height - chassis_z) / 2),
        mass="0.02",
        rgba="0.3 0.3 0.3 1",
        contype="0",
        conaffinity="0",
    )
    _sub(
        robot,
        "geom",
        name="caster",
        type="sphere",
        pos=_vec(-0.10, 0, caster),
        size=_num(caster),
        mass="0.02",
        friction=_vec(model.caster_friction, 0, 0),
        priority="1",
        rgba="0.6 0.6 0.6 1",
    )
    # camera frame of MuJoCo: looks along -z, y up; so x_cam = body -y, y_cam = body z (looking along body x)
    _sub(
        robot,
        "camera",
        name="camera",
        pos=_vec(0, 0, model.camera_height),
        xyaxes="0 -1 0 0 0 1",
        fovy=_num(math.degrees(fovy(model.fov, model.width, model.height))),
    )
    for side, sign in (("left", 1.0), ("right", -1.0)):
        wheel = _sub(robot, "body", name=f"wheel_{side}", pos=_vec(0, sign * model.wheel_separation / 2, r))
        _sub(
            wheel,
            "joint",
            name=f"wheel_{side}",
            type="hinge",
            axis="0 1 0",
            damping="0.001",
            armature=_num(model.armature),
        )
        _sub(
            wheel,
            "geom",
            name=f"wheel_{side}",
            type="sphere",
            size=_num(r),
            mass="0.1",
            friction=_vec(model.wheel_friction, 0.005, 0.0001),
            priority="1",
            solref="0.004 1",
            rgba="0.1 0.1 0.1 1",
        )
