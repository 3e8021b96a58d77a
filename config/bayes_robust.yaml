# bayes_node parameters: the robust configuration (vizloc_bayes.grid.ROBUST), beyond the paper: the
# normalised-posterior mode (Markov localization: log-belief with its maximum at 0, Bayes' rule with the
# likelihood exp(-d^2 / s^2) clamped below, a belief floor relative to the most probable cell instead of the
# paper's saturating clamps), a softer sensor model, and a motion blur in probability space whose sigma is
# a fraction of the motion plus a floor. Chosen over the 30%-motion-noise condition of vizloc_sim.bayes_experiments
# (see the issue 4 note for the sweep and the numbers).
# Use: bayes_node --ros-args --params-file config/bayes_robust.yaml   (or localize_bag --params-file).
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
    # Seconds an image waits for the odometry of its stamp before the latest is used.
    odom_wait: 0.5
    # Odometry translation between two images beyond which the filter resets (a kidnap), m; 0 = never.
    max_odom_jump: 2.0
    # Cell size in x and y, metres.
    resolution: 0.05
    # Cell size in heading, degrees (360 must be a whole multiple of it).
    angle_resolution_deg: 1.0
    # Width s of the sensor model p = exp(-d^2 / s^2), pixels (1 = the paper's e^-d^2).
    s: 1.5
    # Pixels taken off d before the sensor model, d -> max(d - tolerance, 0): the ideal image of a cell's centre differs from that of poses elsewhere in the cell (0 = the paper).
    d_tolerance: 0.0
    # Lowest probability of a cell of the cube (paper 0.000001).
    p_min: 1.0e-06
    # Highest probability of a cell of the cube (paper 0.999999).
    p_max: 0.999999
    # Lowest p(position|obs) of one image (paper 0.000001).
    p_obs_min: 0.001
    # Highest p(position|obs) of one image (paper 0.999999).
    p_obs_max: 0.999999
    # Probability of the cells the motion shift brings in from outside the map (0.5 = the prior).
    entering_probability: 0.5
    # Eq. 4 distance of a beacon with no counterpart, pixels.
    penalty: 80.0
    # Sensor model: eq4 (the paper, p = exp(-d^2 / s^2)) or beacons (the per-beacon likelihood of vizloc_msgs_py.distance, parameters beacons.*; s is then unused).
    observation_model: eq4
    # Per-beacon likelihood: deviation of a beacon's pixel (camera, pose error), pixels.
    beacons.sigma: 1.5
    # Per-beacon likelihood: probability that a beacon in view is not in the image.
    beacons.p_miss: 0.01
    # Per-beacon likelihood: probability of a received beacon the ideal image lacks.
    beacons.p_false: 0.002
    # Blur sigma of the motion update as a fraction of the motion (0 = the paper's pure shift).
    motion_blur: 0.6
    # Largest blur kernel radius in x and y, cells.
    blur_max_cells: 4
    # Blur sigma in x and y added (in quadrature) on every step with motion, cells.
    blur_floor_cells: 0.3
    # Blur sigma in heading added (in quadrature) on every step with motion, degrees.
    blur_floor_deg: 0.5
    # Largest blur kernel radius in heading, cells.
    blur_max_heading_cells: 30
    # Normalised-posterior mode: keep log p(pose | data) with its maximum at 0, add log clamp(exp(-d^2 / s^2)), no cube clamp (false = the paper's clamped log-odds).
    normalised: true
    # Normalised mode: lowest belief of a cell relative to the most probable one (entering cells take it).
    belief_floor: 1.0e-12
    # Normalised mode: the log-belief is multiplied by this before each observation (1 = keep all evidence).
    memory: 1.0
    # Half-width in x and y, cells, of the window around the mode that refines the estimate.
    estimate_window_cells: 2
    # Half-width in heading, degrees, of the window around the mode that refines the estimate.
    estimate_window_deg: 3.0
    # Most probable cells returned as particles.
    top_k: 500
