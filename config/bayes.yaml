# bayes_node parameters: the best grid configuration we have, the node's default (beyond the
# paper; config/bayes_paper.yaml is the paper's). See vizloc_bayes.params.BEST.
# Use: bayes_node --ros-args --params-file config/bayes.yaml   (or localize_bag --params-file config/bayes.yaml).
bayes_node:
  ros__parameters:
    # Map: a shipped map name or a YAML path.
    map: robocup
    # Camera field of view alpha, radians (0, 2 pi].
    camera.alpha: 1.0471975511965976
    # Camera scope L: beacons at range r >= L metres are not seen.
    camera.L: 2.5
    # Image width in pixels (the paper's 80).
    camera.width: 80
    # Most poses published on <method>/particles.
    max_particles: 500
    # Seconds an image waits for odometry past its stamp (interpolated at the stamp), and the longest the last motion is extrapolated; beyond that the newest pose is used.
    odom_wait: 0.5
    # Odometry translation between two images beyond which the filter resets (a kidnap), m; 0 = never.
    max_odom_jump: 2.0
    # Translational movement required before performing a filter update, m (nav2_amcl's): until the odometry since the last update moves this far or turns update_min_a, an image is not observed and its pose is that update's moved by the odometry; 0 (or update_min_a 0): every image updates.
    update_min_d: 0.0
    # Rotational movement required before performing a filter update, rad (nav2_amcl's): see update_min_d; 0 (or update_min_d 0): every image updates.
    update_min_a: 0.0
    # Threads numpy's BLAS may use in this process (1: localizers sharing a machine do not contend for its cores; 0: BLAS's own default, one per core).
    blas_threads: 1
    # Frame of the map: the pose's, the particles' and the parent of the map -> odom transform.
    global_frame_id: map
    # Frame of the odometry: the child of the map -> odom transform.
    odom_frame_id: odom
    # Frame of the robot's body: the child of the odometry (map -> odom -> base_link).
    base_frame_id: base_link
    # Publish map -> odom on /tf for each processed image.
    tf_broadcast: true
    # Seconds the map -> odom transform is future-dated past its image's stamp, s.
    transform_tolerance: 1.0
    # Cell size in x and y, metres.
    resolution: 0.05
    # Cell size in heading, degrees (360 must be a whole multiple of it).
    angle_resolution_deg: 1.0
    # Sensor model: eq4 (the paper: p = exp(-d^2 / scale), d the eq. 4 image distance) or beacons (the per-beacon likelihood, sensor.sigma, sensor.p_miss, sensor.p_false).
    sensor.model: beacons
    # eq4: p = exp(-d^2 / scale), pixels^2 (the paper: 1 for the grid, 256 for the samples).
    sensor.scale: 2.25
    # eq4: distance of a beacon with no counterpart, pixels.
    sensor.penalty: 80.0
    # eq4: pixels taken off d first, d -> max(d - d_tolerance, 0) (0 = the paper).
    sensor.d_tolerance: 0.0
    # beacons: deviation of a beacon's pixel (camera, pose error), pixels.
    sensor.sigma: 0.7
    # beacons: probability that a beacon in view is not in the image.
    sensor.p_miss: 0.05
    # beacons: probability of a received beacon the ideal image lacks.
    sensor.p_false: 0.005
    # Lowest p(image | pose) of one image (the clamp's floor).
    sensor.p_min: 1.0e-06
    # Highest p(image | pose) of one image (the clamp's ceiling).
    sensor.p_max: 0.999999
    # Lowest probability of a cell of the cube (paper 0.000001).
    cube_p_min: 1.0e-06
    # Highest probability of a cell of the cube (paper 0.999999).
    cube_p_max: 0.999999
    # Probability of the cells the motion shift brings in from outside the map (0.5 = the prior).
    entering_probability: 0.5
    # Blur sigma of the motion update as a fraction of the motion (0 = the paper's pure shift).
    motion_blur: 0.0
    # Largest blur kernel radius in x and y (heading model: beyond the displacement), cells.
    blur_max_cells: 10
    # Blur sigma in x and y (heading model: along the direction of travel) added (in quadrature) on every step with motion, cells.
    blur_floor_cells: 0.1
    # Blur sigma in heading added (in quadrature) on every step with motion, degrees.
    blur_floor_deg: 0.5
    # Largest blur kernel radius in heading, cells.
    blur_max_heading_cells: 45
    # Motion blur: isotropic (motion_blur x the motion in x, y and heading, whole-cell shifts) or heading (the robot drives along its heading: translation_blur along each slice's direction of travel, rotation_blur in heading, sub-cell exact; normalised mode only).
    motion_model: heading
    # Heading model: deviation along the direction of travel, as a fraction of the distance.
    translation_blur: 0.3
    # Heading model: slices whose best cell is below this times the cube's best move by whole cells, unspread (0 = every slice exactly).
    motion_threshold: 0.0001
    # Heading model: deviation of the heading, as a fraction of the rotation.
    rotation_blur: 0.6
    # Heading model: levels of the self-tuning motion noise's scale (translation_blur and rotation_blur times 1 down to adaptive_low, their posterior updated from each image's evidence; 1 = the fixed noise; vizloc_bayes.adapt).
    adaptive_levels: 10
    # Self-tuning motion noise: the lowest scale of translation_blur and rotation_blur.
    adaptive_low: 0.01
    # Self-tuning motion noise: the blur's scale is this times the estimated one, at most 1 (the preset's).
    adaptive_margin: 2.5
    # Self-tuning motion noise: below this estimated scale the margin shrinks with the square of the scale, to none at 0 (for odometry close to exact); 0: adaptive_margin at every scale.
    adaptive_knee: 0.25
    # Self-tuning motion noise: fraction of the scale's posterior moved to uniform before each image.
    adaptive_mixing: 0.02
    # Normalised-posterior mode: keep log p(pose | data) with its maximum at 0, add log p(image | cell), no cube clamp (false = the paper's clamped log-odds).
    normalised: true
    # Normalised mode: lowest belief of a cell relative to the most probable one (entering cells take it).
    belief_floor: 1.0e-12
    # Normalised mode: the log-belief is multiplied by this before each observation (1 = keep all evidence).
    memory: 1.0
    # Normalised mode, per-beacon sensor: the observation only in each slice's box around its cells above window_level, grown by this many cells, the others held at the floor (-1 = every cell; vizloc_bayes.window).
    window_margin: 2
    # The observation window only on cubes of at least this many cells.
    window_min_cells: 4000000
    # Window: the support, cells above this belief relative to the last observation's maximum.
    window_level: 1.0e-09
    # Window: the whole cube is observed when the window's best log-likelihood is more than this below the image's attainable one.
    window_gap: 12.0
    # Window rule: while lost, the belief on a cube of cells this many times as large in x, y and heading, until a fine windowed step would be small (1 = off; vizloc_bayes.lost).
    coarse_factor: 2
    # The coarse cube while lost only on cubes of at least this many cells.
    coarse_min_cells: 5000000
    # Half-width in x and y, cells, of the window around the mode that refines the estimate.
    estimate_window_cells: 4
    # Half-width in heading, degrees, of the window around the mode that refines the estimate.
    estimate_window_deg: 10.0
    # Most probable cells returned as particles.
    top_k: 500
