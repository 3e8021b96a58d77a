"""``soak``'s exit: a process that fails as it is stopped keeps the run's figures."""

from __future__ import annotations

import json

from vizloc_sim.live import soak


def _result(failure: str | None) -> soak.SoakResult:
    figures = soak.MethodFigures(
        images=100,
        poses=100,
        latency_ms=[10.0] * 100,
        callback_latency_ms=[9.0] * 100,
        rss_samples=[(0.0, 1000), (20.0, 1000), (40.0, 1010)],
    )
    return soak.SoakResult(40.0, 10.0, 10.0, 100, {"bayes": figures}, failure=failure)


def test_a_failure_at_the_stop_still_reports_and_writes_the_figures(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(soak, "soak", lambda args: _result("sim_node exited with status 1 (log x)"))
    out = tmp_path / "soak.json"
    assert soak.main(["--minutes", "1", "--methods", "bayes", "--json", str(out)]) == 1
    captured = capsys.readouterr()
    assert "goal bayes.p99<=25ms: met" in captured.out
    assert captured.err.strip().splitlines() == [
        "soak: error after the run: sim_node exited with status 1 (log x)"
    ]
    data = json.loads(out.read_text(encoding="utf-8"))
    assert data["failure"].startswith("sim_node exited")
    assert data["methods"]["bayes"]["latency_p99_ms"] == 10.0


def test_a_clean_run_exits_zero_with_no_failure(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(soak, "soak", lambda args: _result(None))
    out = tmp_path / "soak.json"
    assert soak.main(["--minutes", "1", "--methods", "bayes", "--json", str(out)]) == 0
    assert capsys.readouterr().err == ""
    assert json.loads(out.read_text(encoding="utf-8"))["failure"] is None
