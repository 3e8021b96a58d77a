"""A localizer core as a live node runs it, without ROS: the parameters' setup, images waiting for
the odometry of their stamp, and parameter changes applied between two images.

The node (:mod:`vizloc_msgs_py.ros.localizer_node`) only converts messages and publishes; what it
decides is decided here, so a test can drive it with arrays and a clock:

- **Setup**: the map, camera, the loop's parameters (:class:`~vizloc_msgs_py.driver.DriverParams`)
  and the core's dataclass, changed as a whole (:meth:`Setup.changed` validates the set, naming the
  parameter that makes it inconsistent).
- **Pairing**: an image waits until odometry at or after its stamp has arrived, or for ``odom_wait``
  seconds at most (then it is stepped with the odometry there is, extrapolated as
  :class:`~vizloc_msgs_py.driver.OdometryBuffer` allows).
- **Changes at the next image**: a new map or camera rebuilds the core (position unknown); new core
  parameters go to the core's ``reconfigure`` where it has one (which keeps the belief when it can
  and says whether it did), else the core is rebuilt; the image after either updates the filter
  whatever ``update_min_d`` and ``update_min_a`` say. The loop's own parameters apply at once.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from vizloc_msgs_py.camera import Camera
from vizloc_msgs_py.driver import Defects, Driver, DriverParams, OdometryBuffer, StepRecord
from vizloc_msgs_py.errors import VizlocError
from vizloc_msgs_py.geometry import PoseEstimate
from vizloc_msgs_py.localizer import Localizer
from vizloc_msgs_py.map_model import FieldMap, load_map
from vizloc_msgs_py.params import updated

__all__ = ["DEFAULT_INITIAL_COV", "LiveLoop", "Setup"]

#: Covariance used for an initial pose that gives none: 10 cm, 10 degrees.
DEFAULT_INITIAL_COV = np.diag([0.1**2, 0.1**2, np.radians(10.0) ** 2])
#: Odometry poses kept for the images still to come.
_ODOM_HISTORY = 200


@dataclass(frozen=True)
class Setup:
    """What a localizer's parameters set: the map (name and loaded), the camera, the loop's and the core's."""

    map_name: str
    field: FieldMap
    camera: Camera
    driver: DriverParams
    core: Any

    def changed(self, changes: dict[str, Any]) -> Setup:
        """This setup with ``changes`` (parameter name -> value), validated; ParameterError or MapError
        (naming the parameter) when they do not make a consistent setup. Names that are none of its
        parameters are left to the caller."""
        setup = replace(
            self,
            camera=updated(self.camera, changes, "camera."),
            driver=updated(self.driver, changes),
            core=updated(self.core, changes),
        )
        if "map" in changes and changes["map"] != self.map_name:
            setup = replace(setup, map_name=str(changes["map"]), field=load_map(str(changes["map"])))
        return setup


class LiveLoop:
    """One localizer core live: built, fed images paired with odometry, changed between images, freed.

    ``make_core(field, camera, core_params)`` builds the core; ``log`` gets one line per event a user
    should see (built, rebuilt, reconfigured); ``defects`` summarises bad input. ``clock`` gives
    seconds (monotonic) for the odometry wait.
    """

    def __init__(
        self,
        setup: Setup,
        make_core: Callable[[FieldMap, Camera, Any], Localizer],
        defects: Defects,
        log: Callable[[str], None],
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.setup = setup
        self.make_core = make_core
        self.defects = defects
        self.log = log
        self.clock = clock
        #: The core and the loop around it: None until :meth:`build`, and after :meth:`free`.
        self.core: Any = None
        self.driver: Driver | None = None
        self.odometry = OdometryBuffer(_ODOM_HISTORY, setup.driver.odom_wait, defects)
        #: Images waiting for their odometry: (stamp ns, image, clock when it arrived).
        self.waiting: list[tuple[int, np.ndarray, float]] = []
        #: A setup accepted since the last image, applied at the next one.
        self.pending: Setup | None = None
        #: The metrics of the last filter update (dead-reckoned images repeat them).
        self._metrics: dict[str, float] | None = None

    # -- the core's life ------------------------------------------------------------------
    def build(self) -> float:
        """Build the core and its loop from the setup (a pending one first); the seconds it took."""
        if self.pending is not None:
            self.setup, self.pending = self.pending, None
        self.apply_loop_params(self.setup)
        started = time.perf_counter()
        self.core = self.make_core(self.setup.field, self.setup.camera, self.setup.core)
        loop = self.setup.driver
        self.driver = Driver(
            self.core,
            self.setup.field.colour_ids,
            loop.max_odom_jump,
            self.defects,
            loop.update_min_d,
            loop.update_min_a,
        )
        return time.perf_counter() - started

    def free(self) -> None:
        """Drop the core (and the images waiting); the odometry is kept."""
        self.waiting.clear()
        self.core = self.driver = self._metrics = None

    def reset(self) -> bool:
        """Position unknown; False when there is no core to reset."""
        if self.driver is None:
            return False
        self.driver.reset()
        return True

    # -- parameters ------------------------------------------------------------------------
    def propose(self, changes: dict[str, Any]) -> Setup:
        """The setup ``changes`` make of the latest accepted one, kept pending (applied at the next
        image; the loop's own parameters at once). VizlocError, naming the parameter, refuses it."""
        base = self.pending or self.setup
        upcoming = base.changed(changes)
        if upcoming != base:
            self.pending = upcoming
            self.apply_loop_params(upcoming)
        return upcoming

    def apply_loop_params(self, setup: Setup) -> None:
        """The loop's own parameters (``max_odom_jump``, ``odom_wait``, ``update_min_d``,
        ``update_min_a``): they apply at once."""
        if self.driver is not None:
            self.driver.max_odom_jump = setup.driver.max_odom_jump
            self.driver.update_min_d = setup.driver.update_min_d
            self.driver.update_min_a = setup.driver.update_min_a
        self.odometry.max_extrapolation = setup.driver.odom_wait

    def _apply_pending(self) -> None:
        upcoming, self.pending = self.pending, None
        if upcoming is None:
            return
        old, self.setup = self.setup, upcoming
        if (upcoming.map_name, upcoming.camera) != (old.map_name, old.camera):
            self._rebuild(f"map {upcoming.field.name}, camera changed")
        elif upcoming.core != old.core:
            reconfigure = getattr(self.core, "reconfigure", None)
            if reconfigure is None:
                self._rebuild("new parameters")
            elif reconfigure(upcoming.core):
                self.log("new parameters applied, belief kept")
            else:
                self.log("new parameters applied: position unknown")
            if self.driver is not None:
                self.driver.update_due()
        if upcoming.field is not old.field and self.driver is not None:
            self.driver.colour_ids = upcoming.field.colour_ids

    def _rebuild(self, why: str) -> None:
        started = time.perf_counter()
        self.core = self.make_core(self.setup.field, self.setup.camera, self.setup.core)
        if self.driver is not None:
            self.driver.core = self.core
            self.driver.update_due()
        self.log(f"{why}: core rebuilt in {time.perf_counter() - started:.2f} s, position unknown")

    # -- images and odometry ---------------------------------------------------------------
    def add_image(self, stamp: int, image: np.ndarray) -> None:
        """An image to step once the odometry of its stamp is there (see :meth:`ready`)."""
        self.waiting.append((stamp, image, self.clock()))

    def ready(self) -> Iterator[tuple[int, np.ndarray]]:
        """The waiting images, oldest first, whose odometry has arrived or that waited ``odom_wait``
        seconds; each is taken off the queue as it is yielded."""
        while self.waiting:
            stamp, image, arrived = self.waiting[0]
            newest = self.odometry.newest()
            if (newest is None or newest < stamp) and self.clock() - arrived < self.setup.driver.odom_wait:
                return
            self.waiting.pop(0)
            yield stamp, image

    def step(self, stamp: int, image: np.ndarray) -> tuple[PoseEstimate, float, np.ndarray | None] | None:
        """Apply the pending setup, then step the core with the odometry at ``stamp``: the estimate,
        the step's milliseconds and that odometry pose (None: none yet); None for a skipped image.
        ``driver.updated`` and ``driver.reference()`` tell whether it was a filter update (else
        the estimate is dead-reckoned from the last one, see :class:`~vizloc_msgs_py.driver.Driver`)."""
        if self.driver is None:
            raise VizlocError("the localizer is not configured")
        self._apply_pending()
        odom = self.odometry.at(stamp)  # once: the step uses it and the map -> odom transform is made from it
        elapsed = self.driver.step(stamp, image, odom)
        if elapsed is None:
            return None
        return self.driver.estimate(), elapsed, odom

    def record(
        self, stamp: int, estimate: PoseEstimate, elapsed: float, odom: np.ndarray | None
    ) -> StepRecord:
        """The record of the image :meth:`step` just gave ``estimate`` for: the core's metrics after a
        filter update, the last update's for a dead-reckoned image (as :func:`~vizloc_msgs_py.driver.localize`
        records them)."""
        if self.driver is None:
            raise VizlocError("the localizer is not configured")
        if self.driver.updated or self._metrics is None:
            self._metrics = self.core.metrics()
        return StepRecord(
            self.driver.images - 1, stamp, estimate, elapsed, self._metrics, odom, self.driver.reference()
        )

    def initial_pose(self, pose: np.ndarray, cov: np.ndarray) -> str | None:
        """Re-initialise around ``pose`` (a zero ``cov``: :data:`DEFAULT_INITIAL_COV`); the reason when
        refused (no core, outside the map), else None."""
        if self.core is None:
            return "the localizer is not configured"
        if not self.setup.field.contains(pose[0], pose[1]):
            return f"({pose[0]:.2f}, {pose[1]:.2f}) is outside the map"
        cov = cov if np.any(np.diag(cov) > 0.0) else DEFAULT_INITIAL_COV
        if self.driver is None:
            self.core.initialize(pose, cov)
        else:
            self.driver.initialize(pose, cov)
        return None
