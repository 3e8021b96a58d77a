"""The per-image outputs: the pose alone (sent first live) and the rest are the offline messages."""

from __future__ import annotations

import numpy as np

from tests.vizloc_msgs_py.dead_reckoning import DeadReckoning, DeadReckoningParams
from vizloc_msgs_py.driver import StepRecord
from vizloc_msgs_py.ros.outputs import Outputs


def test_the_pose_alone_and_the_rest_are_the_whole_list() -> None:
    core = DeadReckoning(None, None, DeadReckoningParams())
    core.step(np.array([0.3, 0.1, 0.2]), np.zeros(80, np.uint8))
    record = StepRecord(0, 1_500_000_000, core.estimate(), 1.25, core.metrics())
    outputs = Outputs("dr", 2)
    whole = outputs.messages(core, record)
    rest = outputs.messages(core, record, pose=False)
    assert [topic.name for topic, _ in whole] == ["dr/pose", "dr/particles", "dr/metrics"]
    assert whole[0] == (outputs.pose, outputs.pose_message(record.estimate, record.stamp))
    assert whole[1:] == rest
