"""Parameters of the CONDENSATION localizer and its presets (no ROS here).

Presets (:func:`preset`): ``paper`` (section 2.2, the reproduction: ``config/mcl_paper.yaml``),
``robust`` (beyond the paper: the previous best, kept for comparison) and ``best`` (``BEST``, the
best we have: ``config/mcl.yaml``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from vizloc_mcl.resampling import SCHEMES
from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.params import check_ranges, choose, param
from vizloc_msgs_py.sensor.model import SensorModel

__all__ = ["BEST", "CAMERA", "PAPER", "PAPER_SENSOR", "PRESETS", "ROBUST", "McParams", "preset"]


#: The paper's sensor model for the samples (section 2.2): ``e^{-d^2/256}`` clamped to [0.30, 0.95].
PAPER_SENSOR = SensorModel(model="eq4", scale=256.0, p_min=0.30, p_max=0.95)


@dataclass(frozen=True)
class McParams:
    """Parameters of the CONDENSATION localizer (defaults: the paper's)."""

    n_samples: int = param(
        1000,
        "Number of samples N (the paper: 1000, at least 500); with kld, kld_min to kld_max instead.",
        1,
        1_000_000,
    )
    random_movement: float = param(
        0.15,
        "Prediction noise deviation as a fraction of the motion (the paper's random movement).",
        0.0,
        10.0,
    )
    min_sigma_xy: float = param(
        0.01, "Floor of the prediction noise deviation in x and y, metres (samples never stall).", 0.0, 10.0
    )
    min_sigma_theta: float = param(
        0.02, "Floor of the prediction noise deviation in theta, radians.", 0.0, math.pi
    )
    sensor: SensorModel = field(default_factory=lambda: PAPER_SENSOR)
    resampling: str = param(
        "multinomial", "Resampling scheme: multinomial (the paper), systematic, stratified or residual."
    )
    ess_threshold: float = param(
        0.0, "Resample only when ESS < ess_threshold * N; 0 resamples every step (the paper).", 0.0, 1.0
    )
    alpha_slow: float = param(
        0.0, "Augmented MCL: rate of the slow likelihood average; 0 disables injection (the paper).", 0.0, 1.0
    )
    alpha_fast: float = param(
        0.0, "Augmented MCL: rate of the fast likelihood average (must exceed alpha_slow).", 0.0, 1.0
    )
    injection_max: float = param(
        0.5, "Augmented MCL: largest fraction of uniform random samples injected per step.", 0.0, 1.0
    )
    injection_candidates: int = param(
        0,
        "Sensor resetting: injected samples are drawn from this many uniform candidates each (at most "
        "injection_budget in all), in proportion to their likelihood for the last image; 0 injects uniform samples.",
        0,
        1000,
    )
    injection_budget: int = param(
        0,
        "Sensor resetting: the most uniform candidates one injecting step scores; 0: N, the size of the set.",
        0,
        10_000_000,
    )
    kidnap_prior: float = param(
        0.0,
        "Kidnap test: prior probability that the robot was carried away before an image; 0 disables the test.",
        0.0,
        1.0,
    )
    kidnap_candidates: int = param(
        0,
        "Kidnap test: uniform candidates scored at each image; their mean likelihood is the image's anywhere.",
        0,
        10_000_000,
    )
    kidnap_density: float = param(
        0.0,
        "Kidnap test: at least this many candidates per square metre of the field (0: kidnap_candidates alone).",
        0.0,
        1e6,
    )
    kidnap_threshold: float = param(
        0.1,
        "Kidnap test: from this posterior probability of a kidnap on, that fraction of the set is drawn by "
        "sensor resetting.",
        0.0,
        1.0,
    )
    start_candidates: int = param(
        0,
        "Start by sensor resetting: the first image after a reset draws the N samples from this many uniform "
        "candidates in proportion to their likelihood; 0 weighs the N uniform samples (the paper).",
        0,
        10_000_000,
    )
    start_jitter: float = param(
        0.0,
        "Start by sensor resetting: each drawn sample is moved by a Gaussian of this fraction of the "
        "candidates' spacing (the field's width, height and the circle over the cube root of their count); "
        "0 keeps copies of the candidates.",
        0.0,
        10.0,
    )
    injection_jitter: float = param(
        0.0,
        "Sensor resetting: each injected sample is moved by a Gaussian of this fraction of its candidates' "
        "spacing (as start_jitter); 0 keeps copies of the candidates.",
        0.0,
        10.0,
    )
    candidate_pool: bool = param(
        False,
        "Draw the uniform candidates (start, kidnap test, sensor resetting) once, keeping their ideal pixels; "
        "each use scores the first ones it needs (False: fresh candidates each time).",
    )
    adaptive_low: float = param(
        0.0,
        "Self-tuning prediction noise: a second, lower random movement; each sample carries one of the two "
        "and keeps it through resampling, so the images select the one that fits (0: all use random_movement).",
        0.0,
        10.0,
    )
    adaptive_lowest: float = param(
        0.0,
        "Self-tuning prediction noise: a third random movement below adaptive_low, for odometry close to "
        "exact; the three form a ladder a resampled sample climbs or descends a level at a time (0: two levels; "
        "unused when adaptive_low is 0).",
        0.0,
        10.0,
    )
    adaptive_switch: float = param(
        0.05,
        "Self-tuning prediction noise: probability that a resampled low-noise sample takes the next level up "
        "(random_movement with two levels).",
        0.0,
        1.0,
    )
    adaptive_return: float = param(
        0.05,
        "Self-tuning prediction noise: probability that a resampled sample above the lowest level takes the "
        "next level down (adaptive_low from random_movement).",
        0.0,
        1.0,
    )
    lateral_ratio: float = param(
        1.0,
        "Prediction: lateral noise deviation as a fraction of the forward one (1: isotropic, the paper).",
        0.0,
        10.0,
    )
    kld: bool = param(False, "KLD-adaptive sample size (Fox 2003) instead of a fixed N.")
    kld_min: int = param(500, "KLD sampling: fewest samples.", 1, 1_000_000)
    kld_max: int = param(20000, "KLD sampling: most samples.", 1, 1_000_000)
    kld_epsilon: float = param(0.05, "KLD sampling: bound on the Kullback-Leibler error.", 1e-6, 1.0)
    kld_z: float = param(2.326, "KLD sampling: upper standard-normal quantile (2.326: 99 %).", 0.0, 10.0)
    kld_bin_xy: float = param(0.10, "KLD sampling: histogram bin size in x and y, metres.", 1e-4, 100.0)
    kld_bin_theta: float = param(
        math.radians(10.0), "KLD sampling: histogram bin size in theta, radians.", 1e-4, 2 * math.pi
    )
    likely_threshold: float = param(
        0.8, "A sample is likely when p(phi | v_t) exceeds this (the paper's Fig. 5: 0.8).", 0.0, 1.0
    )
    cluster_cell: float = param(
        0.25, "Estimate: cell of the coarse histogram that finds the main cluster, metres.", 1e-3, 100.0
    )
    cluster_radius: float = param(
        0.35, "Estimate: radius around the main mode whose samples are averaged, metres.", 1e-3, 100.0
    )
    cluster_heading_window: float = param(
        math.radians(45.0),
        "Estimate: half-width of the heading window around the mode, radians.",
        0.01,
        math.pi,
    )

    seed: int = param(
        0,
        "Seed of the random generator the node and localize_bag give the core (the core takes an rng).",
        0,
        2**31 - 1,
    )

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.resampling not in SCHEMES:
            raise ParameterError(f"resampling: must be one of {', '.join(SCHEMES)}, got {self.resampling!r}")
        if self.alpha_slow > 0.0 and self.alpha_fast <= self.alpha_slow:
            raise ParameterError(
                f"alpha_fast: must exceed alpha_slow ({self.alpha_slow:g}) when injection is on, "
                f"got {self.alpha_fast:g}"
            )
        if self.kld_min > self.kld_max:
            raise ParameterError(f"kld_min: must not exceed kld_max ({self.kld_max}), got {self.kld_min}")
        ladder = self.adaptive_low > 0.0 and self.adaptive_lowest > 0.0  # adaptive_low 0: no self-tuning
        if ladder and self.adaptive_lowest >= self.adaptive_low:
            raise ParameterError(
                f"adaptive_lowest: must lie below adaptive_low ({self.adaptive_low:g}), got {self.adaptive_lowest:g}"
            )
        if ladder and self.adaptive_switch + self.adaptive_return > 1.0:
            raise ParameterError(
                "adaptive_switch + adaptive_return: at most 1 with three levels (the middle one steps up or "
                f"down), got {self.adaptive_switch + self.adaptive_return:g}"
            )

    @property
    def injection(self) -> bool:
        """Whether augmented-MCL injection is on."""
        return self.alpha_slow > 0.0

    @property
    def kidnap_test(self) -> bool:
        """Whether the kidnap test runs at each image."""
        return self.kidnap_prior > 0.0 and self.kidnap_candidates > 0

    def at_fixed_n(self, n: int) -> McParams:
        """These parameters with a fixed set of ``n`` samples (KLD off, where the set would adapt)."""
        return replace(self, n_samples=n, kld=False)


#: The paper-faithful configuration (section 2.2).
PAPER = McParams()

#: The robust configuration (the best until issue 13, kept for comparison): low-variance and selective resampling, recovery by injection with
#: sensor resetting (injected samples drawn from uniform candidates in proportion to their fit to
#: the image), a wider prediction noise for 30 % motion noise with the lateral part a fifth of the
#: forward one, the per-beacon sensor model (sigma 1 pixel, clamps [1e-9, 1]) and 5000 samples
#: (a step costs ~1.5 ms). Chosen on the 30 % motion-noise condition of
#: :mod:`vizloc_sim.experiments.studies.mcl` (seeds 0-19, checked on 200-219). The issue's goal for it
#: (localized in <= 8 iterations) is not reached: even an oracle that knows the previous true
#: pose and uses the simulator's exact sensor model leaves 10 cm / 10 degrees on ~3.5 % of the
#: steps at 30 % motion noise (the ``oracle`` of :mod:`vizloc_sim.experiments.methods`), so staying
#: inside from image 9 to 50 is rare.
ROBUST = replace(
    PAPER,
    n_samples=5000,
    random_movement=0.30,
    min_sigma_xy=0.005,
    min_sigma_theta=0.01,
    lateral_ratio=0.2,
    sensor=SensorModel(model="beacons", sigma=1.0, p_miss=0.01, p_false=0.002, p_min=1e-9, p_max=1.0),
    resampling="systematic",
    ess_threshold=0.5,
    alpha_slow=0.02,
    alpha_fast=0.3,
    injection_max=0.25,
    injection_candidates=10,
)

#: The best configuration we have (issue 13; ``config/mcl.yaml``): ``ROBUST`` with
#:
#: - a candidate pool: 100,000 uniform poses drawn once with their ideal pixels, so that the
#:   candidates below cost a scoring only (about a tenth of a sample's prediction and camera model);
#: - the start by sensor resetting: the first image after a reset draws the set from the 100,000
#:   candidates by their fit (what the grid does by scoring every cell): first within in 3-4
#:   images instead of 5 at 30 % motion noise (50,000: 4-5), 3 instead of 6 at 10 %;
#: - the drawn start set jittered by the candidates' spacing (``start_jitter`` 1: about 6 cm, 5 cm
#:   and 8 degrees for 100,000 candidates), so that it covers the space between them instead of
#:   holding copies of a few: first within 0.3-0.4 images sooner on average at 30 % and 10 % motion
#:   noise (seeds 1040-1439), 2 on the large map, no clear change on the 6-beacon map (+0.2 +- 0.6
#:   images, inside after 0.012 lower; seeds 1040-1139); jitters of 0.25-0.5 and 1.5-2 helped less or
#:   not at all, 300,000 candidates about as much (scoring three times the candidates at the start);
#: - the kidnap test instead of augmented MCL (:func:`vizloc_mcl.recovery.kidnap_probability`): the
#:   image's mean likelihood under the set against its mean over 2,000 of the candidates, with a
#:   prior of 0.01 per image; from a posterior of 0.1 that fraction of the set is drawn from up to
#:   100,000 candidates. Recovery after a kidnap in a median of 3 images instead of 7; augmented
#:   MCL's injections (about a third of the images on the 6-beacon and large maps, where the
#:   images often fit worse than they used to without a kidnap) cost 0.03-0.05 in images inside;
#: - 10,000 samples: at 30 % motion noise, 5,000 leave ~12.7 % of the images 10-50 outside the
#:   tolerance, 10,000 ~10.5 %, 20,000 ~10 %, the near-optimal filter (50,000) ~10 %;
#: - the prediction noise 27 % of the motion (30 % is better at 30 % motion noise alone, 25 % on the
#:   6-beacon and large maps at 10 %), the lateral part a fifth of the forward one (the simulator's
#:   is 0; 0.2 keeps the set wide enough on the 6-beacon and large maps), the simulator's
#:   rotation-noise floor (0.5 degrees), and a beacon's pixel deviation of 0.8 pixels (1 before;
#:   0.7 and 0.9 did worse, before the self-tuning noise below);
#: - (issue 31, the larger fields) self-tuning prediction noise: each sample carries a random
#:   movement of 0.27 or 0.10 and keeps it through resampling (a low-noise one takes 0.27 with
#:   probability 0.2, the reverse 0.02: ``adaptive_low``, ``adaptive_switch``, ``adaptive_return``),
#:   so the set is as wide as the motion noise it meets, and where the images cannot tell (no
#:   beacon in scope) it drifts to the wide noise. The fixed 0.27 left the published covariance
#:   over-cautious at 10 % motion noise (median 2-D NEES 0.37 on robocup, 0.48 on the 6-beacon
#:   map, 0.49 on the SPL field, reporting seeds; 0.6-2.5 asked), and no fixed value serves both
#:   noises (0.15: NEES 0.67 at 10 %, but inside after 0.78 against 0.87 at 30 %). With it, NEES
#:   0.72-0.92 at 10 % on the four maps (seeds 1000-1015). Symmetric switching (0.05 or 0.2 both
#:   ways) kept too many low-noise samples through blind stretches: over-confident on the large map
#:   at 30 % (NEES 2.64 on the reporting seeds) and 0.03-0.06 lower inside after there;
#: - a beacon's pixel deviation of 0.7 (0.8 before): the sharper model tracks better at 30 % with
#:   the self-tuning noise (the SPL field 0.900 against 0.865 at 0.8, seeds 1040-1071);
#: - (issue 30, the MuJoCo robot's wheel odometry, about 1 % drift) a third level of the self-tuning
#:   noise, 0.02 (``adaptive_lowest``), the three a ladder a resampled sample climbs with probability
#:   0.15 and descends with 0.02: with the two levels of 0.27 and 0.10 the low one is still ten times
#:   that odometry's error, and the published covariance was over-cautious on the detector's rows of
#:   MuJoCo walks (median 2-D NEES 0.29, seeds 0-19). Seeds 1000-1035: NEES there 0.33 -> 0.73, the
#:   cone world's 10 % 0.60 -> 0.66 and 30 % 0.98 -> 1.01, inside after at 30 % 0.915 -> 0.915 (a lowest
#:   level of 0.01: 1.03, 0.61, 0.917; of 0.015: 0.82, 0.68, 0.902; with the climb at 0.2, 0.01 left the
#:   10 % at 0.65 and the 6-beacon and large maps at 0.66 and 0.65, seeds 1000-1011; a descent of 0.05
#:   cost 0.05 of inside after at 30 %). On seeds 1000-1099 the ladder costs a little tracking at 30 %
#:   (inside after 0.935 -> 0.920, RMSE after 5.3 -> 5.6 cm) and gains at 10 % (NEES 0.53 -> 0.61; the
#:   6-beacon map's inside after 0.962 -> 0.976, first within 10 -> 8.5); with the climb at 0.2 it kept
#:   0.932 at 30 % but the 10 % NEES at 0.59 and the 6-beacon map at 0.959;
#: - the kidnap test's candidates at least 287 per square metre (``kidnap_density``: robocup's 2,000,
#:   the large map 7,991, the SPL field 15,498) and the injected samples jittered by their
#:   candidates' spacing, as the start's (``injection_jitter`` 1): on the SPL field recovery after a
#:   kidnap in a median of 5 images instead of 10.5 (seeds 1000-1019; 2,000 candidates there are too
#:   few to find the new pose, and copies of 100,000 candidates too far apart to be within at once);
#: - (issue 31, locating on the larger fields) KLD-adaptive N from 10,000 to 30,000 (``kld``,
#:   ``kld_min``, ``kld_max``): a spread set (lost, or torn between modes) grows to 30,000 samples, a
#:   set that tracks stays at 10,000. Locating from lost was the one gap to the near-optimal filter
#:   (50,000 samples) that more seeds did not close: at 30 % motion noise, seeds 1000-1059, median
#:   first within 21 images against its 16 on the large map and 12 against 9.5 on the 6-beacon map.
#:   With KLD 18 and 10.5 (a fixed 20,000: 20 and 11; 50,000: 17.5 and 9; KLD to 50,000: 17.5 and
#:   11), inside after 0.373 and 0.636 (0.379 and 0.627 before; near-optimal 0.359 and 0.607), and at
#:   30 % on robocup (seeds 1000-1099) 0.926 against 0.920; the 10 % maps, the kidnap, the symmetric
#:   colours and the MuJoCo walks as before (seeds 1000-1059 and 1000-1011). Single-threaded on the SPL
#:   field's kidnap walks: step median 3.2 ms and p99 10.1 ms (fixed 10,000: 2.4 and 6.5; KLD to
#:   50,000: p99 15.4, over the real-time goal's 15);
#:
#: Chosen on seeds 1000-1119 of :mod:`vizloc_sim.experiments.studies.mcl` (the ``tune*`` groups and
#: ``CANDIDATES``: the steps from ``ROBUST`` here, and what failed; issue 31's ``tune_fields`` and
#: ``FIELD_CANDIDATES`` on seeds 1000-1071); the reporting seeds are 0-19. One preset for every
#: map; the one map-dependent choice is the kidnap test's density rule. N is 10,000 while
#: tracking and at most 30,000 (the SPL field's step meets its real-time goal at both).
BEST = replace(
    ROBUST,
    n_samples=10_000,
    random_movement=0.27,
    adaptive_low=0.10,
    adaptive_lowest=0.02,
    adaptive_switch=0.15,
    adaptive_return=0.02,
    kidnap_density=287.0,
    injection_jitter=1.0,
    min_sigma_theta=math.radians(0.5),
    sensor=replace(ROBUST.sensor, sigma=0.7),
    alpha_slow=0.0,
    alpha_fast=0.0,
    kidnap_prior=0.01,
    kidnap_candidates=2000,
    kidnap_threshold=0.1,
    candidate_pool=True,
    start_candidates=100_000,
    start_jitter=1.0,
    injection_budget=100_000,
    kld=True,
    kld_min=10_000,
    kld_max=30_000,
)

#: Presets by name.
PRESETS: dict[str, McParams] = {"paper": PAPER, "robust": ROBUST, "best": BEST}


def preset(name: str) -> McParams:
    """The named preset (``paper``, ``robust`` or ``best``)."""
    chosen: McParams = choose(PRESETS, name)
    return chosen


#: The best MCL for a robot whose odometry is close to exact, as the MuJoCo robot's wheel encoders
#: (about 1 % drift, slip only), and rows from the beacon detector (``config/mcl_camera.yaml``): the
#: self-tuning noise on two levels, 0.27 and 0.01, the robot's own odometry calibration as nav2_amcl's
#: alpha1-4 are per robot, where :data:`BEST` keeps a ladder of three (0.27, 0.10, 0.02) for any robot.
#: Before the ladder, with 0.10 as the low level, the published covariance was over-cautious there
#: (median 2-D NEES 0.29 on the detector's rows of seeds 0-19; this preset 1.01). MuJoCo walks
#: (camera_study bags), seeds 1000-1003: NEES 0.47 -> 1.38 on the detector's rows and 0.45 -> 1.27 on
#: the ideal rows, RMSE after 2.0 -> 1.8 cm and 2.0 -> 1.7 cm (0.03: 1.13, 1.17). Not for the cone
#: world: at 10 % motion noise a low level of 0.03 left robocup at NEES 0.49 and the 6-beacon map at
#: 0.58 (0.73, 0.82 with 0.10; seeds 1000-1011).
CAMERA = replace(BEST, adaptive_low=0.01, adaptive_lowest=0.0, adaptive_switch=0.2)
