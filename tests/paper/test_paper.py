"""make paper: a reduced run end to end, determinism, derived maps and the verdict rules."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.map_model import load_map
from vizloc_sim import paper
from vizloc_sim.paper import FAILS, HOLDS, NOT_RUN, PARTLY, Stats


def synthetic(iterations, final_pos=None, **kw) -> Stats:
    """Stats of made-up runs: ``iterations`` (None = never localized), final errors in metres."""
    its = np.array([np.inf if i is None else i for i in iterations], dtype=float)
    pos = np.full(len(its), 0.05) if final_pos is None else np.asarray(final_pos, float)
    return Stats(iterations=its, final_pos=pos, **kw)


# -- end to end -------------------------------------------------------------------------


def test_reduced_run_writes_the_claims_table(tmp_path, capsys):
    out = tmp_path / "paper"
    status = paper.main(
        [
            "--out",
            str(out),
            "--seeds",
            "2",
            "--only",
            "mcl_ideal",
            "--steps",
            "6",
            "--workers",
            "1",
            "--quiet",
        ]
    )
    assert status == 0
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "| claim | paper's figure | measured | verdict |" in text
    row = next(
        line
        for line in text.splitlines()
        if line.startswith("| MCL needs 13-16 iterations to locate the robot (no noise)")
    )
    assert any(f"**{v}**" in row for v in (HOLDS, PARTLY, FAILS))
    assert "/2 localized" in row
    # every other claim needs a condition that was not run
    assert text.count(f"**{NOT_RUN}**") == len(paper.CLAIMS) - 1
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert results["conditions"]["mcl_ideal"]["runs"] == 2
    assert len(results["conditions"]["mcl_ideal"]["final_pos_m"]) == 2
    assert (out / "mcl_errors.png").stat().st_size > 1000
    assert "mcl_iterations" in capsys.readouterr().out


def test_results_are_deterministic_for_any_worker_count():
    one = paper.run_conditions(["mcl_base"], seeds=2, workers=1, steps=5, progress=False)
    again = paper.run_conditions(["mcl_base"], seeds=2, workers=2, steps=5, progress=False)
    for a, b in zip(one["mcl_base"], again["mcl_base"], strict=True):
        assert a.seed == b.seed
        np.testing.assert_array_equal(a.pos_err, b.pos_err)
        np.testing.assert_array_equal(a.head_err, b.head_err)
        assert a.iterations == b.iterations
    # different seeds give different runs
    assert not np.array_equal(one["mcl_base"][0].pos_err, one["mcl_base"][1].pos_err)


def test_bayes_cube_is_reused_and_reset_between_seeds():
    condition = paper.conditions_by_name()["bayes_base"]
    first = paper.run_one(condition, seed=3, steps=3)
    paper.run_one(condition, seed=4, steps=3)
    repeat = paper.run_one(condition, seed=3, steps=3)
    assert len(paper._CORE_CACHE) == 1  # built once, then reused
    assert first.startup_s > 0 and repeat.startup_s == first.startup_s
    np.testing.assert_array_equal(first.pos_err, repeat.pos_err)  # reset() leaves nothing behind
    assert first.pos_err.shape == (3,) and "mode_cells" in first.metrics


def test_unknown_condition_is_a_one_line_error(tmp_path, capsys):
    assert paper.main(["--out", str(tmp_path), "--only", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: unknown condition 'nope'") and "\n" not in err


def test_claims_name_existing_conditions():
    table = paper.conditions_by_name()
    for claim in paper.CLAIMS:
        for name in claim.conditions:
            assert name in table or name.startswith("bayes_robust"), (claim.key, name)


# -- derived maps -------------------------------------------------------------------------


def test_derived_maps():
    robocup, large = load_map("robocup"), load_map("large")
    nine = paper.build_map("robocup:beacons=9")
    assert len(nine.beacons) == 9 and set(nine.beacons) <= set(robocup.beacons)
    more = paper.build_map("robocup:beacons=24")
    xy = more.beacon_xy
    assert len(more.beacons) == 24 and len({tuple(p) for p in np.round(xy, 6)}) == 24
    on_border = (
        np.isclose(xy[:, 0], 0)
        | np.isclose(xy[:, 0], 2.9)
        | np.isclose(xy[:, 1], 0)
        | np.isclose(xy[:, 1], 2.4)
    )
    assert on_border.all()
    assert len({b.id for b in more.beacons}) == 24
    double = paper.build_map("robocup:scale=2")
    assert (double.width, double.height) == pytest.approx((large.width, large.height))
    np.testing.assert_allclose(double.beacon_xy, large.beacon_xy)
    np.testing.assert_array_equal(double.beacon_colour_ids, large.beacon_colour_ids)
    for bad in ("robocup:beacons=0", "robocup:beacons=99", "robocup:scale=-1", "robocup:colour=2"):
        with pytest.raises(VizlocError):
            paper.build_map(bad)


# -- verdict rules on synthetic numbers -------------------------------------------------------


def test_range_verdict():
    assert paper.range_verdict(np.array([2, 3, 3, 4]), 2, 4) == HOLDS
    assert paper.range_verdict(np.array([1, 3, 3, 9, 9, 9]), 2, 4) == PARTLY  # median 6, 2/6 inside
    assert paper.range_verdict(np.array([1, 3, 9, 9, 9]), 2, 4) == FAILS  # 1/5 inside
    assert paper.range_verdict(np.array([10, 12, 14, np.inf]), 2, 4) == FAILS


def test_minimum_sufficient_and_growth():
    assert paper.minimum_sufficient([100, 250, 500, 1000], [0.1, 0.3, 0.85, 0.9]) == 500
    assert paper.minimum_sufficient([100, 250, 500], [0.0, 0.0, 0.0]) == math.inf
    cells = [1e6, 2.25e6, 4e6]
    assert paper.growth_exponent(cells, [10 * c / 1e6 for c in cells]) == pytest.approx(1.0)
    assert paper.growth_exponent(cells, [(c / 1e6) ** 2 for c in cells]) == pytest.approx(2.0)


def test_iteration_rules():
    assert paper.rule_bayes_iterations({"bayes_ideal": synthetic([2, 3, 3, 4])}).verdict == HOLDS
    assert paper.rule_bayes_iterations({"bayes_ideal": synthetic([None, None, 9])}).verdict == FAILS
    # never staying localized, but first within at 2-4 images: partly
    first = synthetic([None, None, 9], first_within=np.array([2.0, 3.0, 9.0]))
    assert paper.rule_bayes_iterations({"bayes_ideal": first}).verdict == PARTLY
    assert paper.rule_mcl_iterations({"mcl_ideal": synthetic([13, 14, 15, 20])}).verdict == HOLDS
    verdict = paper.rule_mcl_iterations({"mcl_ideal": synthetic([5, 6, None])})
    assert verdict.verdict == FAILS and "2/3 localized" in verdict.measured
    stats = {
        "bayes_beacons_6": synthetic([None, 9, 12]),
        "bayes_ideal": synthetic([3, 4, 5]),
        "bayes_beacons_24": synthetic([2, 2, 3]),
    }
    assert paper.rule_more_beacons(stats).verdict == HOLDS
    assert paper.rule_fewer_beacons(stats).verdict == HOLDS  # 2/3 vs 3/3
    stats["bayes_beacons_24"] = synthetic([9, 9, 9])
    assert paper.rule_more_beacons(stats).verdict == FAILS


def test_accuracy_rules():
    combined = {
        "bayes_combined": synthetic([3, 4], final_pos=[0.01, 0.02], final_head=np.radians([2.0, 3.0]))
    }
    assert paper.rule_bayes_combined(combined).verdict == HOLDS
    combined["bayes_combined"].final_head = np.radians([8.0, 9.0])
    assert paper.rule_bayes_combined(combined).verdict == PARTLY
    good = synthetic([10] * 5, final_pos=[0.05] * 4 + [0.3], final_dcos=np.array([0.01] * 5))
    assert paper.rule_mcl_noise({"mcl_noise10": good}).verdict == HOLDS  # 4/5 within
    most = synthetic([10] * 5, final_pos=[0.05] * 3 + [0.3] * 2, final_dcos=np.array([0.01] * 5))
    assert paper.rule_mcl_noise({"mcl_noise10": most}).verdict == PARTLY  # medians within, 3/5 runs
    bad = synthetic([None] * 3, final_pos=[0.5] * 3, final_dcos=np.array([0.5] * 3))
    assert paper.rule_mcl_noise({"mcl_noise10": bad}).verdict == FAILS


def test_sweep_rules():
    def sweep(kind, values, errors=None, localized=None):
        out = {}
        for i, v in enumerate(values):
            ok = 10 if localized is None else localized[i]
            its = [5] * ok + [None] * (10 - ok)
            pos = [0.05] * 10 if errors is None else [errors[i]] * 10
            out[paper.sweep_name(kind, v)] = synthetic(its, final_pos=pos)
        return out

    rm = paper.RANDOM_MOVEMENTS  # (0.05, 0.10, 0.15, 0.25, 0.40)
    assert paper.rule_random_movement(sweep("rm", rm, errors=[0.3, 0.2, 0.1, 0.2, 0.3])).verdict == HOLDS
    assert paper.rule_random_movement(sweep("rm", rm, errors=[0.1, 0.3, 0.11, 0.3, 0.3])).verdict == PARTLY
    assert paper.rule_random_movement(sweep("rm", rm, errors=[0.1, 0.3, 0.3, 0.3, 0.3])).verdict == FAILS
    n = paper.SAMPLE_COUNTS  # (100, 250, 500, 1000, 2000)
    assert paper.rule_samples(sweep("samples", n, localized=[0, 2, 9, 10, 10])).verdict == HOLDS
    assert paper.rule_samples(sweep("samples", n, localized=[0, 9, 9, 10, 10])).verdict == PARTLY
    assert paper.rule_samples(sweep("samples", n, localized=[10, 10, 10, 10, 10])).verdict == FAILS
    b = paper.BEACON_COUNTS  # (6, 9, 12, 18, 24)
    assert paper.rule_beacons(sweep("beacons", b, localized=[1, 3, 9, 9, 10])).verdict == HOLDS
    s = paper.SENSOR_SCALES  # (16, 64, 256, 1024, 4096)
    assert paper.rule_sensor_model(sweep("scale", s, localized=[0, 5, 9, 6, 1])).verdict == HOLDS
    assert paper.rule_sensor_model(sweep("scale", s, localized=[0, 9, 9, 6, 1])).verdict == PARTLY
    assert paper.rule_sensor_model(sweep("scale", s, localized=[10, 9, 2, 6, 1])).verdict == FAILS


def test_kidnap_goal_and_comparison_rules():
    kidnap = paper._kidnap_rule("k")
    assert kidnap({"k": synthetic([3] * 8 + [None] * 2)}).verdict == HOLDS
    assert kidnap({"k": synthetic([3] * 6 + [None] * 4)}).verdict == PARTLY
    assert kidnap({"k": synthetic([None] * 10)}).verdict == FAILS
    goal = paper._goal_rule("g")
    assert goal({"g": synthetic([4, 6, 8], final_pos=[0.02, 0.03, 0.2])}).verdict == HOLDS
    assert goal({"g": synthetic([12, 14, 15, 16, 20], final_pos=[0.08] * 5)}).verdict == PARTLY
    stats = {"bayes_combined": synthetic([3, 3, None]), "mcl_noise30": synthetic([10, None, None])}
    assert paper.rule_mcl_vs_bayes_noise(stats).verdict == HOLDS
    stats = {
        "bayes_base": synthetic([3], ms=np.array([20.0])),
        "mcl_base": synthetic([3], ms=np.array([1.0])),
    }
    assert paper.rule_mcl_faster(stats).verdict == HOLDS
    stats["mcl_base"].ms = np.array([30.0])
    assert paper.rule_mcl_faster(stats).verdict == FAILS


def test_missing_conditions_are_not_run():
    verdicts = paper.evaluate_claims({"mcl_ideal": synthetic([14, 15])})
    by_key = {claim.key: verdict for claim, verdict in verdicts}
    assert by_key["mcl_iterations"].verdict == HOLDS
    assert by_key["bayes_iterations"].verdict == NOT_RUN and "bayes_ideal" in by_key["bayes_iterations"].rule
