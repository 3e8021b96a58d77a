# mcl_node parameters: the best CONDENSATION for a robot with near-exact odometry and rows from
# beacon_detector / detect_bag, as the MuJoCo robot (config/mcl.yaml with two noise levels, 0.27 and
# 0.01, for its ladder of three).
# See vizloc_mcl.params.CAMERA.
# Use: mcl_node --ros-args --params-file config/mcl_camera.yaml   (or localize_bag --params-file config/mcl_camera.yaml).
mcl_node:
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
    # Number of samples N (the paper: 1000, at least 500); with kld, kld_min to kld_max instead.
    n_samples: 10000
    # Prediction noise deviation as a fraction of the motion (the paper's random movement).
    random_movement: 0.27
    # Floor of the prediction noise deviation in x and y, metres (samples never stall).
    min_sigma_xy: 0.005
    # Floor of the prediction noise deviation in theta, radians.
    min_sigma_theta: 0.008726646259971648
    # Sensor model: eq4 (the paper: p = exp(-d^2 / scale), d the eq. 4 image distance) or beacons (the per-beacon likelihood, sensor.sigma, sensor.p_miss, sensor.p_false).
    sensor.model: beacons
    # eq4: p = exp(-d^2 / scale), pixels^2 (the paper: 1 for the grid, 256 for the samples).
    sensor.scale: 1.0
    # eq4: distance of a beacon with no counterpart, pixels.
    sensor.penalty: 80.0
    # eq4: pixels taken off d first, d -> max(d - d_tolerance, 0) (0 = the paper).
    sensor.d_tolerance: 0.0
    # beacons: deviation of a beacon's pixel (camera, pose error), pixels.
    sensor.sigma: 0.7
    # beacons: probability that a beacon in view is not in the image.
    sensor.p_miss: 0.01
    # beacons: probability of a received beacon the ideal image lacks.
    sensor.p_false: 0.002
    # Lowest p(image | pose) of one image (the clamp's floor).
    sensor.p_min: 1.0e-09
    # Highest p(image | pose) of one image (the clamp's ceiling).
    sensor.p_max: 1.0
    # Resampling scheme: multinomial (the paper), systematic, stratified or residual.
    resampling: systematic
    # Resample only when ESS < ess_threshold * N; 0 resamples every step (the paper).
    ess_threshold: 0.5
    # Augmented MCL: rate of the slow likelihood average; 0 disables injection (the paper).
    alpha_slow: 0.0
    # Augmented MCL: rate of the fast likelihood average (must exceed alpha_slow).
    alpha_fast: 0.0
    # Augmented MCL: largest fraction of uniform random samples injected per step.
    injection_max: 0.25
    # Sensor resetting: injected samples are drawn from this many uniform candidates each (at most injection_budget in all), in proportion to their likelihood for the last image; 0 injects uniform samples.
    injection_candidates: 10
    # Sensor resetting: the most uniform candidates one injecting step scores; 0: N, the size of the set.
    injection_budget: 100000
    # Kidnap test: prior probability that the robot was carried away before an image; 0 disables the test.
    kidnap_prior: 0.01
    # Kidnap test: uniform candidates scored at each image; their mean likelihood is the image's anywhere.
    kidnap_candidates: 2000
    # Kidnap test: at least this many candidates per square metre of the field (0: kidnap_candidates alone).
    kidnap_density: 287.0
    # Kidnap test: from this posterior probability of a kidnap on, that fraction of the set is drawn by sensor resetting.
    kidnap_threshold: 0.1
    # Start by sensor resetting: the first image after a reset draws the N samples from this many uniform candidates in proportion to their likelihood; 0 weighs the N uniform samples (the paper).
    start_candidates: 100000
    # Start by sensor resetting: each drawn sample is moved by a Gaussian of this fraction of the candidates' spacing (the field's width, height and the circle over the cube root of their count); 0 keeps copies of the candidates.
    start_jitter: 1.0
    # Sensor resetting: each injected sample is moved by a Gaussian of this fraction of its candidates' spacing (as start_jitter); 0 keeps copies of the candidates.
    injection_jitter: 1.0
    # Draw the uniform candidates (start, kidnap test, sensor resetting) once, keeping their ideal pixels; each use scores the first ones it needs (False: fresh candidates each time).
    candidate_pool: true
    # Self-tuning prediction noise: a second, lower random movement; each sample carries one of the two and keeps it through resampling, so the images select the one that fits (0: all use random_movement).
    adaptive_low: 0.01
    # Self-tuning prediction noise: a third random movement below adaptive_low, for odometry close to exact; the three form a ladder a resampled sample climbs or descends a level at a time (0: two levels; unused when adaptive_low is 0).
    adaptive_lowest: 0.0
    # Self-tuning prediction noise: probability that a resampled low-noise sample takes the next level up (random_movement with two levels).
    adaptive_switch: 0.2
    # Self-tuning prediction noise: probability that a resampled sample above the lowest level takes the next level down (adaptive_low from random_movement).
    adaptive_return: 0.02
    # Prediction: lateral noise deviation as a fraction of the forward one (1: isotropic, the paper).
    lateral_ratio: 0.2
    # KLD-adaptive sample size (Fox 2003) instead of a fixed N.
    kld: true
    # KLD sampling: fewest samples.
    kld_min: 10000
    # KLD sampling: most samples.
    kld_max: 30000
    # KLD sampling: bound on the Kullback-Leibler error.
    kld_epsilon: 0.05
    # KLD sampling: upper standard-normal quantile (2.326: 99 %).
    kld_z: 2.326
    # KLD sampling: histogram bin size in x and y, metres.
    kld_bin_xy: 0.1
    # KLD sampling: histogram bin size in theta, radians.
    kld_bin_theta: 0.17453292519943295
    # A sample is likely when p(phi | v_t) exceeds this (the paper's Fig. 5: 0.8).
    likely_threshold: 0.8
    # Estimate: cell of the coarse histogram that finds the main cluster, metres.
    cluster_cell: 0.25
    # Estimate: radius around the main mode whose samples are averaged, metres.
    cluster_radius: 0.35
    # Estimate: half-width of the heading window around the mode, radians.
    cluster_heading_window: 0.7853981633974483
    # Seed of the random generator the node and localize_bag give the core (the core takes an rng).
    seed: 0
