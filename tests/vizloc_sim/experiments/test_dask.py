"""A study on an existing distributed engine: the runner on a local Dask cluster gives the process pool's results."""

from __future__ import annotations

import numpy as np
import pytest

from vizloc_bayes.params import PAPER as BAYES_PAPER
from vizloc_mcl.params import ROBUST as MCL_ROBUST
from vizloc_sim.experiments.conditions import Condition, Method
from vizloc_sim.experiments.runner import run

distributed = pytest.importorskip("distributed")

TABLE = [
    Condition(
        "walk",
        "two methods on one walk",
        (Method("bayes", "bayes", BAYES_PAPER), Method("mcl", "mcl", MCL_ROBUST)),
        steps=4,
        motion_noise=0.3,
        p_offset=0.2,
        p_mutation=0.001,
    ),
    Condition("kidnap", "a kidnap", (Method("mcl", "mcl", MCL_ROBUST),), scenario="kidnap", steps=6),
]


@pytest.mark.slow
def test_a_local_dask_cluster_gives_the_process_pools_results():
    pooled = run(TABLE, range(2), workers=2, progress=False)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask = run(TABLE, range(2), executor=client.get_executor(), progress=False)
    assert set(dask) == set(pooled) == {"walk/bayes", "walk/mcl", "kidnap"}
    for key in pooled:
        for a, b in zip(pooled[key], dask[key], strict=True):
            assert a.seed == b.seed
            np.testing.assert_array_equal(a.poses, b.poses)
            np.testing.assert_array_equal(a.covs, b.covs)
            assert a.metrics.first_within == b.metrics.first_within
