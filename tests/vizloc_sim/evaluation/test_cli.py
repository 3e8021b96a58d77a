"""The ``evaluate`` tool on synthetic bags with known answers, its TUM export and its refusals."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import BagWriter, read_messages
from vizloc_sim.evaluation.cli import main
from vizloc_sim.evaluation.metrics import read_tum, write_tum

T = 20
FAR = 5  # the first FAR estimates are 1 m off, the rest off by OFFSET
OFFSET = np.array([0.03, -0.04, math.radians(5.0)])  # 5 cm, 5 degrees
REFERENCE_FIG2 = Path(__file__).resolve().parents[3] / "bags" / "fig2"


def _truth(seed: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    stamps = (np.arange(T, dtype=np.int64) + 1) * 1_000_000_000 + 123
    poses = np.column_stack(
        [rng.uniform(0.2, 2.7, T), rng.uniform(0.2, 2.2, T), rng.uniform(-math.pi, math.pi, T)]
    )
    return stamps, poses


def _write_truth(path: Path, stamps: np.ndarray, poses: np.ndarray) -> None:
    with BagWriter(path) as writer:
        writer.add_topic("/ground_truth", "nav_msgs/msg/Odometry")
        writer.set_metadata("map", "robocup")
        for stamp, pose in zip(stamps, poses, strict=True):
            writer.write("/ground_truth", int(stamp), messages.pose_to_odometry(pose, int(stamp), "map"))


def _estimates(poses: np.ndarray) -> np.ndarray:
    estimates = poses + OFFSET
    estimates[:FAR, 0] += 1.0
    return estimates


def _write_estimates(
    path: Path,
    method: str,
    stamps: np.ndarray,
    estimates: np.ndarray,
    compute_ms: np.ndarray,
    *,
    belief=False,
) -> None:
    with BagWriter(path) as writer:
        writer.add_topic(f"/{method}/pose", "geometry_msgs/msg/PoseWithCovarianceStamped")
        writer.add_topic(f"/{method}/particles", "geometry_msgs/msg/PoseArray")
        writer.add_topic(f"/{method}/metrics", "diagnostic_msgs/msg/DiagnosticStatus")
        if belief:
            writer.add_topic(f"/{method}/belief", "nav_msgs/msg/OccupancyGrid")
        for stamp, pose, ms in zip(stamps, estimates, compute_ms, strict=True):
            stamp = int(stamp)
            writer.write(f"/{method}/pose", stamp, messages.pose_to_msg(pose, np.eye(3) * 0.01, stamp))
            cloud = pose + np.array([[0.1, 0.0, 0.0], [-0.1, 0.0, 0.0]])
            writer.write(f"/{method}/particles", stamp, messages.encode_pose_array(cloud, stamp))
            status = messages.metrics_to_status(method, float(ms), {"likely": 7.0})
            writer.write(f"/{method}/metrics", stamp, status)
            if belief:
                grid = np.zeros((58, 48))
                grid[int(pose[0] / 0.05) % 58, int(pose[1] / 0.05) % 48] = 1.0
                writer.write(f"/{method}/belief", stamp, messages.belief_to_grid(grid, 0.05, stamp))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_known_offset_gives_the_known_error_and_iterations(tmp_path, capsys, seed):
    stamps, poses = _truth(seed)
    _write_truth(tmp_path / "input", stamps, poses)
    compute_ms = np.random.default_rng(seed).uniform(1.0, 9.0, T)
    _write_estimates(tmp_path / "est", "mcl", stamps, _estimates(poses), compute_ms)

    assert (
        main([str(tmp_path / "input"), str(tmp_path / "est"), "--out", str(tmp_path / "out"), "--no-figures"])
        == 0
    )
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["mcl"]
    assert summary["steps"] == T
    assert summary["first_within"] == summary["stays_within_from"] == FAR + 1
    assert summary["inside_after"] == 1.0 and summary["recovery"] is None
    assert summary["rmse_after"] == pytest.approx(0.05, abs=1e-6)
    assert summary["nees_median"] == pytest.approx(0.05**2 / 0.01, rel=1e-6)  # e' S^-1 e, S = 0.01 I
    assert summary["nees_heading_median"] == pytest.approx(math.radians(5.0) ** 2 / 0.01, rel=1e-6)
    assert summary["final_position"] == pytest.approx(0.05, abs=1e-6)
    assert math.degrees(summary["final_heading"]) == pytest.approx(5.0, abs=1e-6)
    assert not summary["final_fine"]
    assert summary["max_position"] > 1.0
    assert summary["ms_per_step"] == pytest.approx(
        float(np.median(compute_ms)), abs=1e-4
    )  # written to 4 places
    assert summary["ms_source"] == "compute"
    printed = capsys.readouterr().out
    row = next(line for line in printed.splitlines() if line.startswith("mcl "))
    assert row.split()[1:4] == [str(T), str(FAR + 1), "1.00"]  # images, first within, inside after
    assert "NEES" in printed and "first image within the tolerance" in printed
    assert (tmp_path / "out" / "report.md").is_file()


def test_tighter_tolerance_says_never(tmp_path):
    stamps, poses = _truth(3)
    _write_truth(tmp_path / "input", stamps, poses)
    _write_estimates(tmp_path / "est", "bayes", stamps, _estimates(poses), np.ones(T))
    out = tmp_path / "out"
    argv = [str(tmp_path / "input"), str(tmp_path / "est"), "--out", str(out), "--no-figures"]
    assert main([*argv, "--position-tolerance", "0.04"]) == 0
    assert json.loads((out / "summary.json").read_text())["bayes"]["first_within"] is None
    assert main([*argv, "--heading-tolerance-deg", "4.9"]) == 0
    assert json.loads((out / "summary.json").read_text())["bayes"]["stays_within_from"] is None


def test_partial_match_uses_the_matched_stamps_only(tmp_path, capsys):
    stamps, poses = _truth(4)
    _write_truth(tmp_path / "input", stamps, poses)
    est_stamps = stamps.copy()
    est_stamps[-3:] += 7  # three estimates with no ground truth at their stamp
    _write_estimates(tmp_path / "est", "mcl", est_stamps, _estimates(poses), np.ones(T))
    assert (
        main([str(tmp_path / "input"), str(tmp_path / "est"), "--out", str(tmp_path / "o"), "--no-figures"])
        == 0
    )
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())["mcl"]
    assert summary["steps"] == T - 3 and summary["unmatched"] == 3
    assert "3 estimates match no ground-truth stamp" in capsys.readouterr().err


def test_figures_and_the_recorded_bayes_belief_from_a_reference_bag(tmp_path):
    truth = list(read_messages(REFERENCE_FIG2, ["/ground_truth"]))[:6]
    stamps = np.array([messages.stamp_to_ns(m.msg.header.stamp) for m in truth], dtype=np.int64)
    poses = np.array([messages.odometry_to_pose(m.msg) for m in truth])
    _write_estimates(tmp_path / "mcl", "mcl", stamps, poses + OFFSET, np.ones(len(stamps)))
    _write_estimates(tmp_path / "bayes", "bayes", stamps, poses + OFFSET, np.ones(len(stamps)), belief=True)
    out = tmp_path / "out"
    assert main([str(REFERENCE_FIG2), str(tmp_path / "mcl"), str(tmp_path / "bayes"), "--out", str(out)]) == 0
    for name in ("errors", "fig2_bayes_belief", "fig3_mcl_samples", "fig4_mcl_spread", "fig5_mcl_likely"):
        assert (out / f"{name}.png").stat().st_size > 1000, name
        assert f"({name}.png)" in (out / "report.md").read_text()
    assert "the recorded Bayes belief slice at the estimated heading" in (out / "report.md").read_text()
    # without /bayes/belief the figure is not drawn and the report says why: nothing is re-run
    _write_estimates(tmp_path / "bare", "bayes", stamps, poses + OFFSET, np.ones(len(stamps)))
    assert main([str(REFERENCE_FIG2), str(tmp_path / "bare"), "--out", str(tmp_path / "o2")]) == 0
    assert not (tmp_path / "o2" / "fig2_bayes_belief.png").exists()
    assert "holds no /bayes/belief" in (tmp_path / "o2" / "report.md").read_text()


def test_tum_round_trip(tmp_path):
    rng = np.random.default_rng(5)
    stamps = np.sort(rng.integers(0, 2**62, 50)).astype(np.int64)
    poses = np.column_stack([rng.normal(0, 3, 50), rng.normal(0, 3, 50), rng.uniform(-math.pi, math.pi, 50)])
    poses[0, 2] = math.pi
    write_tum(tmp_path / "a.tum", stamps, poses)
    back_stamps, back = read_tum(tmp_path / "a.tum")
    np.testing.assert_array_equal(back_stamps, stamps)
    np.testing.assert_allclose(back[:, :2], poses[:, :2], atol=1e-8)
    heading = np.angle(np.exp(1j * (back[:, 2] - poses[:, 2])))
    np.testing.assert_allclose(heading, 0.0, atol=1e-9)
    first = (tmp_path / "a.tum").read_text().splitlines()[0].split()
    assert len(first) == 8 and first[3] == "0"


def test_exported_trajectories_read_back(tmp_path):
    stamps, poses = _truth(6)
    _write_truth(tmp_path / "input", stamps, poses)
    estimates = _estimates(poses)
    _write_estimates(tmp_path / "est", "mcl", stamps, estimates, np.ones(T))
    assert (
        main([str(tmp_path / "input"), str(tmp_path / "est"), "--out", str(tmp_path / "o"), "--no-figures"])
        == 0
    )
    for name, expected in (("ground_truth", poses), ("mcl", estimates)):
        back_stamps, back = read_tum(tmp_path / "o" / "tum" / f"{name}.tum")
        np.testing.assert_array_equal(back_stamps, stamps)
        np.testing.assert_allclose(back[:, :2], expected[:, :2], atol=1e-8)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    assert "Traceback" not in err[0]
    return err[0]


def test_refuses_a_bag_without_ground_truth(tmp_path, capsys):
    stamps, poses = _truth(7)
    _write_estimates(tmp_path / "est", "mcl", stamps, poses, np.ones(T))
    assert main([str(tmp_path / "est"), str(tmp_path / "est"), "--out", str(tmp_path / "o")]) == 1
    line = _one_line_error(capsys)
    assert "no /ground_truth" in line and str(tmp_path / "est") in line


def test_refuses_estimates_that_match_no_stamp(tmp_path, capsys):
    stamps, poses = _truth(8)
    _write_truth(tmp_path / "input", stamps, poses)
    _write_estimates(tmp_path / "est", "mcl", stamps + 1, poses, np.ones(T))
    assert main([str(tmp_path / "input"), str(tmp_path / "est"), "--out", str(tmp_path / "o")]) == 1
    assert "matches a /ground_truth stamp" in _one_line_error(capsys)


def test_refuses_unreadable_bags(tmp_path, capsys):
    stamps, poses = _truth(9)
    _write_truth(tmp_path / "input", stamps, poses)
    assert main([str(tmp_path / "input"), str(tmp_path / "missing"), "--out", str(tmp_path / "o")]) == 1
    assert "missing" in _one_line_error(capsys)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "metadata.yaml").write_text("not: [a bag")
    assert main([str(tmp_path / "junk"), "--out", str(tmp_path / "o")]) == 1
    assert "junk" in _one_line_error(capsys)
    assert main([str(tmp_path / "input"), str(tmp_path / "input"), "--out", str(tmp_path / "o")]) == 1
    assert "no /<method>/pose" in _one_line_error(capsys)
