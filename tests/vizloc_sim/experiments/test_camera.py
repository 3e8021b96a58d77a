"""make paper's camera conditions: their claims on synthetic numbers, the report where the machine
cannot render, and a tiny run (2 seeds x 4 images) whose claims are checked against its recorded bags.
The tiny run is skipped, saying why, where the MuJoCo world cannot render offscreen (no EGL)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments import claims, paper
from vizloc_sim.experiments.claims import CAMERA, CAMERA_IDEAL, FAILS, HOLDS, NOT_RUN, PARTLY
from vizloc_sim.experiments.conditions import CameraWorld, Condition, Method
from vizloc_sim.experiments.stats import Stats

CAMERA_CLAIMS = [c for c in claims.CLAIMS if any(k.startswith("camera_") for k in c.conditions)]


class Score:
    """A stand-in for vizloc_vision's DetectionScore: its counts and summary figures."""

    def __init__(self, images=0, in_view=0, found=0, false=0, errors_deg=()):
        self.images, self.in_view, self.found, self.false = images, in_view, found, false
        self.errors_deg = list(errors_deg)

    def add(self, other):
        self.images += other.images
        self.in_view += other.in_view
        self.found += other.found
        self.false += other.false
        self.errors_deg.extend(other.errors_deg)

    @property
    def median_error_deg(self):
        return float(np.median(np.abs(self.errors_deg))) if self.errors_deg else float("nan")

    @property
    def p95_error_deg(self):
        return float(np.percentile(np.abs(self.errors_deg), 95)) if self.errors_deg else float("nan")

    @property
    def recall(self):
        return self.found / self.in_view if self.in_view else float("nan")

    @property
    def false_per_100(self):
        return 100.0 * self.false / max(self.images, 1)


def detector_stats(*scores: Score) -> Stats:
    total = Score()
    for s in scores:
        total.add(s)
    empty = np.zeros(0)
    return Stats(
        iterations=empty,
        final_pos=empty,
        seeds=np.arange(len(scores)),
        detection=total,
        detections=tuple(scores),
    )


def localizer_stats(first, inside, rmse, nees) -> Stats:
    first = np.array([np.inf if v is None else v for v in first], float)
    n = len(first)
    return Stats(
        iterations=first.copy(),
        final_pos=np.full(n, 0.02),
        first_within=first,
        inside_after=np.asarray(inside, float),
        rmse_after=np.asarray(rmse, float),
        nees=np.asarray(nees, float),
        seeds=np.arange(n),
    )


def test_the_detector_goals_hold_and_fail_on_the_counts():
    rule = claims.detector_goal("camera_dark")
    good = detector_stats(Score(50, 100, 99, 0, [0.1] * 99), Score(50, 100, 100, 1, [-0.2] * 100))
    verdict = rule({"camera_dark": good})
    assert verdict.verdict == HOLDS and "recall 0.9950 (199 of 200" in verdict.measured
    assert "seeds 0-1" in verdict.measured
    missed_recall = detector_stats(Score(50, 100, 90, 0, [0.1] * 90))  # recall 0.90 < 0.97
    assert rule({"camera_dark": missed_recall}).verdict == PARTLY
    all_missed = detector_stats(Score(50, 100, 90, 3, [0.4] * 90))  # error, recall and 6 false / 100
    verdict = rule({"camera_dark": all_missed})
    assert verdict.verdict == FAILS and verdict.measured.count("✗") == 3
    nothing_in_view = detector_stats(Score(50, 0, 0, 0))  # no beacon seen: nothing measured holds
    assert rule({"camera_dark": nothing_in_view}).verdict == FAILS


def test_the_camera_goals_read_the_detector_rows_and_show_the_ideal_rows_beside():
    rule = next(c.rule for c in claims.CLAIMS if c.key == "camera_mcl_best")
    good = localizer_stats([3, 4, 5], [0.95, 1.0, 0.92], [0.03, 0.04, 0.05], [1.0, 1.4, 2.0])
    ideal = localizer_stats([2, 2, 3], [1.0, 1.0, 1.0], [0.01, 0.02, 0.02], [1.1, 1.2, 1.3])
    verdict = rule({f"{CAMERA}/mcl_best": good, f"{CAMERA_IDEAL}/mcl_best": ideal})
    assert (
        verdict.verdict == HOLDS
        and "ideal rows" in verdict.measured
        and "RMSE after 2.0 cm" in verdict.measured
    )
    # over-cautious covariance and one run never within: two of five goals missed, partly
    cautious = localizer_stats([3, 4, None], [0.95, 1.0, 0.92], [0.03, 0.04, 0.05], [0.2, 0.3, 0.2])
    verdict = rule({f"{CAMERA}/mcl_best": cautious, f"{CAMERA_IDEAL}/mcl_best": good})
    assert verdict.verdict == PARTLY and "NEES 0.20 ✗" in verdict.measured and "2/3 ✗" in verdict.measured
    lost = localizer_stats([None, 9, 12], [0.5, 0.6, 0.7], [0.2, 0.3, 0.2], [9.0, 8.0, 7.0])
    assert rule({f"{CAMERA}/mcl_best": lost, f"{CAMERA_IDEAL}/mcl_best": good}).verdict == FAILS


def test_claims_of_conditions_that_could_not_run_say_why():
    verdicts = dict(
        (c.key, v)
        for c, v in claims.evaluate_claims({}, CAMERA_CLAIMS, not_run={"camera_detector": "no EGL here"})
    )
    assert verdicts["camera_bayes_best"].verdict == NOT_RUN
    assert verdicts["camera_bayes_best"].rule == "not run here: no EGL here"
    assert verdicts["detector_dark"].rule.startswith("condition(s) not run: camera_dark")


def test_the_camera_conditions_and_groups():
    table = paper.conditions_by_name()
    assert set(paper.GROUPS["camera"]) == {
        "camera_detector",
        "camera_ideal",
        "camera_dark",
        "camera_bright",
        "camera_warm",
        "camera_balls",
    }
    detector_rows, ideal_rows = table["camera_detector"], table["camera_ideal"]
    assert (
        detector_rows.camera_world == CameraWorld(rows="detector") and ideal_rows.camera_world.rows == "ideal"
    )
    assert [m.name for m in ideal_rows.methods] == ["bayes_best", "mcl_best", "bayes_camera", "mcl_camera"]
    camera_presets = {m.name: m.params for m in ideal_rows.methods}
    assert (
        camera_presets["mcl_camera"].adaptive_low < camera_presets["mcl_best"].adaptive_low
    )  # the calibration
    assert detector_rows.steps == paper.CAMERA_STEPS == 50
    # the two rows of a seed share their bags; lighting makes other bags
    assert detector_rows.camera_world.bag_name("robocup", 3, 50) == ideal_rows.camera_world.bag_name(
        "robocup", 3, 50
    )
    assert table["camera_dark"].camera_world.bag_name(
        "robocup", 3, 50
    ) != detector_rows.camera_world.bag_name("robocup", 3, 50)
    with pytest.raises(VizlocError, match="needs a camera world"):
        Condition("x", "x", (Method("detector", "detector"),))
    with pytest.raises(VizlocError, match="needs the simulated world"):
        Condition("x", "x", (Method("oracle", "oracle"),), camera_world=CameraWorld())


def test_without_rendering_the_report_says_why_in_one_line(tmp_path, monkeypatch, capsys):
    reason = "MuJoCo world: cannot render offscreen with MUJOCO_GL=egl (test); install EGL"
    monkeypatch.setattr(paper, "renderer_unavailable", lambda: reason)
    out = tmp_path / "paper"
    argv = ["--out", str(out), "--only", "camera", "mcl_ideal", "--seeds", "1", "--steps", "4"]
    assert paper.main([*argv, "--workers", "1", "--quiet"]) == 0
    text = (out / "report.md").read_text(encoding="utf-8")
    assert text.count(f"Camera conditions not run on this machine: {reason}") == 1
    rows = [
        line for line in text.splitlines() if "MuJoCo" in line and line.startswith("| The beacon detector")
    ]
    assert len(rows) == 5 and all(f"**{NOT_RUN}** (not run here: {reason})" in row for row in rows)
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert results["info"]["not_run"]["camera_ideal"] == reason
    assert "mcl_ideal" in results["conditions"]  # the rest ran
    assert f"camera conditions not run: {reason}" in capsys.readouterr().err


NO_RENDERER = """
import sys
from vizloc_sim.experiments import paper
from vizloc_vision.ros import camera_study
out = sys.argv[1]
argv = ["--out", out, "--only", "camera_dark", "mcl_ideal", "--seeds", "1", "--steps", "3", "--workers", "1"]
assert paper.main([*argv, "--quiet"]) == 0
assert camera_study.main(["--seeds", "0", "--steps", "3"]) == 1
"""


def test_a_machine_whose_mujoco_cannot_render_gets_the_report_and_one_line(tmp_path):
    """MUJOCO_GL set to a backend that does not exist: mujoco refuses to load, as without EGL."""
    env = {**os.environ, "MUJOCO_GL": "no-such-backend"}
    result = subprocess.run(
        [sys.executable, "-c", NO_RENDERER, str(tmp_path / "paper")],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
        env=env,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    errors = [line for line in result.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "MUJOCO_GL=no-such-backend" in errors[0] and "install EGL" in errors[0]
    text = (tmp_path / "paper" / "report.md").read_text(encoding="utf-8")
    lines = [
        line for line in text.splitlines() if line.startswith("Camera conditions not run on this machine")
    ]
    assert len(lines) == 1 and "MUJOCO_GL=no-such-backend" in lines[0]
    row = next(line for line in text.splitlines() if "light x0.5: bearings" in line)
    assert f"**{NOT_RUN}** (not run here: MuJoCo world: mujoco does not load" in row
    assert "Traceback" not in result.stderr


SEEDS, STEPS = (0, 1), 4


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    os.environ.setdefault("MUJOCO_GL", "egl")
    from vizloc_sim.experiments.camera import renderer_unavailable

    reason = renderer_unavailable()
    if reason is not None:
        pytest.skip(f"the MuJoCo world cannot render here: {reason}")
    base = tmp_path_factory.mktemp("camera_paper")
    argv = ["--out", str(base / "paper"), "--only", "camera", "--seeds", "2", "--steps", str(STEPS)]
    assert paper.main([*argv, "--workers", "2", "--quiet", "--camera-bags", str(base / "bags")]) == 0
    return base


@pytest.mark.slow
def test_the_camera_claims_are_computed_from_the_recorded_bags(tiny, tmp_path):
    from vizloc_mcl.localize_bag import main as mcl_localize
    from vizloc_sim.evaluation.cli import main as evaluate
    from vizloc_vision.ros.score_bag import score_bag

    results = json.loads((tiny / "paper" / "results.json").read_text(encoding="utf-8"))
    verdicts = {c["key"]: c for c in results["claims"]}
    for claim in CAMERA_CLAIMS:
        assert verdicts[claim.key]["verdict"] in (HOLDS, PARTLY, FAILS), claim.key
    world = paper.conditions_by_name()["camera_dark"].camera_world
    # the detector's counts are those of its recorded walks, seed by seed
    dark = results["conditions"]["camera_dark"]
    assert dark["seeds"] == list(SEEDS)
    for seed, counts in zip(SEEDS, dark["per_seed"], strict=True):
        walk = tiny / "bags" / world.bag_name("robocup", seed, STEPS) / "walk"
        score = score_bag(walk)
        assert (score.images, score.in_view, score.found, score.false) == (
            counts["images"],
            counts["in_view"],
            counts["found"],
            counts["false"],
        )
        assert score.images == STEPS
    assert sum(c["in_view"] for c in dark["per_seed"]) == dark["detector"]["in_view"]
    # a localizer's figures are localize_bag + evaluate's on the recorded rows of the same seed
    rows_world = paper.conditions_by_name()["camera_detector"].camera_world
    recorded = results["conditions"]["camera_detector/mcl_best"]
    for seed in SEEDS:
        rows = tiny / "bags" / rows_world.bag_name("robocup", seed, STEPS) / "detector"
        assert (
            mcl_localize([str(rows), "--out", str(tmp_path / f"mcl{seed}"), "--quiet", "-p", f"seed={seed}"])
            == 0
        )
        argv = [
            str(rows),
            str(tmp_path / f"mcl{seed}"),
            "--out",
            str(tmp_path / f"eval{seed}"),
            "--no-figures",
        ]
        assert evaluate(argv) == 0
        summary = json.loads((tmp_path / f"eval{seed}" / "summary.json").read_text())["mcl"]
        assert summary["first_within"] == recorded["first_within"][SEEDS.index(seed)]
        assert summary["final_position"] == pytest.approx(
            recorded["final_pos_m"][SEEDS.index(seed)], abs=1e-6
        )
    text = (tiny / "paper" / "report.md").read_text(encoding="utf-8")
    assert "## From camera images" in text and "| detector | MCL (best) | 0-1 | " in text
    assert "| ideal | Bayes (best) | 0-1 | " in text and "| light x0.5 | 4 | 0-1 | 4 |" not in text
    assert "| light x0.5 | 4 | 0-1 | 8 |" in text
