"""Experiment conditions, the methods run on them, and the seeding rule (no ROS here).

A :class:`Condition` is one simulated world (a map, a scenario, motion and image noise, a number
of images; or a recorded bag) and the :class:`Method` s run on it. Every method of a condition
runs on the same images: seed ``s`` of a condition is one bag, whatever the method.

The seeding rule, written here once and used by every tool
--------------------------------------------------------------
Run seed ``s`` (a non-negative integer):

- the simulator runs ``simulate(map, scenario, sim_params, seed=s, steps)``: its three
  independent streams (scenario, actuation noise, image noise) are
  ``numpy.random.SeedSequence(s).spawn(3)``, exactly as ``make_bag --seed s`` does;
- every method that draws random numbers (MCL, the near-optimal filter, the oracle) gets
  ``numpy.random.default_rng(s)`` (:func:`method_rng`): the generator ``mcl_node`` and
  ``localize_bag`` build from their ``seed`` parameter. So ``make_bag --seed s`` then
  ``localize_bag -p seed:=s`` repeats run ``s`` of the runner, estimate for estimate. The grid
  uses no randomness.

A condition over a recorded bag (:attr:`Condition.bag`) has one set of images; the seed then
drives the methods only. A camera condition (:attr:`Condition.camera_world`, a
:class:`CameraWorld`) records its bags per seed, as ``make_bag --world mujoco --seed s`` does (the
MuJoCo world's scenario stream; the physics adds the motion noise), with its orange balls, if
any, placed by ``numpy.random.default_rng(s + 7919)``; the detector's rows and the ideal rows of
the true poses are made from that bag, and the methods get their generators as above
(:mod:`vizloc_sim.experiments.camera`). Kidnaps are scored as :mod:`vizloc_sim.evaluation.metrics` says: from the
first image after the robot was carried away.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.noise import ImageNoise
from vizloc_sim.simulator import SimParams

__all__ = ["KINDS", "ROWS", "CameraWorld", "Condition", "Method", "method_rng"]

#: The kinds of method: the two filters, the near-optimal particle filter, the exact-noise oracle,
#: and the beacon detector scored against the true bearings (camera conditions only).
KINDS = ("bayes", "mcl", "optimal", "oracle", "detector")

#: The rows a camera condition's localizers read: the detector's, or the ideal rows of the true poses.
ROWS = ("detector", "ideal")


def method_rng(seed: int) -> np.random.Generator:
    """The generator every method gets for run seed ``seed`` (the seeding rule above)."""
    return np.random.default_rng(int(seed))


@dataclass(frozen=True)
class Method:
    """One localizer configuration run on a condition.

    kind : ``bayes`` (params: ``BayesParams``), ``mcl`` (``McParams``), ``optimal`` (the near-optimal
        particle filter: many samples and the simulator's own noise models, built for the condition;
        params: None), ``oracle`` (the exact-noise oracle, it knows the previous true pose) or
        ``detector`` (the beacon detector on a camera condition's images, scored against the true
        bearings; params: a colour file from ``calibrate_colours``, None for the map's palette)
    """

    name: str
    kind: str
    params: Any = None
    label: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise VizlocError(
                f"method {self.name}: kind must be one of {', '.join(KINDS)}, got {self.kind!r}"
            )

    @property
    def title(self) -> str:
        """The label, else the name."""
        return self.label or self.name

    @property
    def bound(self) -> bool:
        """Whether this is a yardstick (oracle) rather than a filter: its first-within images mean nothing."""
        return self.kind == "oracle"


@dataclass(frozen=True)
class CameraWorld:
    """The MuJoCo world seen through its rendered camera: the lighting, the distractors, and the rows
    the condition's localizers read (:data:`ROWS`). Worlds that differ only in ``rows`` share their bags."""

    #: Scale of the lights' brightness (1 = the default lighting).
    light: float = 1.0
    #: The lights' colour factors (r, g, b); (1, 1, 1) is white light.
    tint: tuple[float, float, float] = (1.0, 1.0, 1.0)
    #: Orange balls (a beacon colour, not beacon-shaped) on the floor.
    balls: int = 0
    #: ``detector`` (the detector's rows of the images) or ``ideal`` (the true poses' ideal rows).
    rows: str = "detector"

    def __post_init__(self) -> None:
        if self.rows not in ROWS:
            raise VizlocError(f"camera world: rows must be one of {', '.join(ROWS)}, got {self.rows!r}")

    def describe(self) -> str:
        """The lighting and distractors in words."""
        parts = []
        if self.light != 1.0:
            parts.append(f"light x{self.light:g}")
        if self.tint != (1.0, 1.0, 1.0):
            parts.append("tint (" + ", ".join(f"{t:g}" for t in self.tint) + ")")
        if self.balls:
            parts.append(f"{self.balls} orange ball{'s' if self.balls > 1 else ''}")
        return ", ".join(parts) or "default light"

    def bag_name(self, map_spec: str, seed: int, steps: int) -> str:
        """The name of a seed's recorded bags in the work directory (the same for both rows)."""
        tint = "-".join(f"{t:g}" for t in self.tint)
        return f"{map_spec}_light{self.light:g}_tint{tint}_balls{self.balls}_seed{seed}_steps{steps}"


@dataclass(frozen=True)
class Condition:
    """One world (simulated, or a recorded bag) and the methods run on it, over many seeds.

    steps : images per run; kidnap_step : for ``scenario = "kidnap"``, the step the robot is carried
    away (None: half-way); noise_floors : keep the simulator's absolute motion-noise floors (False:
    exact motion); max_seeds : run at most this many seeds (timing-only conditions), None = all;
    seed_factor : run this many times the run's seeds, the run's own then the next ones in order
    (:meth:`seeds_of`: the conditions whose goals read medians finer than 20 seeds resolve);
    camera_world : a MuJoCo world seen through its camera (then the motion and image noise are the
    physics' and the renderer's, and the camera the detector's rows obey is the recorded bag's)
    """

    name: str
    label: str
    methods: tuple[Method, ...]
    map_spec: str = "robocup"
    scenario: str = "random_walk"
    steps: int = 50
    motion_noise: float = 0.10
    p_offset: float = 0.0
    p_mutation: float = 0.0
    noise_floors: bool = True
    kidnap_step: int | None = None
    bag: str | None = None
    max_seeds: int | None = None
    seed_factor: int = 1
    camera_scope: float | None = None
    camera_world: CameraWorld | None = None

    def __post_init__(self) -> None:
        if self.seed_factor < 1:
            raise VizlocError(
                f"condition {self.name}: seed_factor must be at least 1, got {self.seed_factor}"
            )
        names = [m.name for m in self.methods]
        if not names or len(set(names)) != len(names):
            raise VizlocError(f"condition {self.name}: needs methods with distinct names, got {names}")
        for method in self.methods:
            if method.kind == "detector" and self.camera_world is None:
                raise VizlocError(
                    f"condition {self.name}: method {method.name} (detector) needs a camera world"
                )
            if method.kind in ("optimal", "oracle") and self.camera_world is not None:
                raise VizlocError(
                    f"condition {self.name}: method {method.name} ({method.kind}) needs the simulated world"
                )

    def seeds_of(self, seeds: Sequence[int]) -> list[int]:
        """The seeds this condition runs of the run's ``seeds``: its first :attr:`max_seeds`, or,
        with a :attr:`seed_factor` of k, the run's seeds and then (k - 1) times as many more, counted on
        from the highest (seeds 0-19 and a factor of 3: 0-59)."""
        chosen = [int(s) for s in seeds]
        if self.max_seeds is not None:
            return chosen[: self.max_seeds]
        if self.seed_factor > 1 and chosen:
            start = max(chosen) + 1
            chosen += range(start, start + (self.seed_factor - 1) * len(chosen))
        return chosen

    def camera(self) -> Camera:
        """The camera of this world: the default one, with :attr:`camera_scope` where given."""
        return Camera() if self.camera_scope is None else Camera(L=self.camera_scope)

    def sim_params(self, camera: Camera | None = None) -> SimParams:
        """The simulator's parameters for this condition (its own camera unless one is given)."""
        floors = {} if self.noise_floors else {"noise_floor_trans": 0.0, "noise_floor_rot": 0.0}
        return SimParams(
            **floors,
            motion_noise_trans=self.motion_noise,
            motion_noise_rot=self.motion_noise,
            camera=self.camera() if camera is None else camera,
            image_noise=ImageNoise(p_offset=self.p_offset, p_mutation=self.p_mutation),
        )

    def scenario_options(self) -> dict[str, Any]:
        """The options handed to the scenario (``kidnap_step``)."""
        return {} if self.kidnap_step is None else {"kidnap_step": self.kidnap_step}

    def key(self, method: Method) -> str:
        """Where a method's results are kept: the condition's name when it has one method, else
        ``condition/method``."""
        return self.name if len(self.methods) == 1 else f"{self.name}/{method.name}"

    def keys(self) -> list[str]:
        """The keys of all its methods, in order."""
        return [self.key(m) for m in self.methods]

    def describe(self) -> str:
        """Map, scenario and noise in words."""
        if self.bag is not None:
            return f"bag {self.bag}"
        if self.camera_world is not None:
            world = self.camera_world
            rows = "the detector's rows" if world.rows == "detector" else "the ideal rows of the true poses"
            return (
                f"MuJoCo {self.map_spec}, {self.scenario} x {self.steps}, the physics' motion noise, "
                f"{world.describe()}, {rows}"
            )
        if self.noise_floors or self.motion_noise:
            noise = f"{self.motion_noise:.0%} motion"
        else:
            noise = "no motion noise"
        if self.p_offset or self.p_mutation:
            noise += f", P_offset {self.p_offset:g}, P_mutation {self.p_mutation:g}"
        scope = "" if self.camera_scope is None else f", camera scope {self.camera_scope:g} m"
        return f"{self.map_spec}{scope}, {self.scenario} x {self.steps}, {noise}"

    def cost(self, method: Method) -> float:
        """A rough relative cost of one run, to schedule the costliest first."""
        per_image = {"bayes": 50.0, "mcl": 1.0, "optimal": 20.0, "oracle": 30.0, "detector": 20.0}[
            method.kind
        ]
        if method.kind == "mcl" and method.params is not None:
            per_image *= max(1.0, getattr(method.params, "n_samples", 1000) / 1000.0) ** 0.7
        if self.camera_world is not None:
            per_image += 100.0  # the render, where this job is the first of its seed
        size = (
            8.0
            if "spl" in self.map_spec
            else 4.0
            if "large" in self.map_spec or "scale" in self.map_spec
            else 1.0
        )
        return per_image * self.steps * size
