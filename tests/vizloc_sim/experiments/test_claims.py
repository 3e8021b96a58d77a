"""The verdict rules of the paper's claims, on synthetic numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vizloc_sim.experiments import claims
from vizloc_sim.experiments.claims import FAILS, HOLDS, NOT_RUN, PARTLY
from vizloc_sim.experiments.stats import Stats, paired_signs


def synthetic(iterations, final_pos=None, **kw) -> Stats:
    """Stats of made-up runs: ``iterations`` (None = never localized), final errors in metres."""
    its = np.array([np.inf if i is None else i for i in iterations], dtype=float)
    pos = np.full(len(its), 0.05) if final_pos is None else np.asarray(final_pos, float)
    return Stats(iterations=its, final_pos=pos, **kw)


def test_range_verdict():
    assert claims.range_verdict(np.array([2, 3, 3, 4]), 2, 4) == HOLDS
    assert claims.range_verdict(np.array([1, 3, 3, 9, 9, 9]), 2, 4) == PARTLY  # median 6, 2/6 inside
    assert claims.range_verdict(np.array([1, 3, 9, 9, 9]), 2, 4) == FAILS  # 1/5 inside
    assert claims.range_verdict(np.array([10, 12, 14, np.inf]), 2, 4) == FAILS


def test_minimum_sufficient_and_growth():
    assert claims.minimum_sufficient([100, 250, 500, 1000], [0.1, 0.3, 0.85, 0.9]) == 500
    assert claims.minimum_sufficient([100, 250, 500], [0.0, 0.0, 0.0]) == math.inf
    cells = [1e6, 2.25e6, 4e6]
    assert claims.growth_exponent(cells, [10 * c / 1e6 for c in cells]) == pytest.approx(1.0)
    assert claims.growth_exponent(cells, [(c / 1e6) ** 2 for c in cells]) == pytest.approx(2.0)


def firsts(values, **kw) -> Stats:
    """Stats whose runs first get within at ``values`` (None = never) and stay within from there."""
    first = np.array([np.inf if v is None else v for v in values], dtype=float)
    curves = {"pos_err": np.zeros((len(first), 50))}
    return synthetic(list(values), first_within=first, curves=curves, **kw)


def test_iteration_rules_read_first_within():
    assert claims.rule_bayes_iterations({"bayes_ideal": firsts([2, 3, 3, 4])}).verdict == HOLDS
    assert claims.rule_bayes_iterations({"bayes_ideal": firsts([None, None, 9])}).verdict == FAILS
    # first within at 2-4 images in a third of the runs: partly
    assert claims.rule_bayes_iterations({"bayes_ideal": firsts([2, 9, 9])}).verdict == PARTLY
    # staying within does not count, first within does: never staying but first within at 3 holds
    first_only = synthetic([None, None, None], first_within=np.array([3.0, 3.0, 3.0]))
    assert claims.rule_bayes_iterations({"bayes_ideal": first_only}).verdict == HOLDS
    assert claims.rule_mcl_iterations({"mcl_ideal": firsts([13, 14, 15, 20])}).verdict == HOLDS
    verdict = claims.rule_mcl_iterations({"mcl_ideal": firsts([5, 6, None])})
    assert verdict.verdict == FAILS and "2/3 runs" in verdict.measured and "first within" in verdict.rule
    stats = {
        "bayes_beacons_6": firsts([None, 9, 12]),
        "bayes_ideal": firsts([3, 4, 5]),
        "bayes_beacons_24": firsts([2, 2, 3]),
    }
    assert claims.rule_more_beacons(stats).verdict == HOLDS
    stats["bayes_beacons_24"] = firsts([9, 9, 9])
    assert claims.rule_more_beacons(stats).verdict == FAILS
    same = {"bayes_ideal": firsts([2, 3, 3]), "bayes_symmetric": firsts([3, 3, 4])}
    assert claims.rule_symmetric_iterations(same).verdict == HOLDS
    same["bayes_symmetric"] = firsts([8, 9, 9])
    assert claims.rule_symmetric_iterations(same).verdict == FAILS


def test_fewer_beacons_degrade_gracefully():
    base = firsts([2, 3, 3], inside_after=np.array([1.0, 0.9, 0.8]))
    few = firsts([4, 6, None], inside_after=np.array([0.7, 0.5, np.nan]))
    assert claims.rule_fewer_beacons({"bayes_beacons_6": few, "bayes_ideal": base}).verdict == HOLDS
    poor = firsts([4, None, None], inside_after=np.array([0.1, np.nan, np.nan]))
    assert claims.rule_fewer_beacons({"bayes_beacons_6": poor, "bayes_ideal": base}).verdict == PARTLY
    never = firsts([None, None, None], inside_after=np.full(3, np.nan))
    assert claims.rule_fewer_beacons({"bayes_beacons_6": never, "bayes_ideal": base}).verdict == FAILS


def test_accuracy_rules():
    combined = {
        "bayes_combined": synthetic([3, 4], final_pos=[0.01, 0.02], final_head=np.radians([2.0, 3.0]))
    }
    assert claims.rule_bayes_combined(combined).verdict == HOLDS
    combined["bayes_combined"].final_head = np.radians([8.0, 9.0])
    assert claims.rule_bayes_combined(combined).verdict == PARTLY
    good = synthetic([10] * 5, final_pos=[0.05] * 4 + [0.3], final_dcos=np.array([0.01] * 5))
    assert claims.rule_mcl_noise({"mcl_noise10": good}).verdict == HOLDS  # 4/5 within
    most = synthetic([10] * 5, final_pos=[0.05] * 3 + [0.3] * 2, final_dcos=np.array([0.01] * 5))
    assert claims.rule_mcl_noise({"mcl_noise10": most}).verdict == PARTLY  # medians within, 3/5 runs
    bad = synthetic([None] * 3, final_pos=[0.5] * 3, final_dcos=np.array([0.5] * 3))
    assert claims.rule_mcl_noise({"mcl_noise10": bad}).verdict == FAILS


def test_sweep_rules():
    def sweep(kind, values, errors=None, localized=None):
        out = {}
        for i, v in enumerate(values):
            ok = 10 if localized is None else localized[i]
            its = [5] * ok + [None] * (10 - ok)
            pos = [0.05] * 10 if errors is None else [errors[i]] * 10
            out[claims.sweep_name(kind, v)] = synthetic(its, final_pos=pos)
        return out

    rm = claims.RANDOM_MOVEMENTS  # (0.05, 0.10, 0.15, 0.25, 0.40)
    assert claims.rule_random_movement(sweep("rm", rm, errors=[0.3, 0.2, 0.1, 0.2, 0.3])).verdict == HOLDS
    assert claims.rule_random_movement(sweep("rm", rm, errors=[0.1, 0.3, 0.11, 0.3, 0.3])).verdict == PARTLY
    assert claims.rule_random_movement(sweep("rm", rm, errors=[0.1, 0.3, 0.3, 0.3, 0.3])).verdict == FAILS
    n = claims.SAMPLE_COUNTS  # (100, 250, 500, 1000, 2000)
    assert claims.rule_samples(sweep("samples", n, localized=[0, 2, 9, 10, 10])).verdict == HOLDS
    assert claims.rule_samples(sweep("samples", n, localized=[0, 9, 9, 10, 10])).verdict == PARTLY
    assert claims.rule_samples(sweep("samples", n, localized=[10, 10, 10, 10, 10])).verdict == FAILS
    b = claims.BEACON_COUNTS  # (6, 9, 12, 18, 24)
    assert claims.rule_beacons(sweep("beacons", b, localized=[1, 3, 9, 9, 10])).verdict == HOLDS
    s = claims.SENSOR_SCALES  # (16, 64, 256, 1024, 4096)
    assert claims.rule_sensor_model(sweep("scale", s, localized=[0, 5, 9, 6, 1])).verdict == HOLDS
    assert claims.rule_sensor_model(sweep("scale", s, localized=[0, 9, 9, 6, 1])).verdict == PARTLY
    assert claims.rule_sensor_model(sweep("scale", s, localized=[10, 9, 2, 6, 1])).verdict == FAILS


def test_kidnap_goal_and_comparison_rules():
    kidnap = claims._kidnap_rule("k")

    def recovered(values):
        return synthetic(
            [None] * len(values), recovery=np.array([np.inf if v is None else v for v in values], float)
        )

    assert kidnap({"k": recovered([3] * 8 + [None] * 2)}).verdict == HOLDS
    assert kidnap({"k": recovered([3] * 6 + [None] * 4)}).verdict == PARTLY
    assert kidnap({"k": recovered([None] * 10)}).verdict == FAILS
    tracking = {
        "h2h_noise30/bayes_paper": firsts([3, 3, None], inside_after=np.array([0.9, 0.8, np.nan])),
        "h2h_noise30/mcl_paper": firsts([10, None, None], inside_after=np.array([0.5, np.nan, np.nan])),
    }
    assert claims.rule_mcl_vs_bayes_noise(tracking).verdict == HOLDS
    tracking["h2h_noise30/mcl_paper"] = firsts([2, 2, 2], inside_after=np.array([1.0, 1.0, 1.0]))
    assert claims.rule_mcl_vs_bayes_noise(tracking).verdict == FAILS
    stats = {
        "h2h_noise10/bayes_paper": synthetic([3], ms=np.array([20.0])),
        "h2h_noise10/mcl_paper": synthetic([3], ms=np.array([1.0])),
    }
    assert claims.rule_mcl_faster(stats).verdict == HOLDS
    stats["h2h_noise10/mcl_paper"].ms = np.array([30.0])
    assert claims.rule_mcl_faster(stats).verdict == FAILS


def test_missing_conditions_are_not_run():
    verdicts = claims.evaluate_claims({"mcl_ideal": firsts([14, 15])})
    by_key = {claim.key: verdict for claim, verdict in verdicts}
    assert by_key["mcl_iterations"].verdict == HOLDS
    assert by_key["bayes_iterations"].verdict == NOT_RUN and "bayes_ideal" in by_key["bayes_iterations"].rule


def tracked(first, inside, rmse, nees, **kw) -> Stats:
    """Stats of runs first within at ``first`` with the same inside after, RMSE after and NEES each."""
    n = len(first)
    return firsts(
        first,
        inside_after=np.full(n, inside),
        rmse_after=np.full(n, rmse),
        nees=np.full(n, nees),
        **kw,
    )


def test_hardest_goal_checks_every_figure_and_names_the_bound():
    goal = claims._hardest_goal("best")
    good = tracked([3, 3, 4], 0.93, 0.055, 1.2)
    optimal = tracked([3, 3, 3], 0.94, 0.05, 1.0)
    verdict = goal({"h2h_noise30/best": good, "h2h_noise30/optimal": optimal})
    assert verdict.verdict == HOLDS and "near-optimal: first within 3" in verdict.measured
    # one run never within: most checks hold, not all
    assert goal({"h2h_noise30/best": tracked([3, 3, None], 0.93, 0.055, 1.2)}).verdict == PARTLY
    # over-confident covariance (NEES 4) and loose tracking
    verdict = goal({"h2h_noise30/best": tracked([3, 3, 4], 0.80, 0.07, 4.0)})
    assert verdict.verdict == FAILS and "NEES 4.00 ✗" in verdict.measured
    assert goal({"h2h_noise30/best": tracked([3, 3, 4], 0.93, 0.055, 0.5)}).verdict == PARTLY


def test_tracking_recovery_and_maps_goals():
    assert claims._tracking_goal("b")({"h2h_noise10/b": tracked([2, 2], 0.98, 0.04, 1)}).verdict == HOLDS
    assert claims._tracking_goal("b")({"h2h_noise10/b": tracked([2, 2], 0.95, 0.04, 1)}).verdict == FAILS
    recovery = claims._recovery_goal("b")
    assert (
        recovery({"h2h_kidnap/b": synthetic([None] * 3, recovery=np.array([4.0, 6.0, 9.0]))}).verdict == HOLDS
    )
    assert (
        recovery({"h2h_kidnap/b": synthetic([None] * 3, recovery=np.array([4.0, 7.0, np.inf]))}).verdict
        == FAILS
    )
    maps = claims._no_worse_goal("b", "r")
    same = {f"h2h_{m}/{k}": tracked([5, 6], 0.9, 0.05, 1) for m in ("few", "large") for k in ("b", "r")}
    assert maps(same).verdict == HOLDS
    # within the slack of inside after, still no worse; a later first within on one map is a miss
    assert maps({**same, "h2h_few/b": tracked([5, 6], 0.895, 0.05, 1)}).verdict == HOLDS
    assert maps({**same, "h2h_large/b": tracked([9, 9], 0.9, 0.05, 1)}).verdict == PARTLY
    worse = tracked([9, 9], 0.8, 0.05, 1)
    assert maps({**same, "h2h_few/b": worse, "h2h_large/b": worse}).verdict == FAILS


def test_paired_signs_counts_and_exact_p():
    # 10 runs above, none below: p = 2 / 2^10; a tie (inf against inf) and a NaN pair are not counted
    a = [5.0] * 10 + [np.inf, np.nan]
    b = [4.0] * 10 + [np.inf, 3.0]
    paired = paired_signs(a, b)
    assert (paired.greater, paired.less, paired.ties) == (10, 0, 1)
    assert paired.p == pytest.approx(2.0 / 1024)
    assert paired_signs(b, a).p == paired.p and paired_signs(b, a).less == 10
    # 9 against 6 with 5 ties: sum_{i<=6} C(15, i) / 2^15 doubled
    split = paired_signs([1.0] * 9 + [0.0] * 6 + [2.0] * 5, [0.0] * 9 + [1.0] * 6 + [2.0] * 5)
    assert (split.greater, split.less, split.ties) == (9, 6, 5)
    assert split.p == pytest.approx(2 * sum(math.comb(15, i) for i in range(7)) / 2**15)
    assert paired_signs([1.0], [1.0]).p == 1.0
    # by seed: the runs of seed 7 are compared with each other, whatever their order
    by_seed = paired_signs([1.0, 9.0], [0.0, 5.0], seeds_a=[3, 7], seeds_b=[7, 3])
    assert (by_seed.greater, by_seed.less) == (1, 1)  # seed 3: 1 < 5, seed 7: 9 > 0
    by_position = paired_signs([1.0, 9.0], [0.0, 5.0])
    assert (by_position.greater, by_position.less) == (2, 0)
    with pytest.raises(ValueError, match="2 runs against 3"):
        paired_signs([1.0, 2.0], [1.0, 2.0, 3.0])


def test_maps_goal_reports_the_paired_comparison():
    maps = claims._no_worse_goal("b", "r")
    same = {f"h2h_{m}/{k}": tracked([5, 6, 7], 0.9, 0.05, 1) for m in ("few", "large") for k in ("b", "r")}
    later = tracked([6, 7, 7], 0.9, 0.05, 1)
    text = maps({**same, "h2h_large/b": later}).measured
    assert (
        "large: first within 7 (before 6; paired: later on 2, sooner on 0 of 3 bags, sign test p 0.50)"
        in text
    )
    assert (
        "few: inside after 0.900 (before 0.900; paired: lower on 0, higher on 0 of 3 bags, sign test p 1.00)"
        in text
    )
    # the near-optimal filter's figures beside them where it ran on the same bags (not part of the rule)
    bound = {**same, "h2h_large/b": later, "h2h_large/optimal": tracked([8, 9, 9], 0.8, 0.05, 1)}
    text = maps(bound).measured
    assert "large: first within 7 (before 6; near-optimal 9; paired: later on 2" in text
    assert "large: inside after 0.900 (before 0.900; near-optimal 0.800; paired:" in text
    assert "few: first within 6 (before 6; paired:" in text
    assert maps(bound).verdict == maps({**same, "h2h_large/b": later}).verdict
    ten = [tracked([5] * 10, 0.9, 0.05, 1), tracked([6] * 10, 0.9, 0.05, 1)]
    runs = {**{k: ten[0] for k in same}, "h2h_few/b": ten[1]}
    assert "later on 10, sooner on 0 of 10 bags, sign test p < 0.01)" in maps(runs).measured


def test_exponential_prediction_runs_through_the_two_smallest_cubes():
    cells = [1e6, 2e6, 4e6, 8e6]
    doubling = [10.0 * 2 ** (c / 1e6 - 1) for c in cells]  # an exponential: x2 per million cells
    assert claims.exponential_prediction(cells, doubling) == pytest.approx(doubling[-1])
    linear = [10.0 * c / 1e6 for c in cells]  # x2 from 1 M to 2 M, so the exponential says x128 at 8 M
    assert claims.exponential_prediction(cells, linear) == pytest.approx(10.0 * 2**7)
    assert claims.exponential_prediction(cells[::-1], linear[::-1]) == pytest.approx(10.0 * 2**7)


def test_bound_goal_reads_each_larger_field_against_the_near_optimal_filter():
    goal = claims._bound_goal("b", ("h2h_large30", "h2h_spl30"))
    optimal = tracked([8, 9, 9], 0.80, 0.05, 1, seeds=np.arange(3))
    near = {f"{c}/{m}": s for c in ("h2h_large30", "h2h_spl30") for m, s in (("optimal", optimal),)}
    ok = {
        **near,
        "h2h_large30/b": tracked([10, 11, 11], 0.76, 0.06, 1),
        "h2h_spl30/b": tracked([9] * 3, 0.8, 0.05, 1),
    }
    verdict = goal(ok)
    assert verdict.verdict == HOLDS
    assert "large30: first within 11 (near-optimal 9) ✓" in verdict.measured
    assert "large30: inside after 0.760 (near-optimal 0.800) ✓" in verdict.measured
    assert "near-optimal: first within 9, inside after 0.800" in verdict.measured  # its figures beside
    assert "large30, seeds 0-2 (same bags: near-optimal" in verdict.measured  # and the seeds they read
    # three images later on one field: a miss; 0.06 below on the other too: most checks fail
    late = {**ok, "h2h_spl30/b": tracked([12] * 3, 0.8, 0.05, 1)}
    assert goal(late).verdict == PARTLY and "spl30: first within 12 (near-optimal 9) ✗" in goal(late).measured
    low = {**late, "h2h_large30/b": tracked([10, 11, 11], 0.74, 0.06, 1)}
    assert goal(low).verdict == FAILS


def test_nees_goal_checks_every_map_and_noise():
    goal = claims._nees_goal("b", ("h2h_noise10", "h2h_noise30", "h2h_spl30"))
    honest = {f"{c}/b": tracked([3, 3], 0.9, 0.05, 1.1) for c in ("h2h_noise10", "h2h_noise30", "h2h_spl30")}
    assert goal(honest).verdict == HOLDS
    cautious = {**honest, "h2h_noise10/b": tracked([3, 3], 0.9, 0.05, 0.36)}
    assert goal(cautious).verdict == PARTLY and "noise10: 0.36 ✗" in goal(cautious).measured
    bad = {**cautious, "h2h_spl30/b": tracked([3, 3], 0.9, 0.05, 2.6)}
    assert goal(bad).verdict == FAILS
    with_bound = {**honest, "h2h_spl30/optimal": tracked([3, 3], 0.9, 0.05, 0.9)}
    assert "spl30: 1.10 (near-optimal 0.90) ✓" in goal(with_bound).measured
