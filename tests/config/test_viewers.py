"""The shipped viewer configurations, config/vizloc.rviz (RViz2) and
config/foxglove/vizloc_layout.json (Foxglove), reference only topics the vizloc nodes publish,
with the message type each display or panel takes, in the frame ``map``, and only TF frames the
nodes publish (the simulator's ``odom -> base_link``, ``map -> base_link_truth`` and
``base_link -> camera``, a localizer's ``map -> odom``, with their default names), showing the robot
at ``base_link`` and the truth at ``base_link_truth`` through TF.

Each check is a small function over the parsed file, so that the negative tests can feed it
a copy with one thing broken and see it report exactly that.
"""

from __future__ import annotations

import copy
import importlib
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml

from vizloc_msgs_py.ros.outputs import TfParams
from vizloc_msgs_py.topics import TOPIC_TYPES
from vizloc_sim.tools.bags import Frames

CONFIG = Path(__file__).resolve().parents[2] / "config"
RVIZ = CONFIG / "vizloc.rviz"
FOXGLOVE = CONFIG / "foxglove" / "vizloc_layout.json"

#: The message type each RViz display (or tool) class subscribes to (publishes, for the tool),
#: as rviz_default_plugins' plugins_description.xml declares it.
RVIZ_CLASS_TYPES = {
    "rviz_default_plugins/Image": "sensor_msgs/msg/Image",
    "rviz_default_plugins/Map": "nav_msgs/msg/OccupancyGrid",
    "rviz_default_plugins/MarkerArray": "visualization_msgs/msg/MarkerArray",
    "rviz_default_plugins/Odometry": "nav_msgs/msg/Odometry",
    "rviz_default_plugins/PoseArray": "geometry_msgs/msg/PoseArray",
    "rviz_default_plugins/PoseWithCovariance": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "rviz_default_plugins/SetInitialPose": "geometry_msgs/msg/PoseWithCovarianceStamped",
}

#: The ROS types Foxglove's 3D panel renders (foxglove/studio, panels/ThreeDeeRender/ros.ts).
#: nav_msgs/Odometry is not among them, so /ground_truth is plotted, not drawn in 3D.
FOXGLOVE_3D_TYPES = frozenset(
    {
        "geometry_msgs/msg/PolygonStamped",
        "geometry_msgs/msg/PoseArray",
        "geometry_msgs/msg/PoseStamped",
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "nav_msgs/msg/OccupancyGrid",
        "sensor_msgs/msg/CameraInfo",
        "sensor_msgs/msg/CompressedImage",
        "sensor_msgs/msg/Image",
        "sensor_msgs/msg/LaserScan",
        "sensor_msgs/msg/PointCloud2",
        "tf2_msgs/msg/TFMessage",
        "visualization_msgs/msg/Marker",
        "visualization_msgs/msg/MarkerArray",
    }
)
FOXGLOVE_IMAGE_TYPES = frozenset({"sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"})

#: Published transient-local (interface.md): a viewer started late must still get them, so it
#: must subscribe transient-local too.
TRANSIENT_LOCAL = {"/field_markers", "/bayes/pose", "/mcl/pose", "/bayes/belief"}
#: What a view of a vizloc run has to show, in RViz and in Foxglove's 3D and Image panels.
REQUIRED = {
    "/field_markers",
    "/bayes/pose",
    "/mcl/pose",
    "/bayes/particles",
    "/mcl/particles",
    "/bayes/belief",
    "/camera/image_color",
}

#: The TF tree the nodes publish with their default frame names: child -> parent.
_SIM, _LOCALIZER = Frames(), TfParams()
TF_TREE = {
    _SIM.base_frame_id: _SIM.odom_frame_id,  # sim_node, /tf
    _SIM.truth_frame_id: _SIM.global_frame_id,  # sim_node, /tf
    _SIM.camera_frame_id: _SIM.base_frame_id,  # sim_node, /tf_static
    _LOCALIZER.odom_frame_id: _LOCALIZER.global_frame_id,  # a localizer, /tf
}
FRAMES = set(TF_TREE) | set(TF_TREE.values())
#: The frames a view shows the robot at: the estimate through TF, and the truth.
ROBOT_FRAMES = {_SIM.base_frame_id, _SIM.truth_frame_id}
FIELD_CENTRE = (1.45, 1.20)
FIELD_SIZE = (2.90, 2.40)
NUMERIC = {"double", "float", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64"}


@pytest.fixture(scope="module")
def rviz() -> dict[str, Any]:
    return yaml.safe_load(RVIZ.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def layout() -> dict[str, Any]:
    return json.loads(FOXGLOVE.read_text(encoding="utf-8"))


# -- RViz ------------------------------------------------------------------------------------


def rviz_displays(config: dict[str, Any]) -> Iterator[dict[str, Any]]:
    """Every display of an RViz config, groups (``rviz_common/Group``) flattened."""
    stack = list(reversed(config["Visualization Manager"]["Displays"]))
    while stack:
        display = stack.pop()
        stack.extend(reversed(display.get("Displays", [])))
        yield display


def _topic_name(entry: dict[str, Any]) -> str | None:
    topic = entry.get("Topic")
    return topic.get("Value") if isinstance(topic, dict) else topic


def rviz_topics(config: dict[str, Any]) -> dict[str, set[str]]:
    """topic -> the message types the displays and tools referencing it take.

    A class missing from :data:`RVIZ_CLASS_TYPES` maps to ``"?<class>"``, which matches no topic
    type. A Map display's ``Update Topic`` is RViz's own ``<topic>_updates`` and is not counted.
    """
    manager = config["Visualization Manager"]
    topics: dict[str, set[str]] = {}
    for entry in [*rviz_displays(config), *manager.get("Tools", [])]:
        name = _topic_name(entry)
        if name:
            cls = entry["Class"]
            topics.setdefault(name, set()).add(RVIZ_CLASS_TYPES.get(cls, f"?{cls}"))
    return topics


def rviz_qos(config: dict[str, Any], policy: str) -> dict[str, str]:
    """topic -> the value of one QoS ``policy`` ("Durability Policy", ...) its display asks for."""
    return {
        display["Topic"]["Value"]: display["Topic"].get(policy, "")
        for display in rviz_displays(config)
        if isinstance(display.get("Topic"), dict)
    }


def rviz_enabled_topics(config: dict[str, Any]) -> set[str]:
    """The topics of the displays that are enabled."""
    return {
        name
        for display in rviz_displays(config)
        if display.get("Enabled", True) and (name := _topic_name(display))
    }


def rviz_qos_problems(config: dict[str, Any]) -> list[str]:
    """Each display whose QoS cannot work with the publisher's.

    A latched (transient-local) topic must be asked for transient-local and reliable, or a late
    RViz misses it; any other topic must be asked for volatile, since a transient-local request
    is incompatible with a volatile publisher and receives nothing.
    """
    durability = rviz_qos(config, "Durability Policy")
    reliability = rviz_qos(config, "Reliability Policy")
    problems = []
    for topic in sorted(durability):
        wanted = "Transient Local" if topic in TRANSIENT_LOCAL else "Volatile"
        if durability[topic] != wanted:
            problems.append(f"{topic}: durability {durability[topic]!r}, must be {wanted!r}")
        if topic in TRANSIENT_LOCAL and reliability[topic] != "Reliable":
            problems.append(f"{topic}: reliability {reliability[topic]!r}, must be 'Reliable'")
    return problems


def rviz_tf_tree(config: dict[str, Any]) -> dict[str, str]:
    """child -> parent of the enabled TF displays' ``Tree``."""
    edges: dict[str, str] = {}

    def walk(parent: str, children: Any) -> None:
        for child, grandchildren in (children or {}).items():
            edges[child] = parent
            walk(child, grandchildren)

    for display in rviz_displays(config):
        if display["Class"] == "rviz_default_plugins/TF" and display.get("Enabled", True):
            for root, children in (display.get("Tree") or {}).items():
                walk(root, children)
    return edges


def rviz_frames(config: dict[str, Any]) -> dict[str, set[str]]:
    """frame -> where the config names it: the fixed frame, displays' ``Reference Frame``, the TF
    displays' ``Frames`` and ``Tree``, the views' ``Target Frame`` (``<Fixed Frame>`` is the fixed one)."""
    manager = config["Visualization Manager"]
    named: dict[str, set[str]] = {}

    def add(frame: Any, where: str) -> None:
        if isinstance(frame, str) and frame and frame != "<Fixed Frame>":
            named.setdefault(frame, set()).add(where)

    add(manager["Global Options"]["Fixed Frame"], "Fixed Frame")
    for display in rviz_displays(config):
        add(display.get("Reference Frame"), display["Name"])
        if display["Class"] == "rviz_default_plugins/TF":
            for frame in display.get("Frames", {}):
                if frame != "All Enabled":
                    add(frame, f"{display['Name']}: Frames")
    for child, parent in rviz_tf_tree(config).items():
        add(child, "TF Tree")
        add(parent, "TF Tree")
    views = manager["Views"]
    for view in [views["Current"], *views.get("Saved", [])]:
        add(view.get("Target Frame"), view["Name"])
    return named


def rviz_robot_frames(config: dict[str, Any]) -> set[str]:
    """The frames enabled Axes displays draw the robot at."""
    return {
        d["Reference Frame"]
        for d in rviz_displays(config)
        if d["Class"] == "rviz_default_plugins/Axes" and d.get("Enabled", True)
    }


# -- Foxglove --------------------------------------------------------------------------------


def panels(layout: dict[str, Any], kind: str) -> dict[str, dict[str, Any]]:
    """The panels of one ``kind`` ("3D", "Image", "Plot"): id ``kind!xyz`` -> config."""
    return {pid: cfg for pid, cfg in layout["configById"].items() if pid.split("!")[0] == kind}


def layout_panel_ids(node: Any) -> set[str]:
    """The panel ids the mosaic ``layout`` tree places on screen."""
    if isinstance(node, str):
        return {node}
    if isinstance(node, dict):
        return layout_panel_ids(node.get("first")) | layout_panel_ids(node.get("second"))
    return set()


def split_message_path(path: str) -> tuple[str, str]:
    """A Foxglove message path ``/topic.field.sub`` as ``("/topic", "field.sub")``."""
    match = re.fullmatch(r"(/[\w/]+)\.([\w.]+)", path)
    if match is None:
        raise ValueError(f"not a plain message path: {path!r}")
    return match.group(1), match.group(2)


def foxglove_topics(layout: dict[str, Any]) -> dict[str, set[frozenset[str]]]:
    """topic -> for each panel referencing it, the set of message types that panel takes.

    3D panels: their ``topics`` (any the 3D panel renders) and the pose-estimate topic they
    publish to; Image panels: the image topic; Plot panels: each path's topic (any type; the
    field is checked by :func:`plot_path_problems`).
    """
    topics: dict[str, set[frozenset[str]]] = {}

    def add(topic: str, accepts: frozenset[str]) -> None:
        if topic:
            topics.setdefault(topic, set()).add(accepts)

    for cfg in panels(layout, "3D").values():
        for topic in cfg.get("topics", {}):
            add(topic, FOXGLOVE_3D_TYPES)
        if cfg.get("publish", {}).get("type") == "pose_estimate":
            add(
                cfg["publish"]["poseEstimateTopic"],
                frozenset({"geometry_msgs/msg/PoseWithCovarianceStamped"}),
            )
    for cfg in panels(layout, "Image").values():
        add(cfg.get("imageMode", {}).get("imageTopic", ""), FOXGLOVE_IMAGE_TYPES)
        add(cfg.get("cameraTopic", ""), FOXGLOVE_IMAGE_TYPES)  # the legacy Image panel's key
    for cfg in panels(layout, "Plot").values():
        for path in cfg.get("paths", []):
            add(split_message_path(path["value"])[0], frozenset(TOPIC_TYPES.values()))
    return topics


def foxglove_shown_topics(layout: dict[str, Any]) -> set[str]:
    """The topics a 3D panel draws (``visible``; an unset OccupancyGrid is hidden) or an Image
    panel shows, counting only panels the layout tree puts on screen."""
    on_screen = layout_panel_ids(layout["layout"])
    shown = set()
    for pid, cfg in panels(layout, "3D").items():
        if pid in on_screen:
            shown |= {topic for topic, settings in cfg.get("topics", {}).items() if settings.get("visible")}
    for pid, cfg in panels(layout, "Image").items():
        if pid in on_screen:
            shown.add(cfg.get("imageMode", {}).get("imageTopic", ""))
    return shown


def field_type(msgtype: str, field: str) -> str:
    """The ROS type of ``field`` ("pose.pose.position.x") in ``msgtype`` ("nav_msgs/msg/Odometry");
    ValueError if there is no such field."""
    typ = msgtype
    for part in field.split("."):
        if "/" not in typ or "<" in typ or "[" in typ:  # a primitive, an array or a sequence
            raise ValueError(f"{msgtype}: {field}: {typ} has no field {part!r}")
        pkg, name = typ.split("/")[0], typ.split("/")[-1]
        fields = getattr(importlib.import_module(f"{pkg}.msg"), name).get_fields_and_field_types()
        if part not in fields:
            raise ValueError(f"{msgtype}: {field}: {typ} has no field {part!r}")
        typ = fields[part]
    return typ


def plot_path_problems(layout: dict[str, Any]) -> list[str]:
    """Each Plot path that does not name a numeric field of its topic's type."""
    problems = []
    for pid, cfg in panels(layout, "Plot").items():
        for path in cfg.get("paths", []):
            topic, field = split_message_path(path["value"])
            if topic not in TOPIC_TYPES:
                problems.append(f"{pid}: {path['value']}: no node publishes {topic}")
                continue
            try:
                typ = field_type(TOPIC_TYPES[topic], field)
            except ValueError as error:
                problems.append(f"{pid}: {error}")
                continue
            if typ not in NUMERIC:
                problems.append(f"{pid}: {path['value']} is a {typ}, not a number")
    return problems


def foxglove_frames(layout: dict[str, Any]) -> dict[str, set[str]]:
    """frame -> where a 3D panel names it: ``followTf``, ``transforms`` (``frame:<id>``), layers' ``frameId``."""
    named: dict[str, set[str]] = {}
    for pid, cfg in panels(layout, "3D").items():
        if cfg.get("followTf"):
            named.setdefault(cfg["followTf"], set()).add(f"{pid}: followTf")
        for key in cfg.get("transforms", {}):
            named.setdefault(key.removeprefix("frame:"), set()).add(f"{pid}: transforms")
        for layer_id, layer in cfg.get("layers", {}).items():
            if layer.get("frameId"):
                named.setdefault(layer["frameId"], set()).add(f"{pid}: {layer_id}")
    return named


def foxglove_shown_frames(layout: dict[str, Any]) -> set[str]:
    """The frames an on-screen 3D panel draws (its transforms shown, the frame's own ``visible``)."""
    on_screen = layout_panel_ids(layout["layout"])
    shown = set()
    for pid, cfg in panels(layout, "3D").items():
        if pid in on_screen and cfg.get("scene", {}).get("transforms", {}).get("visible", True):
            shown |= {
                key.removeprefix("frame:")
                for key, s in cfg.get("transforms", {}).items()
                if s.get("visible", True)
            }
    return shown


# -- shared ----------------------------------------------------------------------------------


def topic_problems(referenced: dict[str, set[str]] | dict[str, set[frozenset[str]]]) -> list[str]:
    """Each referenced topic no node publishes, or published with a type its display does not take.

    ``referenced``: topic -> the type (RViz) or the set of types (Foxglove) each referencing
    display or panel takes.
    """
    problems = []
    for topic, accepts in sorted(referenced.items()):
        if topic not in TOPIC_TYPES:
            problems.append(f"{topic}: no vizloc node publishes it (not in TOPIC_TYPES)")
            continue
        for accepted in accepts:
            types = {accepted} if isinstance(accepted, str) else accepted
            if TOPIC_TYPES[topic] not in types:
                problems.append(f"{topic}: published as {TOPIC_TYPES[topic]}, displayed as {sorted(types)}")
    return problems


def frame_problems(named: dict[str, set[str]]) -> list[str]:
    """Each frame a view names that no vizloc node publishes (a display there would show nothing)."""
    return [
        f"{frame}: named by {', '.join(sorted(where))}; no vizloc node publishes it"
        for frame, where in sorted(named.items())
        if frame not in FRAMES
    ]


# -- the RViz config -------------------------------------------------------------------------


def test_rviz_topics_are_published_with_the_type_of_their_display(rviz: dict[str, Any]) -> None:
    assert topic_problems(rviz_topics(rviz)) == []


def test_rviz_fixed_frame_is_map(rviz: dict[str, Any]) -> None:
    assert rviz["Visualization Manager"]["Global Options"]["Fixed Frame"] == "map"


def test_rviz_names_only_frames_the_nodes_publish(rviz: dict[str, Any]) -> None:
    assert frame_problems(rviz_frames(rviz)) == []


def test_rviz_shows_the_tf_tree_the_nodes_publish(rviz: dict[str, Any]) -> None:
    assert rviz_tf_tree(rviz) == TF_TREE


def test_rviz_shows_the_robot_and_the_truth_through_tf(rviz: dict[str, Any]) -> None:
    assert rviz_robot_frames(rviz) == ROBOT_FRAMES


def test_rviz_subscribes_the_latched_topics_transient_local_and_reliable(rviz: dict[str, Any]) -> None:
    assert rviz_qos_problems(rviz) == []
    durability = rviz_qos(rviz, "Durability Policy")
    assert {durability[topic] for topic in TRANSIENT_LOCAL} == {"Transient Local"}


def test_rviz_shows_the_field_both_localizers_and_the_camera(rviz: dict[str, Any]) -> None:
    assert rviz_enabled_topics(rviz) >= REQUIRED


def test_rviz_pose_covariance_is_shown_and_the_two_localizers_differ_in_colour(rviz: dict[str, Any]) -> None:
    poses = {
        d["Topic"]["Value"]: d for d in rviz_displays(rviz) if d["Class"].endswith("/PoseWithCovariance")
    }
    assert set(poses) == {"/bayes/pose", "/mcl/pose"}
    assert all(d["Covariance"]["Value"] for d in poses.values())
    assert poses["/bayes/pose"]["Color"] != poses["/mcl/pose"]["Color"]


def test_rviz_view_is_centred_on_the_field_and_shows_all_of_it(rviz: dict[str, Any]) -> None:
    view = rviz["Visualization Manager"]["Views"]["Current"]
    assert view["Class"] == "rviz_default_plugins/TopDownOrtho"
    assert view["X"] == pytest.approx(FIELD_CENTRE[0], abs=0.05)
    assert view["Y"] == pytest.approx(FIELD_CENTRE[1], abs=0.05)
    window = rviz["Window Geometry"]
    # Scale is pixels per metre: the field must fit the window (the render panel is smaller).
    assert view["Scale"] * FIELD_SIZE[0] < window["Width"]
    assert view["Scale"] * FIELD_SIZE[1] < window["Height"]


# -- the Foxglove layout ---------------------------------------------------------------------


def test_foxglove_layout_has_the_exported_layout_keys(layout: dict[str, Any]) -> None:
    assert {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"} <= set(layout)
    # every panel configured is placed on screen, and every placed panel is configured
    assert layout_panel_ids(layout["layout"]) == set(layout["configById"])


def test_foxglove_topics_are_published_with_a_type_their_panel_takes(layout: dict[str, Any]) -> None:
    assert topic_problems(foxglove_topics(layout)) == []


def test_foxglove_plot_paths_are_numeric_fields_of_the_poses_and_truth(layout: dict[str, Any]) -> None:
    assert plot_path_problems(layout) == []
    (plot,) = panels(layout, "Plot").values()
    assert {p["value"] for p in plot["paths"]} == {
        "/bayes/pose.pose.pose.position.x",
        "/mcl/pose.pose.pose.position.x",
        "/ground_truth.pose.pose.position.x",
    }


def test_foxglove_3d_panel_is_in_the_map_frame(layout: dict[str, Any]) -> None:
    (field,) = panels(layout, "3D").values()
    assert field["followTf"] == "map"
    assert field["cameraState"]["targetOffset"][:2] == pytest.approx(FIELD_CENTRE, abs=0.05)


def test_foxglove_shows_the_field_both_localizers_and_the_camera(layout: dict[str, Any]) -> None:
    assert foxglove_shown_topics(layout) >= REQUIRED


def test_foxglove_names_only_frames_the_nodes_publish(layout: dict[str, Any]) -> None:
    assert frame_problems(foxglove_frames(layout)) == []


def test_foxglove_shows_the_robot_and_the_truth_through_tf(layout: dict[str, Any]) -> None:
    assert foxglove_shown_frames(layout) >= ROBOT_FRAMES


# -- the checks can fail ---------------------------------------------------------------------


def test_a_renamed_rviz_topic_is_reported(rviz: dict[str, Any]) -> None:
    broken = copy.deepcopy(rviz)
    (pose,) = [d for d in rviz_displays(broken) if _topic_name(d) == "/bayes/pose"]
    pose["Topic"]["Value"] = "/bayes/poses"
    problems = topic_problems(rviz_topics(broken))
    assert len(problems) == 1
    assert problems[0].startswith("/bayes/poses:")
    assert "/bayes/pose" not in rviz_enabled_topics(broken)


def test_an_rviz_display_of_the_wrong_type_is_reported(rviz: dict[str, Any]) -> None:
    broken = copy.deepcopy(rviz)
    (samples,) = [d for d in rviz_displays(broken) if _topic_name(d) == "/mcl/particles"]
    samples["Class"] = "rviz_default_plugins/PoseWithCovariance"
    assert topic_problems(rviz_topics(broken)) == [
        "/mcl/particles: published as geometry_msgs/msg/PoseArray, displayed as "
        "['geometry_msgs/msg/PoseWithCovarianceStamped']"
    ]


def test_a_wrong_durability_is_reported(rviz: dict[str, Any]) -> None:
    broken = copy.deepcopy(rviz)
    displays = {_topic_name(d): d for d in rviz_displays(broken)}
    displays["/bayes/belief"]["Topic"]["Durability Policy"] = "Volatile"
    displays["/mcl/particles"]["Topic"]["Durability Policy"] = "Transient Local"
    assert rviz_qos_problems(broken) == [
        "/bayes/belief: durability 'Volatile', must be 'Transient Local'",
        "/mcl/particles: durability 'Transient Local', must be 'Volatile'",
    ]


def test_renamed_foxglove_topics_are_reported(layout: dict[str, Any]) -> None:
    broken = copy.deepcopy(layout)
    (field,) = panels(broken, "3D").values()
    field["topics"]["/bayes/poses"] = field["topics"].pop("/bayes/pose")
    (plot,) = panels(broken, "Plot").values()
    plot["paths"][1]["value"] = "/mcl/pose.pose.position.x"  # one "pose" short
    (problem,) = topic_problems(foxglove_topics(broken))
    assert problem.startswith("/bayes/poses:")
    assert "/bayes/pose" not in foxglove_shown_topics(broken)
    (problem,) = plot_path_problems(broken)
    assert "has no field 'position'" in problem


def test_a_frame_no_node_publishes_is_reported(rviz: dict[str, Any], layout: dict[str, Any]) -> None:
    broken = copy.deepcopy(rviz)
    (robot,) = [d for d in rviz_displays(broken) if d.get("Reference Frame") == "base_link"]
    robot["Reference Frame"] = "base_footprint"
    (problem,) = frame_problems(rviz_frames(broken))
    assert problem.startswith("base_footprint: named by Robot")
    assert ROBOT_FRAMES - rviz_robot_frames(broken) == {"base_link"}
    broken_layout = copy.deepcopy(layout)
    (field,) = panels(broken_layout, "3D").values()
    field["followTf"] = "world"
    (problem,) = frame_problems(foxglove_frames(broken_layout))
    assert problem.startswith("world: named by 3D!vizloc-field: followTf")


def test_a_wrong_tf_tree_or_hidden_frames_are_reported(rviz: dict[str, Any], layout: dict[str, Any]) -> None:
    broken = copy.deepcopy(rviz)
    (tf,) = [d for d in rviz_displays(broken) if d["Class"] == "rviz_default_plugins/TF"]
    tf["Tree"]["map"]["base_link"] = tf["Tree"]["map"]["odom"].pop("base_link")  # base_link off map
    assert rviz_tf_tree(broken)["base_link"] == "map" != TF_TREE["base_link"]
    broken_layout = copy.deepcopy(layout)
    (field,) = panels(broken_layout, "3D").values()
    field["transforms"]["frame:base_link_truth"]["visible"] = False
    assert ROBOT_FRAMES - foxglove_shown_frames(broken_layout) == {"base_link_truth"}
    field["scene"]["transforms"]["visible"] = False
    assert foxglove_shown_frames(broken_layout) == set()


def test_a_hidden_foxglove_belief_grid_is_not_shown(layout: dict[str, Any]) -> None:
    broken = copy.deepcopy(layout)
    (field,) = panels(broken, "3D").values()
    del field["topics"]["/bayes/belief"]["visible"]  # Foxglove hides an OccupancyGrid by default
    assert REQUIRED - foxglove_shown_topics(broken) == {"/bayes/belief"}
