"""The offline driver applies the node's guards: duplicate image stamps, unknown colours, odometry jumps."""

from __future__ import annotations

import numpy as np
import pytest

from tests.msgs.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py import load_map
from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.offline import localize

S = 1_000_000_000


def _core():
    return DeadReckoning(load_map("robocup"), Camera(), DeadReckoningParams())


def test_duplicate_image_stamp_is_skipped_with_one_warning():
    warnings: list[str] = []
    image = np.zeros(80, np.uint8)
    run = localize(
        _core(), [S, 2 * S], np.zeros((2, 3)), [(S, image), (S, image), (2 * S, image)], warn=warnings.append
    )
    assert run.stamps == [S, 2 * S]
    assert len(warnings) == 1 and "same stamp" in warnings[0]


def test_unknown_colour_is_no_beacon_offline():
    core = _core()
    image = np.zeros(80, np.uint8)
    image[[3, 9]] = [1, 250]
    localize(core, [S], np.zeros((1, 3)), [(S, image)], colour_ids=load_map("robocup").colour_ids)
    assert core.images[0][3] == 1 and core.images[0][9] == 0


def test_odometry_jump_resets_offline_and_small_moves_do_not():
    core = _core()
    odom = np.array([[0.0, 0, 0], [0.3, 0, 0], [5.3, 0, 0], [5.5, 0, 0]])
    stamps = [S, 2 * S, 3 * S, 4 * S]
    images = [(s, np.zeros(80, np.uint8)) for s in stamps]
    warnings: list[str] = []
    run = localize(core, stamps, odom, images, max_odom_jump=2.0, warn=warnings.append)
    assert run.poses[1, 0] == pytest.approx(0.3)
    assert run.poses[2, 0] == pytest.approx(0.0), "reset by the 5 m jump"
    assert run.poses[3, 0] == pytest.approx(0.2)
    assert len(warnings) == 1 and "kidnap" in warnings[0]
    same = localize(_core(), stamps, odom, images)  # max_odom_jump 0: never
    assert same.poses[3, 0] == pytest.approx(5.5)


@pytest.mark.parametrize("method", ["bayes", "mcl"])
def test_localize_bag_refuses_a_negative_max_odom_jump(tmp_path, capsys, method):
    import importlib

    from tests.robustness.helpers import REFERENCE_BAG, one_line_refusal

    main = importlib.import_module(f"vizloc_{method}.localize_bag").main
    argv = [str(REFERENCE_BAG), "--out", str(tmp_path / "o"), "-p", "max_odom_jump=-1", "--quiet"]
    one_line_refusal(main, argv, capsys, "max_odom_jump")
