"""benchmarks/bench_mcl.py still runs against the core (its tiny form: N = 200, 2 repeats, one walk)."""

from __future__ import annotations

import importlib.util
import math
import shutil
import sys
from pathlib import Path

import pytest

from vizloc_msgs_py import jit

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_mcl.py"


def _load():
    spec = importlib.util.spec_from_file_location("bench_mcl", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["bench_mcl"] = module
    spec.loader.exec_module(module)
    return module


def test_bench_mcl_tiny_run() -> None:
    module = _load()
    compiled = jit.AVAILABLE
    rows = module.run(sizes=(200,), repeats=2, walks=1, rounds=3, spl=("spl:scale=0.25", 6.0))
    assert jit.AVAILABLE == compiled  # switched back on after the numpy-only rows
    labels = [row.label for row in rows]
    assert len(set(labels)) == len(labels)
    # per preset (paper, robust, best): 2 phases x (step, step+estimate, the work around it) and the
    # walk's median (with p99) and max; the paper rows add 5 parts; the two SPL rows; the best preset
    # with one sample and, where numba is there, the best preset without it and the gain; where a C++
    # compiler is found, the C++ reference and, paired with it, the best preset with and without its
    # kidnap test
    with_reference = shutil.which("g++") or shutil.which("c++")
    assert len(rows) == 3 * (6 + 2) + 5 + 2 + 1 + (2 if compiled else 0) + (3 if with_reference else 0)
    by_label = {row.label: row for row in rows}
    if compiled:
        gain = by_label["mcl best numpy only / compiled N=200 tracking step+estimate"].median
        assert gain == (
            by_label["mcl best N=200 tracking step+estimate, numpy only"].median
            / by_label["mcl best N=200 tracking step+estimate"].median
        )
    assert "mcl best N=1 tracking step+estimate (the fixed cost)" in labels
    # the best preset's rows are held to the baseline; the other presets', the parts and KLD are shown only
    assert by_label["mcl best N=200 tracking step+estimate"].checked
    assert not by_label["mcl paper N=200 tracking step+estimate"].checked
    assert not by_label["mcl paper, part: predict N=200"].checked
    if with_reference:
        cpp = by_label["mcl C++ reference (the reference) N=200 tracking step+estimate"].median
        assert 0.0 < by_label["mcl best N=200 tracking step+estimate, paired"].ratio < 100.0
        assert (
            0.0
            < by_label["mcl best without the kidnap test N=200 tracking step+estimate, paired"].ratio
            < 100.0
        )
        # every step row at N = 200 is held to a block of the reference's steps at N = 200 timed after it
        assert cpp > 0.0
        steps = [
            row
            for row in rows
            if "N=200" in row.label
            and row.unit == "ms"
            and "(the reference)" not in row.label
            and row.label.endswith(("step", "step+estimate"))
        ]
        assert len(steps) == 3 * 2 * 2
        assert all(row.reference == module.REFERENCE for row in steps)
        assert all(0.0 < row.ratio < 1000.0 for row in steps)
        # the walks' rows too, at their N (10,000 for the best preset); the SPL rows on the SPL field
        assert by_label["mcl best N=10000 walk step+estimate"].ratio is not None
        spl = [row for row in rows if " on spl:scale=0.25," in row.label]
        assert len(spl) == 2 and all(row.ratio is not None and "spl" in row.reference for row in spl)
    assert by_label["mcl best N=1 tracking step+estimate (the fixed cost)"].ratio is None
    assert "mcl robust N=200 tracking step" in labels
    assert "mcl best N=200 tracking estimate+particles+metrics" in labels
    assert "mcl paper, part: log_likelihoods_to_image N=200" in labels
    assert "mcl best N=10000 walk step+estimate max" in labels
    walk = by_label["mcl best N=10000 walk step+estimate"]
    assert (
        walk.p99 is not None
        and walk.median <= walk.p99 <= by_label["mcl best N=10000 walk step+estimate max"].median
    )
    # the SPL rows: issue 31 item 5's goals and the N they ran at
    kld, fixed = (
        by_label[f"mcl {name} on spl:scale=0.25, 1 kidnap walks of 50 images, step+estimate"]
        for name in ("best", "best at a fixed N = 10,000")
    )
    assert [(g.figure, g.at_most) for g in kld.goals] == [("median", 5.0), ("p99", 15.0)]
    # the best preset's N adapts (KLD, 10,000-30,000) and is held to the goals; the fixed N is shown
    assert kld.note.startswith("N median ") and "KLD 10,000-30,000" in kld.note and kld.checked
    assert fixed.note.startswith("N = 10,000;") and not fixed.checked
    assert all(math.isfinite(row.median) and row.median > 0.0 for row in rows)


def test_paired_ratio_is_the_median_of_the_rounds_ratios() -> None:
    module = _load()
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
    module = _load()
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
