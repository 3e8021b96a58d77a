"""make paper: a reduced run end to end, its condition table and its claims."""

from __future__ import annotations

import json

import pytest

from vizloc_sim.experiments import paper
from vizloc_sim.experiments.claims import BOUND_CONDITIONS, CLAIMS, FAILS, HOLDS, NOT_RUN, PARTLY


def test_reduced_run_writes_the_claims_table(tmp_path, capsys):
    out = tmp_path / "paper"
    argv = [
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
    assert paper.main(argv) == 0
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "| claim | paper's figure | measured | verdict |" in text
    row = next(
        line
        for line in text.splitlines()
        if line.startswith("| MCL needs 13-16 iterations to locate the robot (no noise)")
    )
    assert any(f"**{v}**" in row for v in (HOLDS, PARTLY, FAILS))
    assert "/2 runs" in row and "first within" in row
    # every other claim needs a condition that was not run
    assert text.count(f"**{NOT_RUN}**") == len(CLAIMS) - 1
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert results["conditions"]["mcl_ideal"]["runs"] == 2
    assert len(results["conditions"]["mcl_ideal"]["final_pos_m"]) == 2
    assert (out / "mcl_errors.png").stat().st_size > 1000
    assert "mcl_iterations" in capsys.readouterr().out


def test_unknown_condition_is_a_one_line_error(tmp_path, capsys):
    assert paper.main(["--out", str(tmp_path), "--only", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: unknown condition 'nope'") and "\n" not in err


def test_claims_name_existing_conditions():
    table = paper.conditions_by_name()
    keys = {key for condition in table.values() for key in condition.keys()}
    for claim in CLAIMS:
        for name in claim.conditions:
            assert name in keys, (claim.key, name)
    six = [m.name for m in paper.HEAD_TO_HEAD_METHODS]
    for name in paper.HEAD_TO_HEAD:  # every head-to-head condition runs all six methods on one bag
        if name in ("h2h_few30", "h2h_large30", "h2h_spl30", "h2h_spl10"):  # no paper or robust grid
            assert table[name].methods == paper.FIELD_METHODS
            assert {"bayes_best", "mcl_best", "optimal", "oracle"} <= {m.name for m in paper.FIELD_METHODS}
            assert not {"bayes_paper", "bayes_robust"} & {m.name for m in paper.FIELD_METHODS}
            if table[name].map_spec == "spl":
                assert table[name].camera().L == paper.SPL_CAMERA_SCOPE
        else:
            assert [m.name for m in table[name].methods][:6] == six
        assert table[name].steps == 50
    # the goals' conditions also run the robust presets (before and after on the same bags)
    for claim in CLAIMS:
        for key in claim.conditions:
            if key.endswith("_robust"):
                condition = key.split("/")[0]
                assert [m.name for m in table[condition].methods][-2:] == ["bayes_robust", "mcl_robust"]


def test_the_larger_fields_run_at_both_motion_noises_with_the_bound_beside_the_best_forms():
    table = paper.conditions_by_name()
    for name in ("h2h_few30", "h2h_large30", "h2h_spl30", "h2h_few", "h2h_large", "h2h_spl10"):
        condition = table[name]
        assert name in paper.HEAD_TO_HEAD
        assert (condition.p_offset, condition.p_mutation) == (0.2, 0.001)
        assert condition.motion_noise == (0.30 if name.endswith("30") else 0.10)
        assert {"bayes_best", "mcl_best", "optimal"} <= {m.name for m in condition.methods}
        # the bound goals' conditions run three times the seeds (0-59 for 0-19), the others the run's
        assert condition.seed_factor == (paper.BOUND_SEED_FACTOR if name in BOUND_CONDITIONS else 1)
    assert paper.BOUND_SEED_FACTOR == 3
    # the time-against-cells series reaches the SPL field's 7.8 M cells with the others' camera
    sizes = ("bayes_base", "bayes_size_1.5", "bayes_size_2", "bayes_size_spl")
    assert table["bayes_size_spl"].map_spec == "spl"
    assert {table[n].camera() for n in sizes} == {table["bayes_base"].camera()}


def test_every_condition_runs_the_preset_its_methods_name():
    from vizloc_bayes import params as bayes
    from vizloc_mcl import params as mcl

    presets = {"bayes": bayes, "mcl": mcl}
    for condition in paper.conditions_by_name().values():
        for method in condition.methods:
            if condition.name in paper.HEAD_TO_HEAD and method.kind in presets:
                preset = method.name.split("_")[1].upper()  # bayes_paper -> PAPER
                assert method.params == getattr(presets[method.kind], preset), (condition.name, method.name)
            elif condition.name.startswith("bayes"):
                assert method.params == bayes.PAPER, condition.name


@pytest.mark.parametrize("bad", [["--seeds", "0"], ["--steps", "1"]])
def test_bad_arguments_are_refused(tmp_path, capsys, bad):
    assert paper.main(["--out", str(tmp_path), *bad]) == 2
    assert capsys.readouterr().err.startswith("error: ")
