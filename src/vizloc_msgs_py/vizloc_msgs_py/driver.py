"""The loop around a localizer core, shared by the live node and the offline tools (no ROS here).

One image at a time: guard -> odometry increment -> ``core.step`` (-> the caller converts and
publishes or writes). The cases decided here, the same live and offline:

- an image stamp earlier than the last one processed (a simulator or bag restart): the
  filter is reset (position unknown), as AMCL does on a time jump;
- an image with the same stamp as the last one processed (a duplicate delivery): skipped,
  no estimate is made for it;
- pixels holding a colour id that is not in the map's palette: treated as "no beacon" (set
  to 0) and the rest of the image is used; an unknown colour can correspond to no beacon of
  the map, and eq. 4 would otherwise charge it the full penalty against every pose;
- odometry in another frame than its first message's (two sources mixed): dropped, as the
  increment between poses of two frames means nothing;
- an odometry translation between two images longer than ``max_odom_jump`` metres
  (odometry reset, wheel slip, a teleported robot): treated as a kidnap, the filter is reset
  and the image is observed without motion;
- an image before the odometry has moved the robot ``update_min_d`` metres or turned it
  ``update_min_a`` radians since the last filter update (nav2_amcl's parameters): the core is not
  stepped; the image's estimate is the last update's moved by the odometry since it (its
  covariance the update's, not grown by the motion: at 5 cm and 5 degrees, on streamed 30 Hz
  MuJoCo walks of seeds 0-19, the median NEES over every image stays below 1, 0.86 for the best
  grid and 0.27 for the best MCL), so ``map -> odom`` stays the update's. Consecutive camera frames 33 ms apart see nearly
  the same thing; observing each as independent evidence over-counts it. The first image, an
  image after a reset, an initial pose or a rebuilt or reconfigured core, and an image without
  odometry always update. The test is "moved at least update_min_d or turned at least
  update_min_a", so either at 0 (the defaults: both) updates on every image.

Each defect is reported through a :class:`Defects` summary: the first of a kind at once, then
only counted (a line per kind with the count and the first stamp, not a line per message).
:func:`localize` runs a core over recorded arrays (what ``localize_bag`` and the experiment
runner use).
"""

from __future__ import annotations

import bisect
import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import threadpoolctl

from vizloc_msgs_py.geometry import PoseEstimate, compose, relative_motion, wrap_angle
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.params import check_ranges, param

__all__ = [
    "Defects",
    "Driver",
    "DriverParams",
    "LocalizationRun",
    "OdometryBuffer",
    "StepRecord",
    "guard_image",
    "interpolate_pose",
    "is_odom_jump",
    "limit_blas_threads",
    "localize",
    "moved_enough",
]


@dataclass(frozen=True)
class DriverParams:
    """Parameters of the loop around the core (the node and ``localize_bag``; the core has its own)."""

    max_particles: int = param(500, "Most poses published on <method>/particles.", 0, 1_000_000)
    odom_wait: float = param(
        0.5,
        "Seconds an image waits for odometry past its stamp (interpolated at the stamp), and the longest "
        "the last motion is extrapolated; beyond that the newest pose is used.",
        0.0,
        10.0,
    )
    max_odom_jump: float = param(
        2.0,
        "Odometry translation between two images beyond which the filter resets (a kidnap), m; 0 = never.",
        0.0,
        1000.0,
    )
    update_min_d: float = param(
        0.0,
        "Translational movement required before performing a filter update, m (nav2_amcl's): until the "
        "odometry since the last update moves this far or turns update_min_a, an image is not observed and "
        "its pose is that update's moved by the odometry; 0 (or update_min_a 0): every image updates.",
        0.0,
        1000.0,
    )
    update_min_a: float = param(
        0.0,
        "Rotational movement required before performing a filter update, rad (nav2_amcl's): see "
        "update_min_d; 0 (or update_min_d 0): every image updates.",
        0.0,
        7.0,
    )
    blas_threads: int = param(
        1,
        "Threads numpy's BLAS may use in this process (1: localizers sharing a machine do not contend "
        "for its cores; 0: BLAS's own default, one per core).",
        0,
        1024,
    )

    def __post_init__(self) -> None:
        check_ranges(self)


#: The limit :func:`limit_blas_threads` holds (empty: BLAS's own default).
_BLAS_LIMIT: list[threadpoolctl.threadpool_limits] = []


def limit_blas_threads(count: int) -> None:
    """Let numpy's BLAS use at most ``count`` threads in this process (0: its own default again).

    OpenBLAS starts one thread per core and lets them spin between products: two localizers on
    a 2-core machine then take each other's cores (live, with both best presets at 10 Hz here:
    image-to-pose p50 28.5 ms for the grid and 12.1 ms for MCL with BLAS's default, 21.2 and
    6.4 ms with one thread each). The limit is the process's, as BLAS's thread pool is.
    """
    while _BLAS_LIMIT:
        _BLAS_LIMIT.pop().restore_original_limits()
    if count > 0:
        _BLAS_LIMIT.append(threadpoolctl.threadpool_limits(limits=count, user_api="blas"))


def guard_image(image: np.ndarray, colour_ids: np.ndarray) -> tuple[np.ndarray, list[int]]:
    """``(image with unknown colour ids set to 0, sorted unknown ids)`` for an ``(W,) uint8`` image.

    ``colour_ids`` is the map's palette (``FieldMap.colour_ids``); 0 is "no beacon".
    """
    image = np.asarray(image, dtype=np.uint8)
    known = np.zeros(256, dtype=bool)
    known[0] = True
    known[np.asarray(colour_ids, dtype=np.int64)] = True
    unknown = ~known[image]
    if not unknown.any():
        return image, []
    ids = sorted(int(v) for v in np.unique(image[unknown]))
    cleaned = image.copy()
    cleaned[unknown] = 0
    return cleaned, ids


def is_odom_jump(increment: np.ndarray, max_jump: float) -> bool:
    """Whether a robot-frame increment ``(3,)`` moves farther than ``max_jump`` metres (0 = never)."""
    return max_jump > 0.0 and float(np.hypot(increment[0], increment[1])) > max_jump


def moved_enough(increment: np.ndarray, min_d: float, min_a: float) -> bool:
    """Whether a robot-frame increment ``(3,)`` moves at least ``min_d`` metres or turns at least
    ``min_a`` radians: a filter update is due (both 0: always)."""
    return bool(float(np.hypot(increment[0], increment[1])) >= min_d or abs(float(increment[2])) >= min_a)


@dataclass
class _Kind:
    text: str
    first_stamp: int
    count: int = 0
    reported: int = 0
    last_report: float = 0.0


class Defects:
    """One warning per kind of defect with a count and the first stamp, not a line per message.

    ``note(kind, stamp, text)`` tells ``emit`` the first defect of a kind at once; later ones of
    that kind are counted, and with ``throttle_s`` (live) a line ``N more ...`` is emitted at
    most that often while they keep coming (as rclpy's ``throttle_duration_sec``). ``summary()``
    gives one line per kind (offline: printed at the end).
    """

    def __init__(self, emit: Callable[[str], None] | None = None, throttle_s: float | None = None) -> None:
        self.emit = emit
        self.throttle_s = throttle_s
        self.kinds: dict[str, _Kind] = {}

    def note(self, kind: str, stamp: int, text: str) -> None:
        """Record one defect of ``kind`` at ``stamp`` (ns); ``text`` describes this one."""
        now = time.monotonic()
        entry = self.kinds.get(kind)
        if entry is None:
            entry = self.kinds[kind] = _Kind(text, int(stamp), last_report=now)
            entry.count = entry.reported = 1
            if self.emit is not None:
                self.emit(f"{text} (further ones of this kind are counted, not logged)")
            return
        entry.count += 1
        if (
            self.emit is not None
            and self.throttle_s is not None
            and now - entry.last_report >= self.throttle_s
        ):
            self.emit(
                f"{entry.count - entry.reported} more: {text} ({entry.count} in all since {entry.first_stamp} ns)"
            )
            entry.reported, entry.last_report = entry.count, now

    def count(self, kind: str) -> int:
        """How many defects of ``kind`` were noted."""
        entry = self.kinds.get(kind)
        return 0 if entry is None else entry.count

    def summary(self) -> list[str]:
        """One line per kind: count, first stamp and the first defect's text."""
        return [
            f"{entry.count} x {kind}, first at stamp {entry.first_stamp} ns: {entry.text}"
            for kind, entry in self.kinds.items()
        ]


class OdometryBuffer:
    """Odometry poses by stamp, in one frame; the pose at any stamp, interpolated as tf2 does.

    :meth:`at` gives the pose at a stamp between two odometry messages by interpolating them
    (position linearly, heading on the circle: the shorter way round), the stored pose itself at a
    stamp it holds, and beyond the newest one the motion of the last two extrapolated for at most
    ``max_extrapolation`` seconds (the node's ``odom_wait``); later than that, the newest pose as it is,
    noted in ``defects`` as ``odom_stale``. A stamp before the first pose has none (None). A real
    robot's odometry (50-100 Hz) and camera (30 Hz) are not synchronised: the latest pose at or before
    an image would be up to one odometry period stale (20 ms at 50 Hz: over a degree at 1 rad/s).

    A pose in another frame than the first one is refused (``add`` returns False); a stamp
    earlier than the newest clears the buffer first (a restart). ``capacity`` bounds it (live).
    """

    def __init__(
        self, capacity: int | None = None, max_extrapolation: float = 0.5, defects: Defects | None = None
    ) -> None:
        self.capacity = capacity
        self.max_extrapolation = max_extrapolation
        self.defects = defects
        self.frame: str | None = None
        self.stamps: list[int] = []
        self.poses: list[np.ndarray] = []

    def add(self, stamp: int, pose: np.ndarray, frame: str = "") -> bool:
        if self.frame is None:
            self.frame = frame
        elif frame != self.frame:
            return False
        if self.stamps and stamp < self.stamps[-1]:
            self.stamps.clear()
            self.poses.clear()
        self.stamps.append(int(stamp))
        self.poses.append(np.asarray(pose, dtype=np.float64))
        if self.capacity is not None and len(self.stamps) > self.capacity:
            del self.stamps[: -self.capacity], self.poses[: -self.capacity]
        return True

    def newest(self) -> int | None:
        """The newest stamp, None when empty."""
        return self.stamps[-1] if self.stamps else None

    def at(self, stamp: int) -> np.ndarray | None:
        """The pose ``(3,)`` at ``stamp`` (interpolated, or extrapolated, see the class); None before the first."""
        index = bisect.bisect_right(self.stamps, stamp) - 1
        if index < 0:
            return None
        if self.stamps[index] == stamp:
            return self.poses[index]
        if index + 1 < len(self.stamps):
            return interpolate_pose(
                self.poses[index], self.poses[index + 1], self.stamps[index], self.stamps[index + 1], stamp
            )
        late_s = 1e-9 * (stamp - self.stamps[index])
        if index == 0 or late_s > self.max_extrapolation:
            if index > 0 and self.defects is not None:
                self.defects.note(
                    "odom_stale",
                    stamp,
                    f"no odometry within {late_s * 1000.0:.0f} ms of the image (more than odom_wait "
                    f"{self.max_extrapolation:g} s): the newest pose is used as it is",
                )
            return self.poses[index]
        return interpolate_pose(
            self.poses[index - 1], self.poses[index], self.stamps[index - 1], self.stamps[index], stamp
        )


def interpolate_pose(p0: np.ndarray, p1: np.ndarray, t0: int, t1: int, t: int) -> np.ndarray:
    """The pose at ``t`` on the straight motion from ``p0`` at ``t0`` to ``p1`` at ``t1`` (ns; beyond
    ``t1``, extrapolated): position linearly, heading along the shorter arc, wrapped into (-pi, pi].

    p0, p1 : (3,) float; returns (3,) float64
    """
    f = (t - t0) / (t1 - t0)
    dtheta = float(wrap_angle(p1[2] - p0[2]))
    return np.array(
        [p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]), wrap_angle(p0[2] + f * dtheta)]
    )


class Driver:
    """Guards, odometry increments and timing around one core (see the module docstring).

    After :meth:`step`, :attr:`updated` tells whether the image stepped the core, :meth:`estimate`
    gives the image's estimate and :meth:`reference` what ``map -> odom`` is made from.
    """

    def __init__(
        self,
        core: Localizer,
        colour_ids: np.ndarray | None = None,
        max_odom_jump: float = 0.0,
        defects: Defects | None = None,
        update_min_d: float = 0.0,
        update_min_a: float = 0.0,
    ) -> None:
        self.core = core
        self.colour_ids = colour_ids
        self.max_odom_jump = max_odom_jump
        self.update_min_d = update_min_d
        self.update_min_a = update_min_a
        self.defects = Defects() if defects is None else defects
        self.last_stamp: int | None = None
        #: The odometry pose of the last filter update (the increments start there).
        self.last_odom: np.ndarray | None = None
        #: Core steps (filter updates) and processed images (updates and dead-reckoned ones).
        self.steps = 0
        self.images = 0
        #: Whether the last processed image stepped the core (False: dead-reckoned).
        self.updated = True
        self._due = True
        self._update_estimate: PoseEstimate | None = None
        self._dead_reckoned: PoseEstimate | None = None

    def reset(self) -> None:
        """Position unknown (global localization); the odometry reference is kept."""
        self.core.reset()
        self.update_due()

    def initialize(self, pose: np.ndarray, cov: np.ndarray) -> None:
        """The core concentrated around ``pose (3,)`` with ``cov (3, 3)``; the next image updates."""
        self.core.initialize(pose, cov)
        self.update_due()

    def update_due(self) -> None:
        """The next image steps the core whatever the motion (the core changed outside :meth:`step`)."""
        self._due = True
        self._update_estimate = None

    def estimate(self) -> PoseEstimate:
        """The estimate of the last processed image: the core's after an update, else the update's
        moved by the odometry since it (with the update's covariance)."""
        if not self.updated and self._dead_reckoned is not None:
            return self._dead_reckoned
        return self._core_estimate()

    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """For a dead-reckoned image, ``(pose, odom)`` of the last update, ``(3,)`` each: the
        ``map -> odom`` it keeps; None after an update."""
        if self.updated or self.last_odom is None:
            return None
        return self._core_estimate().pose, self.last_odom

    def _core_estimate(self) -> PoseEstimate:
        if self._update_estimate is None:  # once per update, when first asked for
            self._update_estimate = self.core.estimate()
        return self._update_estimate

    def step(self, stamp: int, image: np.ndarray, odom: np.ndarray | None) -> float | None:
        """Process the image of ``stamp`` with the odometry pose of that stamp (None: none yet).

        Returns the compute time of ``core.step`` (or of the dead reckoning, see the module
        docstring) in milliseconds, or None when the image was skipped (a duplicate).
        """
        if self.last_stamp is not None and stamp == self.last_stamp:
            self.defects.note(
                "duplicate", stamp, f"/camera/image stamp {stamp} ns repeats the last one: skipped"
            )
            return None
        if self.last_stamp is not None and stamp < self.last_stamp:
            self.defects.note("time_jump", stamp, "image stamp went backwards: time jump, filter reset")
            self.core.reset()
            self.last_odom = None
            self._due = True
        if self.colour_ids is not None:
            image, unknown = guard_image(image, self.colour_ids)
            if unknown:
                self.defects.note(
                    "colour",
                    stamp,
                    f"/camera/image holds colour ids {unknown} not in the map: treated as no beacon",
                )
        if odom is None or self.last_odom is None:
            increment = np.zeros(3)
        else:
            increment = relative_motion(self.last_odom, odom)
        if is_odom_jump(increment, self.max_odom_jump):
            self.defects.note(
                "odom_jump",
                stamp,
                f"odometry jumped {np.hypot(increment[0], increment[1]):.2f} m between two images "
                f"(max_odom_jump {self.max_odom_jump:g} m): treated as a kidnap, filter reset",
            )
            self.core.reset()
            increment = np.zeros(3)
            self._due = True
        self.last_stamp = stamp
        self.images += 1
        started = time.perf_counter()
        if not (
            self._due
            or odom is None
            or self.last_odom is None
            or moved_enough(increment, self.update_min_d, self.update_min_a)
        ):
            last = self._core_estimate()
            self._dead_reckoned = PoseEstimate(compose(last.pose, increment), last.cov)
            self.updated = False
            return 1000.0 * (time.perf_counter() - started)
        if odom is not None:
            self.last_odom = odom
        self.core.step(increment, image)
        self.steps += 1
        self.updated, self._due = True, False
        self._update_estimate = self._dead_reckoned = None
        return 1000.0 * (time.perf_counter() - started)


@dataclass(frozen=True)
class StepRecord:
    """One processed image: its index in the input, stamp (ns), the estimate after it, the
    compute time of ``core.step`` (ms), the core's metrics and the odometry pose ``(3,)`` the image
    was stepped with (None: none yet; what its ``map -> odom`` is computed from); ``reference``:
    for an image that did not update the filter (:class:`DriverParams` ``update_min_d``), the last
    update's ``(pose, odom)``, the ``map -> odom`` it keeps (None: this image updated)."""

    index: int
    stamp: int
    estimate: PoseEstimate
    compute_ms: float
    metrics: dict[str, float]
    odom: np.ndarray | None = None
    reference: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def updated(self) -> bool:
        """Whether the image stepped the core (else its estimate is dead-reckoned)."""
        return self.reference is None


@dataclass
class LocalizationRun:
    """What one offline run produced, per processed image.

    stamps : (T,) int64 ns; poses : (T, 3); covs : (T, 3, 3); compute_ms : (T,);
    metrics : one dict per image (the core's :meth:`~vizloc_msgs_py.localizer.Localizer.metrics`,
    as of its last update); updated : (T,) bool, whether the image stepped the core
    """

    stamps: np.ndarray
    poses: np.ndarray
    covs: np.ndarray
    compute_ms: np.ndarray
    metrics: list[dict[str, float]] = dataclasses.field(default_factory=list)
    updated: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0, dtype=bool))


def localize(
    core: Localizer,
    odom_stamps: np.ndarray | list[int],
    odom_poses: np.ndarray,
    images: list[tuple[int, np.ndarray]],
    on_step: Callable[[StepRecord], None] | None = None,
    *,
    colour_ids: np.ndarray | None = None,
    max_odom_jump: float = 0.0,
    odom_wait: float = DriverParams.odom_wait,
    defects: Defects | None = None,
    update_min_d: float = DriverParams.update_min_d,
    update_min_a: float = DriverParams.update_min_a,
) -> LocalizationRun:
    """Run ``core`` over recorded images (in stamp order) with their odometry, through a :class:`Driver`.

    ``on_step(record)`` is called after each processed image (a :class:`StepRecord`), before the
    next one; the writer of ``localize_bag`` uses it. Each image's odometry pose is interpolated at its
    stamp (:class:`OdometryBuffer`, extrapolated at most ``odom_wait`` seconds past the last pose);
    ``update_min_d`` and ``update_min_a`` as :class:`DriverParams`'.
    """
    defects = Defects() if defects is None else defects
    odometry = OdometryBuffer(max_extrapolation=odom_wait, defects=defects)
    for stamp, pose in zip(odom_stamps, np.asarray(odom_poses).reshape(-1, 3), strict=True):
        odometry.add(int(stamp), pose)
    driver = Driver(core, colour_ids, max_odom_jump, defects, update_min_d, update_min_a)
    stamps, poses, covs, times, metrics, updated = [], [], [], [], [], []
    last_metrics: dict[str, float] = {}
    for index, (stamp, image) in enumerate(images):
        odom = odometry.at(stamp)
        elapsed = driver.step(stamp, image, odom)
        if elapsed is None:
            continue
        estimate = driver.estimate()
        if driver.updated:
            last_metrics = core.metrics()
        record = StepRecord(index, stamp, estimate, elapsed, last_metrics, odom, driver.reference())
        stamps.append(stamp)
        poses.append(record.estimate.pose)
        covs.append(record.estimate.cov)
        times.append(elapsed)
        metrics.append(record.metrics)
        updated.append(driver.updated)
        if on_step is not None:
            on_step(record)
    return LocalizationRun(
        np.array(stamps, dtype=np.int64),
        np.array(poses, dtype=np.float64).reshape(-1, 3),
        np.array(covs, dtype=np.float64).reshape(-1, 3, 3),
        np.array(times, dtype=np.float64),
        metrics,
        np.array(updated, dtype=bool),
    )
