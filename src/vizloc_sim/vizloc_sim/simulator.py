"""The paper's simulator (section 3): noisy robot motion and noisy 80-pixel images.

ROS-free (numpy and :mod:`vizloc_msgs_py` only). :func:`simulate` runs a *scenario*
from a seed and returns one :class:`Step` per image.

The step model
--------------
Step 0 is the first observation: no motion before it, command ``(0, 0)``. Every later
step ``k``:

1. the scenario issues a command ``(forward, rotation)``: drive ``forward`` metres
   along the current heading, then turn ``rotation`` radians (counter-clockwise
   positive). In the increment notation of :mod:`vizloc_msgs_py.geometry` that is
   ``(forward, 0, rotation)``;
2. the robot moves: the *true* motion is the command plus Gaussian actuation noise,
   independently for translation and rotation, with standard deviations::

       sigma_trans = sqrt((motion_noise_trans * |forward|)^2 + noise_floor_trans^2)
       sigma_rot   = sqrt((motion_noise_rot   * |rotation|)^2 + noise_floor_rot^2)

   (``motion_noise_trans = 0.30`` is the paper's "30% error motor commands"). A
   command of exactly ``(0, 0)`` means "stand still" and moves nothing;
3. odometry integrates the *commanded* motion: ``odom_k = compose(odom_{k-1},
   (forward, 0, rotation))``. The odometry frame starts at ``(0, 0, 0)`` at step 0
   (the ROS ``odom`` convention), not at the true start; localizers only ever use
   the increment between two odometry poses (:func:`vizloc_msgs_py.geometry.relative_motion`);
4. the image is taken from the true pose: :func:`~vizloc_msgs_py.camera.ideal_pixels`
   and :func:`~vizloc_msgs_py.camera.render_images`, then
   :func:`~vizloc_msgs_py.noise.apply_noise`.

Stamps advance by ``period`` seconds of simulated time: ``stamp_ns = t0_ns + k *
period`` (``t0_ns`` = 1 s by default, so no stamp is zero, which ROS reads as "unset").

Staying on the field
--------------------
The robot never leaves the map. Two mechanisms, documented here once:

- *Planners turn instead.* The generated scenarios (``random_walk``, ``kidnap`` and
  the continuation of ``paper``) look at the true pose (as a referee would) and never
  command a forward move whose commanded end point lies closer than ``planner_margin``
  (an option, default 0.30 m) to the field's edge; they command a turn towards the
  field centre instead.
- *The edge stops the robot.* Whatever the command (scenario files included) and
  whatever the noise, the true translation is cut where it would cross the band
  ``field_margin`` from the edge: the robot drives into the edge and stops there,
  then turns as commanded. Odometry does not know (it still integrates the full
  command), as with wheels slipping against a wall.

Scenarios
---------
``paper``
    The run of the paper's Fig. 2 on ``robocup.yaml``: observe; forward 0.50 m (10
    cells); observe; turn +45 degrees (left) and observe, repeated until the robot
    sees a beacon it did not see in the first image (at most 8 turns). The default
    start pose ``(1.25, 1.20, 180 deg)`` stands near the centre circle facing the
    left beacon ``L`` (green, pixel 40 = dead ahead): the first image shows that one
    beacon only (one cone of compatible cells), the forward move keeps it ahead, and
    the first 45 degree turn brings the pink corner beacon ``B0`` into view, so with
    the default noise the run is 3 steps, as in the figure. With ``steps`` larger
    than that, the run continues in the same pattern: forward 0.50 m where it fits,
    45 degree turns otherwise, alternating. Options: ``start`` ``(x, y, theta)``.
``random_walk``
    From a random start (or option ``start``), each step is a pure turn of +-45 degrees
    with probability ``p_turn`` (default 0.25), else a forward move uniform in
    ``[forward_min, forward_max]`` (default 0.10-0.30 m) followed by a turn uniform in
    ``[-turn_max_deg, turn_max_deg]`` (default 30). Default 50 steps.
``kidnap``
    A ``random_walk`` in which, at step ``kidnap_step`` (default: half the steps), the
    robot is carried to another pose (option ``kidnap_pose``, else drawn uniformly at
    least 1 m away, any heading); the command of that step is ``(0, 0)``, so odometry
    does not show it. That step has ``kidnapped = True``.
a scenario file
    A path to a YAML file, or the bare name of one in ``config/scenarios/``::

        start: {x: 0.60, y: 0.60, theta_deg: 0}   # the true start pose
        commands:                                  # one per step after step 0
          - {forward: 0.50}                        # metres; missing keys are 0
          - {turn_deg: 90}
          - {forward: 0.30, turn_deg: -45}

    Without ``steps`` the run has ``len(commands) + 1`` steps; a smaller ``steps``
    truncates it, a larger one repeats the command list.

Randomness
----------
Everything comes from ``seed``: ``numpy.random.SeedSequence(seed).spawn(3)`` gives
three independent streams, for the scenario (start pose, random commands, kidnap
pose), for the actuation noise and for the image noise, so changing one kind of noise
never shifts the draws of another. The motion stream draws two standard normals on
every motion step, whatever the command.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vizloc_msgs_py.camera import Camera, ideal_pixels, render_images
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.geometry import compose, wrap_angle
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.noise import ImageNoise, apply_noise
from vizloc_msgs_py.params import check_ranges, param
from vizloc_msgs_py.paths import resolve_named_yaml, shipped_dir

__all__ = [
    "BUILTIN_SCENARIOS",
    "DEFAULT_STEPS",
    "ScenarioError",
    "ScenarioFile",
    "SimParams",
    "Step",
    "load_scenario_file",
    "resolve_scenario_path",
    "run",
    "scenarios_dir",
    "simulate",
]

#: The scenarios generated in code; any other name is a scenario file.
BUILTIN_SCENARIOS = ("paper", "random_walk", "kidnap")

#: Number of steps of ``random_walk`` and ``kidnap`` when ``steps`` is not given.
DEFAULT_STEPS = 50

#: Stamp of step 0, nanoseconds of simulated time.
T0_NS = 1_000_000_000

_PAPER_START = (1.25, 1.20, math.pi)
_PAPER_FORWARD = 0.50
_PAPER_TURN = math.radians(45.0)
_PAPER_MAX_TURNS = 8


class ScenarioError(VizlocError):
    """A scenario name, option or scenario file is invalid."""


@dataclass(frozen=True)
class SimParams:
    """Parameters of the simulated robot, its camera and its image noise."""

    motion_noise_trans: float = param(
        0.10,
        "Std of the translation actuation noise as a fraction of the commanded distance (0.30 = the paper's 30%).",
        0.0,
        2.0,
    )
    motion_noise_rot: float = param(
        0.10,
        "Std of the rotation actuation noise as a fraction of the commanded rotation.",
        0.0,
        2.0,
    )
    noise_floor_trans: float = param(
        0.005, "Absolute floor of the translation noise std on every motion step, metres.", 0.0, 1.0
    )
    noise_floor_rot: float = param(
        math.radians(0.5), "Absolute floor of the rotation noise std on every motion step, radians.", 0.0, 1.0
    )
    field_margin: float = param(
        0.05, "The true pose never comes closer than this to the field's edge, metres.", 0.0, 1.0
    )
    period: float = param(1.0, "Simulated time between two steps (images), seconds.", 1e-3, 3600.0)
    camera: Camera = field(default_factory=Camera)
    image_noise: ImageNoise = field(default_factory=ImageNoise)

    def __post_init__(self) -> None:
        check_ranges(self)


@dataclass(frozen=True)
class Step:
    """One simulated step: the command executed before the image, odometry, truth, image.

    command : ``(forward metres, rotation radians)``, ``(0, 0)`` at step 0
    odom : (3,) float64, integrated commanded motion, ``odom`` frame starting at ``(0, 0, 0)``
    truth : (3,) float64, the true pose, ``map`` frame, theta in (-pi, pi]
    image : (W,) uint8, the noisy image from the true pose
    kidnapped : the robot was carried to ``truth`` at this step (kidnap scenario)
    """

    index: int
    stamp_ns: int
    command: tuple[float, float]
    odom: np.ndarray
    truth: np.ndarray
    image: np.ndarray
    kidnapped: bool = False


@dataclass(frozen=True)
class ScenarioFile:
    """A parsed scenario file: start pose ``(3,)`` and commands ``(N, 2)`` (metres, radians)."""

    source: str
    start: np.ndarray
    commands: np.ndarray


# -- scenario files ---------------------------------------------------------------------------------


def scenarios_dir() -> Path:
    """The shipped scenario files: ``share/vizloc_sim/scenarios`` when installed, else ``config/scenarios``."""
    directory = shipped_dir("vizloc_sim", "scenarios", "config/scenarios")
    if directory is None:
        raise ScenarioError("no scenarios directory found: install vizloc_sim or run from the source tree")
    return directory


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file given as a path, or as the bare name of a shipped one (``square``)."""
    return resolve_named_yaml(name_or_path, scenarios_dir)


def _number(value: Any, source: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{source}: {key}: expected a finite number, got {value!r}")
    return float(value)


def load_scenario_file(name_or_path: str | Path) -> ScenarioFile:
    """Parse and validate a scenario file (format in the module docstring)."""
    path = resolve_scenario_path(name_or_path)
    source = str(path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise ScenarioError(f"{source}: cannot read scenario file: {error.strerror or error}") from None
    except yaml.YAMLError:
        raise ScenarioError(f"{source}: YAML does not parse") from None
    if not isinstance(data, dict):
        raise ScenarioError(f"{source}: expected a mapping with 'start' and 'commands'")
    start = data.get("start")
    if not isinstance(start, dict):
        raise ScenarioError(f"{source}: start: expected {{x: .., y: .., theta_deg: ..}}, got {start!r}")
    for key in start:
        if key not in ("x", "y", "theta_deg"):
            raise ScenarioError(f"{source}: start.{key}: unknown key (x, y, theta_deg)")
    pose = np.array(
        [
            _number(start.get("x"), source, "start.x"),
            _number(start.get("y"), source, "start.y"),
            math.radians(_number(start.get("theta_deg", 0.0), source, "start.theta_deg")),
        ]
    )
    raw = data.get("commands")
    if not isinstance(raw, list) or not raw:
        raise ScenarioError(f"{source}: commands: expected a non-empty list")
    commands = np.zeros((len(raw), 2))
    for i, spec in enumerate(raw):
        key = f"commands[{i}]"
        if not isinstance(spec, dict):
            raise ScenarioError(f"{source}: {key}: expected {{forward: .., turn_deg: ..}}, got {spec!r}")
        for name in spec:
            if name not in ("forward", "turn_deg"):
                raise ScenarioError(f"{source}: {key}.{name}: unknown key (forward, turn_deg)")
        commands[i, 0] = _number(spec.get("forward", 0.0), source, f"{key}.forward")
        commands[i, 1] = math.radians(_number(spec.get("turn_deg", 0.0), source, f"{key}.turn_deg"))
    pose[2] = wrap_angle(pose[2])
    return ScenarioFile(source, pose, commands)


# -- planners ---------------------------------------------------------------------------------------


class _Policy:
    """A scenario: start pose, then one command per step given the true pose."""

    default_steps: int | None = DEFAULT_STEPS

    def __init__(self, field_map: FieldMap, params: SimParams, rng: np.random.Generator) -> None:
        self.field = field_map
        self.params = params
        self.rng = rng

    def start(self) -> np.ndarray:
        raise NotImplementedError

    def teleport(self, index: int, truth: np.ndarray) -> np.ndarray | None:
        return None

    def command(self, index: int, truth: np.ndarray) -> tuple[float, float]:
        raise NotImplementedError

    def observed(self, index: int, truth: np.ndarray) -> None:
        """Called after each step's image; ``paper`` uses it to decide when it is done."""

    def finished(self, index: int) -> bool:
        """Whether the natural end of the scenario was reached after step ``index``."""
        return self.default_steps is not None and index + 1 >= self.default_steps


class _Planner(_Policy):
    """Shared helpers of the generated scenarios: keep commanded moves inside the planner region."""

    def __init__(
        self,
        field_map: FieldMap,
        params: SimParams,
        rng: np.random.Generator,
        *,
        planner_margin: float = 0.30,
    ) -> None:
        super().__init__(field_map, params, rng)
        planner_margin = float(planner_margin)
        if not params.field_margin <= planner_margin < min(field_map.width, field_map.height) / 2:
            raise ScenarioError(
                f"planner_margin: must be in [field_margin, half the field's smaller side), got {planner_margin:g}"
            )
        self.margin = planner_margin

    def fits(self, truth: np.ndarray, forward: float) -> bool:
        x = truth[0] + forward * math.cos(truth[2])
        y = truth[1] + forward * math.sin(truth[2])
        m = self.margin
        return bool(m <= x <= self.field.width - m and m <= y <= self.field.height - m)

    def turn_to_centre(self, truth: np.ndarray, least: float = math.radians(30.0)) -> float:
        """A turn towards the field centre, at least ``least`` and at most 90 degrees."""
        bearing = math.atan2(self.field.height / 2 - truth[1], self.field.width / 2 - truth[0])
        delta = float(wrap_angle(bearing - truth[2]))
        magnitude = min(max(abs(delta), least), math.pi / 2)
        return math.copysign(magnitude, delta if delta != 0.0 else 1.0)

    def random_pose(self) -> np.ndarray:
        m = self.margin
        return np.array(
            [
                self.rng.uniform(m, self.field.width - m),
                self.rng.uniform(m, self.field.height - m),
                self.rng.uniform(-math.pi, math.pi),
            ]
        )


def _pose_option(value: Any, name: str) -> np.ndarray:
    try:
        pose = np.asarray(value, dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        raise ScenarioError(f"{name}: expected (x, y, theta), got {value!r}") from None
    if not np.all(np.isfinite(pose)):
        raise ScenarioError(f"{name}: expected finite numbers, got {value!r}")
    pose[2] = wrap_angle(pose[2])
    return pose


class _PaperPolicy(_Planner):
    default_steps = None

    def __init__(
        self,
        field_map: FieldMap,
        params: SimParams,
        rng: np.random.Generator,
        *,
        start: Any = _PAPER_START,
        planner_margin: float = 0.30,
    ) -> None:
        super().__init__(field_map, params, rng, planner_margin=planner_margin)
        self._start = _pose_option(start, "start")
        self._first_seen: set[int] | None = None
        self._story_done = False
        self._end_index: int | None = None
        self._last_forward = False

    def start(self) -> np.ndarray:
        return self._start.copy()

    def _seen(self, truth: np.ndarray) -> set[int]:
        pixels = ideal_pixels(self.field.beacon_xy, truth[None, :], self.params.camera)[0]
        return {int(b) for b in np.flatnonzero(pixels >= 0)}

    def command(self, index: int, truth: np.ndarray) -> tuple[float, float]:
        if index == 1:
            self._last_forward = True
            return (_PAPER_FORWARD, 0.0)
        if not self._story_done:
            return (0.0, _PAPER_TURN)
        # continuation: alternate forward moves (where they fit) and 45 degree turns
        if not self._last_forward and self.fits(truth, _PAPER_FORWARD):
            self._last_forward = True
            return (_PAPER_FORWARD, 0.0)
        self._last_forward = False
        return (0.0, _PAPER_TURN)

    def observed(self, index: int, truth: np.ndarray) -> None:
        if index == 0:
            self._first_seen = self._seen(truth)
        elif index >= 2 and not self._story_done:
            new = self._seen(truth) - (self._first_seen or set())
            if new or index - 1 >= _PAPER_MAX_TURNS:
                self._story_done = True
                self._end_index = index
                self._last_forward = False

    def finished(self, index: int) -> bool:
        return self._end_index is not None and index >= self._end_index


class _RandomWalkPolicy(_Planner):
    def __init__(
        self,
        field_map: FieldMap,
        params: SimParams,
        rng: np.random.Generator,
        *,
        start: Any = None,
        planner_margin: float = 0.30,
        p_turn: float = 0.25,
        forward_min: float = 0.10,
        forward_max: float = 0.30,
        turn_max_deg: float = 30.0,
    ) -> None:
        super().__init__(field_map, params, rng, planner_margin=planner_margin)
        if not 0.0 <= p_turn <= 1.0:
            raise ScenarioError(f"p_turn: must be in [0, 1], got {p_turn:g}")
        if not 0.0 <= forward_min <= forward_max:
            raise ScenarioError(
                f"forward_min, forward_max: need 0 <= min <= max, got {forward_min:g}, {forward_max:g}"
            )
        if not 0.0 <= turn_max_deg <= 180.0:
            raise ScenarioError(f"turn_max_deg: must be in [0, 180], got {turn_max_deg:g}")
        self.p_turn = float(p_turn)
        self.forward_range = (float(forward_min), float(forward_max))
        self.turn_max = math.radians(turn_max_deg)
        self._start = None if start is None else _pose_option(start, "start")

    def start(self) -> np.ndarray:
        # the start is drawn even when given, so the option does not shift later draws
        drawn = self.random_pose()
        return drawn if self._start is None else self._start.copy()

    def command(self, index: int, truth: np.ndarray) -> tuple[float, float]:
        # three draws per step whatever the branch, so one branch never shifts the next steps
        u_kind, u_forward, u_turn = self.rng.random(3)
        if u_kind < self.p_turn:
            return (0.0, _PAPER_TURN if u_turn < 0.5 else -_PAPER_TURN)
        lo, hi = self.forward_range
        forward = lo + (hi - lo) * u_forward
        if not self.fits(truth, forward):
            return (0.0, self.turn_to_centre(truth))
        return (forward, self.turn_max * (2.0 * u_turn - 1.0))


class _KidnapPolicy(_RandomWalkPolicy):
    def __init__(
        self,
        field_map: FieldMap,
        params: SimParams,
        rng: np.random.Generator,
        *,
        steps: int,
        kidnap_step: int | None = None,
        kidnap_pose: Any = None,
        **walk: Any,
    ) -> None:
        super().__init__(field_map, params, rng, **walk)
        self.kidnap_step = max(1, steps // 2) if kidnap_step is None else int(kidnap_step)
        if not 1 <= self.kidnap_step < steps:
            raise ScenarioError(
                f"kidnap_step: must be in [1, {steps - 1}] for {steps} steps, got {kidnap_step}"
            )
        self._kidnap_pose = None if kidnap_pose is None else _pose_option(kidnap_pose, "kidnap_pose")

    def teleport(self, index: int, truth: np.ndarray) -> np.ndarray | None:
        if index != self.kidnap_step:
            return None
        if self._kidnap_pose is not None:
            return self._kidnap_pose.copy()
        for _ in range(1000):
            pose = self.random_pose()
            if math.hypot(pose[0] - truth[0], pose[1] - truth[1]) >= 1.0:
                return pose
        return pose


class _FilePolicy(_Policy):
    def __init__(
        self, field_map: FieldMap, params: SimParams, rng: np.random.Generator, scenario: ScenarioFile
    ) -> None:
        super().__init__(field_map, params, rng)
        self.scenario = scenario
        self.default_steps = len(scenario.commands) + 1

    def start(self) -> np.ndarray:
        return self.scenario.start.copy()

    def command(self, index: int, truth: np.ndarray) -> tuple[float, float]:
        forward, rotation = self.scenario.commands[(index - 1) % len(self.scenario.commands)]
        return (float(forward), float(rotation))


def _make_policy(
    field_map: FieldMap,
    scenario: str | Path,
    params: SimParams,
    rng: np.random.Generator,
    *,
    steps: int | None,
    options: dict[str, Any],
) -> _Policy:
    name = str(scenario)
    try:
        if name == "paper":
            return _PaperPolicy(field_map, params, rng, **options)
        if name == "random_walk":
            return _RandomWalkPolicy(field_map, params, rng, **options)
        if name == "kidnap":
            return _KidnapPolicy(field_map, params, rng, steps=steps or DEFAULT_STEPS, **options)
    except TypeError as error:
        # "_RandomWalkPolicy.__init__() got an unexpected keyword argument 'x'" -> the part after "() "
        raise ScenarioError(f"scenario {name}: {str(error).split('() ', 1)[-1]}") from None
    if options:
        raise ScenarioError(f"scenario file {name}: takes no options, got {', '.join(sorted(options))}")
    return _FilePolicy(field_map, params, rng, load_scenario_file(scenario))


# -- motion and observation -------------------------------------------------------------------------


def _max_travel(xy: np.ndarray, displacement: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """The largest fraction ``t`` in [0, 1] with ``xy + t * displacement`` inside the box ``[lo, hi]``."""
    t = 1.0
    for axis in range(2):
        d = displacement[axis]
        if d > 0.0:
            t = min(t, (hi[axis] - xy[axis]) / d)
        elif d < 0.0:
            t = min(t, (lo[axis] - xy[axis]) / d)
    return max(t, 0.0)


def _move(
    truth: np.ndarray,
    command: tuple[float, float],
    params: SimParams,
    field_map: FieldMap,
    rng: np.random.Generator,
) -> np.ndarray:
    """The true pose after executing ``command`` with actuation noise, stopped at the field margin."""
    forward, rotation = command
    z = rng.standard_normal(2)  # always drawn: the stream never depends on the commands
    if forward == 0.0 and rotation == 0.0:
        return truth.copy()
    sigma_trans = math.hypot(params.motion_noise_trans * abs(forward), params.noise_floor_trans)
    sigma_rot = math.hypot(params.motion_noise_rot * abs(rotation), params.noise_floor_rot)
    true_forward = forward + sigma_trans * z[0]
    true_rotation = rotation + sigma_rot * z[1]
    m = params.field_margin
    lo = np.array([m, m])
    hi = np.array([field_map.width - m, field_map.height - m])
    xy = np.clip(truth[:2], lo, hi)
    displacement = true_forward * np.array([math.cos(truth[2]), math.sin(truth[2])])
    xy = np.clip(xy + _max_travel(xy, displacement, lo, hi) * displacement, lo, hi)
    return np.array([xy[0], xy[1], wrap_angle(truth[2] + true_rotation)])


def _check_on_field(pose: np.ndarray, field_map: FieldMap, margin: float, what: str) -> None:
    if not (margin <= pose[0] <= field_map.width - margin and margin <= pose[1] <= field_map.height - margin):
        raise ScenarioError(
            f"{what}: ({pose[0]:g}, {pose[1]:g}) is not on the field [{margin:g}, {field_map.width - margin:g}]"
            f" x [{margin:g}, {field_map.height - margin:g}] (field_margin {margin:g} m)"
        )


def run(
    field_map: FieldMap,
    scenario: str | Path,
    params: SimParams,
    seed: int,
    steps: int | None = None,
    *,
    t0_ns: int = T0_NS,
    **scenario_options: Any,
) -> Iterator[Step]:
    """The steps of :func:`simulate`, one at a time (the live node uses this)."""
    if steps is not None and (isinstance(steps, bool) or int(steps) != steps or steps < 1):
        raise ScenarioError(f"steps: must be a positive integer, got {steps!r}")
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ScenarioError(f"seed: must be a non-negative integer, got {seed!r}")
    if 2 * params.field_margin >= min(field_map.width, field_map.height):
        raise ScenarioError(f"field_margin: {params.field_margin:g} m leaves no room on map {field_map.name}")
    scenario_ss, motion_ss, image_ss = np.random.SeedSequence(int(seed)).spawn(3)
    rng_scenario = np.random.default_rng(scenario_ss)
    rng_motion = np.random.default_rng(motion_ss)
    rng_image = np.random.default_rng(image_ss)
    policy = _make_policy(field_map, scenario, params, rng_scenario, steps=steps, options=scenario_options)
    period_ns = round(params.period * 1e9)
    beacon_xy = field_map.beacon_xy
    beacon_colours = field_map.beacon_colour_ids
    palette = field_map.colour_ids

    truth = np.asarray(policy.start(), dtype=np.float64)
    _check_on_field(truth, field_map, params.field_margin, f"scenario {scenario}: start pose")
    odom = np.zeros(3)
    index = 0
    while True:
        command = (0.0, 0.0)
        kidnapped = False
        if index > 0:
            carried = policy.teleport(index, truth)
            if carried is not None:
                _check_on_field(carried, field_map, params.field_margin, "kidnap_pose")
                truth = np.asarray(carried, dtype=np.float64)
                kidnapped = True
                rng_motion.standard_normal(2)  # keep the motion stream aligned with the step index
            else:
                command = policy.command(index, truth)
                truth = _move(truth, command, params, field_map, rng_motion)
                odom = compose(odom, np.array([command[0], 0.0, command[1]]))
        pixels = ideal_pixels(beacon_xy, truth[None, :], params.camera)
        ideal = render_images(pixels, beacon_colours, params.camera.width)[0]
        image = apply_noise(ideal, params.image_noise, palette, rng_image)
        policy.observed(index, truth)
        yield Step(
            index=index,
            stamp_ns=int(t0_ns) + index * period_ns,
            command=(float(command[0]), float(command[1])),
            odom=odom.copy(),
            truth=truth.copy(),
            image=image,
            kidnapped=kidnapped,
        )
        index += 1
        if (steps is not None and index >= steps) or (steps is None and policy.finished(index - 1)):
            return


def simulate(
    field_map: FieldMap,
    scenario: str | Path,
    params: SimParams,
    seed: int,
    steps: int | None = None,
    **scenario_options: Any,
) -> list[Step]:
    """Run ``scenario`` on ``field_map`` from ``seed``; one :class:`Step` per image.

    scenario : ``"paper"``, ``"random_walk"``, ``"kidnap"`` or a scenario file (path or bare name)
    steps : number of steps including step 0; None = the scenario's natural length
        (``paper``: until the new beacon is seen; walks: :data:`DEFAULT_STEPS`; files: all commands)
    scenario_options : per scenario, see the module docstring (``start``, ``kidnap_step``, ...)

    Raises :class:`ScenarioError` on a bad scenario, option or start pose.
    """
    return list(run(field_map, scenario, params, seed, steps, **scenario_options))
