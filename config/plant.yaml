# Parameters of the plant node at their defaults (ros2 run quad_gait_planner plant
# --ros-args --params-file FILE).  Rendered from PARAMETERS in
# quad_gait_planner/ros/nodes/plant.py by
# `scripts/with_env.sh python -m quad_gait_planner.ros.parameter_files --write`.
plant:
  ros__parameters:
    # a shipped robot's name (a1, anymal, anymal_c, b1, default, go1, go2, hyq, laikago,
    # solo12) or a robot file path; must be the planner's
    robot: default
    # physics integration step [s]; range 0.0001 .. 0.01
    time_step: 0.001
    # the plant's dynamics: 'pinocchio' (rigid point contacts, constraint dynamics;
    # sim.simulator) or 'mujoco' (MuJoCo's soft contacts, foot spheres, noslip;
    # sim.mujoco_plant); one of pinocchio, mujoco
    physics: pinocchio
    # true: run each trajectory at its header.stamp on the node clock; false: as fast as
    # possible on simulated time, publishing clock
    real_time: true
    # joint_states, odom, contact_state, measured_zmp (and clock) per simulated second; at
    # most 1 / time_step [Hz]; range 1 .. 10000
    publish_rate: 100.0
    # measured_zmp_markers per simulated second [Hz]; range 0.1 .. 1000
    marker_rate: 10.0
    # joint feed-forward torque: 'plan' (the trajectory's efforts, else inverse dynamics
    # along its GaitPlan's whole-body motion, else online), 'online' (contact-consistent
    # inverse dynamics at every step; about 4x slower), 'none' (PD only); one of plan,
    # online, none
    feedforward: plan
    # factor on the robot-scaled PD stiffness kp (kd stays critically damping) [-]; range
    # 0.01 .. 100
    gain_scale: 1.0
    # model error: the simulated base body's mass and rotational inertia are this factor
    # times the robot file's (trajectories, PD gains and feed-forward stay the nominal
    # robot's) [-]; range 0.5 .. 2
    body_mass_scale: 1.0
    # friction coefficient: a contact force outside its cone is a slip [-]; range 0 .. 10
    mu: 0.8
    # a fall: the base lower than this fraction of its standing height [-]; range 0.05 ..
    # 0.95
    fall_height_fraction: 0.5
    # a fall: the base tilted more than this from the vertical [rad]; range 0.01 .. 3
    fall_tilt: 0.5
    # how long a trajectory waits for its gait_plan before it runs without a contact schedule
    # (wall clock) [s]; range 0 .. 60
    plan_timeout: 1.0
    # trajectories that may wait while one is executed; range 1 .. 1000
    queue_length: 16
    # a trajectory with more points is rejected (a point costs ~2.5 kB in memory); range 2 ..
    # 1e+06
    max_trajectory_points: 10000
    # a trajectory whose last time_from_start is later is rejected (the targets of all its
    # steps are computed at once) [s]; range 0.01 .. 3600
    max_trajectory_duration: 60.0
    # real_time: a trajectory whose header.stamp is further ahead of the node clock is
    # rejected (it would hold every later one back) [s]; range 0 .. 86400
    max_start_delay: 60.0
    # world frame of odom, contact_state, measured_zmp and markers
    frame_id: odom
    # child_frame_id of odom (the base)
    base_frame: base_link
    # put in front of every URDF link frame on /tf and /tf_static (several robots in one TF
    # tree: e.g. 'r1/' with base_frame 'r1/base_link' and frame_id 'r1/odom')
    frame_prefix: ''
    # record the topics this node publishes into this MCAP file (Foxglove opens it; a
    # relative path is from the node's working directory, an existing file is overwritten);
    # empty: no recording
    mcap_path: ''
