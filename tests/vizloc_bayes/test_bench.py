"""benchmarks/bench_bayes.py runs, in its few-second form (the full one is ``make bench``)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_bayes.py"


def _load():
    spec = importlib.util.spec_from_file_location("bench_bayes", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_bayes"] = module
    spec.loader.exec_module(module)
    return module


def test_bench_bayes_tiny_run() -> None:
    """The tiny form: robocup without the reference, and the SPL rows on a quarter-size SPL field
    (the same code as the 7.8M-cell cube, in a subprocess of its own)."""
    rows = {
        row.label: row
        for row in _load().run(steps=3, maps=("robocup",), reference=False, spl="spl:scale=0.25", spl_steps=3)
    }
    assert list(rows) == [
        "grid paper preset step, robocup 58x48x360 (1,002,240 cells)",
        "grid robust preset step (blur on), robocup",
        "grid best preset step (heading model), robocup",
        "grid best / paper step time, robocup",
        "grid best preset slices holding belief (median of 360), robocup",
        "grid best preset step, tracking from the true pose, robocup",
        "grid best preset slices holding belief, tracking, robocup",
        "grid best, every slice moved (motion_threshold 0), robocup",
        "grid paper preset start-up, robocup",
        "grid peak RSS after robocup",
        "grid best preset step, 3-image walk from lost, spl:scale=0.25 45x30x360 (486,000 cells)",
        "grid best preset step, the walk tracking from the true pose, spl:scale=0.25",
        "grid best preset start-up, spl:scale=0.25",
        "grid best preset peak RSS, spl:scale=0.25",
    ]
    assert all(row.median > 0.0 for row in rows.values()), rows
    # without the reference no ratio; every timed row has its p99 at or above its median
    assert all(row.ratio is None for row in rows.values())
    for row in rows.values():
        if row.unit == "ms":
            assert row.p99 is not None and row.p99 >= row.median, row
    # at most every slice holds belief, and a filter started at the true pose in no more of them
    held = rows["grid best preset slices holding belief (median of 360), robocup"].median
    assert 1 <= rows["grid best preset slices holding belief, tracking, robocup"].median <= held <= 360
    # the paper step carries issue 31's ratio goal; the SPL rows theirs (median, p99; tracking; memory)
    assert [g.figure for g in rows["grid paper preset step, robocup 58x48x360 (1,002,240 cells)"].goals] == [
        "ratio"
    ]
    lost = rows["grid best preset step, 3-image walk from lost, spl:scale=0.25 45x30x360 (486,000 cells)"]
    assert [(g.figure, g.at_most) for g in lost.goals] == [("median", 30.0), ("p99", 60.0)]
    # the SPL process's own peak: below the bench process's, which holds the robocup cubes as well
    assert (
        rows["grid best preset peak RSS, spl:scale=0.25"].median < rows["grid peak RSS after robocup"].median
    )


def test_every_step_row_gets_its_ratio_to_the_reference() -> None:
    module = _load()
    Row = module.Row
    rows = [
        Row("grid paper preset step, robocup", 6.0, p99=7.0),
        Row("grid best / paper step time, robocup", 0.5, "x"),
        Row("grid paper preset start-up, robocup", 1.0, "s"),
        Row("grid straightforward numpy update (the reference), robocup", 60.0),
    ]
    out = module.against(rows, 60.0, module.REFERENCE, lambda row: "(the reference)" not in row.label)
    assert [row.ratio for row in out] == [0.1, None, None, None]
    assert out[0].reference == module.REFERENCE and out[0].p99 == 7.0
