"""The grid Bayes filter written plainly: the reference the fast core is tested against.

Everything is in logical order ``(NT, NX, NY)``, float64, one cell at a time where that
reads best. Slow: for cubes of a few thousand cells only.
"""

from __future__ import annotations

import math

import numpy as np

from vizloc_bayes.params import BayesParams
from vizloc_msgs_py.camera import Camera, ideal_pixels, render_images
from vizloc_msgs_py.geometry import wrap_angle
from vizloc_msgs_py.map_model import FieldMap
from vizloc_msgs_py.sensor.beacons import image_log_likelihood
from vizloc_msgs_py.sensor.eq4 import image_distance


class ReferenceGrid:
    """Paper eq. 1-4 and the shift-by-odometry motion update, without any speed trick."""

    def __init__(self, field: FieldMap, camera: Camera, params: BayesParams) -> None:
        self.params = params
        res = params.resolution
        self.res = res
        self.nx = round(field.width / res)
        self.ny = round(field.height / res)
        self.nt = round(360.0 / params.angle_resolution_deg)
        self.dtheta = math.radians(params.angle_resolution_deg)
        self.xs = (np.arange(self.nx) + 0.5) * res
        self.ys = (np.arange(self.ny) + 0.5) * res
        self.thetas = np.asarray(wrap_angle(np.arange(self.nt) * self.dtheta))
        poses = np.array([(x, y, t) for t in self.thetas for x in self.xs for y in self.ys])
        pixels = ideal_pixels(field.beacon_xy, poses, camera)
        self.ideal = render_images(pixels, field.beacon_colour_ids, camera.width).reshape(
            self.nt, self.nx, self.ny, camera.width
        )
        self.lo = math.log(params.cube_p_min / (1 - params.cube_p_min))
        self.hi = math.log(params.cube_p_max / (1 - params.cube_p_max))
        self.entering = 0.0  # cells from outside: the prior, log-odds 0
        if params.normalised:  # log-belief in [log floor, 0]; cells from outside at the floor
            self.lo, self.hi = math.log(params.belief_floor), 0.0
            self.entering = self.lo
        self.logodds = np.zeros((self.nt, self.nx, self.ny))
        self.residual = np.zeros((self.nt, 2))
        self.residual_theta = 0.0

    def p_obs(self, ideal: np.ndarray, image: np.ndarray, lo: float, hi: float) -> float:
        """``p(position | obs)`` of one cell, clamped to ``[lo, hi]``: eq. 4 or the beacons model."""
        sensor = self.params.sensor
        if sensor.model == "beacons":
            likelihood = math.exp(image_log_likelihood(ideal, image, sensor.beacons))
        else:
            d = max(image_distance(ideal, image, sensor.penalty) - sensor.d_tolerance, 0.0)
            likelihood = math.exp(-(d**2) / sensor.scale)
        return min(max(likelihood, lo), hi)

    def update(self, image: np.ndarray) -> None:
        """Eq. 1-3 cell by cell (or :meth:`update_normalised`)."""
        if self.params.normalised:
            self.update_normalised(image)
            return
        r_apriori = 0.5 / (1 - 0.5)
        for h in range(self.nt):
            for i in range(self.nx):
                for j in range(self.ny):
                    p = self.p_obs(
                        self.ideal[h, i, j], image, self.params.sensor.p_min, self.params.sensor.p_max
                    )
                    r_obs = p / (1 - p)
                    r_map = math.exp(self.logodds[h, i, j]) * r_obs / r_apriori
                    self.logodds[h, i, j] = min(max(math.log(r_map), self.lo), self.hi)

    def update_normalised(self, image: np.ndarray) -> None:
        """Bayes' rule on the log-belief with the clamped likelihood, then max to 0 and the floor."""
        p = self.params
        for h in range(self.nt):
            for i in range(self.nx):
                for j in range(self.ny):
                    likelihood = self.p_obs(self.ideal[h, i, j], image, p.sensor.p_min, p.sensor.p_max)
                    self.logodds[h, i, j] = p.memory * self.logodds[h, i, j] + math.log(likelihood)
        self.logodds -= self.logodds.max()
        self.logodds = np.maximum(self.logodds, self.lo)

    def blur(self, sigma_xy: float, sigma_t: float) -> None:
        """Gaussian blur of the probabilities (normalised) or odds, tap by tap."""
        p = self.params
        values = np.exp(self.logodds)
        outside = 0.0 if p.normalised else 1.0
        for axis, sigma, max_radius in (
            (1, sigma_xy, p.blur_max_cells),
            (2, sigma_xy, p.blur_max_cells),
            (0, sigma_t, p.blur_max_heading_cells),
        ):
            if sigma < 0.2:
                continue
            sigma = min(sigma, max_radius / 2)
            radius = min(math.ceil(2 * sigma), max_radius)
            taps = [math.exp(-0.5 * (k / sigma) ** 2) for k in range(-radius, radius + 1)]
            taps = [w / sum(taps) for w in taps]
            n = values.shape[axis]
            lines = np.moveaxis(values, axis, -1)
            out = np.zeros_like(lines)
            for index in np.ndindex(lines.shape[:-1]):
                for c in range(n):
                    for k in range(-radius, radius + 1):
                        src = c - k
                        if axis == 0:
                            out[(*index, c)] += taps[k + radius] * lines[(*index, src % n)]
                        elif 0 <= src < n:
                            out[(*index, c)] += taps[k + radius] * lines[(*index, src)]
                        else:
                            out[(*index, c)] += taps[k + radius] * outside
            values = np.moveaxis(out, -1, axis)
        self.logodds = np.log(np.maximum(values, math.exp(self.lo)))
        if p.normalised:
            self.logodds -= self.logodds.max()
        self.logodds = np.clip(self.logodds, self.lo, self.hi)

    def predict(self, increment: np.ndarray | tuple[float, float, float]) -> None:
        """Each slice shifted cell by cell, residuals kept; the headings rolled; the blur."""
        forward, lateral, rotation = increment
        if forward == 0 and lateral == 0 and rotation == 0:
            return
        for h in range(self.nt):
            heading = (h + self.residual_theta) * self.dtheta
            move_x = (
                self.residual[h, 0] + (forward * math.cos(heading) - lateral * math.sin(heading)) / self.res
            )
            move_y = (
                self.residual[h, 1] + (forward * math.sin(heading) + lateral * math.cos(heading)) / self.res
            )
            sx, sy = int(np.rint(move_x)), int(np.rint(move_y))
            self.residual[h] = (move_x - sx, move_y - sy)
            moved = np.full((self.nx, self.ny), self.entering)
            for i in range(self.nx):
                for j in range(self.ny):
                    if 0 <= i - sx < self.nx and 0 <= j - sy < self.ny:
                        moved[i, j] = self.logodds[h, i - sx, j - sy]
            self.logodds[h] = moved
        turn = self.residual_theta + rotation / self.dtheta
        whole = int(np.rint(turn))
        self.residual_theta = turn - whole
        self.logodds = np.roll(self.logodds, whole, axis=0)
        self.residual = np.roll(self.residual, whole, axis=0)
        p = self.params
        if p.motion_blur > 0 or p.blur_floor_cells > 0 or p.blur_floor_deg > 0:
            move = math.hypot(forward, lateral) / self.res
            turn_cells = abs(rotation) / self.dtheta
            self.blur(
                math.hypot(p.motion_blur * move, p.blur_floor_cells),
                math.hypot(p.motion_blur * turn_cells, p.blur_floor_deg / p.angle_resolution_deg),
            )
