"""Every benchmark runs (in a tiny form), so a benchmark that stops running fails the tests; and
``make bench``'s report and baseline check (benchmarks/benchrows.py, benchmarks/run.py) do what they say."""

from __future__ import annotations

import importlib.util
import json
import math
import os
import sys
import textwrap
import time
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name: str, directory: Path = BENCHMARKS):
    """The module ``name`` of ``directory``, loaded once (the benchmarks share ``benchrows``' classes)."""
    loaded = sys.modules.get(name)
    if loaded is not None and Path(getattr(loaded, "__file__", "")) == directory / f"{name}.py":
        return loaded
    spec = importlib.util.spec_from_file_location(name, directory / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def test_every_benchmark_module_is_run_by_a_test():
    """bench_bayes and bench_mcl have tests next to their cores; this file runs the others."""
    modules = {p.stem for p in BENCHMARKS.glob("bench_*.py")}
    tested = {"bench_bayes", "bench_camera", "bench_mcl", "bench_outputs"}
    assert modules <= tested, modules - tested
    assert set(_load("run").TINY) == modules  # make bench --tiny has a tiny size for each


def test_bench_outputs_tiny_run():
    rows = {row.label: row for row in _load("bench_outputs").run(images=3, sizes=(300,))}
    assert "outputs offline bayes paper: around the step" in rows
    assert "outputs live mcl best N=300: whole path per image" in rows
    assert len(rows) == 4 * 2 * 3  # 4 configurations x offline/live x 3 rows
    for label, row in rows.items():
        assert math.isfinite(row.median), label
        assert row.p99 is not None and row.p99 >= row.median, label
        if "around" not in label:
            assert row.median > 0.0, label
    step = rows["outputs offline bayes paper: core step"].median
    whole = rows["outputs offline bayes paper: whole path per image"].median
    assert whole >= step
    around = rows["outputs offline bayes paper: around the step"]
    assert 0.0 <= around.median <= around.p99  # per image: whole path less its step
    assert 0.0 <= around.ratio < whole / step
    assert [g.source for g in around.goals] == ["issue 14"]


def test_bench_camera_tiny_run(capsys):
    """The detector's and the render's rows at 320 x 240 (skipped where the MuJoCo world cannot render)."""
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco's first import, which reads it
    pytest.importorskip("mujoco")
    rows = {row.label: row for row in _load("bench_camera").run(**_load("run").TINY["bench_camera"])}
    if not rows:
        pytest.skip(capsys.readouterr().out.strip())
    assert set(rows) == {
        "detector, 320 x 240",
        "detector driver step + drawing, 320 x 240",
        "MuJoCo render, 320 x 240",
        "MuJoCo stream, 320 x 240 at 30 Hz, per frame",
        "camera chain compute per frame, detector + best grid",
        "camera chain compute per frame, detector + best MCL",
    }
    for label, row in rows.items():
        assert row.median > 0.0 and row.p99 is not None and row.p99 >= row.median, label
        assert not row.checked and row.ratio is None and "not held to the baseline" in row.note, label
    (goal,) = rows["detector, 320 x 240"].goals
    assert (goal.figure, goal.at_most, goal.source) == ("median", 2.0, "issue 30")
    assert goal.met(rows["detector, 320 x 240"]) is (rows["detector, 320 x 240"].median <= 2.0)
    assert "3 calls" in rows["detector, 320 x 240"].note  # 3 frames x 1 round
    assert rows["MuJoCo render, 320 x 240"].goals == ()
    assert (
        "frames of 2 streamed random-walk steps" in rows["MuJoCo stream, 320 x 240 at 30 Hz, per frame"].note
    )


# ---------------------------------------------------------------------------------------- the check


def _rows(step_ratio: float = 0.1, cpp_ratio: float = 0.9) -> list:
    Row = _load("benchrows").Row
    return [
        Row("grid paper preset step, robocup", 6.0, p99=8.0, ratio=step_ratio, reference="straightforward"),
        Row("grid straightforward numpy update (the reference), robocup", 60.0, p99=61.0),
        Row("mcl best N=500 tracking step+estimate, paired", 0.25, ratio=cpp_ratio, reference="C++"),
        Row("grid peak RSS after robocup", 240.0, "MB"),
    ]


def test_the_baseline_limit_is_one_and_a_half_times_the_highest_run():
    rows = _load("benchrows")
    runs = [_rows(0.10, 0.80), _rows(0.11, 1.10), _rows(0.10, 0.90)]
    baseline = rows.baseline_from_runs(
        runs, {"commit": "abc", "date": "today", "cpu": "AMD EPYC", "cores": 2}
    )
    assert baseline["commit"] == "abc" and baseline["machine"]["cpu"] == "AMD EPYC"
    step = baseline["ratios"]["grid paper preset step, robocup"]
    assert step == {"ratio": 0.1, "runs": [0.1, 0.11, 0.1], "limit": pytest.approx(0.165)}
    # the C++ ratio swings on its own: its slack is its own highest run, 1.10, times 1.5
    assert baseline["ratios"]["mcl best N=500 tracking step+estimate, paired"]["limit"] == pytest.approx(1.65)
    assert "highest" in baseline["how"] and "3 runs" in baseline["how"]
    assert len(baseline["ratios"]) == 2  # rows without a ratio are not held to anything


def test_extending_a_baseline_adds_runs_to_each_ratio():
    rows = _load("benchrows")
    baseline = rows.baseline_from_runs([_rows(0.10, 0.80), _rows(0.11, 0.90)], {"commit": "abc"})
    wider = rows.extend_baseline(baseline, [_rows(0.10, 1.20)], {"commit": "def"})
    entry = wider["ratios"]["mcl best N=500 tracking step+estimate, paired"]
    assert entry["runs"] == [0.8, 0.9, 1.2] and entry["limit"] == pytest.approx(1.8) and entry["ratio"] == 0.9
    assert wider["commit"] == "def" and "3 runs" in wider["how"]
    assert (
        rows.compare(_rows(0.10, 1.7), wider).behind == [] and rows.compare(_rows(0.10, 1.7), baseline).behind
    )


def test_a_diagnostic_row_is_shown_but_not_held_to_the_baseline():
    rows = _load("benchrows")
    diagnostic = rows.Row("mcl paper, part: predict N=500", 0.03, ratio=0.1, reference="C++", checked=False)
    baseline = rows.baseline_from_runs([[*_rows(), diagnostic]], {"commit": "abc"})
    assert "mcl paper, part: predict N=500" not in baseline["ratios"]
    worse = [
        *_rows(),
        rows.Row("mcl paper, part: predict N=500", 0.3, ratio=1.0, reference="C++", checked=False),
    ]
    check = rows.compare(worse, baseline)
    assert check.behind == [] and check.new == [] and check.missing == []
    text = rows.markdown({"bench_mcl": worse}, {"load_average": []}, check, 1.0)
    assert "| mcl paper, part: predict N=500 | 0.3 ms |  | 1x | C++ | not checked |" in text


def test_a_ratio_twice_as_bad_fails_the_check_and_is_named():
    rows = _load("benchrows")
    baseline = rows.baseline_from_runs([_rows()], {"commit": "abc"})
    assert rows.compare(_rows(), baseline).behind == []
    assert rows.compare(_rows(0.149), baseline).behind == []  # within 1.5x
    check = rows.compare(_rows(step_ratio=0.2), baseline)  # the grid step twice as slow against its reference
    assert [label for label, *_ in check.behind] == ["grid paper preset step, robocup"]
    (message,) = check.messages()
    assert message.startswith("grid paper preset step, robocup: ratio 0.200") and "limit 0.150" in message
    nan = rows.compare(_rows(step_ratio=float("nan")), baseline)  # a broken ratio fails too
    assert len(nan.behind) == 1
    # a row the baseline does not know is reported as new, a baseline row the run lacks as missing
    renamed = [rows.Row("grid paper preset step, robocup 1M", 6.0, ratio=0.1), *_rows()[1:]]
    check = rows.compare(renamed, baseline)
    assert check.new == ["grid paper preset step, robocup 1M"]
    assert check.missing == ["grid paper preset step, robocup"]


def test_the_report_shows_every_row_its_goals_and_what_fell_behind():
    rows = _load("benchrows")
    goal = rows.Goal("ratio", 0.15, "issue 31")
    sections = {
        "bench_bayes": [
            rows.Row(
                "grid paper preset step, robocup",
                9.0,
                p99=12.5,
                ratio=0.15,
                reference="straightforward",
                goals=(goal,),
            )
        ]
    }
    sections["bench_mcl"] = _rows(cpp_ratio=2.0)[2:]
    info = {
        "cpu": "AMD EPYC",
        "cores": 2,
        "commit": "0123456789abcdef",
        "date": "2026-12-24",
        "load_average": [1.0, 1.0, 1.0],
    }
    baseline = rows.baseline_from_runs([_rows()], info)
    check = rows.compare([row for part in sections.values() for row in part], baseline)
    text = rows.markdown(sections, info, check, 60.0)
    assert "AMD EPYC, 2 cores" in text and "`0123456789`" in text
    for part in sections.values():
        for row in part:
            assert f"| {row.label} |" in text
    assert (
        "| 9 ms | 12.5 ms | 0.15x | straightforward | 0.1x (0.15x) | ratio <= 0.15x (issue 31): met |" in text
    )
    assert "| **2x behind** | C++ | 0.9x (1.35x) |" in text
    assert "1 ratio(s) more than 1.5x behind" in text
    assert "- mcl best N=500 tracking step+estimate, paired: ratio 2.000" in text
    # the JSON holds every row and reads back as the same rows
    data = json.loads(json.dumps(rows.rows_to_json(sections, info)))
    assert rows.rows_from_json(data) == sections
    assert data["machine"]["commit"] == "0123456789abcdef"


def test_slowed_runs_a_function_longer_and_puts_it_back():
    rows = _load("benchrows")

    def busy() -> float:
        started = time.perf_counter()
        while time.perf_counter() - started < 0.002:
            pass
        return 1.0

    module = type(sys)("slow_target")
    module.busy = busy
    sys.modules["slow_target"] = module
    try:
        with rows.slowed("slow_target:busy", 3.0):
            started = time.perf_counter()
            assert module.busy() == 1.0
            slowed = time.perf_counter() - started
            assert os.environ["VIZLOC_BENCH_SLOW"] == "slow_target:busy=3"  # for the benchmarks' subprocesses
            with rows.slowed_as_asked():  # what such a subprocess does: slowed once more
                started = time.perf_counter()
                module.busy()
                assert time.perf_counter() - started >= 0.0175  # 2 ms x 3 x 3
        assert module.busy is busy and "VIZLOC_BENCH_SLOW" not in os.environ
        assert slowed >= 0.0055  # its own 2 ms and 4 ms more
        with pytest.raises(ValueError, match="module:attribute"):
            with rows.slowed("slow_target", 2.0):
                pass
    finally:
        del sys.modules["slow_target"]


FAKE_CORE = """
import time

def _spin(seconds):
    started = time.perf_counter()
    while time.perf_counter() - started < seconds:
        pass

def step():
    _spin(0.002)

def reference():
    _spin(0.004)
"""

FAKE_BENCH = """
import time
from dataclasses import replace
import numpy as np
import fakecore
from benchrows import timed

def run():
    ours, theirs = [], []
    for _ in range(9):  # paired: each step beside a reference step
        for fn, times in ((fakecore.step, ours), (fakecore.reference, theirs)):
            started = time.perf_counter()
            fn()
            times.append(1000.0 * (time.perf_counter() - started))
    step = timed("fake step", ours)
    step = replace(step, ratio=step.median / float(np.median(theirs)), reference="fake reference")
    return [step, timed("fake reference (the reference)", theirs)]
"""


def test_run_py_fails_on_a_slowed_step_and_names_its_ratio(tmp_path, monkeypatch, capsys):
    """The whole path of make bench on a two-row benchmark: a run, a baseline written from it, a run
    within it (exit 0), and a run with the step slowed 10x by ``--slow`` (exit 1, the ratio named). The
    factor is far past the 1.5x limit so that a burst of load on a shared machine, which can double one
    run's ratio, cannot hide it."""
    directory = tmp_path / "benchmarks"
    directory.mkdir()
    (directory / "fakecore.py").write_text(textwrap.dedent(FAKE_CORE))
    (directory / "bench_fake.py").write_text(textwrap.dedent(FAKE_BENCH))
    run = _load("run")
    monkeypatch.setattr(run, "HERE", directory)
    monkeypatch.syspath_prepend(str(directory))
    baseline = tmp_path / "baseline.json"
    assert run.main(["--out", str(tmp_path / "first"), "--no-check"]) == 0
    first = json.loads((tmp_path / "first" / "latest.json").read_text())
    assert [row["label"] for row in first["benchmarks"]["bench_fake"]] == [
        "fake step",
        "fake reference (the reference)",
    ]
    assert first["machine"]["cores"] >= 1 and "took_s" in first["machine"]
    args = [
        "--write-baseline",
        "--from",
        str(tmp_path / "first" / "latest.json"),
        "--baseline",
        str(baseline),
    ]
    assert run.main(args) == 0
    assert list(json.loads(baseline.read_text())["ratios"]) == ["fake step"]
    assert run.main(["--out", str(tmp_path / "again"), "--baseline", str(baseline)]) == 0
    capsys.readouterr()
    slow = ["--out", str(tmp_path / "slow"), "--baseline", str(baseline), "--slow", "fakecore:step=10"]
    assert run.main(slow) == 1
    printed = capsys.readouterr().out
    assert "1 ratio(s) more than 1.5x behind" in printed and "  fake step: ratio " in printed
    report = (tmp_path / "slow" / "latest.md").read_text()
    assert (
        "- fake step: ratio" in report
        and "fakecore:step x10" in (tmp_path / "slow" / "latest.json").read_text()
    )


def test_pacer_ratio_is_the_median_of_its_rounds_ratios():
    """Rounds of three steps, each closed by one reference block; the second round is a burst of load
    that slows both the steps and their reference; the ratio stays that of the calm rounds."""
    rows = _load("benchrows")
    references = iter([10.0, 40.0, 10.0, 10.0])
    pacer = rows.Pacer(lambda: next(references), every=3).start()
    times = [1.0, 1.0, 1.0, 4.0, 4.0, 4.0, 1.0, 1.0, 1.0, 2.0]
    for _ in times:
        pacer.tick()
    pacer.finish()  # the tenth step: a part-round with its own reference block
    assert pacer.ratio(times) == pytest.approx(0.1)  # rounds: 0.1, 0.1, 0.1, 0.2
    row = pacer.paired(rows.Row("step", 1.0), times, "ref")
    assert row.ratio == pytest.approx(0.1) and row.reference == "ref"
    with pytest.raises(ValueError, match="9 times for 10 ticks"):
        pacer.ratio(times[:-1])
    unpaced = rows.Pacer(None, every=3).start()  # no reference: no ratio, the row unchanged
    unpaced.tick()
    unpaced.finish()
    assert unpaced.ratio([1.0]) is None and unpaced.paired(rows.Row("step", 1.0), [1.0], "ref").ratio is None
