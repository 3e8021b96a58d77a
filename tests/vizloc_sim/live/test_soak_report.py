"""``soak``'s exit: a process that fails as it is stopped keeps the run's figures."""

from __future__ import annotations

import json
from types import SimpleNamespace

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


def test_the_camera_chain_is_measured_from_the_rendered_frames_sim_node_published():
    """figures_of with a camera observer: images are the /camera/image_raw frames, a pose's latency runs
    from the frame's publication, a frame without a row is the detector's drop, one without a pose the
    localizer's; frames of the last second are not counted."""
    ms = 1_000_000
    observer = SimpleNamespace(
        camera=True,
        raw_arrival={1: 100 * ms, 2: 133 * ms, 3: 166 * ms, 4: 2_000 * ms},  # stamp -> callback time
        raw_sent={1: 10 * ms, 2: 43 * ms, 3: 76 * ms, 4: 1_910 * ms},  # stamp -> publication time
        image_arrival={1: 105 * ms, 3: 171 * ms},  # the rows: frame 2 has none
        image_received={1: 15 * ms, 3: 81 * ms},
        image_sent={1: 14 * ms, 3: 80 * ms},
        pose_arrival={"mcl": {1: 120 * ms}},
        pose_received={"mcl": {1: 30 * ms}},
    )
    end = 2_500 * ms  # frame 4 arrived within the last second: in flight, not counted
    rows = soak.figures_of(observer, soak.DETECTOR, end)
    assert (rows.images, rows.poses, rows.dropped, rows.dropped_at) == (3, 2, 1, [1])
    assert rows.latency_ms == [5.0, 5.0]  # row received - frame published
    mcl = soak.figures_of(observer, "mcl", end)
    assert (mcl.images, mcl.poses, mcl.dropped) == (3, 1, 2)
    assert mcl.latency_ms == [20.0] and mcl.callback_latency_ms == [20.0]
    lines = soak.latency_lines({soak.DETECTOR: rows, "mcl": mcl})
    assert lines[1].split()[:4] == ["beacon_detector", "3", "2", "1"]
