"""The one experiment runner: the seeding rule, determinism on any executor, one bag for all methods."""

from __future__ import annotations

import concurrent.futures
from dataclasses import replace

import numpy as np
import pytest

from vizloc_bayes.params import PAPER as BAYES_PAPER
from vizloc_mcl.params import PAPER as MCL_PAPER
from vizloc_mcl.params import ROBUST as MCL_ROBUST
from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments import methods
from vizloc_sim.experiments.conditions import Condition, Method
from vizloc_sim.experiments.runner import Job, jobs_of, run, run_job

BOTH = Condition(
    "both",
    "both methods",
    (Method("bayes", "bayes", BAYES_PAPER), Method("mcl", "mcl", MCL_PAPER)),
    steps=5,
    motion_noise=0.1,
)


def test_every_method_of_a_condition_sees_the_same_images():
    bayes = run_job(Job(BOTH, BOTH.methods[0], seed=4))
    mcl = run_job(Job(BOTH, BOTH.methods[1], seed=4))
    np.testing.assert_array_equal(bayes.truth, mcl.truth)
    assert bayes.key == "both/bayes" and mcl.key == "both/mcl"
    other = run_job(Job(BOTH, BOTH.methods[0], seed=5))
    assert not np.array_equal(bayes.truth, other.truth)


def test_results_are_deterministic_for_any_worker_count_and_executor():
    inline = run([BOTH], range(3), workers=1, progress=False)
    pooled = run([BOTH], range(3), workers=2, progress=False)
    with concurrent.futures.ThreadPoolExecutor(2) as threads:
        threaded = run([BOTH], range(3), executor=threads, progress=False)
    for key in BOTH.keys():
        for a, b, c in zip(inline[key], pooled[key], threaded[key], strict=True):
            assert a.seed == b.seed == c.seed
            np.testing.assert_array_equal(a.poses, b.poses)
            np.testing.assert_array_equal(a.poses, c.poses)
            assert a.metrics.first_within == b.metrics.first_within
    assert [r.seed for r in inline["both/mcl"]] == [0, 1, 2]


def test_the_seed_drives_the_sampler_as_localize_bag_does():
    """Run s of the runner gives MCL ``default_rng(s)``: the generator ``-p seed:=s`` builds."""
    condition = replace(BOTH, methods=(Method("mcl", "mcl", MCL_ROBUST),))
    a = run_job(Job(condition, condition.methods[0], seed=7))
    b = run_job(Job(condition, condition.methods[0], seed=7))
    c = run_job(Job(condition, replace(condition.methods[0], params=replace(MCL_ROBUST, seed=99)), seed=8))
    np.testing.assert_array_equal(a.poses, b.poses)
    assert not np.array_equal(a.poses, c.poses)


def test_the_grid_sensor_cache_is_built_once_per_process():
    methods._CACHES.clear()
    first = run_job(Job(BOTH, BOTH.methods[0], seed=3, steps=3))
    run_job(Job(BOTH, BOTH.methods[0], seed=4, steps=3))
    repeat = run_job(Job(BOTH, BOTH.methods[0], seed=3, steps=3))
    assert len(methods._CACHES) == 1
    assert first.startup_s > 0 and repeat.startup_s == first.startup_s
    np.testing.assert_array_equal(first.pos_err, repeat.pos_err)  # nothing carried over between runs
    assert first.pos_err.shape == (3,) and "mode_cells" in first.core_metrics


def test_jobs_run_costliest_first_and_max_seeds_keeps_the_first():
    timing = replace(BOTH, name="timing", max_seeds=1)
    jobs = jobs_of([BOTH, timing], range(3))
    assert [j.method.kind for j in jobs][:2] == ["bayes", "bayes"]
    assert sorted(j.seed for j in jobs if j.condition.name == "timing") == [0, 0]


def test_a_seed_factor_runs_the_seeds_then_as_many_more_again_on_from_the_highest():
    tripled = replace(BOTH, name="tripled", seed_factor=3)
    assert tripled.seeds_of(range(20)) == list(range(60))
    assert tripled.seeds_of([1000, 1001]) == [1000, 1001, 1002, 1003, 1004, 1005]
    jobs = jobs_of([BOTH, tripled], [5, 6])
    assert sorted({j.seed for j in jobs if j.condition.name == "tripled"}) == [5, 6, 7, 8, 9, 10]
    assert sorted({j.seed for j in jobs if j.condition.name == "both"}) == [5, 6]
    with pytest.raises(VizlocError, match="seed_factor must be at least 1, got 0"):
        replace(BOTH, seed_factor=0)


def test_a_kidnap_is_scored_from_the_kidnapped_image():
    condition = Condition("k", "kidnap", (Method("mcl", "mcl", MCL_PAPER),), scenario="kidnap", steps=12)
    result = run_job(Job(condition, condition.methods[0], seed=1))
    assert result.metrics.start == 6  # the scenario's default: half-way
    assert result.metrics.recovery == result.metrics.first_within


def test_the_oracle_tracks_and_the_near_optimal_filter_is_matched_to_the_world():
    condition = Condition(
        "bound",
        "bound",
        (Method("oracle", "oracle"),),
        steps=8,
        motion_noise=0.3,
        p_offset=0.2,
        p_mutation=0.001,
    )
    result = run_job(Job(condition, condition.methods[0], seed=2))
    assert result.metrics.first_within == 1 and result.pos_err[0] == 0.0
    assert result.metrics.inside_after >= 0.5
    optimal = methods.optimal_params(condition)
    assert optimal.n_samples == methods.OPTIMAL_SAMPLES and optimal.random_movement == 0.3
    assert optimal.lateral_ratio == 0.0 and optimal.sensor.model == "beacons"


def test_an_unknown_method_kind_is_refused():
    from vizloc_msgs_py.errors import VizlocError

    with pytest.raises(VizlocError, match="kind must be one of"):
        Method("x", "kalman")


def test_a_condition_s_camera_scope_reaches_the_simulator_and_the_filter():
    wide = replace(BOTH, camera_scope=6.0)
    assert wide.camera().L == 6.0 and wide.sim_params().camera.L == 6.0
    assert BOTH.camera().L == 2.5 and "camera scope 6 m" in wide.describe()
    near, far = (run_job(Job(c, c.methods[1], seed=2)) for c in (BOTH, wide))
    np.testing.assert_array_equal(near.truth, far.truth)  # the same walk, seen further
    assert not np.array_equal(near.poses, far.poses)
