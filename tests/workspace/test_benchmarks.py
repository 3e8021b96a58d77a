"""Every benchmark runs (in a tiny form), so a benchmark that stops running fails the tests."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_benchmark_module_is_run_by_a_test():
    """bench_bayes and bench_mcl have tests next to their cores; this file runs the others."""
    modules = {p.stem for p in BENCHMARKS.glob("bench_*.py")}
    tested = {"bench_bayes", "bench_mcl", "bench_outputs"}
    assert modules <= tested, modules - tested


def test_bench_outputs_tiny_run():
    rows = _load("bench_outputs").run(images=3, sizes=(300,))
    labels = [label for label, _ in rows]
    assert "outputs offline bayes paper: around / step" in labels
    assert "outputs live mcl best N=300: whole path per image [ms]" in labels
    assert len(rows) == 4 * 2 * 5  # 4 configurations x offline/live x 5 rows
    values = dict(rows)
    for label, value in rows:
        assert math.isfinite(value), label
        if label.endswith("[ms]") and "around" not in label:
            assert value > 0.0, label
    step = values["outputs offline bayes paper: core step [ms]"]
    assert values["outputs offline bayes paper: whole path per image [ms]"] >= step
    whole = values["outputs offline bayes paper: whole path per image [ms]"]
    assert values["outputs offline bayes paper: whole path p99 [ms]"] >= whole
