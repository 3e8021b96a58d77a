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
    """The tiny form: robocup with blocks of two reference steps, and the SPL rows on a quarter-size
    SPL field (the same code as the 7.8M-cell cube, in a subprocess of its own)."""
    module = _load()
    out = module.run(steps=3, maps=("robocup",), spl="spl:scale=0.25", spl_steps=3, block=2)
    rows = {row.label: row for row in out}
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
        "grid straightforward numpy update (the reference), robocup",
    ]
    assert all(row.median > 0.0 for row in rows.values()), rows
    # every step row but the reference's own has its ratio to the reference block timed after it;
    # every timed row its p99 at or above its median
    reference = rows.pop("grid straightforward numpy update (the reference), robocup")
    assert reference.ratio is None and len(reference.note) > 0
    for row in rows.values():
        if row.unit == "ms":
            assert row.p99 is not None and row.p99 >= row.median, row
            assert row.ratio is not None and row.ratio > 0.0 and row.reference == module.REFERENCE, row
        else:
            assert row.ratio is None, row
    # at most every slice holds belief, and a filter started at the true pose in no more of them
    held = rows["grid best preset slices holding belief (median of 360), robocup"].median
    assert 1 <= rows["grid best preset slices holding belief, tracking, robocup"].median <= held <= 360
    # the paper step carries issue 31's ratio goal; the SPL rows theirs (median, p99; tracking; memory)
    paper = rows["grid paper preset step, robocup 58x48x360 (1,002,240 cells)"]
    assert [(g.figure, g.at_most) for g in paper.goals] == [("ratio", 0.15)]
    lost = rows["grid best preset step, 3-image walk from lost, spl:scale=0.25 45x30x360 (486,000 cells)"]
    assert [(g.figure, g.at_most) for g in lost.goals] == [("median", 30.0), ("p99", 60.0)]
    # the SPL process's own peak: below the bench process's, which holds the robocup cubes as well
    assert (
        rows["grid best preset peak RSS, spl:scale=0.25"].median < rows["grid peak RSS after robocup"].median
    )
