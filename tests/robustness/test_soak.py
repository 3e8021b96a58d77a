"""A short ``make soak``: sim_node at 10 Hz with both localizer executables for ~40 s."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_short_soak_reports_memory_drops_and_latency(tmp_path):
    figures = tmp_path / "soak.json"
    result = subprocess.run(
        [sys.executable, "-m", "vizloc_sim.live.soak", "--minutes", "0.6", "--warmup", "10", "--sample-every", "2",
         "--out", str(tmp_path / "logs"), "--json", str(figures)],
        env=dict(os.environ),
        capture_output=True,
        text=True,
        timeout=90,
        check=False,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "goal bayes.p99<=25ms" in result.stdout
    data = json.loads(figures.read_text(encoding="utf-8"))
    assert data["images_received"] > 200, "10 Hz for 36 s"
    assert data["failure"] is None, data["failure"]
    for method in ("bayes", "mcl"):
        s = data["methods"][method]
        assert s["images"] > 200
        assert s["poses"] + s["dropped"] == s["images"]
        assert s["dropped"] <= s["images"] // 100, f"{method}: {s['dropped']} images without a pose"
        assert 0.0 < s["latency_p50_ms"] <= s["latency_p99_ms"] <= s["latency_max_ms"] < 5000.0
        assert s["latency_count"] == s["poses"], "every pose has the middleware's times"
        assert 0.0 < s["callback_latency_p50_ms"] <= s["callback_latency_p99_ms"]
        # the same delay from two clocks: the middleware's (publication to reception) and the observer's
        assert abs(s["latency_p50_ms"] - s["callback_latency_p50_ms"]) < 10.0
        assert s["rss_samples"] >= 5 and s["rss_start_kib"] > 10_000
        assert abs(s["rss_growth"]) < 0.5, "a sane growth figure (the 5 % goal is for the long run)"
