"""The MJCF model of a map, read back from the XML :func:`build_mjcf` returns (no MuJoCo needed)."""

from __future__ import annotations

import itertools
import math
import xml.etree.ElementTree as ET

import pytest

from vizloc_msgs_py.map_model import load_map, map_from_dict
from vizloc_sim.worlds.mjcf import CARPET_RGB, Ball, WorldModel, build_mjcf, fovy

TINY = {
    "name": "tiny",
    "size": [2.0, 1.5],
    "colours": {"red": {"id": 1, "rgb": [255, 0, 0]}, "blue": {"id": 2, "rgb": [0, 0, 255]}},
    "lines": [
        {"type": "segment", "from": [0, 0], "to": [2, 0]},
        {"type": "circle", "centre": [1, 0.75], "radius": 0.2},
    ],
    "beacon_height": 0.4,
    "beacons": [
        {"id": 1, "position": [0.0, 0.0], "colour": "red"},
        {"id": 7, "position": [2.0, 1.5], "colour": "blue", "radius": 0.08, "height": 0.25},
    ],
}


def floats(text: str) -> list[float]:
    return [float(v) for v in text.split()]


@pytest.fixture
def tiny():
    return map_from_dict(TINY, "tiny.yaml")


def parse(xml: str) -> ET.Element:
    return ET.fromstring(xml)


def geom(root: ET.Element, name: str) -> ET.Element:
    found = root.find(f".//geom[@name='{name}']")
    assert found is not None, name
    return found


def test_beacons_are_cylinders_at_their_positions_in_their_colours(tiny):
    root = parse(build_mjcf(tiny))
    red = geom(root, "beacon_1")
    assert red.get("type") == "cylinder"
    assert floats(red.get("pos")) == pytest.approx([0.0, 0.0, 0.2])  # standing on the floor: z = height / 2
    assert floats(red.get("size")) == pytest.approx([0.05, 0.2])  # radius default, the map's height 0.4
    blue = geom(root, "beacon_7")
    assert floats(blue.get("pos")) == pytest.approx([2.0, 1.5, 0.125])
    assert floats(blue.get("size")) == pytest.approx([0.08, 0.125])
    materials = {m.get("name"): floats(m.get("rgba")) for m in root.iter("material")}
    assert materials[red.get("material")] == pytest.approx([1, 0, 0, 1])
    assert materials[blue.get("material")] == pytest.approx([0, 0, 1, 1])
    assert materials["carpet"] == pytest.approx([c / 255 for c in CARPET_RGB] + [1])
    assert len([g for g in root.iter("geom") if g.get("name", "").startswith("beacon_")]) == 2


def test_every_shipped_beacon_is_built():
    field = load_map("robocup")
    root = parse(build_mjcf(field))
    for b in field.beacons:
        assert floats(geom(root, f"beacon_{b.id}").get("pos"))[:2] == pytest.approx([b.x, b.y])


def test_low_wall_surrounds_the_field_beyond_the_border(tiny):
    model = WorldModel(border=0.3, wall_height=0.1)
    root = parse(build_mjcf(tiny, model))
    inner = {}
    for side in ("south", "north", "west", "east"):
        wall = geom(root, f"wall_{side}")
        pos, size = floats(wall.get("pos")), floats(wall.get("size"))
        assert pos[2] == pytest.approx(0.05) and size[2] == pytest.approx(0.05)  # 10 cm high, on the floor
        axis = 1 if side in ("south", "north") else 0
        inner[side] = pos[axis] + (size[axis] if side in ("south", "west") else -size[axis])
    assert inner == pytest.approx({"south": -0.3, "north": 1.8, "west": -0.3, "east": 2.3})
    carpet = geom(root, "carpet")
    assert floats(carpet.get("size"))[:2] == pytest.approx([1.3, 1.05])  # reaches the walls


def test_white_lines_follow_the_map(tiny):
    root = parse(build_mjcf(tiny, WorldModel(line_width=0.02)))
    lines = [g for g in root.iter("geom") if g.get("name", "").startswith("line_")]
    first = lines[0]
    assert floats(first.get("pos"))[:2] == pytest.approx([1.0, 0.0])
    assert floats(first.get("size"))[:2] == pytest.approx([1.01, 0.01])
    assert all(g.get("contype") == "0" and g.get("conaffinity") == "0" for g in lines)
    # the circle as chords: every chord's midpoint near the circle, the whole way round
    chords = [floats(g.get("pos"))[:2] for g in lines[1:]]
    radii = [math.hypot(x - 1.0, y - 0.75) for x, y in chords]
    assert min(radii) > 0.2 - 0.003 and max(radii) <= 0.2
    angles = sorted(math.atan2(y - 0.75, x - 1.0) for x, y in chords)
    assert max(b - a for a, b in itertools.pairwise(angles)) < 0.5


def test_robot_camera_and_wheels():
    model = WorldModel(width=320, height=240, fov=math.radians(60.0), camera_height=0.2)
    root = parse(build_mjcf(load_map("robocup"), model, start=(1.0, 0.5, 0.3)))
    robot = root.find(".//body[@name='robot']")
    assert floats(robot.get("pos")) == pytest.approx([1.0, 0.5, 0.0])
    assert floats(robot.get("euler")) == pytest.approx([0, 0, 0.3])
    assert robot.find("freejoint") is not None
    camera = robot.find("camera[@name='camera']")
    assert floats(camera.get("pos")) == pytest.approx([0, 0, 0.2])
    assert floats(camera.get("xyaxes")) == [0, -1, 0, 0, 0, 1]  # looks along the body's x, level
    expected_fovy = 2 * math.degrees(math.atan(math.tan(math.radians(30)) * 240 / 320))
    assert float(camera.get("fovy")) == pytest.approx(expected_fovy) == pytest.approx(46.826, abs=1e-3)
    assert math.degrees(fovy(math.radians(60), 320, 240)) == pytest.approx(expected_fovy)
    for side, y in (("left", 0.07), ("right", -0.07)):
        wheel = robot.find(f"body[@name='wheel_{side}']")
        assert floats(wheel.get("pos")) == pytest.approx([0, y, 0.03])
        assert floats(wheel.find("joint").get("axis")) == [0, 1, 0]
        actuator = root.find(f"actuator/position[@joint='wheel_{side}']")
        assert floats(actuator.get("forcerange")) == pytest.approx([-0.1, 0.1])
    assert robot.find("geom[@name='caster']") is not None
    offscreen = root.find("visual/global")
    assert (offscreen.get("offwidth"), offscreen.get("offheight")) == ("320", "240")


def test_balls_lie_on_the_floor(tiny):
    root = parse(build_mjcf(tiny, balls=[Ball(1.0, 0.5, 0.04, (255, 140, 0))]))
    ball = geom(root, "ball_0")
    assert floats(ball.get("pos")) == pytest.approx([1.0, 0.5, 0.04])
    assert floats(ball.get("rgba")) == pytest.approx([1, 140 / 255, 0, 1])


def test_the_xml_compiles_in_mujoco(tiny):
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(build_mjcf(tiny))
    assert model.nu == 2  # the two wheel servos
    assert model.body("robot").id > 0


def test_same_map_same_xml(tiny):
    assert build_mjcf(tiny) == build_mjcf(map_from_dict(TINY, "tiny.yaml"))
