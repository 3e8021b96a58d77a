"""Bag-driven system tests: the core over the committed reference bags, no node running.

Each bag is one recorded run (bags/README.md). Tolerances: the error measured on that bag
(by :func:`run_bag`) with a margin; the robust preset's numbers are in the comments. *tail* = median position error over the
last 10 images; *recovered* = images after the kidnap until the estimate stays within
10 cm and 10 degrees to the end. The ``large`` bag (4 million cells, ~30 s) is left to the
experiments: the robust preset does not localize it (final 29 cm, 25 degrees).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from vizloc_bayes.grid import BayesGrid
from vizloc_bayes.localize_bag import main as localize_bag_main
from vizloc_bayes.params import BayesParams, preset
from vizloc_msgs_py import topics
from vizloc_msgs_py.driver import localize
from vizloc_msgs_py.map_model import load_map
from vizloc_msgs_py.ros.bagio import bag_metadata, read_messages
from vizloc_msgs_py.ros.localize_bag import load_inputs
from vizloc_msgs_py.ros.messages import odometry_to_pose, stamp_to_ns
from vizloc_msgs_py.sensor.grid_cache import GridCache
from vizloc_sim.evaluation.metrics import (
    HEADING_TOLERANCE,
    POSITION_TOLERANCE,
    inside,
    pose_errors,
    stays_within_from,
)

ROOT = Path(__file__).resolve().parents[2]
BAGS = ROOT / "bags"
_MODELS: dict[tuple[str, float, float, float], GridCache] = {}  # one sensor cache per map for the whole file


def iterations_to_localize(
    position: np.ndarray,
    heading: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> int | None:
    """The 1-based image from which the error stays within both tolerances to the end; None if never."""
    return stays_within_from(inside(position, heading, position_tolerance, heading_tolerance))


def truth_of(bag: Path) -> dict[int, np.ndarray]:
    return {
        stamp_to_ns(m.msg.header.stamp): odometry_to_pose(m.msg)
        for m in read_messages(bag, [topics.GROUND_TRUTH])
    }


def run_bag(name: str, params: BayesParams) -> tuple[np.ndarray, np.ndarray, dict[str, str]]:
    """Position (m) and heading (rad) errors per image of ``params`` over bag ``name``."""
    path = BAGS / name
    if not path.exists():
        pytest.skip(f"{path} not generated")
    meta = bag_metadata(path)
    field = load_map(meta.get("map", "robocup"))
    key = (meta.get("map", "robocup"), params.resolution, params.angle_resolution_deg, params.sensor.penalty)
    core = BayesGrid(field, params=params, observation=_MODELS.get(key))
    _MODELS[key] = core.observation
    inputs = load_inputs(path)
    run = localize(core, inputs.odom_stamps, inputs.odom_poses, inputs.images)
    truth = truth_of(path)
    position, heading = pose_errors(run.poses, np.array([truth[s] for s in run.stamps]))
    return position, heading, meta


@pytest.mark.parametrize(
    ("bag", "tail_cm", "final_deg"),
    [
        ("fig2", 5.0, 5.0),  # robust: tail 2.3 cm, final 0.4 deg
        ("walk_noise10", 8.0, 5.0),  # 4.4 cm, 0.4 deg
        ("walk_noise30", 16.0, 5.0),  # 11.3 cm, 0.1 deg: 30 % motion noise, tracked within ~10-15 cm
        ("symmetric", 7.0, 6.0),  # 3.4 cm, 2.7 deg
        ("few_beacons", 8.0, 8.0),  # 3.9 cm, 4.3 deg
    ],
)
def test_robust_preset_over_reference_bag(bag: str, tail_cm: float, final_deg: float) -> None:
    position, heading, _ = run_bag(bag, preset("robust"))
    assert np.median(position[-10:]) * 100 < tail_cm, np.round(position * 100, 1)
    assert math.degrees(heading[-1]) < final_deg
    assert iterations_to_localize(position, heading, 0.20, math.radians(15.0)) is not None


def test_robust_preset_recovers_from_the_kidnap() -> None:
    """The belief floor keeps every pose alive: after the kidnap (odometry does not show it)
    the estimate comes back (robust: 6 images) and tracks (tail 2.8 cm)."""
    position, heading, meta = run_bag("kidnap", preset("robust"))
    kidnap = int(meta["kidnapped_steps"].split(",")[0])
    assert np.median(position[kidnap - 10 : kidnap] * 100) < 8.0  # tracked before the kidnap
    assert position[kidnap] > 0.5  # the kidnap itself is a big error
    recovered = iterations_to_localize(position[kidnap:], heading[kidnap:])
    assert recovered is not None and recovered <= 12, recovered
    assert np.median(position[-10:]) * 100 < 6.0


def test_paper_preset_over_fig2() -> None:
    """The paper's own run (noise-free images, 10 % motion noise): paper settings track it
    (final 3.8 cm, 1.4 deg). On the noisy bags they do not (see the issue note)."""
    position, heading, _ = run_bag("fig2", preset("paper"))
    assert position[-1] * 100 < 10.0 and math.degrees(heading[-1]) < 5.0
    assert np.median(position[-10:]) < 0.10


def test_localize_bag_writes_poses_belief_and_times(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = BAGS / "fig2"
    if not path.exists():
        pytest.skip(f"{path} not generated")
    out = tmp_path / "out"
    robust = str(ROOT / "config" / "bayes.yaml")  # the best configuration: the robust preset
    assert (
        localize_bag_main(
            [str(path), "--out", str(out), "--params-file", robust, "-p", "top_k=50", "--quiet"]
        )
        == 0
    )
    assert "step median" in capsys.readouterr().out
    topics_seen = {m.topic for m in read_messages(out)}
    assert topics_seen == {"/bayes/pose", "/tf", "/bayes/particles", "/bayes/metrics", "/bayes/belief"}
    assert float(bag_metadata(out)["median_compute_ms"]) > 0.0
    poses = [m.msg for m in read_messages(out, ["/bayes/pose"])]
    truth = truth_of(path)
    last = poses[-1]
    error = math.hypot(
        last.pose.pose.position.x - truth[stamp_to_ns(last.header.stamp)][0],
        last.pose.pose.position.y - truth[stamp_to_ns(last.header.stamp)][1],
    )
    assert error < 0.05  # the robust file was used: robust's final error on fig2 is 0.6 cm
    assert localize_bag_main([str(tmp_path / "missing"), "--out", str(tmp_path / "o2")]) == 1
