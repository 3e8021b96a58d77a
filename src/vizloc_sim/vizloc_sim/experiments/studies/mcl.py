"""The Monte Carlo tuning study as condition tables (no ROS here).

Each group (:func:`group`) is a list of conditions; a condition is one world (a map, a scenario,
motion and image noise) and the MCL settings compared on it, so they see the same images. The
``bound`` group adds the yardsticks: the near-optimal particle filter (50,000 samples, the
simulator's own noise models) and the exact-noise oracle (:mod:`vizloc_sim.experiments.methods`).
``python -m vizloc_sim.experiments.studies mcl presets --seeds 20 --first-seed 100``.

The tuning of ``BEST`` (issue 13) is the ``tune*`` groups, on seeds 1000-1029 only
(``--first-seed 1000 --seeds 30``; the start's jitter, ``tune_start``, on seeds 1040-1439; the
reporting seeds 0-19 of ``make paper`` were not looked at while choosing): :data:`CANDIDATES`, the
steps from ``ROBUST`` to ``BEST``, on the 50-image walks at 30 % and 10 % motion noise (``tune30``,
``tune10``), the kidnap at 10 % (``tune_kidnap``) and the 6-beacon and large maps at 10 %
(``tune_maps``); ``tune_sensor`` the variations around the matched motion model with the start by
sensor resetting at 30 %.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from vizloc_mcl.params import BEST, PAPER, ROBUST, McParams
from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments.conditions import Condition, Method

__all__ = ["BEST_13", "CANDIDATES", "FIELD_CANDIDATES", "GROUPS", "group"]

_NOISY = {"p_offset": 0.2, "p_mutation": 0.001}
_M10: dict[str, Any] = {"motion_noise": 0.10, **_NOISY}
_M30: dict[str, Any] = {"motion_noise": 0.30, **_NOISY}


def _world(name: str, label: str, methods: Mapping[str, McParams | None], **world: Any) -> Condition:
    """A condition; a method whose params are None is the yardstick of that name (optimal, oracle)."""
    return Condition(
        name,
        label,
        tuple(Method(n, n if p is None else "mcl", p) for n, p in methods.items()),
        **world,
    )


#: The motion model of the simulator (translation noise along the heading only, its floors).
_MATCHED = replace(ROBUST, lateral_ratio=0.0, min_sigma_theta=math.radians(0.5))
_STARTED = replace(_MATCHED, start_candidates=50_000)
_LATERAL = replace(_STARTED, lateral_ratio=0.2)

_FIRST_BEST = replace(_LATERAL, n_samples=10_000, injection_budget=50_000)
_KIDNAP = replace(
    _FIRST_BEST,
    alpha_slow=0.0,
    alpha_fast=0.0,
    kidnap_prior=0.01,
    kidnap_candidates=2000,
    kidnap_threshold=0.1,
)
_POOLED = replace(_KIDNAP, candidate_pool=True, start_candidates=100_000, injection_budget=100_000)

#: The steps from ROBUST to BEST, in the order they were tried (seeds 1000-1029, the last ones 1000-1119).
CANDIDATES: dict[str, McParams] = {
    "robust": ROBUST,
    "robust + start 50k": replace(ROBUST, start_candidates=50_000),
    "robust + start 200k": replace(ROBUST, start_candidates=200_000),
    "matched motion": _MATCHED,
    "matched + start 50k": _STARTED,
    "+ lateral 0.2": _LATERAL,
    "+ lateral 0.2, N 10k": replace(_LATERAL, n_samples=10_000),
    "+ lateral 0.2, injection budget 50k": replace(_LATERAL, injection_budget=50_000),
    "+ lateral 0.2, N 10k, injection budget 50k": _FIRST_BEST,
    "+ the kidnap test instead of augmented MCL": _KIDNAP,
    "+ a pool of 100k candidates (start, kidnap, injection)": _POOLED,
    "+ random movement 0.27": replace(_POOLED, random_movement=0.27),
    "+ random movement 0.27, beacon sigma 0.8": replace(BEST, start_jitter=0.0),
    "best (+ start jitter 1)": BEST,
}


def _start_variants() -> dict[str, McParams | None]:
    """The start by sensor resetting of ``BEST``: its jitter and the number of candidates."""
    return {
        "best": BEST,
        **{f"best, start jitter {j:g}": replace(BEST, start_jitter=j) for j in (0.0, 0.25, 0.5, 1.5, 2.0)},
        "best, start 300k": replace(BEST, start_candidates=300_000),
        "best, start 300k, jitter 0": replace(BEST, start_candidates=300_000, start_jitter=0.0),
    }


def _sensor_variants() -> Condition:
    s = _STARTED.sensor
    methods: dict[str, McParams | None] = {
        "matched + start 50k": _STARTED,
        **{f"sigma {g:g}": replace(_STARTED, sensor=replace(s, sigma=g)) for g in (0.5, 0.7, 1.5)},
        "optimal's sensor (0.7, 0.001, 0.0002)": replace(
            _STARTED, sensor=replace(s, sigma=0.7, p_miss=0.001, p_false=0.0002)
        ),
        "p_miss 0.05, p_false 0.01": replace(_STARTED, sensor=replace(s, p_miss=0.05, p_false=0.01)),
        "N 10k": replace(_STARTED, n_samples=10_000),
        "N 20k": replace(_STARTED, n_samples=20_000),
        "random movement 0.35": replace(_STARTED, random_movement=0.35),
        "ess threshold 1 (always)": replace(_STARTED, ess_threshold=1.0),
        "no injection": replace(_STARTED, alpha_slow=0.0, alpha_fast=0.0),
    }
    return _world("tune_sensor30", "30% motion + image noise", methods, **_M30)


def _best_variants() -> dict[str, McParams]:
    """Single changes of ``BEST`` tried against its losses on the 6-beacon and large maps."""
    s = BEST.sensor
    return {
        "robust": ROBUST,
        "best": BEST,
        "best, sigma 1": replace(BEST, sensor=replace(s, sigma=1.0)),
        "best, random movement 0.3": replace(BEST, random_movement=0.3),
        "best + augmented MCL": replace(BEST, alpha_slow=ROBUST.alpha_slow, alpha_fast=ROBUST.alpha_fast),
        "best, N 20k": replace(BEST, n_samples=20_000),
        "best, start 200k": replace(BEST, start_candidates=200_000, injection_budget=200_000),
        "best, lateral 0.4": replace(BEST, lateral_ratio=0.4),
    }


def _estimate_variants() -> dict[str, McParams | None]:
    """The main-cluster estimate of ``BEST`` made tighter (first within depends on it early on),
    beside the near-optimal filter."""
    return {
        "best": BEST,
        "best, cluster radius 0.25": replace(BEST, cluster_radius=0.25),
        "best, cluster radius 0.2": replace(BEST, cluster_radius=0.2),
        "best, heading window 30": replace(BEST, cluster_heading_window=math.radians(30.0)),
        "best, heading window 20": replace(BEST, cluster_heading_window=math.radians(20.0)),
        "best, radius 0.25, window 30": replace(
            BEST, cluster_radius=0.25, cluster_heading_window=math.radians(30.0)
        ),
        "optimal": None,
    }


def _tuned(low: float = 0.10, switch: float = 0.05, sigma: float = 0.8, **more: Any) -> McParams:
    """The issue-13 best with self-tuning prediction noise (``adaptive_low``), a switch rate and a
    beacon pixel deviation (switching both ways at that rate unless ``adaptive_return`` is given)."""
    more.setdefault("adaptive_return", switch)
    return replace(
        BEST_13, adaptive_low=low, adaptive_switch=switch, sensor=replace(BEST_13.sensor, sigma=sigma), **more
    )


#: The issue-13 best configuration (before the self-tuning prediction noise).
BEST_13 = replace(
    BEST,
    adaptive_low=0.0,
    adaptive_switch=0.05,
    adaptive_return=0.05,
    kidnap_density=0.0,
    injection_jitter=0.0,
    sensor=replace(BEST.sensor, sigma=0.8),
)

#: Issue 31, the larger fields (``tune_fields``): the issue-13 best against what was tried, in the
#: order tried (seeds 1000-1015 at 10 % and on the SPL field, 1016-1039 on robocup, the 6-beacon and
#: the large map at 30 %). A fixed random movement cannot serve both noises (0.15 gives an honest
#: NEES at 10 % but tracks far worse at 30 %); the self-tuning noise does; a sharper beacon model
#: (0.6-0.7 pixels) tracks better at 30 %, most on the SPL field; KLD sampling of 10k-40k samples
#: locates sooner on the large map but tracks worse on the 6-beacon one, for 5x the step.
FIELD_CANDIDATES: dict[str, McParams] = {
    "best of issue 13": BEST_13,
    "random movement 0.20": replace(BEST_13, random_movement=0.20),
    "random movement 0.15": replace(BEST_13, random_movement=0.15),
    "random movement 0.10": replace(BEST_13, random_movement=0.10),
    "sigma 0.6": replace(BEST_13, sensor=replace(BEST_13.sensor, sigma=0.6)),
    "self-tuning 0.10": _tuned(),
    "self-tuning 0.10, switch 0.02": _tuned(switch=0.02),
    "self-tuning 0.10, sigma 0.6": _tuned(sigma=0.6),
    "self-tuning 0.12, switch 0.1, sigma 0.6": _tuned(low=0.12, switch=0.1, sigma=0.6),
    "self-tuning 0.08, sigma 0.6": _tuned(low=0.08, sigma=0.6),
    "self-tuning 0.10, sigma 0.7": _tuned(sigma=0.7),
    "self-tuning 0.10, switch 0.2, sigma 0.6": _tuned(switch=0.2, sigma=0.6),
    "self-tuning 0.10, switch 0.2, sigma 0.7": _tuned(switch=0.2, sigma=0.7),
    "self-tuning 0.10, switch 0.1, sigma 0.7": _tuned(switch=0.1, sigma=0.7),
    "self-tuning 0.10, switch 0.1, sigma 0.6": _tuned(switch=0.1, sigma=0.6),
    "self-tuning 0.10, switch 0.2, sigma 0.65": _tuned(switch=0.2, sigma=0.65),
    "self-tuning 0.10, switch 0.2, sigma 0.7, KLD 10k-40k": _tuned(
        switch=0.2, sigma=0.7, kld=True, kld_min=10_000, kld_max=40_000
    ),
    "self-tuning 0.10, up 0.2, down 0.02, sigma 0.7": _tuned(switch=0.2, sigma=0.7, adaptive_return=0.02),
    "self-tuning 0.10, up 0.1, down 0.01, sigma 0.7": _tuned(switch=0.1, sigma=0.7, adaptive_return=0.01),
    "self-tuning 0.15, sigma 0.8": _tuned(low=0.15),
    "self-tuning 0.15, sigma 0.7": _tuned(low=0.15, sigma=0.7),
    "best": BEST,
}


def _fields() -> list[Condition]:
    """``tune_fields``: FIELD_CANDIDATES and the near-optimal filter on the four maps at 10 % and 30 %."""
    methods: dict[str, McParams | None] = {**FIELD_CANDIDATES, "optimal": None}
    maps: dict[str, dict[str, Any]] = {
        "robocup": {},
        "few": {"map_spec": "robocup_few"},
        "large": {"map_spec": "large"},
        "spl": {"map_spec": "spl", "camera_scope": 6.0},
    }
    return [
        _world(f"fields_{name}{level}", f"{name}, {level}% motion + image noise", methods, **where, **noise)
        for name, where in maps.items()
        for level, noise in ((10, _M10), (30, _M30))
    ]


def _tuning() -> dict[str, list[Condition]]:
    variants = _best_variants()
    return {
        "tune_fields": _fields(),
        "tune_start": [
            _world("tune_start30", "30% motion + image noise", _start_variants(), **_M30),
            _world("tune_start10", "10% motion + image noise", _start_variants(), **_M10),
        ],
        "tune_estimate": [
            _world("tune_estimate30", "30% motion + image noise", _estimate_variants(), **_M30)
        ],
        "tune_best": [
            _world("tune_best30", "30% motion + image noise", variants, **_M30),
            _world(
                "tune_best_few",
                "6 beacons, 10% motion + image noise",
                variants,
                map_spec="robocup_few",
                **_M10,
            ),
            _world(
                "tune_best_large", "large map, 10% motion + image noise", variants, map_spec="large", **_M10
            ),
        ],
        "tune30": [_world("tune30", "30% motion + image noise", CANDIDATES, **_M30)],
        "tune10": [_world("tune10", "10% motion + image noise", CANDIDATES, **_M10)],
        "tune_kidnap": [
            _world(
                "tune_kidnap",
                "kidnap half-way of 50, 10% motion + image noise",
                CANDIDATES,
                scenario="kidnap",
                **_M10,
            )
        ],
        "tune_maps": [
            _world(
                "tune_few",
                "6 beacons (robocup_few), 10% motion + image noise",
                CANDIDATES,
                map_spec="robocup_few",
                **_M10,
            ),
            _world(
                "tune_large",
                "large 5.80 x 4.80, 10% motion + image noise",
                CANDIDATES,
                map_spec="large",
                **_M10,
            ),
        ],
        "tune_sensor": [_sensor_variants()],
    }


def _presets() -> list[Condition]:
    both = {"paper": PAPER, "robust": ROBUST}
    return [
        _world("noise_free", "no noise", both, motion_noise=0.0),
        _world("noise10", "10% motion, P_offset 0.2, P_mutation 0.001", both, **_M10),
        _world("noise30", "30% motion, P_offset 0.2, P_mutation 0.001", both, **_M30),
    ]


def _sweep(name: str, label: str, field: str, values: list[Any], **world: Any) -> Condition:
    return _world(name, label, {f"{field}={v:g}": replace(PAPER, **{field: v}) for v in values}, **world)


def _sensor_scales() -> Condition:
    methods = {
        f"scale={s:g}": replace(PAPER, sensor=replace(PAPER.sensor, scale=s))
        for s in (4.0, 16.0, 64.0, 256.0, 1024.0, 4096.0)
    }
    return _world("sensor_scale", "paper preset, eq. 4 scales, 10% motion + image noise", methods, **_M10)


def _sensor_model() -> Condition:
    eq4 = replace(ROBUST.sensor, model="eq4", scale=4.0, p_min=0.01)
    methods = {
        "robust (per-beacon model)": ROBUST,
        "robust, eq. 4 exp(-d^2/4) in [0.01, 1]": replace(ROBUST, sensor=eq4),
        "robust, eq. 4, isotropic (previous)": replace(
            ROBUST, sensor=eq4, lateral_ratio=1.0, min_sigma_xy=0.01, min_sigma_theta=0.03
        ),
    }
    return _world("sensor_model", "30% motion + image noise", methods, **_M30)


def _resampling() -> Condition:
    methods: dict[str, McParams | None] = {
        f"resampling={s}": replace(ROBUST, resampling=s)
        for s in ("multinomial", "systematic", "stratified", "residual")
    }
    methods["ess_threshold=0 (always)"] = replace(ROBUST, ess_threshold=0.0)
    methods["KLD on"] = replace(ROBUST, kld=True, kld_min=500, kld_max=5000)
    return _world("resampling", "robust preset, 30% motion + image noise", methods, **_M30)


def _bags() -> list[Condition]:
    both = {"paper": PAPER, "robust": ROBUST}
    return [
        _world(f"bag_{bag}", f"reference bag bags/{bag}", both, bag=f"bags/{bag}")
        for bag in ("fig2", "walk_noise10", "walk_noise30", "kidnap", "few_beacons", "symmetric", "large")
    ]


def _groups() -> dict[str, list[Condition]]:
    both = {"paper": PAPER, "robust": ROBUST}
    return {
        "presets": _presets(),
        "random_movement": [
            _sweep(
                "random_movement",
                "paper preset, 10% motion + image noise",
                "random_movement",
                [0.05, 0.10, 0.15, 0.25, 0.40],
                **_M10,
            )
        ],
        "samples": [
            _sweep(
                "samples",
                "paper preset, 10% motion + image noise",
                "n_samples",
                [100, 250, 500, 1000, 2000, 5000],
                **_M10,
            )
        ],
        "beacons": [
            _world("beacons_12", "12 beacons (robocup)", {"paper": PAPER}, **_M10),
            _world("beacons_6", "6 beacons (robocup_few)", both, map_spec="robocup_few", **_M10),
        ],
        "large": [
            _world("robocup", "robocup 2.90 x 2.40", both, **_M10),
            _world("large", "large 5.80 x 4.80", both, map_spec="large", **_M10),
        ],
        "sensor": [_sensor_scales()],
        "noise_free": [_world("images_noise_free", "10% motion, noise-free images", both, motion_noise=0.10)],
        "kidnap": [
            _world(
                "kidnap",
                "kidnap at step 30 of 60, 10% motion",
                both,
                scenario="kidnap",
                steps=60,
                motion_noise=0.10,
            )
        ],
        "resampling": [_resampling()],
        "sensor_model": [_sensor_model()],
        "bound": [
            _world(
                "bound30",
                "30% motion + image noise",
                {"robust": ROBUST, "optimal": None, "oracle": None},
                **_M30,
            ),
            _world(
                "bound10",
                "10% motion + image noise",
                {"robust": ROBUST, "optimal": None, "oracle": None},
                **_M10,
            ),
        ],
        "bags": _bags(),
        **_tuning(),
    }


#: The group names (``all`` runs every group but ``bags``, which needs the reference bags, and the
#: ``tune*`` groups).
GROUPS = tuple(_groups())


def group(name: str) -> list[Condition]:
    """The named group of conditions (``all``: every group but ``bags`` and ``tune*``)."""
    groups = _groups()
    if name == "all":
        return [c for n, g in groups.items() if n != "bags" and not n.startswith("tune") for c in g]
    if name not in groups:
        raise VizlocError(f"unknown group {name!r}; one of {', '.join(groups)}, all")
    return groups[name]
