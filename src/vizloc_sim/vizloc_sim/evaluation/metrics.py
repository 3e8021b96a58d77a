"""The accuracy metrics of vizloc, one definition each (no ROS here).

A run is scored image by image against the ground truth of the same stamps. Images are
counted from 1. The tolerance is 10 cm and 10 degrees unless said (:data:`POSITION_TOLERANCE`,
:data:`HEADING_TOLERANCE`); an image is *inside* when both errors are within it.

- **first within**: the first image inside the tolerance (it may leave again): the paper's
  "iterations to locate" (its Fig. 2 shows the belief concentrating after 2-4 images);
- **inside after**: the fraction of images, from first within to the end, inside (tracking);
- **RMSE after**: the root mean square of the position error over those same images;
- **final error** (position, heading) and **final fine**: the last image within 2.5 cm and 5
  degrees (the paper's accuracy claim for the grid);
- **stays within from**: the first image from which every image to the end is inside (what
  earlier reports called "localized after N iterations");
- **NEES**: the 2-D position NEES ``e' S^-1 e`` with ``S`` the published x-y covariance, over the
  images from first within on; its median is about 1.39 (the median of chi-square with 2 degrees
  of freedom) for a filter whose covariance is honest. The heading NEES ``dtheta^2 / var(theta)``
  likewise (about 0.45 for 1 degree of freedom);
- **recovery**: after a kidnap, the images until first within again.

The kidnap convention, the one every tool uses: a run with a kidnap is scored from the first
image taken after the robot was carried away (its index, 0-based, is the bag's metadata
``kidnapped_steps``, :attr:`vizloc_sim.simulator.Step.kidnapped`); first within, inside after,
RMSE after, stays within from and NEES then count from that image, and recovery is first within.

Also here: matching estimates to ground truth by stamp, the spread of a sample set (paper Fig.
4), and trajectories in the TUM format (``timestamp x y z qx qy qz qw``, one pose per line,
seconds) that the ``evo`` tools read.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from vizloc_msgs_py.geometry import wrap_angle

__all__ = [
    "FINE_HEADING",
    "FINE_POSITION",
    "HEADING_TOLERANCE",
    "NEES_CONSISTENT",
    "POSITION_TOLERANCE",
    "RunMetrics",
    "first_within",
    "inside",
    "inside_after",
    "match_stamps",
    "nees",
    "pose_errors",
    "read_tum",
    "rmse_after",
    "run_metrics",
    "sample_spread",
    "stays_within_from",
    "tum_lines",
    "write_tum",
]

POSITION_TOLERANCE = 0.10
HEADING_TOLERANCE = math.radians(10.0)
#: The paper's accuracy claim for the grid: errors below 2.5 cm and 5 degrees.
FINE_POSITION = 0.025
FINE_HEADING = math.radians(5.0)
#: The median of chi-square with 2 degrees of freedom: the 2-D NEES median of an honest filter.
NEES_CONSISTENT = 2.0 * math.log(2.0)


def pose_errors(estimates: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position error (metres) and absolute heading error (radians), ``(T,)`` each."""
    estimates = np.asarray(estimates, dtype=np.float64).reshape(-1, 3)
    truth = np.asarray(truth, dtype=np.float64).reshape(-1, 3)
    position = np.hypot(estimates[:, 0] - truth[:, 0], estimates[:, 1] - truth[:, 1])
    heading = np.abs(wrap_angle(estimates[:, 2] - truth[:, 2]))
    return position, np.asarray(heading, dtype=np.float64).reshape(-1)


def inside(
    position_error: np.ndarray,
    heading_error: np.ndarray,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> np.ndarray:
    """``(T,) bool``: each image within both tolerances."""
    return (np.asarray(position_error) <= position_tolerance) & (
        np.asarray(heading_error) <= heading_tolerance
    )


def first_within(ok: np.ndarray) -> int | None:
    """The 1-based image first inside (``ok : (T,) bool``, from :func:`inside`); None if never."""
    hits = np.flatnonzero(ok)
    return int(hits[0]) + 1 if hits.size else None


def inside_after(ok: np.ndarray) -> float:
    """The fraction of images from first within to the end that are inside; NaN if never within."""
    first = first_within(ok)
    return float("nan") if first is None else float(np.mean(ok[first - 1 :]))


def rmse_after(ok: np.ndarray, position_error: np.ndarray) -> float:
    """The position RMSE (metres) over the images from first within to the end; NaN if never within."""
    first = first_within(ok)
    if first is None:
        return float("nan")
    return float(np.sqrt(np.mean(np.square(np.asarray(position_error)[first - 1 :]))))


def stays_within_from(ok: np.ndarray) -> int | None:
    """The 1-based image from which every image to the end is inside; None if the last one is not."""
    if ok.size == 0 or not ok[-1]:
        return None
    outside = np.flatnonzero(~ok)
    return 1 if outside.size == 0 else int(outside[-1]) + 2


def nees(estimates: np.ndarray, covs: np.ndarray, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(2-D position NEES (T,), heading NEES (T,))`` of estimates ``(T, 3)`` with covariances
    ``(T, 3, 3)`` against the truth ``(T, 3)``; ``inf`` where a covariance is singular."""
    estimates = np.asarray(estimates, dtype=np.float64).reshape(-1, 3)
    truth = np.asarray(truth, dtype=np.float64).reshape(-1, 3)
    covs = np.asarray(covs, dtype=np.float64).reshape(-1, 3, 3)
    e = estimates[:, :2] - truth[:, :2]
    a, b, d = covs[:, 0, 0], covs[:, 0, 1], covs[:, 1, 1]
    det = a * d - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        quad = (d * e[:, 0] ** 2 - 2.0 * b * e[:, 0] * e[:, 1] + a * e[:, 1] ** 2) / det
        position = np.where(det > 0.0, quad, np.inf)
        dtheta = np.asarray(wrap_angle(estimates[:, 2] - truth[:, 2]), dtype=np.float64).reshape(-1)
        heading = np.where(covs[:, 2, 2] > 0.0, dtheta**2 / covs[:, 2, 2], np.inf)
    return position, heading


@dataclass(frozen=True)
class RunMetrics:
    """The metrics of one method on one run (see the module docstring); images counted from 1
    from ``start`` (0, or the first kidnapped image), None where it never happened."""

    images: int
    start: int
    first_within: int | None
    inside_after: float
    rmse_after: float
    final_position: float
    final_heading: float
    final_fine: bool
    stays_within_from: int | None
    nees_median: float
    nees_heading_median: float
    recovery: int | None
    mean_position: float
    median_position: float
    max_position: float
    median_ms: float

    def as_dict(self) -> dict[str, float | int | bool | None]:
        """The metrics as plain values (JSON)."""
        return asdict(self)


def run_metrics(
    estimates: np.ndarray,
    covs: np.ndarray,
    truth: np.ndarray,
    compute_ms: np.ndarray | None = None,
    kidnaps: tuple[int, ...] = (),
    *,
    position_tolerance: float = POSITION_TOLERANCE,
    heading_tolerance: float = HEADING_TOLERANCE,
) -> RunMetrics:
    """Every metric of one run: estimates ``(T, 3)``, covariances ``(T, 3, 3)``, truth ``(T, 3)``
    of the same images, per-image compute times, the 0-based kidnapped images."""
    position, heading = pose_errors(estimates, truth)
    start = min(kidnaps) if kidnaps else 0
    ok = inside(position[start:], heading[start:], position_tolerance, heading_tolerance)
    first = first_within(ok)
    nees_xy, nees_theta = nees(
        np.asarray(estimates)[start:], np.asarray(covs)[start:], np.asarray(truth)[start:]
    )
    after = slice(first - 1, None) if first is not None else slice(0, 0)
    times = np.asarray(compute_ms if compute_ms is not None else [], dtype=np.float64)
    return RunMetrics(
        images=int(position.size),
        start=start,
        first_within=first,
        inside_after=inside_after(ok),
        rmse_after=rmse_after(ok, position[start:]),
        final_position=float(position[-1]),
        final_heading=float(heading[-1]),
        final_fine=bool(position[-1] < FINE_POSITION and heading[-1] < FINE_HEADING),
        stays_within_from=stays_within_from(ok),
        nees_median=float(np.median(nees_xy[after])) if first is not None else float("nan"),
        nees_heading_median=float(np.median(nees_theta[after])) if first is not None else float("nan"),
        recovery=first if kidnaps else None,
        mean_position=float(position.mean()),
        median_position=float(np.median(position)),
        max_position=float(position.max()),
        median_ms=float(np.median(times)) if times.size else float("nan"),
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
