"""The filter-update thresholds on streamed camera walks: both best localizers at 30 Hz with and without
``update_min_d`` / ``update_min_a`` (what ``demo --world mujoco`` passes them), offline.

``python -m vizloc_sim.live.update_study --seeds 0-19 --steps 20`` streams each seed's random walk in
the MuJoCo world (:func:`vizloc_sim.worlds.mujoco_world.stream`, what ``sim_node camera_rate:=30``
runs: odometry at every control tick, a frame at 30 Hz), makes the detector's rows
(:class:`vizloc_vision.driver.DetectorDriver`, as ``beacon_detector``), runs each best preset over
them through :func:`vizloc_msgs_py.driver.localize` (the loop of ``localize_bag`` and the node) once
per ``--thresholds`` pair, scores the estimates of every frame against the physics' pose
(:func:`vizloc_sim.evaluation.metrics.run_metrics`) and prints one JSON line per run, then the
medians per method and thresholds. Needs the MuJoCo world's renderer (EGL).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from vizloc_msgs_py.localizer import Localizer

__all__ = ["main", "stream_walk"]


def stream_walk(seed: int, steps: int, rate: float = 30.0) -> dict[str, Any]:
    """One streamed random walk on robocup: odometry ``(M,)`` stamps and ``(M, 3)`` poses, the frames'
    stamps ``(T,)``, rows ``(T, W)``, true poses ``(T, 3)`` and the rows' camera."""
    from vizloc_msgs_py.map_model import load_map
    from vizloc_msgs_py.ros import messages
    from vizloc_sim.tools.mujoco_bags import CAMERA_IMAGE_RAW, CAMERA_INFO, mujoco_step_messages
    from vizloc_sim.worlds.base import WorldStep
    from vizloc_sim.worlds.mujoco_world import MujocoParams, StreamParams, stream
    from vizloc_vision.detector import Detector
    from vizloc_vision.driver import DetectorDriver

    field, params = load_map("robocup"), MujocoParams()
    detector = DetectorDriver(Detector(field), draw=False)
    odom_stamps, odom, stamps, rows, truth = [], [], [], [], []
    for event in stream(field, "random_walk", params, seed, steps, stream_params=StreamParams(rate)):
        odom_stamps.append(event.stamp_ns)
        odom.append(np.asarray(event.odom, dtype=np.float64))
        if isinstance(event, WorldStep):
            published = dict(mujoco_step_messages(event, params))
            image = messages.deserialize(
                messages.serialize(published[CAMERA_IMAGE_RAW]), "sensor_msgs/msg/Image"
            )
            out = detector.step(image, published[CAMERA_INFO])
            if out is None:
                raise RuntimeError(f"seed {seed}: the detector refused frame {event.index}")
            stamps.append(event.stamp_ns)
            rows.append(out.row)
            truth.append(np.asarray(event.truth, dtype=np.float64))
    return {
        "field": field,
        "camera": detector.row_camera,
        "odom_stamps": np.array(odom_stamps, dtype=np.int64),
        "odom": np.array(odom),
        "stamps": np.array(stamps, dtype=np.int64),
        "rows": np.array(rows),
        "truth": np.array(truth),
    }


def _seeds(text: str) -> list[int]:
    seeds: list[int] = []
    for part in text.split(","):
        first, _, last = part.partition("-")
        seeds.extend(range(int(first), int(last or first) + 1))
    return seeds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="update_study", description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", default="0-4", help="seeds, e.g. 0-19 or 1000-1005 (default 0-4)")
    parser.add_argument("--steps", type=int, default=20, help="random-walk steps per seed (default 20)")
    parser.add_argument(
        "--thresholds",
        default="0/0,0.05/5",
        help="update_min_d (m) / update_min_a (degrees) pairs, comma-separated (default 0/0,0.05/5)",
    )
    args = parser.parse_args(argv)
    import threadpoolctl

    from vizloc_bayes.grid import BayesGrid
    from vizloc_bayes.params import BEST as BAYES_BEST
    from vizloc_mcl.condensation import make_condensation
    from vizloc_mcl.params import BEST as MCL_BEST
    from vizloc_msgs_py.driver import DriverParams, localize
    from vizloc_sim.evaluation.metrics import run_metrics

    threadpoolctl.threadpool_limits(1, user_api="blas")
    try:
        pairs = [tuple(float(v) for v in pair.split("/")) for pair in args.thresholds.split(",")]
        seeds = _seeds(args.seeds)
    except ValueError as error:
        parser.error(f"--seeds or --thresholds: {error}")
    if any(len(pair) != 2 or min(pair) < 0 for pair in pairs):
        parser.error(
            f"--thresholds: expected pairs D/A of metres and degrees, at least 0, got {args.thresholds!r}"
        )
    makers: dict[str, Callable[[dict[str, Any]], Localizer]] = {
        "bayes": lambda w: BayesGrid(w["field"], w["camera"], BAYES_BEST),
        "mcl": lambda w: make_condensation(w["field"], w["camera"], MCL_BEST),
    }
    results: list[dict[str, Any]] = []
    for seed in seeds:
        walk = stream_walk(seed, args.steps)
        images = list(zip((int(s) for s in walk["stamps"]), walk["rows"], strict=True))
        for method, make in makers.items():
            for min_d, min_a in pairs:
                run = localize(
                    make(walk),
                    walk["odom_stamps"],
                    walk["odom"],
                    images,
                    colour_ids=walk["field"].colour_ids,
                    max_odom_jump=DriverParams().max_odom_jump,
                    update_min_d=min_d,
                    update_min_a=math.radians(min_a),
                )
                m = run_metrics(run.poses, run.covs, walk["truth"], run.compute_ms[run.updated])
                row = {
                    "method": method,
                    "update_min_d": min_d,
                    "update_min_a_deg": min_a,
                    "seed": seed,
                    "frames": m.images,
                    "updates": int(run.updated.sum()),
                    "first_within": m.first_within,
                    "inside_after": round(m.inside_after, 3),
                    "rmse_after_cm": round(100 * m.rmse_after, 2),
                    "nees": round(m.nees_median, 2),
                    "update_ms": round(m.median_ms, 2),
                }
                results.append(row)
                print(json.dumps(row), flush=True)
    for method in makers:
        for min_d, min_a in pairs:
            rows = [
                r
                for r in results
                if (r["method"], r["update_min_d"], r["update_min_a_deg"]) == (method, min_d, min_a)
            ]
            median = {
                k: statistics.median(r[k] for r in rows) for k in ("inside_after", "rmse_after_cm", "nees")
            }
            print(
                f"{method} update_min_d {min_d:g} m, update_min_a {min_a:g} deg, {len(rows)} seeds: inside after "
                f"{median['inside_after']:.3f} (worst {min(r['inside_after'] for r in rows):.3f}), RMSE after "
                f"{median['rmse_after_cm']:.1f} cm, NEES {median['nees']:.2f}, updates "
                f"{sum(r['updates'] for r in rows)} of {sum(r['frames'] for r in rows)} frames (medians)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
