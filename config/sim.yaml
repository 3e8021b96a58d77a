# sim_node parameters (vizloc_sim.ros.sim_node). Every key is a ROS parameter declared from the
# documented dataclasses SimNodeParams and SimParams; each comment is its description.
# Use: sim_node --ros-args --params-file config/sim.yaml   (-p name:=value overrides).
# use_sim_time (standard ROS parameter): true = publish /clock and stamp with simulated time.
sim_node:
  ros__parameters:
    use_sim_time: false
    # Map: a shipped map name (robocup, robocup_symmetric, robocup_few, large) or a path.
    map: robocup
    # Scenario: paper, random_walk, kidnap, or a scenario file (path or bare name).
    scenario: random_walk
    # World: cone (the paper's cone camera, 80-pixel images) or mujoco (physics, rgb8 renders).
    world: cone
    # Seed of every random draw of the run. Range [0, 2.14748e+09].
    seed: 0
    # Steps per run, step 0 included; 0 = the scenario's own length. Range [0, 1e+06].
    steps: 0
    # Steps published per second of wall-clock time, Hz. Range [0.001, 1000].
    rate: 2.0
    # At the scenario's end, run it again instead of stopping.
    loop: false
    # Log one line every this many steps (0 = never). Range [0, 1e+06].
    log_every: 10
    # Seconds between start-up and the first step (time for subscribers to connect). Range [0, 3600].
    start_delay: 0.0
    # Before the first step (after start_delay), wait until each of these outputs has at least this many subscriptions matched: comma-separated TOPIC:N, e.g. /ground_truth:1,/odom:2 (a recorder and localizers started beforehand then miss no message; empty: start at once).
    wait_for: ""
    # MuJoCo world: 0 steps (one period per rate tick, as make_bag); above 0 streams in real time, the robot driving continuously and the camera at this many frames per second, Hz. Range [0, 100].
    camera_rate: 0.0
    # MuJoCo stream: multisample anti-aliasing of the renders (0 is some 3x faster on a software renderer; the stepping mode renders with 4). Range [0, 16].
    render_samples: 0
    # Std of the translation actuation noise as a fraction of the commanded distance (0.30 = the paper's 30%). Range [0, 2].
    motion_noise_trans: 0.1
    # Std of the rotation actuation noise as a fraction of the commanded rotation. Range [0, 2].
    motion_noise_rot: 0.1
    # Absolute floor of the translation noise std on every motion step, metres. Range [0, 1].
    noise_floor_trans: 0.005
    # Absolute floor of the rotation noise std on every motion step, radians. Range [0, 1].
    noise_floor_rot: 0.008726646259971648
    # The true pose never comes closer than this to the field's edge, metres. Range [0, 1].
    field_margin: 0.05
    # Simulated time between two steps (images), seconds. Range [0.001, 3600].
    period: 1.0
    # Camera field of view alpha, radians (0, 2 pi]. Range [1e-06, 6.28319].
    camera.alpha: 1.0471975511965976
    # Camera scope L: beacons at range r >= L metres are not seen. Range [1e-06, inf].
    camera.L: 2.5
    # Image width in pixels (the paper's 80). Range [1, 4096].
    camera.width: 80
    # Probability that an image is displaced (the paper's P_offset). Range [0, 1].
    image_noise.p_offset: 0.0
    # Largest displacement in pixels when an offset happens. Range [1, 4096].
    image_noise.max_offset: 4
    # Per-pixel flip probability (the paper's P_mutation). Range [0, 1].
    image_noise.p_mutation: 0.0
    # The map frame: of /ground_truth and /field_markers, parent of the true pose on /tf.
    global_frame_id: map
    # The odometry frame: of /odom, parent of the base on /tf.
    odom_frame_id: odom
    # The robot's frame: child of /odom, /ground_truth and of the odometry on /tf.
    base_frame_id: base_link
    # The camera's frame: of the images, child of the base on /tf_static.
    camera_frame_id: camera
    # The true pose's frame on /tf, child of the map frame (for viewers and evaluation).
    truth_frame_id: base_link_truth
    # Height of the camera above the robot's centre, metres. Range [0, 100].
    camera_height: 0.2
