"""Sensor models: how well a received image fits the ideal image of a pose.

- :mod:`~vizloc_msgs_py.sensor.eq4`: the paper's image distance (eq. 4);
- :mod:`~vizloc_msgs_py.sensor.beacons`: the per-beacon likelihood (beyond the paper);
- :mod:`~vizloc_msgs_py.sensor.grid_cache`: both, fast, for a fixed grid of poses (the cube);
- :mod:`~vizloc_msgs_py.sensor.model`: :class:`SensorModel`, the one value both filters take;
- :mod:`~vizloc_msgs_py.sensor.exact`: the simulator's own image-noise likelihood (the oracle's).
"""

from __future__ import annotations

from vizloc_msgs_py.sensor.beacons import BeaconLikelihood, image_log_likelihood, log_likelihoods_to_image
from vizloc_msgs_py.sensor.eq4 import DEFAULT_PENALTY, distances_to_image, image_beacons, image_distance
from vizloc_msgs_py.sensor.exact import exact_log_likelihood
from vizloc_msgs_py.sensor.grid_cache import GridCache
from vizloc_msgs_py.sensor.model import MODELS, SensorModel

__all__ = [
    "DEFAULT_PENALTY",
    "MODELS",
    "BeaconLikelihood",
    "GridCache",
    "SensorModel",
    "distances_to_image",
    "exact_log_likelihood",
    "image_beacons",
    "image_distance",
    "image_log_likelihood",
    "log_likelihoods_to_image",
]
