"""Parameters of the grid Bayes filter and its presets (no ROS here).

Presets (:func:`preset`): ``paper`` (section 2.1, the reproduction: ``config/bayes_paper.yaml``)
and ``robust`` (beyond the paper).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from vizloc_msgs_py.errors import ParameterError
from vizloc_msgs_py.params import check_ranges, choose, param
from vizloc_msgs_py.sensor.model import SensorModel

__all__ = [
    "BEST",
    "CAMERA",
    "MOTION_MODELS",
    "PAPER",
    "PAPER_SENSOR",
    "PRESETS",
    "ROBUST",
    "BayesParams",
    "preset",
]


#: The forms of :attr:`BayesParams.motion_model`.
MOTION_MODELS = ("isotropic", "heading")

#: The paper's sensor model for the grid (section 2.1): ``p = e^{-d^2}`` clamped to [0.000001, 0.999999].
PAPER_SENSOR = SensorModel(model="eq4", scale=1.0, sigma=1.5, p_min=1e-6, p_max=0.999999)


@dataclass(frozen=True)
class BayesParams:
    """Parameters of the grid Bayes filter."""

    resolution: float = param(0.05, "Cell size in x and y, metres.", 0.005, 1.0)
    angle_resolution_deg: float = param(
        1.0, "Cell size in heading, degrees (360 must be a whole multiple of it).", 0.1, 90.0
    )
    sensor: SensorModel = field(default_factory=lambda: PAPER_SENSOR)
    cube_p_min: float = param(1e-6, "Lowest probability of a cell of the cube (paper 0.000001).", 1e-12, 0.5)
    cube_p_max: float = param(
        0.999999, "Highest probability of a cell of the cube (paper 0.999999).", 0.5, 1.0 - 1e-12
    )
    entering_probability: float = param(
        0.5,
        "Probability of the cells the motion shift brings in from outside the map (0.5 = the prior).",
        1e-12,
        1.0 - 1e-12,
    )
    motion_blur: float = param(
        0.0,
        "Blur sigma of the motion update as a fraction of the motion (0 = the paper's pure shift).",
        0.0,
        5.0,
    )
    blur_max_cells: int = param(
        4, "Largest blur kernel radius in x and y (heading model: beyond the displacement), cells.", 1, 50
    )
    blur_floor_cells: float = param(
        0.0,
        "Blur sigma in x and y (heading model: along the direction of travel) added (in quadrature) on "
        "every step with motion, cells.",
        0.0,
        20.0,
    )
    blur_floor_deg: float = param(
        0.0, "Blur sigma in heading added (in quadrature) on every step with motion, degrees.", 0.0, 90.0
    )
    blur_max_heading_cells: int = param(8, "Largest blur kernel radius in heading, cells.", 1, 90)
    motion_model: str = param(
        "isotropic",
        "Motion blur: isotropic (motion_blur x the motion in x, y and heading, whole-cell shifts) or heading "
        "(the robot drives along its heading: translation_blur along each slice's direction of travel, "
        "rotation_blur in heading, sub-cell exact; normalised mode only).",
    )
    translation_blur: float = param(
        0.3,
        "Heading model: deviation along the direction of travel, as a fraction of the distance.",
        0.0,
        5.0,
    )
    motion_threshold: float = param(
        0.0,
        "Heading model: slices whose best cell is below this times the cube's best move by whole cells, "
        "unspread (0 = every slice exactly).",
        0.0,
        1e-2,
    )
    rotation_blur: float = param(
        0.3, "Heading model: deviation of the heading, as a fraction of the rotation.", 0.0, 5.0
    )
    adaptive_levels: int = param(
        1,
        "Heading model: levels of the self-tuning motion noise's scale (translation_blur and rotation_blur "
        "times 1 down to adaptive_low, their posterior updated from each image's evidence; 1 = the fixed "
        "noise; vizloc_bayes.adapt).",
        1,
        50,
    )
    adaptive_low: float = param(
        0.01, "Self-tuning motion noise: the lowest scale of translation_blur and rotation_blur.", 1e-3, 1.0
    )
    adaptive_margin: float = param(
        1.0,
        "Self-tuning motion noise: the blur's scale is this times the estimated one, at most 1 (the preset's).",
        1.0,
        10.0,
    )
    adaptive_knee: float = param(
        0.0,
        "Self-tuning motion noise: below this estimated scale the margin shrinks with the square of the scale, to none at 0 "
        "(for odometry close to exact); 0: adaptive_margin at every scale.",
        0.0,
        1.0,
    )
    adaptive_mixing: float = param(
        0.02,
        "Self-tuning motion noise: fraction of the scale's posterior moved to uniform before each image.",
        0.0,
        1.0,
    )
    normalised: bool = param(
        False,
        "Normalised-posterior mode: keep log p(pose | data) with its maximum at 0, add "
        "log p(image | cell), no cube clamp (false = the paper's clamped log-odds).",
    )
    belief_floor: float = param(
        1e-12,
        "Normalised mode: lowest belief of a cell relative to the most probable one (entering cells take it).",
        1e-30,
        0.5,
    )
    memory: float = param(
        1.0,
        "Normalised mode: the log-belief is multiplied by this before each observation (1 = keep all evidence).",
        0.0,
        1.0,
    )
    window_margin: int = param(
        -1,
        "Normalised mode, per-beacon sensor: the observation only in each slice's box around its cells above "
        "window_level, grown by this many cells, the others held at the floor (-1 = every cell; "
        "vizloc_bayes.window).",
        -1,
        1000,
    )
    window_min_cells: int = param(
        0, "The observation window only on cubes of at least this many cells.", 0, 1_000_000_000
    )
    window_level: float = param(
        1e-9,
        "Window: the support, cells above this belief relative to the last observation's maximum.",
        1e-30,
        0.5,
    )
    window_gap: float = param(
        12.0,
        "Window: the whole cube is observed when the window's best log-likelihood is more than this below "
        "the image's attainable one.",
        0.0,
        1e6,
    )
    coarse_factor: int = param(
        1,
        "Window rule: while lost, the belief on a cube of cells this many times as large in x, y and heading, "
        "until a fine windowed step would be small (1 = off; vizloc_bayes.lost).",
        1,
        8,
    )
    coarse_min_cells: int = param(
        0, "The coarse cube while lost only on cubes of at least this many cells.", 0, 1_000_000_000
    )
    estimate_window_cells: int = param(
        2, "Half-width in x and y, cells, of the window around the mode that refines the estimate.", 0, 50
    )
    estimate_window_deg: float = param(
        3.0,
        "Half-width in heading, degrees, of the window around the mode that refines the estimate.",
        0.0,
        90.0,
    )
    top_k: int = param(500, "Most probable cells returned as particles.", 1, 10_000_000)

    def __post_init__(self) -> None:
        check_ranges(self)
        if not self.cube_p_min < self.cube_p_max:
            raise ParameterError(
                f"cube_p_min: must be below cube_p_max ({self.cube_p_max:g}), got {self.cube_p_min:g}"
            )
        if not 0.0 < self.sensor.p_min:
            raise ParameterError(f"sensor.p_min: the grid needs it above 0, got {self.sensor.p_min:g}")
        if not self.sensor.p_max < 1.0:
            raise ParameterError(f"sensor.p_max: the grid needs it below 1 (odds), got {self.sensor.p_max:g}")
        if self.motion_model not in MOTION_MODELS:
            raise ParameterError(
                f"motion_model: must be one of {', '.join(MOTION_MODELS)}, got {self.motion_model!r}"
            )
        if self.motion_model == "heading" and not self.normalised:
            raise ParameterError("motion_model: heading needs normalised = true (it moves probabilities)")
        ratio = 360.0 / self.angle_resolution_deg
        if abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError(
                f"angle_resolution_deg: 360 must be a whole multiple of it, got {self.angle_resolution_deg:g}"
            )


#: The paper-faithful configuration (section 2.1; config/bayes_paper.yaml).
PAPER = BayesParams()

#: The robust configuration (config/bayes.yaml, as :data:`BEST`): the normalised-posterior mode with
#: a wider sensor, s = 1.5 pixels (``sensor.scale = s^2``; the paper's s = 1 was too sharp only for
#: the clamped odds) and a likelihood floor of 1e-3 per image, and a motion blur in probability space of 0.6 x
#: the motion (plus 0.3 cell and 0.5 degree). Chosen on the 30 %-motion-noise condition of
#: :mod:`vizloc_sim.experiments.studies.bayes` (20 seeds per candidate, seeds 100-119; see the issue note).
ROBUST = BayesParams(
    normalised=True,
    sensor=replace(PAPER_SENSOR, scale=1.5**2, p_min=1e-3),
    motion_blur=0.6,
    blur_floor_cells=0.3,
    blur_floor_deg=0.5,
    blur_max_heading_cells=30,
)

#: Presets by name.
PRESETS: dict[str, BayesParams] = {"paper": PAPER, "robust": ROBUST}


def preset(name: str) -> BayesParams:
    """The named preset (``paper`` or ``robust``)."""
    chosen: BayesParams = choose(PRESETS, name)
    return chosen


#: The best configuration we have (issue 13): the node's and the core's default (``config/bayes.yaml``).
#: ``ROBUST`` with
#:
#: - the per-beacon sensor model (a beacon's pixel deviation 0.7, p_miss 0.05, p_false 0.005,
#:   likelihood floor 1e-6) instead of eq. 4: the image noise is per beacon. p_false 0.005 rather than
#:   0.02 (the choice before): a received beacon the cell's ideal image lacks is rare (the simulator's
#:   mutations, 0.001 per pixel), and on the sparse maps, where one beacon decides between modes, the
#:   laxer term let wrong modes live: seeds 1000-1039 at 10 % motion, inside after 0.912 against 0.871
#:   on the 6-beacon map, 0.729 against 0.657 on the large one (first within 8 against 8.5, 10 and
#:   10); the same at 30 % (seeds 1040-1099: 0.927 against 0.928, NEES 0.69 against 0.65) and on
#:   robocup at 10 %, symmetric, kidnap (recovery 4 images against 5); 0.002 no better than 0.005 on
#:   the large map (0.729); a lower p_miss (0.02, 0.01) was worse on the 6-beacon map (0.861, 0.856).
#:   A deviation of 0.85 (with p_false 0.02) held more images inside on the 6-beacon and large maps
#:   at 10 % motion (seeds 1000-1039: 0.889 against 0.871, 0.678 against 0.657) but widened the
#:   published covariance: on the reporting seeds its median NEES at 30 % motion fell to 0.55, under
#:   the goal's 0.6 (0.67 with 0.7), and inside after to 0.907 (0.917); not taken (the ``i13 best sigma*`` settings of the study);
#: - the heading motion model (:mod:`vizloc_bayes.drive`): each heading slice moves by the odometry
#:   turned into its heading, sub-cell exact, and spreads along its direction of travel only (0.3 of
#:   the distance, floor 0.1 cell) and in heading (0.6 of the rotation, floor 0.5 degree), as the
#:   simulator's actuation noise does, instead of the isotropic blur of 0.6 x the motion; slices
#:   whose best cell is below 1e-4 of the cube's only shift by whole cells (the cost follows the
#:   slices that matter: the step is faster than the paper's). 1e-4 rather than 1e-6: on seeds
#:   1000-1039 the same on every world (30 %: inside after 0.915 against 0.913, RMSE 5.9 cm against
#:   5.8, NEES 0.74 against 0.73; the maps unchanged) but the kidnap's recovery, 5 images against
#:   4.5, for a step 7-10 % shorter at the median and 10-16 % at the 99th percentile (the live
#:   latency of issue 14); 1e-3 was worse at 30 % (0.910, 6.0 cm);
#: - the estimate's window 4 cells and 10 degrees around the mode;
#: - the heading spread's kernel at most 45 cells from its centre (a deviation of 18 degrees): on
#:   seeds 1000-1039 no worse than 90 on any world and better on the large map (inside after 0.665
#:   against 0.606 at 10% motion), and the wide kernels of a large turn on a spread belief cost less.
#:
#: - on cubes of 4,000,000 cells or more (the large map's 4,008,960 and the SPL field's 7,776,000; not
#:   robocup's 1,002,240), the observation window (:mod:`vizloc_bayes.window`): the observation only
#:   in each heading slice's box around its cells above 1e-9 of the maximum, grown by 2 cells, the
#:   others held at the floor, the whole cube where the window's best log-likelihood is 12 below the
#:   image's attainable one; the motion then only in the region round the belief. The same estimates
#:   on the tuning seeds at 30 % motion noise (large: seeds 1000-1011, SPL: 1000-1019; first within,
#:   inside after, RMSE and NEES unchanged) for a tracking step on the SPL field of 13 ms against 69.
#:
#: - (issue 31, the honest covariance at every motion noise) the self-tuning motion noise
#:   (:mod:`vizloc_bayes.adapt`): translation_blur and rotation_blur scaled by 2.5 times the scale the
#:   images' evidence supports (10 levels from 1 down to 0.01, 2 % forgetting per image), at most 1.
#:   The fixed fractions are sized for 30 % actuation noise: at 10 % the belief was about 3 times too
#:   wide (median 2-D NEES 0.44 on robocup, 0.36 on the 6-beacon map, 0.44 on the SPL field, reporting
#:   seeds; 0.6-2.5 asked), on the MuJoCo robot's wheel odometry (1 % drift) 0.24-0.28. Seeds
#:   1000-1011: robocup 10 % NEES 0.41 -> 0.79, 6 beacons 10 % 0.52 -> 0.72 (inside after 0.859 ->
#:   0.946), robocup 30 % inside after 0.879 -> 0.879, RMSE after 5.9 -> 6.1 cm; margin 2 kept 10 %
#:   at 0.82 but 30 % at 6.4 cm, 3 lowered 10 % to 0.68; the large map at 10 % (seeds 1000-1007)
#:   inside after 0.849 -> 0.822; the kidnap's recovery 4.5 -> 5 images;
#:
#: - on cubes of 5,000,000 cells or more (the SPL field's), a lost filter carries its belief on a coarse
#:   cube of 10 cm x 10 cm x 2 degree cells (:mod:`vizloc_bayes.lost`) until a fine windowed step would
#:   visit 2 % of the cube (its cells above 1e-4 of the maximum), then goes on fine: the first 2-3
#:   images of a walk from lost cost a coarse step instead of a pass over the 7.8M cells and the motion
#:   of hundreds of slices over the whole field (``bench_bayes.py --spl spl``, load 5-6 on 2 cores, two
#:   runs each: p99 of the walk from lost 149 and 263 -> 47 and 51 ms). Seeds 1000-1011 (the
#:   head-to-head's bayes_best alone), SPL at 10 % motion noise: first within 2.5 -> 2.5, inside after
#:   0.990 -> 0.980, RMSE after 4.3 -> 4.5 cm, NEES 0.53 -> 0.52; at 30 %: 3.5 -> 3.0, 0.845 -> 0.838,
#:   7.1 -> 6.8 cm, 1.02 -> 0.93 (the same at a hand-over at 6 %).
#:
#: - (issue 30, the MuJoCo robot's wheel odometry, about 1 % drift) the margin of 2.5 shrinks below a
#:   scale of 0.25 (``adaptive_knee``) with the square of the scale, to none at 0, the scale there the
#:   posterior's upper quartile (:data:`vizloc_bayes.adapt.KNEE_QUANTILE`): the images indicate a scale
#:   near 0.02 there, and the full margin left the published covariance over-cautious on the detector's
#:   rows of MuJoCo walks (median 2-D NEES 0.48, seeds 0-19). Seeds 1000-1011: NEES there 0.48 -> 0.72
#:   (no margin at all, the camera preset: 0.73; the cell's own spread, the estimate's floor, keeps both
#:   below 1); the cone world within 0.01 of before on robocup at 10 % and 30 % (inside after at 30 %
#:   0.879, RMSE after 6.1 cm), the 6-beacon, large and SPL maps within 0.025 of inside after, the large
#:   map at 30 % 0.366 -> 0.414 (NEES 3.41 -> 1.94). The posterior's mean scale in place of the quartile
#:   (knee 0.15) gave the detector's rows 0.71 but the large map at 30 % 0.220 (NEES 6.34); the margin
#:   shrinking in proportion instead, 0.68 and 0.341;
#:
#: Chosen on seeds 1000-1039 (:mod:`vizloc_sim.experiments.studies.bayes`, the ``i13`` settings on
#: ``h30``, ``h10``, ``kidnap10``, ``few10``, ``large10``); the reporting seeds are 0-19.
BEST = replace(
    ROBUST,
    sensor=replace(ROBUST.sensor, model="beacons", sigma=0.7, p_miss=0.05, p_false=0.005, p_min=1e-6),
    estimate_window_cells=4,
    estimate_window_deg=10.0,
    motion_model="heading",
    motion_blur=0.0,
    translation_blur=0.3,
    rotation_blur=0.6,
    blur_floor_cells=0.1,
    blur_floor_deg=0.5,
    blur_max_cells=10,
    blur_max_heading_cells=45,
    motion_threshold=1e-4,
    window_margin=2,
    window_min_cells=4_000_000,
    coarse_factor=2,
    coarse_min_cells=5_000_000,
    adaptive_levels=10,
    adaptive_margin=2.5,
    adaptive_knee=0.25,
)

#: The best grid for rows from a camera through the beacon detector (``config/bayes_camera.yaml``):
#: :data:`BEST` with ``adaptive_margin`` 1, the blur at the motion noise the images indicate. The
#: margin of 2.5 is slack for the cone world's image noise (a fifth of its images shifted, P_offset
#: 0.2); the detector's rows have none (MuJoCo walks, seeds 0-19: 0 false beacons in 1000 images,
#: median bearing error 0.03 degrees), and there the slack leaves the covariance over-cautious. MuJoCo
#: walks (camera_study bags), seeds 1000-1003: median 2-D NEES 0.56 -> 0.91 on the detector's rows,
#: 0.79 -> 1.00 on the ideal rows (margin 1.5: 0.79, 0.88); seeds 0-19: 0.48 -> 0.66 and 0.42 -> 0.67,
#: RMSE after 2.6 -> 2.8 cm and 2.4 -> 2.7 cm (BEST before the self-tuning noise: 0.31, 2.9 cm).
CAMERA = replace(BEST, adaptive_margin=1.0)
