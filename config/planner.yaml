# Parameters of the planner node at their defaults (ros2 run quad_gait_planner planner
# --ros-args --params-file FILE).  Rendered from PARAMETERS in
# quad_gait_planner/ros/nodes/planner.py by
# `scripts/with_env.sh python -m quad_gait_planner.ros.parameter_files --write`.
planner:
  ros__parameters:
    # a shipped robot's name (a1, anymal, anymal_c, b1, default, go1, go2, hyq, laikago,
    # solo12) or a robot file path
    robot: default
    # leg swing sequence of the paper's fig. 7; one of A, B, C
    sequence: B
    # required ZMP distance inside the support polygon [m]; range 0 .. 0.2
    zmp_margin: 0.03
    # the smallest share of the vertical contact force every stance foot must be able to
    # carry (the ZMP kept inside the support polygon shrunk about its feet's centroid) [-];
    # negative: the robot file's min_foot_load; range -1 .. 0.25
    min_foot_load: -1.0
    # friction coefficient the planned contact force may use, below the ground's (the plant's
    # mu) [-]; range 0.01 .. 2
    mu_plan: 0.6
    # NLP constraint samples per second in every phase [Hz]; range 100 .. 1000
    sample_rate: 100.0
    # gait_plan, marker and path samples per second [Hz]; range 10 .. 1000
    output_rate: 100.0
    # dense re-check rate, a multiple of output_rate [Hz]; range 100 .. 10000
    recheck_rate: 1000.0
    # joint_trajectory points: 'adaptive' (as few re-check samples as keep the quintic
    # through them within 2.5e-05 rad, 0.01 rad/s and 10 rad/s^2 of the planned motion, at
    # most 0.1 s apart) or 'uniform' (one per output_rate sample, each with the planned joint
    # torques as its effort); one of adaptive, uniform
    trajectory_points: adaptive
    # commands that may wait while one is solved; range 1 .. 1000
    queue_length: 8
    # from the first trajectory's publication to its start [s]; range 0 .. 10
    start_delay: 0.5
    # build at start-up the NLP whose class covers this step duration, so its first command
    # does not wait ~0.7 s for it [s]; 0 = none; range 0 .. 10
    prepare_step_duration: 1.0
    # world frame of markers, paths and poses
    frame_id: odom
    # the robot's measured base (nav_msgs/Odometry)
    odom_topic: odom
    # the robot's measured joints (sensor_msgs/JointState)
    joint_states_topic: joint_states
    # a measured state older than this is not used (the cycle chains from the planned end
    # state); 0: never plan from the measured state [s]; range 0 .. 10
    state_timeout: 0.5
    # a robot at rest further than this from the planned end state (base or a foot), or a
    # drift measured at a cycle's end beyond it, moves the next start to the measured state
    # [m]; range 0 .. 1
    state_tolerance: 0.005
    # record the topics this node publishes into this MCAP file (Foxglove opens it; a
    # relative path is from the node's working directory, an existing file is overwritten);
    # empty: no recording
    mcap_path: ''
