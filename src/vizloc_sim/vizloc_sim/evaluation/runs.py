"""What was recorded, read back: the ground truth of a bag and each method's estimates (rosbags only).

- The input bag holds ``/ground_truth`` (``nav_msgs/Odometry``); its metadata says where a kidnap
  happened (:mod:`vizloc_msgs_py.ros.bag_contract`).
- Each estimate bag holds, per method, ``/<method>/pose`` (``geometry_msgs/PoseWithCovarianceStamped``)
  and optionally ``/<method>/particles``, ``/<method>/metrics`` and ``/<method>/belief``, as
  ``localize_bag`` writes and the nodes publish; the method name is the topic's namespace
  (``bayes``, or ``paper/bayes`` for a node started in the namespace ``/paper``).

Estimates are matched to the ground truth by header stamp, exactly, and scored with
:func:`vizloc_sim.evaluation.metrics.run_metrics`. Nothing is re-computed: a figure that needs
data reads it from the bag (the Bayes belief slices of Fig. 2 from ``/bayes/belief``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vizloc_msgs_py import topics
from vizloc_msgs_py.errors import MessageError, VizlocError
from vizloc_msgs_py.ros import messages
from vizloc_msgs_py.ros.bag_contract import contract_of
from vizloc_msgs_py.ros.bagio import bag_metadata, bag_topics, read_messages, read_raw
from vizloc_sim.evaluation.metrics import (
    HEADING_TOLERANCE,
    POSITION_TOLERANCE,
    RunMetrics,
    match_stamps,
    pose_errors,
    run_metrics,
    sample_spread,
)

__all__ = ["EvaluationError", "MethodRun", "Truth", "evaluate", "load_estimates", "load_truth", "match"]

POSE_TYPE = "geometry_msgs/msg/PoseWithCovarianceStamped"
_POSE_TOPIC = re.compile(r"^/((?:[A-Za-z0-9_]+/)*[A-Za-z0-9_]+)/pose$")


class EvaluationError(VizlocError):
    """Inputs that cannot be evaluated (no ground truth, nothing matched)."""


@dataclass
class Truth:
    """Ground truth of the input bag, in stamp order; kidnaps as 0-based image indices."""

    stamps: np.ndarray  # (T,) int64 ns
    poses: np.ndarray  # (T, 3)
    map_name: str
    path: Path
    kidnaps: tuple[int, ...] = ()


@dataclass
class MethodRun:
    """One method's estimates, in stamp order, matched against the truth."""

    name: str
    path: Path
    stamps: np.ndarray  # (N,) int64, header stamps of /<method>/pose
    poses: np.ndarray  # (N, 3)
    covs: np.ndarray  # (N, 3, 3)
    particles: dict[int, np.ndarray] = field(default_factory=dict)  # stamp -> (K, 3)
    beliefs: dict[int, tuple[np.ndarray, float]] = field(default_factory=dict)  # stamp -> (slice, resolution)
    metrics: dict[str, np.ndarray] = field(default_factory=dict)  # key -> (N,), NaN if absent
    latency_ms: np.ndarray = field(default_factory=lambda: np.zeros(0))
    params: str = ""
    # filled by match()
    truth_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    position_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    heading_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    summary: RunMetrics | None = None

    @property
    def matched(self) -> np.ndarray:
        """Boolean mask ``(N,)`` of estimates whose stamp has a ground truth."""
        return self.truth_index >= 0

    @property
    def ms_per_step(self) -> tuple[float, str]:
        """Median ms per step and where it comes from (``compute`` or ``latency``)."""
        compute = self.metrics.get("compute_ms")
        if compute is not None and np.isfinite(compute).any():
            return float(np.nanmedian(compute)), "compute"
        if self.latency_ms.size:
            return float(np.median(self.latency_ms)), "latency"
        return float("nan"), "none"


def _topic_list(available: dict[str, str]) -> str:
    return ", ".join(sorted(available)) or "none"


def load_truth(path: str | Path) -> Truth:
    """The ``/ground_truth`` of a bag (header stamps); EvaluationError if it has none."""
    path = Path(path)
    available = bag_topics(path)
    if topics.GROUND_TRUTH not in available:
        raise EvaluationError(f"{path}: no {topics.GROUND_TRUTH} topic (topics: {_topic_list(available)})")
    stamps, poses = [], []
    for message in read_messages(path, [topics.GROUND_TRUTH]):
        stamps.append(messages.stamp_to_ns(message.msg.header.stamp))
        poses.append(messages.odometry_to_pose(message.msg))
    if not stamps:
        raise EvaluationError(f"{path}: {topics.GROUND_TRUTH} has no messages")
    order = np.argsort(np.array(stamps, dtype=np.int64), kind="stable")
    contract = contract_of(path)
    return Truth(
        np.array(stamps, dtype=np.int64)[order],
        np.array(poses, dtype=np.float64).reshape(-1, 3)[order],
        contract.map_ref,
        path,
        contract.kidnaps,
    )


def load_estimates(path: str | Path) -> list[MethodRun]:
    """Every method's estimates in one bag (topics ``/<method>/pose``)."""
    path = Path(path)
    available = bag_topics(path)
    methods = sorted(
        m.group(1) for t, kind in available.items() if kind == POSE_TYPE and (m := _POSE_TOPIC.match(t))
    )
    if not methods:
        raise EvaluationError(f"{path}: no /<method>/pose topic (topics: {_topic_list(available)})")
    meta = bag_metadata(path)
    wanted = [topics.CAMERA_IMAGE] if topics.CAMERA_IMAGE in available else []
    for method in methods:
        wanted += [f"/{method}/{kind}" for kind in ("pose", "particles", "metrics", "belief")]
    poses: dict[str, list] = {m: [] for m in methods}
    particles: dict[str, dict[int, np.ndarray]] = {m: {} for m in methods}
    beliefs: dict[str, dict[int, tuple[np.ndarray, float]]] = {m: {} for m in methods}
    metrics: dict[str, list[tuple[int, dict[str, float]]]] = {m: [] for m in methods}
    image_log: dict[int, int] = {}
    for raw in read_raw(path, [t for t in wanted if t in available]):
        if raw.topic == topics.CAMERA_IMAGE:
            msg = messages.deserialize(raw.data, raw.msgtype)
            image_log.setdefault(messages.stamp_to_ns(msg.header.stamp), raw.stamp_ns)
            continue
        method, _, kind = raw.topic.strip("/").rpartition("/")
        try:
            if kind == "particles":  # decoded straight into an array: no pose objects
                stamp, array = messages.decode_pose_array(raw.data)
                particles[method][stamp] = array
                continue
            msg = messages.deserialize(raw.data, raw.msgtype)
            if kind == "pose":
                pose, cov = messages.msg_to_pose(msg)
                poses[method].append((messages.stamp_to_ns(msg.header.stamp), pose, cov, raw.stamp_ns))
            elif kind == "belief":
                beliefs[method][messages.stamp_to_ns(msg.header.stamp)] = messages.grid_to_belief(msg)
            else:
                metrics[method].append((raw.stamp_ns, messages.status_to_metrics(msg)))
        except MessageError as error:
            raise EvaluationError(f"{path}: {raw.topic} at {raw.stamp_ns}: {error}") from None
    runs = []
    for method in methods:
        if not poses[method]:
            raise EvaluationError(f"{path}: /{method}/pose has no messages")
        rows = sorted(poses[method], key=lambda row: row[0])
        stamps = np.array([r[0] for r in rows], dtype=np.int64)
        run = MethodRun(
            method,
            path,
            stamps,
            np.array([r[1] for r in rows]).reshape(-1, 3),
            np.array([r[2] for r in rows]).reshape(-1, 3, 3),
            particles[method],
            beliefs[method],
            _align_metrics(stamps, metrics[method]),
            params=meta.get("params", "") if meta.get("method") == method.rpartition("/")[2] else "",
        )
        latency = [(log - image_log[stamp]) / 1e6 for stamp, _, _, log in rows if stamp in image_log]
        run.latency_ms = np.array([v for v in latency if v >= 0.0])
        runs.append(run)
    return runs


def _align_metrics(stamps: np.ndarray, rows: list[tuple[int, dict[str, float]]]) -> dict[str, np.ndarray]:
    """Metrics per estimate: by log time equal to the estimate's stamp (localize_bag), else in order."""
    if not rows:
        return {}
    keys = sorted({k for _, values in rows for k in values})
    out = {k: np.full(stamps.shape, np.nan) for k in keys}
    index = match_stamps(np.array([log for log, _ in rows], dtype=np.int64), stamps)
    if (index < 0).all():
        index = np.arange(len(rows)) if len(rows) == stamps.size else index
    for i, (_, values) in zip(index, rows, strict=True):
        if 0 <= i < stamps.size:
            for k, v in values.items():
                out[k][i] = v
    return out


def match(
    run: MethodRun,
    truth: Truth,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> None:
    """Match a run's stamps to the truth and compute its errors and metrics; EvaluationError if none match.

    A kidnap of the input bag (its image index) is mapped onto the matched estimates by stamp.
    """
    run.truth_index = match_stamps(run.stamps, truth.stamps)
    if not run.matched.any():
        raise EvaluationError(
            f"{run.path}: none of the {run.stamps.size} /{run.name}/pose stamps matches a "
            f"{topics.GROUND_TRUTH} stamp of {truth.path} (stamps {run.stamps[0]}..{run.stamps[-1]} ns vs "
            f"{truth.stamps[0]}..{truth.stamps[-1]} ns)"
        )
    ok = run.matched
    estimates, reference = run.poses[ok], truth.poses[run.truth_index[ok]]
    run.position_error, run.heading_error = pose_errors(estimates, reference)
    compute = run.metrics.get("compute_ms", np.zeros(0))
    ms = compute[ok][np.isfinite(compute[ok])] if compute.size else run.latency_ms
    kidnaps = tuple(
        int(np.searchsorted(run.truth_index[ok], k)) for k in truth.kidnaps if k < truth.stamps.size
    )
    run.summary = run_metrics(
        estimates,
        run.covs[ok],
        reference,
        ms,
        kidnaps,
        position_tolerance=position_tolerance,
        heading_tolerance=heading_tolerance,
    )


def spread_series(run: MethodRun) -> dict[str, np.ndarray]:
    """Fig. 4/5 series of matched steps: std_x, std_y, std_cos (metrics, else from particles), likely."""
    ok = run.matched
    series: dict[str, np.ndarray] = {}
    for key in ("std_x", "std_y", "std_cos", "likely", "n_samples"):
        if key in run.metrics and np.isfinite(run.metrics[key][ok]).any():
            series[key] = run.metrics[key][ok]
    if "std_x" not in series and run.particles:
        spread = np.array(
            [sample_spread(run.particles.get(int(s), np.zeros((0, 3)))) for s in run.stamps[ok]]
        ).reshape(-1, 3)
        series.update(std_x=spread[:, 0], std_y=spread[:, 1], std_cos=spread[:, 2], from_particles=np.ones(1))
    return series


def evaluate(
    input_bag: str | Path,
    estimate_bags: list[str | Path],
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> tuple[Truth, list[MethodRun]]:
    """Load and match everything; the runs are in the order of the bags, methods sorted in a bag."""
    truth = load_truth(input_bag)
    runs: list[MethodRun] = []
    for path in estimate_bags or [input_bag]:
        for run in load_estimates(path):
            if any(r.name == run.name for r in runs):
                run.name = f"{run.name}@{Path(path).name}"
            match(run, truth, position_tolerance, heading_tolerance)
            runs.append(run)
    return truth, runs
