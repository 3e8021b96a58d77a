"""Localization error against ground truth (no ROS here).

The paper's measure of success: the estimate is *localized* once it stays within a
position tolerance (default 10 cm) and a heading tolerance (default 10 degrees) of
the truth until the end of the run. ``iterations`` counts images: a filter localized
from its first image on has ``iterations = 1``.

Also here: matching estimates to ground truth by stamp, the spread of a sample set
(paper Fig. 4), and trajectories in the TUM format (``timestamp x y z qx qy qz qw``,
one pose per line, seconds) that the ``evo`` tools read.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vizloc_msgs_py.camera import wrap_angle

__all__ = [
    "Summary",
    "first_within",
    "iterations_to_localize",
    "localize_steps",
    "match_stamps",
    "pose_errors",
    "read_tum",
    "sample_spread",
    "summarize",
    "tum_lines",
    "write_tum",
]

POSITION_TOLERANCE = 0.10
HEADING_TOLERANCE = math.radians(10.0)


def pose_errors(estimates: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (metres) and absolute heading error (radians), ``(T,)`` each."""
    estimates = np.asarray(estimates, dtype=np.float64).reshape(-1, 3)
    truth = np.asarray(truth, dtype=np.float64).reshape(-1, 3)
    position = np.hypot(estimates[:, 0] - truth[:, 0], estimates[:, 1] - truth[:, 1])
    heading = np.abs(wrap_angle(estimates[:, 2] - truth[:, 2]))
    return position, np.asarray(heading, dtype=np.float64).reshape(-1)


def iterations_to_localize(
    position_error: np.ndarray,
    heading_error: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> int | None:
    """The number of images after which the error stays within both tolerances; None if never."""
    inside = (np.asarray(position_error) <= position_tolerance) & (
        np.asarray(heading_error) <= heading_tolerance
    )
    if inside.size == 0 or not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return 1 if outside.size == 0 else int(outside[-1]) + 2


def first_within(
    position_error: np.ndarray,
    heading_error: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> int | None:
    """The 1-based image at which the error is first within both tolerances (it may leave them
    again); None if never."""
    inside = np.flatnonzero(
        (np.asarray(position_error) <= position_tolerance) & (np.asarray(heading_error) <= heading_tolerance)
    )
    return int(inside[0]) + 1 if inside.size else None


def localize_steps(core, steps):
    """Run a localizer ``core`` over simulated ``steps`` (:func:`vizloc_sim.simulator.simulate`)
    with the offline driver, as ``localize_bag`` would over their bag; returns its
    :class:`~vizloc_msgs_py.offline.LocalizationRun`."""
    from vizloc_msgs_py.offline import localize  # bag I/O behind it: imported only here

    return localize(
        core,
        [s.stamp_ns for s in steps],
        np.array([s.odom for s in steps]),
        [(s.stamp_ns, s.image) for s in steps],
    )


@dataclass(frozen=True)
class Summary:
    """One method on one run."""

    iterations: int | None
    final_position: float
    final_heading: float
    mean_position: float
    median_position: float
    max_position: float
    median_ms: float


def summarize(
    estimates: np.ndarray,
    truth: np.ndarray,
    compute_ms: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> Summary:
    """Errors and iterations to localize of one run."""
    position, heading = pose_errors(estimates, truth)
    return Summary(
        iterations=iterations_to_localize(position, heading, position_tolerance, heading_tolerance),
        final_position=float(position[-1]),
        final_heading=float(heading[-1]),
        mean_position=float(position.mean()),
        median_position=float(np.median(position)),
        max_position=float(position.max()),
        median_ms=float(np.median(compute_ms)) if len(compute_ms) else float("nan"),
    )


def match_stamps(stamps: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Index into ``reference (R,)`` of each of ``stamps (T,)`` (int nanoseconds), -1 where absent.

    Matching is exact: an estimate is stamped as the image it was computed from, and the
    simulator stamps image and ground truth alike.
    """
    stamps = np.asarray(stamps, dtype=np.int64).reshape(-1)
    reference = np.asarray(reference, dtype=np.int64).reshape(-1)
    order = np.argsort(reference, kind="stable")
    ordered = reference[order]
    at = np.searchsorted(ordered, stamps)
    inside = at < ordered.size
    found = np.zeros(stamps.shape, dtype=bool)
    found[inside] = ordered[at[inside]] == stamps[inside]
    index = np.full(stamps.shape, -1, dtype=np.int64)
    index[found] = order[at[found]]
    return index


def sample_spread(samples: np.ndarray) -> tuple[float, float, float]:
    """Standard deviation of x, y and cos(theta) of an (unweighted) sample set ``(K, 3)`` (Fig. 4)."""
    samples = np.asarray(samples, dtype=np.float64).reshape(-1, 3)
    if samples.shape[0] == 0:
        return float("nan"), float("nan"), float("nan")
    return (
        float(samples[:, 0].std()),
        float(samples[:, 1].std()),
        float(np.cos(samples[:, 2]).std()),
    )


def _seconds(stamp_ns: int) -> str:
    """A nanosecond stamp as exact decimal seconds (no float rounding)."""
    stamp_ns = int(stamp_ns)
    sign = "-" if stamp_ns < 0 else ""
    whole, frac = divmod(abs(stamp_ns), 1_000_000_000)
    return f"{sign}{whole}.{frac:09d}"


def _nanoseconds(text: str) -> int:
    """Inverse of :func:`_seconds`; also takes any decimal or exponent form of seconds."""
    text = text.strip()
    sign = -1 if text.startswith("-") else 1
    body = text.lstrip("+-")
    whole, dot, frac = body.partition(".")
    if whole.isdigit() and (not dot or frac.isdigit() or frac == ""):
        return sign * (int(whole) * 1_000_000_000 + int((frac + "0" * 9)[:9] or 0))
    return round(float(text) * 1e9)


def tum_lines(stamps_ns: np.ndarray, poses: np.ndarray) -> list[str]:
    """TUM lines ``timestamp x y z qx qy qz qw`` of planar poses ``(T, 3)``: z = 0, yaw about z."""
    poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    half = poses[:, 2] / 2.0
    qz, qw = np.sin(half), np.cos(half)
    return [
        f"{_seconds(t)} {x:.9f} {y:.9f} 0 0 0 {z:.12f} {w:.12f}"
        for t, (x, y), z, w in zip(stamps_ns, poses[:, :2], qz, qw, strict=True)
    ]


def write_tum(path: str | Path, stamps_ns: np.ndarray, poses: np.ndarray) -> None:
    """Write a trajectory as a TUM file (one pose per line, stamps in seconds)."""
    Path(path).write_text("\n".join(tum_lines(stamps_ns, poses)) + "\n", encoding="utf-8")


def read_tum(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(stamps_ns (T,) int64, poses (T, 3))`` of a TUM file; '#' lines are comments.

    The heading is the yaw of the quaternion (planar poses). Raises ValueError naming the
    file and line of a malformed line.
    """
    stamps: list[int] = []
    poses: list[tuple[float, float, float]] = []
    for number, line in enumerate(Path(path).read_text(encoding="utf-8").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.replace(",", " ").split()
        if len(fields) != 8:
            raise ValueError(f"{path}:{number}: expected 8 fields (timestamp x y z qx qy qz qw)")
        try:
            stamp = _nanoseconds(fields[0])
            x, y, _, qx, qy, qz, qw = (float(v) for v in fields[1:])
        except ValueError:
            raise ValueError(f"{path}:{number}: not a number") from None
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        stamps.append(stamp)
        poses.append((x, y, yaw))
    return np.array(stamps, dtype=np.int64), np.array(poses, dtype=np.float64).reshape(-1, 3)
