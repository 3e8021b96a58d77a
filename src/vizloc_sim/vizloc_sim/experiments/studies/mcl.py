"""The Monte Carlo tuning study as condition tables (no ROS here).

Each group (:func:`group`) is a list of conditions; a condition is one world (a map, a scenario,
motion and image noise) and the MCL settings compared on it, so they see the same images. The
``bound`` group adds the yardsticks: the near-optimal particle filter (50,000 samples, the
simulator's own noise models) and the exact-noise oracle (:mod:`vizloc_sim.experiments.methods`).
``python -m vizloc_sim.experiments.studies mcl presets --seeds 20 --first-seed 100``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from vizloc_mcl.params import PAPER, ROBUST, McParams
from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments.conditions import Condition, Method

__all__ = ["GROUPS", "group"]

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
    }


#: The group names (``all`` runs every group but ``bags``, which needs the reference bags).
GROUPS = tuple(_groups())


def group(name: str) -> list[Condition]:
    """The named group of conditions (``all``: every group but ``bags``)."""
    groups = _groups()
    if name == "all":
        return [c for n, g in groups.items() if n != "bags" for c in g]
    if name not in groups:
        raise VizlocError(f"unknown group {name!r}; one of {', '.join(groups)}, all")
    return groups[name]
