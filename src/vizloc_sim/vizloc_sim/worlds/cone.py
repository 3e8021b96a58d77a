"""The paper's cone-camera world behind the :class:`~vizloc_sim.worlds.base.World` interface.

The same motion and images as :func:`vizloc_sim.simulator.run` (its functions, not a copy): the
true motion is the command plus Gaussian actuation noise (``SimParams.motion_noise_*``), stopped at
the field margin; odometry integrates the command; the image is the cone camera's 80-pixel row
with image noise. The motion and image streams are ``SeedSequence(seed).spawn(3)[1:]``, as
``run``'s, so :func:`~vizloc_sim.worlds.base.drive` over this world gives ``simulate``'s steps.
"""

from __future__ import annotations

import numpy as np

from vizloc_msgs_py.camera import ideal_pixels, render_images
from vizloc_msgs_py.geometry import compose
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.noise import apply_noise
from vizloc_sim.simulator import SimParams, _move
from vizloc_sim.worlds.base import Observation

__all__ = ["ConeWorld"]


class ConeWorld:
    """The cone camera world of the paper (section 3)."""

    def __init__(self, field_map: FieldMap, params: SimParams | None = None) -> None:
        self.field = field_map
        self.params = SimParams() if params is None else params
        self._truth = np.zeros(3)
        self._odom = np.zeros(3)
        self._rng_motion = np.random.default_rng(0)
        self._rng_image = np.random.default_rng(0)

    def reset(self, start: np.ndarray, seed: int) -> None:
        _, motion_ss, image_ss = np.random.SeedSequence(int(seed)).spawn(3)
        self._rng_motion = np.random.default_rng(motion_ss)
        self._rng_image = np.random.default_rng(image_ss)
        self._truth = np.asarray(start, dtype=np.float64).copy()
        self._odom = np.zeros(3)

    def step(self, command: tuple[float, float]) -> None:
        self._truth = _move(self._truth, command, self.params, self.field, self._rng_motion)
        self._odom = compose(self._odom, np.array([command[0], 0.0, command[1]]))

    def teleport(self, pose: np.ndarray) -> None:
        self._truth = np.asarray(pose, dtype=np.float64).copy()
        self._rng_motion.standard_normal(2)  # keep the motion stream aligned with the step index

    def observe(self) -> Observation:
        camera = self.params.camera
        pixels = ideal_pixels(self.field.beacon_xy, self._truth[None, :], camera)
        ideal = render_images(pixels, self.field.beacon_colour_ids, camera.width)[0]
        image = apply_noise(ideal, self.params.image_noise, self.field.colour_ids, self._rng_image)
        return Observation(self._odom.copy(), self._truth.copy(), image)
