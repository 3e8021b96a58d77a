"""The grid Bayes tuning study as condition tables (no ROS here).

Worlds (:data:`WORLDS`): the simulator's ``random_walk`` (and ``kidnap``) with the paper's combined
image noise (P_offset 0.2, P_mutation 0.001) on robocup and its variants; ``paper30`` is the
paper's own Fig. 2 run (``scenario = "paper"``, 10 images). Settings (:data:`SETTINGS`): the two
presets, single changes from the paper's, and the candidates screened for the robust preset
(:data:`SWEEP`: the normalised-mode grid). :func:`conditions` makes one condition per world with
the chosen settings as its methods, so every setting sees the same images.
``python -m vizloc_sim.experiments.studies bayes --settings paper,robust --worlds noise30``.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from typing import Any

from vizloc_bayes.params import BEST, PRESETS, BayesParams
from vizloc_sim.experiments.conditions import Condition, Method

__all__ = ["BOUND_METHODS", "SETTINGS", "SWEEP", "WORLDS", "conditions"]

_NOISY = {"p_offset": 0.2, "p_mutation": 0.001}

#: The worlds of the study: condition fields (the methods are added by :func:`conditions`).
WORLDS: dict[str, dict[str, Any]] = {
    "noise30": {"motion_noise": 0.3, "steps": 30, **_NOISY},
    "noise10": {"motion_noise": 0.1, "steps": 30, **_NOISY},
    "symmetric30": {"map_spec": "robocup_symmetric", "motion_noise": 0.3, "steps": 30, **_NOISY},
    "few30": {"map_spec": "robocup_few", "motion_noise": 0.3, "steps": 30, **_NOISY},
    "large30": {"map_spec": "large", "motion_noise": 0.3, "steps": 40, **_NOISY},
    "kidnap30": {"scenario": "kidnap", "kidnap_step": 25, "motion_noise": 0.3, "steps": 50, **_NOISY},
    "paper30": {"scenario": "paper", "motion_noise": 0.3, "steps": 10, **_NOISY},
    # the head-to-head worlds of make paper (50 images; vizloc_sim.experiments.paper), for issue 13
    "h30": {"motion_noise": 0.3, "steps": 50, **_NOISY},
    "h10": {"motion_noise": 0.1, "steps": 50, **_NOISY},
    "kidnap10": {"scenario": "kidnap", "motion_noise": 0.1, "steps": 50, **_NOISY},
    "few10": {"map_spec": "robocup_few", "motion_noise": 0.1, "steps": 50, **_NOISY},
    "large10": {"map_spec": "large", "motion_noise": 0.1, "steps": 50, **_NOISY},
    # the same bags with the yardsticks beside the settings: the near-optimal filter and the oracle
    "bound30": {"motion_noise": 0.3, "steps": 50, "bound": True, **_NOISY},
    "bound10": {"motion_noise": 0.1, "steps": 50, "bound": True, **_NOISY},
}

PAPER = PRESETS["paper"]


def _with(base: BayesParams, sensor: dict[str, Any] | None = None, **changes: Any) -> BayesParams:
    """``base`` with ``changes``, its sensor model with ``sensor``."""
    if sensor:
        changes["sensor"] = replace(base.sensor, **sensor)
    return replace(base, **changes)


#: Named settings: the two presets and a few single changes from the paper.
SETTINGS: dict[str, BayesParams] = {
    **PRESETS,
    "paper+enter_floor": _with(PAPER, entering_probability=PAPER.cube_p_min),
    "paper+blur0.3": _with(PAPER, motion_blur=0.3),
    "paper+s3+pobs1e-3..0.9": _with(PAPER, {"scale": 9.0, "p_min": 1e-3, "p_max": 0.9}),
    "norm": _with(PAPER, normalised=True),
    "norm+s3+pmin1e-3": _with(PAPER, {"scale": 9.0, "p_min": 1e-3}, normalised=True),
    # the robust preset with the per-beacon sensor model; not adopted: no better than eq. 4 on
    # seeds 0-19 and 200-219
    "robust+beacons": _with(
        PRESETS["robust"], {"model": "beacons", "p_min": 1e-10, "sigma": 2.5, "p_miss": 0.05, "p_false": 0.01}
    ),
}
_BASE = _with(
    PAPER,
    {"p_min": 1e-3},
    normalised=True,
    blur_floor_cells=0.3,
    blur_floor_deg=0.5,
    blur_max_heading_cells=30,
)
SETTINGS.update(
    {
        "cand s1.5 blur0.2": _with(_BASE, {"scale": 2.25}, motion_blur=0.2),
        "cand s1.5 blur0.3": _with(_BASE, {"scale": 2.25}, motion_blur=0.3),
        "cand s2 blur0.3": _with(_BASE, {"scale": 4.0}, motion_blur=0.3),
        "cand s2 blur0.3 mem0.9": _with(_BASE, {"scale": 4.0}, motion_blur=0.3, memory=0.9),
        "cand s2 blur0.3 floor1e-6": _with(_BASE, {"scale": 4.0}, motion_blur=0.3, belief_floor=1e-6),
        "cand s1 blur0.3": _with(_BASE, {"scale": 1.0}, motion_blur=0.3),
        "cand s0.7 blur0.3": _with(_BASE, {"scale": 0.49}, motion_blur=0.3),
        "cand s1 blur0.2": _with(_BASE, {"scale": 1.0}, motion_blur=0.2),
        "cand s1 blur0.45": _with(_BASE, {"scale": 1.0}, motion_blur=0.45),
        "cand s1 blur0.3 pmin1e-2": _with(_BASE, {"scale": 1.0, "p_min": 1e-2}, motion_blur=0.3),
        "cand s1 blur0.6": _with(_BASE, {"scale": 1.0}, motion_blur=0.6),
        "cand s1 blur0.8": _with(_BASE, {"scale": 1.0}, motion_blur=0.8),
        "cand s1.5 blur0.6": _with(_BASE, {"scale": 2.25}, motion_blur=0.6),
        "cand s1 blur0.45 floors1": _with(
            _BASE, {"scale": 1.0}, motion_blur=0.45, blur_floor_cells=1.0, blur_floor_deg=2.0
        ),
    }
)


# Issue 13: the per-beacon sensor model, the heading motion model, the window estimate (seeds 1000-1029)
_BEACONS = _with(
    PRESETS["robust"],
    {"model": "beacons", "sigma": 0.7, "p_miss": 0.05, "p_false": 0.02, "p_min": 1e-6},
    estimate_window_cells=4,
    estimate_window_deg=10.0,
)
# the heading motion model on the per-beacon sensor: BEST (vizloc_bayes.params) with every slice moved exactly
_HEADING = _with(BEST, motion_threshold=0.0)
#: The fields of the heading motion model (and the window estimate), to put on another sensor model.
_HEADING_FIELDS = (
    "motion_model",
    "motion_blur",
    "translation_blur",
    "rotation_blur",
    "blur_floor_cells",
    "blur_floor_deg",
    "blur_max_cells",
    "blur_max_heading_cells",
    "estimate_window_cells",
    "estimate_window_deg",
)
SETTINGS.update(
    {
        "i13 heading t0.3 r0.6": _HEADING,
        "i13 heading t0.3 r0.6 thr1e-6": _with(_HEADING, motion_threshold=1e-6),
        **{
            f"i13 heading thr1e-6 win{c}/{d}": _with(
                _HEADING, motion_threshold=1e-6, estimate_window_cells=c, estimate_window_deg=float(d)
            )
            for c, d in ((4, 5), (4, 3), (3, 5), (6, 5), (6, 10))
        },
        **{
            f"i13 heading thr1e-6 t{t:g} r{r:g} f{f:g}": _with(
                _HEADING, motion_threshold=1e-6, translation_blur=t, rotation_blur=r, blur_floor_deg=f
            )
            for t, r, f in (
                (0.3, 0.3, 0.5),
                (0.3, 0.4, 0.5),
                (0.3, 0.8, 0.5),
                (0.3, 0.4, 1.5),
                (0.3, 0.3, 2.5),
                (0.25, 0.6, 0.5),
                (0.4, 0.6, 0.5),
            )
        },
        "i13 heading t0.3 r0.6 thr1e-4": _with(_HEADING, motion_threshold=1e-4),
        "i13 heading t0.3 r0.6 thr1e-6 eq4": _with(
            PRESETS["robust"],
            **{k: getattr(_HEADING, k) for k in _HEADING_FIELDS},
            motion_threshold=1e-6,
        ),
        # the heading spread capped (its cost on a spread belief follows the kernel's width): 45 taken
        # into BEST (seeds 1000-1039); "i13 best heading cap 90" is BEST before
        **{f"i13 best heading cap {c}": _with(BEST, blur_max_heading_cells=c) for c in (20, 30, 45, 90)},
        "i13 best": BEST,
        # for the sparse maps (few10, large10), where BEST locates later than the robust preset; none
        # taken: 0.85 did better on the maps (seeds 1000-1039) but left the NEES at 30 % under 0.6 on the
        # reporting seeds, 1 and 1.2 fall under 0.90 inside after at 30 % on the tuning seeds
        **{f"i13 best sigma{v:g}": _with(BEST, {"sigma": v}) for v in (0.85, 1.0, 1.2)},
        "i13 best sigma0.85 pmin1e-3": _with(BEST, {"sigma": 0.85, "p_min": 1e-3}),
        "i13 best pmin1e-3": _with(BEST, {"p_min": 1e-3}),
        "i13 best pmin1e-4": _with(BEST, {"p_min": 1e-4}),
        "i13 best miss0.1": _with(BEST, {"p_miss": 0.1}),
        # the false-beacon term for the sparse maps: 0.005 taken into BEST (seeds 1000-1039; 1040-1099 at
        # 30 %); "i13 best false0.02" is BEST before
        **{f"i13 best false{v:g}": _with(BEST, {"p_false": v}) for v in (0.02, 0.01, 0.002)},
        **{f"i13 best miss{v:g}": _with(BEST, {"p_miss": v}) for v in (0.02, 0.01)},
        "i13 best t0.45": _with(BEST, translation_blur=0.45),
        "i13 best floor0.3": _with(BEST, blur_floor_cells=0.3),
        # fewer slices moved exactly (the step's cost follows them), for the live latency of issue 14:
        # 1e-4 taken into BEST (seeds 1000-1039); "i13 best thr1e-06" is BEST before
        **{f"i13 best thr{v:g}": _with(BEST, motion_threshold=v) for v in (1e-6, 1e-4, 1e-3)},
        "i13 iso 0.3": _with(
            _BEACONS, motion_blur=0.3, blur_floor_cells=0.1, blur_max_cells=10, blur_max_heading_cells=90
        ),
        "i13 iso 0.45": _with(
            _BEACONS, motion_blur=0.45, blur_floor_cells=0.1, blur_max_cells=10, blur_max_heading_cells=90
        ),
        "i13 iso 0.6": _with(
            _BEACONS, motion_blur=0.6, blur_floor_cells=0.1, blur_max_cells=10, blur_max_heading_cells=90
        ),
    }
)


def _sweep() -> dict[str, BayesParams]:
    """The normalised-mode grid searched for the robust preset (``s`` the width of exp(-d^2 / s^2))."""
    grid = {}
    for s, p_min, blur, window in itertools.product((1.5, 2.0, 3.0), (1e-2, 1e-3), (0.2, 0.3, 0.5), (2, 5)):
        grid[f"norm s{s:g} pmin{p_min:g} blur{blur:g} win{window}"] = _with(
            PAPER,
            {"scale": s * s, "p_min": p_min},
            normalised=True,
            motion_blur=blur,
            blur_floor_cells=0.3,
            blur_floor_deg=0.5,
            blur_max_heading_cells=30,
            estimate_window_cells=window,
            estimate_window_deg=2.0 * window,
        )
    return grid


#: The sweep of ``--sweep``.
SWEEP: dict[str, BayesParams] = _sweep()


#: The yardsticks a world with ``bound`` runs beside the settings (:mod:`vizloc_sim.experiments.methods`).
BOUND_METHODS = (Method("optimal", "optimal"), Method("oracle", "oracle"))


def conditions(worlds: list[str], settings: dict[str, BayesParams]) -> list[Condition]:
    """One condition per world, the settings its methods (all on the same images); a world with
    ``bound`` also runs the near-optimal filter and the oracle on those images."""
    methods = tuple(Method(name, "bayes", params) for name, params in settings.items())
    out = []
    for world in worlds:
        fields = dict(WORLDS[world])
        extra = BOUND_METHODS if fields.pop("bound", False) else ()
        out.append(Condition(world, f"Bayes study: {world}", methods + extra, **fields))
    return out
