"""The vizloc graph for a real ROS 2 install: ``ros2 launch vizloc_sim vizloc.launch.py``.

Starts the simulator, both localizers and (optionally) a recorder, the same graph as
``make demo`` (which runs it here without ``ros2 launch``, via vizloc_sim.live.graph):

- ``sim_node`` (vizloc_sim), the paper's scenario on the chosen map,
- ``bayes_node`` (vizloc_bayes) and ``mcl_node`` (vizloc_mcl),
- ``record`` (vizloc_sim) into ``bag:=DIR`` when ``record:=true``.

Arguments: ``preset`` (``best``, the default: config/bayes.yaml and config/mcl.yaml; or ``paper``:
config/bayes_paper.yaml and config/mcl_paper.yaml, the paper-faithful localizers), ``map``
(default robocup), ``scenario`` (paper), ``steps`` (40), ``rate`` (2.0), ``seed`` (1), ``start_delay``
(4.0 s before the first step, so the localizers and the recorder are connected), ``record``
(false), ``bag`` (vizloc_run), ``use_sim_time`` (false; true: the simulator publishes ``/clock`` and
every node, the recorder too, runs on it), ``tf_from`` (``mcl``: which localizer publishes
``map -> odom`` on ``/tf``; ``bayes``, ``both`` or ``none``. Two localizers publishing the same
transform would make TF jump between their estimates each image, so by default only one does; each
still publishes its pose).

TF: ``sim_node`` publishes ``odom -> base_link``, the true pose as ``map -> base_link_truth`` and, on
``/tf_static``, the camera's mounting ``base_link -> camera``; the localizer of ``tf_from`` joins the
trees with ``map -> odom``. The frame names are the nodes' defaults (``map``, ``odom``, ``base_link``),
the same in the simulator and the localizers. Visualise with ``rviz2 -d $(ros2 pkg prefix vizloc_sim)/share/vizloc_sim/config/vizloc.rviz``.
Evaluate a recording with ``ros2 run vizloc_sim evaluate DIR --out report``.
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackagePrefix, FindPackageShare

RECORDED = [
    "/odom",
    "/tf",
    "/tf_static",
    "/camera/image",
    "/camera/image_color",
    "/ground_truth",
    "/field_markers",
    "/bayes/pose",
    "/bayes/particles",
    "/bayes/belief",
    "/mcl/pose",
    "/mcl/particles",
    "/bayes/metrics",
    "/mcl/metrics",
]


def _params_file(package: str, method: str) -> PathJoinSubstitution:
    """share/<package>/config/<method>.yaml, or <method>_paper.yaml with preset:=paper."""
    name = PythonExpression(
        [f"'{method}_paper.yaml' if '", LaunchConfiguration("preset"), f"' == 'paper' else '{method}.yaml'"]
    )
    return PathJoinSubstitution([FindPackageShare(package), "config", name])


def _broadcasts(method: str) -> PythonExpression:
    """Whether ``method``'s localizer publishes ``map -> odom``: ``tf_from`` names it or is ``both``."""
    return PythonExpression(["'", LaunchConfiguration("tf_from"), f"' in ('{method}', 'both')"])


def generate_launch_description() -> LaunchDescription:
    arguments = {
        "preset": (
            "best",
            "Localizer parameters: best (config/bayes.yaml, config/mcl.yaml) or paper (*_paper.yaml).",
        ),
        "map": ("robocup", "Map: a shipped map name or a YAML path."),
        "scenario": ("paper", "Simulator scenario: paper, random_walk, kidnap, or a scenario file."),
        "steps": ("40", "Images in the run (0 = the scenario's own length)."),
        "rate": ("2.0", "Simulator steps per second of wall-clock time."),
        "seed": ("1", "Seed of the simulator and of the MCL sampler."),
        "start_delay": ("4.0", "Seconds before the simulator's first step."),
        "record": ("false", "Record every vizloc topic into an MCAP bag."),
        "bag": ("vizloc_run", "Bag directory written when record is true."),
        "use_sim_time": ("false", "true: the simulator publishes /clock and every node runs on it."),
        "tf_from": ("mcl", "The localizer that publishes map -> odom on /tf: mcl, bayes, both or none."),
    }
    declared = [DeclareLaunchArgument(k, default_value=v, description=d) for k, (v, d) in arguments.items()]
    map_name = LaunchConfiguration("map")
    seed = LaunchConfiguration("seed")
    sim_time = LaunchConfiguration("use_sim_time")
    record_exe = PathJoinSubstitution([FindPackagePrefix("vizloc_sim"), "lib", "vizloc_sim", "record"])
    return LaunchDescription(
        [
            *declared,
            ExecuteProcess(
                cmd=[
                    record_exe,
                    LaunchConfiguration("bag"),
                    *RECORDED,
                    "--ros-args",
                    "-p",
                    ["use_sim_time:=", sim_time],
                ],
                condition=IfCondition(LaunchConfiguration("record")),
                output="screen",
                sigterm_timeout="10",
            ),
            Node(
                package="vizloc_bayes",
                executable="bayes_node",
                name="bayes_node",
                parameters=[
                    _params_file("vizloc_bayes", "bayes"),
                    {"map": map_name, "use_sim_time": sim_time, "tf_broadcast": _broadcasts("bayes")},
                ],
                output="screen",
            ),
            Node(
                package="vizloc_mcl",
                executable="mcl_node",
                name="mcl_node",
                parameters=[
                    _params_file("vizloc_mcl", "mcl"),
                    {
                        "map": map_name,
                        "seed": seed,
                        "use_sim_time": sim_time,
                        "tf_broadcast": _broadcasts("mcl"),
                    },
                ],
                output="screen",
            ),
            Node(
                package="vizloc_sim",
                executable="sim_node",
                name="sim_node",
                parameters=[
                    {
                        "map": map_name,
                        "scenario": LaunchConfiguration("scenario"),
                        "steps": LaunchConfiguration("steps"),
                        "rate": LaunchConfiguration("rate"),
                        "seed": seed,
                        "start_delay": LaunchConfiguration("start_delay"),
                        "use_sim_time": sim_time,
                        "motion_noise_trans": 0.1,
                        "motion_noise_rot": 0.1,
                        "image_noise.p_offset": 0.2,
                        "image_noise.p_mutation": 0.001,
                    }
                ],
                output="screen",
            ),
        ]
    )
