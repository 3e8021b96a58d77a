"""benchmarks/bench_bayes.py runs, in its few-second form (the full one is ``make bench``)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_bayes.py"


def test_bench_bayes_tiny_run() -> None:
    spec = importlib.util.spec_from_file_location("bench_bayes", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    rows = dict(module.run(steps=3, maps=("robocup",), reference=False))
    assert list(rows) == [
        "bayes: step ms, robocup 58x48x360 (1,002,240 cells)",
        "bayes: robust preset step ms (blur on), robocup",
        "bayes: best preset step ms (heading model), robocup",
        "bayes: best / paper step time, robocup",
        "bayes: best preset slices holding belief (median of 360), robocup",
        "bayes: best preset step ms, tracking from the true pose, robocup",
        "bayes: best preset slices holding belief, tracking, robocup",
        "bayes: best, every slice moved (motion_threshold 0), robocup",
        "bayes: start-up s, robocup",
        "bayes: peak RSS MB after robocup",
    ]
    assert all(value > 0.0 for value in rows.values()), rows
    # at most every slice holds belief, and a filter started at the true pose in no more of them
    held = rows["bayes: best preset slices holding belief (median of 360), robocup"]
    assert 1 <= rows["bayes: best preset slices holding belief, tracking, robocup"] <= held <= 360
