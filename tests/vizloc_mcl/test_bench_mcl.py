"""benchmarks/bench_mcl.py still runs against the core (its tiny form: N = 200, 2 repeats, one walk)."""

from __future__ import annotations

import importlib.util
import math
import shutil
from pathlib import Path

import pytest

from vizloc_msgs_py import jit

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_mcl.py"


def test_bench_mcl_tiny_run() -> None:
    spec = importlib.util.spec_from_file_location("bench_mcl", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    compiled = jit.AVAILABLE
    rows = module.run(sizes=(200,), repeats=2, walks=1, rounds=3)
    assert jit.AVAILABLE == compiled  # switched back on after the numpy-only rows
    labels = [label for label, _ in rows]
    # per preset (paper, robust, best): 2 phases x (step, step+estimate, the work around it) and the
    # walk's median, p99 and max; the paper rows add 5 parts; then the best preset with one sample
    # and, where numba is there, the best preset without it and the gain; where a C++ compiler is
    # found, the C++ reference and, paired with it, the best preset with and without its kidnap test
    # (each a time and a ratio)
    with_reference = shutil.which("g++") or shutil.which("c++")
    assert len(rows) == 3 * (6 + 3) + 5 + 1 + (2 if compiled else 0) + (5 if with_reference else 0)
    if compiled:
        gain = dict(rows)["mcl best numpy only / compiled N=200 tracking step+estimate"]
        assert gain == (
            dict(rows)["mcl best N=200 tracking step+estimate, numpy only [ms]"]
            / dict(rows)["mcl best N=200 tracking step+estimate [ms]"]
        )
    assert "mcl best N=1 tracking step+estimate (the fixed cost) [ms]" in labels
    if with_reference:
        rows_by_label = dict(rows)
        assert "mcl C++ reference N=200 tracking step+estimate [ms]" in labels
        assert "mcl best N=200 tracking step+estimate, paired [ms]" in labels
        ratio = rows_by_label["mcl best / C++ reference N=200 tracking step+estimate, paired"]
        assert 0.0 < ratio < 100.0  # a step of a few hundred microseconds on either side
        bound = rows_by_label[
            "mcl best without the kidnap test / C++ reference N=200 tracking step+estimate, paired"
        ]
        assert 0.0 < bound < 100.0
    assert "mcl robust N=200 tracking step [ms]" in labels
    assert "mcl best N=200 tracking step+estimate [ms]" in labels
    assert "mcl best N=200 tracking estimate+particles+metrics [ms]" in labels
    assert "mcl   log_likelihoods_to_image N=200 [ms]" in labels
    assert "mcl best N=10000 walk step+estimate max [ms]" in labels
    assert all(math.isfinite(value) and value > 0.0 for _, value in rows)


def test_paired_ratio_is_the_median_of_the_rounds_ratios() -> None:
    spec = importlib.util.spec_from_file_location("bench_mcl", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # a slow minute for the reference in round 2, for ours in round 3: the ratio of the medians
    # (0.30 / 0.26) says 1.15, each round says 1.0, 0.5 and 2.0
    ours = [0.26, 0.21, 0.52, 0.30, 0.25]
    theirs = [0.26, 0.42, 0.26, 0.30, 0.25]
    assert module.paired_ratio(ours, theirs) == 1.0
    assert module.paired_ratio([0.5], [0.25]) == 2.0
    with pytest.raises(ValueError, match="as many rounds"):
        module.paired_ratio([0.3, 0.2], [0.3])


def test_tracking_ms_runs_the_untimed_steps_first_and_leaves_them_out(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    spec = importlib.util.spec_from_file_location("bench_mcl", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    clock = [0.0]

    class Core:  # its first step takes 0.1 s of the fake clock, each later one 1 ms
        steps = 0

        def initialize(self, pose: object, covariance: object) -> None:
            pass

        def step(self, increment: object, image: object) -> None:
            clock[0] += 0.1 if self.steps == 0 else 0.001
            self.steps += 1

        def estimate(self) -> None:
            pass

    monkeypatch.setattr(module.time, "perf_counter", lambda: clock[0])
    core = Core()
    assert module._tracking_ms(core, (1.0, 1.0, 0.0), None, None, 1, untimed=1) == pytest.approx(1.0)
    assert core.steps == 2
    assert module._tracking_ms(Core(), (1.0, 1.0, 0.0), None, None, 1) == pytest.approx(100.0)
