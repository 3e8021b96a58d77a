"""The work around the core step per image: the whole path against the step, offline and live.

For each localizer configuration (the paper preset and the best one of both methods; MCL at
N = 5,000) over a simulated 30% motion-noise walk with image noise:

- **offline**, as ``localize_bag`` does per image: the driver's step (guards, odometry increment,
  ``core.step``), then ``estimate()``, ``metrics()``, the output messages of
  :class:`vizloc_msgs_py.ros.outputs.Outputs` (pose, particles, metrics, the grid's belief slice),
  serialized once, and their bag writes;
- **live**, in a real ``LocalizerNode`` (in this process, no subscriber): the serialized odometry and
  image handed to the node's subscription handlers (decode, guard, step, estimate, metrics, messages,
  publish).

Rows per configuration: the core step (``core.step`` alone) and the whole path, each median and 99th
percentile (the whole path's p99 is what the soak's image-to-pose p99 starts from), and ``around`` =
whole - step per image, in ms (median, p99) and as its ratio to the image's step (the in-run reference;
the median of the images' ratios). Targets (issue 14): around <= 30% of
the step for the grid's paper preset on the million-cell cube, and <= 0.5 ms for MCL at N = 5,000.
``run(images=3, sizes=(300,))`` is the tiny form a test runs.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

from vizloc_bayes import params as bayes  # noqa: E402
from vizloc_bayes.grid import BayesGrid  # noqa: E402
from vizloc_mcl import params as mcl  # noqa: E402
from vizloc_mcl.condensation import make_condensation  # noqa: E402
from vizloc_msgs_py.camera import Camera  # noqa: E402
from vizloc_msgs_py.driver import Driver, DriverParams, OdometryBuffer, StepRecord  # noqa: E402
from vizloc_msgs_py.map_model import load_map  # noqa: E402
from vizloc_msgs_py.noise import ImageNoise  # noqa: E402
from vizloc_msgs_py.ros import messages  # noqa: E402
from vizloc_msgs_py.ros.bagio import BagWriter  # noqa: E402
from vizloc_msgs_py.ros.outputs import Outputs  # noqa: E402
from vizloc_sim.simulator import SimParams, simulate  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchrows import Goal, Row, timed  # noqa: E402


def _walk(images: int) -> list[Any]:
    noise = SimParams(motion_noise_trans=0.3, motion_noise_rot=0.3, image_noise=ImageNoise(0.2, 4, 0.001))
    return simulate(load_map("robocup"), "random_walk", noise, 3, images)


def _configurations(sizes: tuple[int, ...]) -> list[tuple[str, str, Any, Any, bool]]:
    """``(label, method, params, make_core, belief)``."""
    out: list[tuple[str, str, Any, Any, bool]] = [
        ("bayes paper", "bayes", bayes.PAPER, BayesGrid, True),
        ("bayes best", "bayes", bayes.BEST, BayesGrid, True),
    ]
    for n in sizes:
        out.append((f"mcl paper N={n}", "mcl", mcl.PAPER.at_fixed_n(n), make_condensation, False))
        out.append((f"mcl best N={n}", "mcl", mcl.BEST.at_fixed_n(n), make_condensation, False))
    return out


#: Issue 14's goals on the work around the step: (label, figure, bound).
GOALS = {"bayes paper": Goal("ratio", 0.30, "issue 14"), "mcl best N=5000": Goal("median", 0.5, "issue 14")}


def _rows(label: str, where: str, step: list[float], whole: list[float]) -> list[Row]:
    """The core step, the whole path (median, p99) and the work around the step, image by image (the
    whole path less its step), with its ratio to the step (the in-run reference): the median of the
    images' ratios, each image's two times taken together."""
    s, w = np.asarray(step), np.asarray(whole)
    goal = GOALS.get(label)
    return [
        timed(f"outputs {where} {label}: core step", step),
        timed(f"outputs {where} {label}: whole path per image", whole),
        Row(
            f"outputs {where} {label}: around the step",
            float(np.median(w - s)),
            p99=float(np.percentile(w - s, 99)),
            ratio=float(np.median((w - s) / s)),
            reference="the image's own core step",
            goals=() if goal is None else (goal,),
            note="per image: whole path - core step",
            checked="best" in label,  # the paper presets' rows: shown, not held to the baseline
        ),
    ]


def offline(
    label: str, method: str, params: Any, make_core: Any, *, belief: bool, walk: list[Any]
) -> list[Row]:
    field, camera = load_map("robocup"), Camera()
    core = make_core(field, camera, params)
    odometry = OdometryBuffer()
    for s in walk:
        odometry.add(s.stamp_ns, s.odom)
    driver = Driver(core, field.colour_ids, DriverParams().max_odom_jump)
    outputs = Outputs(method, DriverParams().max_particles, belief=belief)
    step, whole = [], []
    with tempfile.TemporaryDirectory() as tmp, BagWriter(Path(tmp) / "out") as writer:
        for topic in outputs.topics:
            writer.add_topic(f"/{topic.name}", topic.msgtype, latched=topic.latched)
        for index, s in enumerate(walk):
            started = time.perf_counter()
            elapsed = driver.step(s.stamp_ns, s.image, odometry.at(s.stamp_ns))
            assert elapsed is not None
            record = StepRecord(index, s.stamp_ns, core.estimate(), elapsed, core.metrics())
            for topic, data in outputs.messages(core, record):
                writer.write(f"/{topic.name}", s.stamp_ns, data)
            whole.append(1000.0 * (time.perf_counter() - started))
            step.append(elapsed)
    return _rows(label, "offline", step[1:], whole[1:])


def live(label: str, method: str, params: Any, make_core: Any, *, belief: bool, walk: list[Any]) -> list[Row]:
    import rclpy
    from rclpy.parameter import Parameter

    from vizloc_msgs_py.params import flat_param_infos
    from vizloc_msgs_py.ros.localizer_node import LocalizerNode

    context = rclpy.Context()
    rclpy.init(args=[], context=context)
    overrides = [Parameter(name, value=info.default) for name, info in flat_param_infos(params)]
    node = LocalizerNode(
        method,
        type(params),
        make_core,
        f"bench_{method}_node",
        belief=belief,
        context=context,
        parameter_overrides=overrides,
    )
    try:
        assert node.params == params
        field = load_map("robocup")
        step, whole = [], []
        for s in walk:
            odom = messages.serialize(messages.pose_to_odometry(s.odom, s.stamp_ns))
            image = messages.serialize(messages.image_to_msg(s.image, s.stamp_ns))
            node.inputs["/odom"](odom)
            started = time.perf_counter()
            node.inputs["/camera/image"](image)
            whole.append(1000.0 * (time.perf_counter() - started))
            assert node.last_record is not None and node.last_record.stamp == s.stamp_ns, "not processed"
            step.append(node.last_record.compute_ms)
        assert field.name == node.field.name
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return _rows(label, "live", step[1:], whole[1:])


def run(images: int = 40, sizes: tuple[int, ...] = (5_000,), live_too: bool = True) -> list[Row]:
    """``(label, value)`` rows for every configuration, offline (and live)."""
    walk = _walk(images)
    rows: list[Row] = []
    for label, method, params, make_core, belief in _configurations(sizes):
        rows += offline(label, method, params, make_core, belief=belief, walk=walk)
        if live_too:
            rows += live(label, method, params, make_core, belief=belief, walk=walk)
    return rows


if __name__ == "__main__":
    for row in run():
        print(f"{row.label:<60} {row.median:>12.3f} {row.unit}")
