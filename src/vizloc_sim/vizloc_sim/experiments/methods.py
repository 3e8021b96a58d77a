"""The methods of the runner: the two filters, the near-optimal particle filter, the exact-noise oracle.

:func:`make_core` builds a filter for one run (the grid reuses its per-process sensor cache, the
costly part of its start-up; the samplers get the seeding rule's generator).
:func:`optimal_params` is the near-optimal particle filter of a condition: 50,000 samples and
the simulator's own noise models (prediction noise the simulator's actuation noise, along the
heading only; the per-beacon likelihood tight around the simulator's image noise). :func:`oracle_run`
is the exact-noise oracle: at each image it knows the *previous true pose*, draws poses from the
simulator's true motion model, weighs them by the exact image-noise likelihood
(:func:`vizloc_msgs_py.sensor.exact.exact_log_likelihood`) and reports their weighted mean and
covariance. Given the previous pose, older images say nothing more about the current one, so no
filter, which never knows the previous pose, can track better on average: it is the bound the
filters are read against.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any

import numpy as np

from vizloc_bayes.grid import BayesGrid
from vizloc_mcl.condensation import make_condensation
from vizloc_mcl.estimation import weighted_pose_stats
from vizloc_mcl.params import ROBUST, McParams
from vizloc_msgs_py.camera import Camera, ideal_pixels, render_images
from vizloc_msgs_py.driver import LocalizationRun
from vizloc_msgs_py.geometry import relative_motion, wrap_angle
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.sensor.exact import exact_log_likelihood
from vizloc_msgs_py.sensor.grid_cache import GridCache
from vizloc_sim.experiments.conditions import Condition, Method
from vizloc_sim.simulator import Step

__all__ = ["OPTIMAL_SAMPLES", "ORACLE_DRAWS", "make_core", "optimal_params", "oracle_run"]

#: Samples of the near-optimal particle filter.
OPTIMAL_SAMPLES = 50_000
#: Poses the oracle draws from the motion model at each image.
ORACLE_DRAWS = 10_000

#: The grid's sensor caches of this process, by what they depend on (one kept: they are large).
_CACHES: dict[tuple[Any, ...], GridCache] = {}


def make_core(
    method: Method, field: FieldMap, camera: Camera, condition: Condition, seed: int
) -> tuple[Localizer, float]:
    """The filter of ``method`` for run ``seed`` of ``condition`` and its start-up seconds (a grid
    that reused this process's sensor cache reports the cache's own build time)."""
    started = time.perf_counter()
    if method.kind == "bayes":
        key = BayesGrid.observation_key(field, camera, method.params)
        cached = _CACHES.get(key)
        core = BayesGrid(field, camera, method.params, observation=cached)
        if cached is None:
            _CACHES.clear()
            _CACHES[key] = core.observation
            _BUILD_S[key] = time.perf_counter() - started
        return core, _BUILD_S[key]
    params = optimal_params(condition) if method.kind == "optimal" else method.params
    sampler = make_condensation(field, camera, replace(params, seed=int(seed)))
    return sampler, time.perf_counter() - started


_BUILD_S: dict[tuple[Any, ...], float] = {}


def optimal_params(condition: Condition) -> McParams:
    """The near-optimal particle filter for ``condition`` (see the module docstring)."""
    sim = condition.sim_params()
    return replace(
        ROBUST,
        n_samples=OPTIMAL_SAMPLES,
        random_movement=condition.motion_noise if condition.motion_noise > 0.0 else ROBUST.random_movement,
        lateral_ratio=0.0,
        min_sigma_xy=max(sim.noise_floor_trans, 0.005),
        min_sigma_theta=max(sim.noise_floor_rot, math.radians(0.5)),
        sensor=replace(ROBUST.sensor, sigma=0.7, p_miss=0.001, p_false=0.0002),
    )


def oracle_run(
    steps: list[Step], condition: Condition, field: FieldMap, camera: Camera, rng: np.random.Generator
) -> LocalizationRun:
    """The exact-noise oracle over simulated ``steps`` (see the module docstring).

    On the first image, and on the image after a kidnap, it knows the true pose itself.
    """
    sim = condition.sim_params(camera)
    noise = condition.motion_noise
    margin = sim.field_margin
    lo, hi = np.array([margin, margin]), np.array([field.width - margin, field.height - margin])
    n_colours = len(field.colour_ids)
    poses, covs, times = [], [], []
    previous: Step | None = None
    for step in steps:
        started = time.perf_counter()
        if previous is None or step.kidnapped:
            pose, cov = step.truth.copy(), np.diag([1e-6, 1e-6, 1e-6])
        else:
            forward, _, rotation = relative_motion(previous.odom, step.odom)
            if forward == 0.0 and rotation == 0.0:  # standing still: the pose is known
                pose, cov = previous.truth.copy(), np.diag([1e-6, 1e-6, 1e-6])
            else:
                s_f = math.hypot(noise * forward, sim.noise_floor_trans)
                s_r = math.hypot(noise * rotation, sim.noise_floor_rot)
                f = forward + s_f * rng.standard_normal(ORACLE_DRAWS)
                r = rotation + s_r * rng.standard_normal(ORACLE_DRAWS)
                x0, y0, th0 = previous.truth
                xy = np.clip(np.column_stack([x0 + f * np.cos(th0), y0 + f * np.sin(th0)]), lo, hi)
                candidates = np.column_stack([xy, wrap_angle(th0 + r)])
                ideal = render_images(
                    ideal_pixels(field.beacon_xy, candidates, camera), field.beacon_colour_ids, camera.width
                )
                log_w = exact_log_likelihood(ideal, step.image, sim.image_noise, n_colours)
                pose, cov = weighted_pose_stats(candidates, np.exp(log_w - log_w.max()))
        poses.append(pose)
        covs.append(cov)
        times.append(1000.0 * (time.perf_counter() - started))
        previous = step
    return LocalizationRun(
        np.array([s.stamp_ns for s in steps], dtype=np.int64),
        np.array(poses).reshape(-1, 3),
        np.array(covs).reshape(-1, 3, 3),
        np.array(times),
        [{} for _ in steps],
    )
