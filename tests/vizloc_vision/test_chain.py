"""The whole camera chain through the installed executables: ``make_bag --world mujoco`` (rendered
320 x 240 images) -> ``detect_bag`` (80-pixel beacon rows) -> ``localize_bag`` (mcl and bayes) ->
``evaluate``. Skipped, saying why, where the MuJoCo world cannot render offscreen (no EGL)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from vizloc_msgs_py import topics
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bagio import bag_metadata, read_messages

VENV = Path(__file__).resolve().parents[2] / ".venv"
STEPS = 8


def _exe(package: str, name: str) -> str:
    path = VENV / "lib" / package / name
    if not path.exists():
        pytest.skip(f"{path} is not installed (make setup)")
    return str(path)


def _run(command: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {
        **os.environ,
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
        "AMENT_PREFIX_PATH": str(VENV),
        "PATH": f"{VENV / 'bin'}:{os.environ.get('PATH', '')}",
    }
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=120, check=False)


def _ok(done: subprocess.CompletedProcess[str]) -> None:
    assert done.returncode == 0, f"{done.args[0]} exited {done.returncode}: {done.stderr.strip()}"


@pytest.fixture(scope="module")
def chain(tmp_path_factory):
    """The chain's directory: walk (camera bag), rows (detections), mcl, bayes (estimates), eval."""
    cwd = tmp_path_factory.mktemp("chain")
    walk = ["--world", "mujoco", "--map", "robocup", "--scenario", "random_walk", "--seed", "11"]
    made = _run([_exe("vizloc_sim", "make_bag"), "walk", *walk, "--steps", str(STEPS)], cwd)
    if made.returncode != 0 and "MuJoCo world:" in made.stderr:  # NoRendererError: no EGL / no mujoco
        pytest.skip(f"the MuJoCo world cannot render here: {made.stderr.strip()}")
    _ok(made)
    _ok(_run([_exe("vizloc_vision", "detect_bag"), "walk", "--out", "rows"], cwd))
    for method in ("mcl", "bayes"):
        _ok(_run([_exe(f"vizloc_{method}", "localize_bag"), "rows", "--out", method, "--quiet"], cwd))
    evaluated = _run(
        [_exe("vizloc_sim", "evaluate"), "rows", "mcl", "bayes", "--out", "eval", "--no-figures"], cwd
    )
    _ok(evaluated)
    return cwd, evaluated.stdout


def test_the_camera_bag_holds_rendered_rgb_images(chain):
    cwd, _ = chain
    images = list(read_messages(cwd / "walk", ["/camera/image_raw"]))
    assert len(images) == STEPS
    assert {(m.msg.height, m.msg.width, m.msg.encoding) for m in images} == {(240, 320, "rgb8")}
    assert bag_metadata(cwd / "walk")["world"] == "mujoco"


def test_detect_bag_makes_a_row_of_beacons_for_every_image(chain):
    cwd, _ = chain
    rows = [messages.msg_to_image(m.msg) for m in read_messages(cwd / "rows", [topics.CAMERA_IMAGE])]
    assert len(rows) == STEPS and {row.shape for row in rows} == {(80,)}
    assert sum(1 for row in rows if np.count_nonzero(row)) >= STEPS // 2  # beacons seen on most images
    assert len(list(read_messages(cwd / "rows", [topics.GROUND_TRUTH]))) == STEPS


@pytest.mark.parametrize("method", ["mcl", "bayes"])
def test_both_localizers_estimate_every_image_and_find_the_robot(chain, method):
    cwd, stdout = chain
    poses = list(read_messages(cwd / method, [f"/{method}/pose"]))
    assert len(poses) == STEPS
    summary = json.loads((cwd / "eval" / "summary.json").read_text())
    assert set(summary) == {"mcl", "bayes"}
    row = summary[method]
    assert (row["images"], row["unmatched"]) == (STEPS, 0)
    assert row["first_within"] is not None and row["final_position"] < 0.25
    assert any(line.split()[:1] == [method] for line in stdout.splitlines())
