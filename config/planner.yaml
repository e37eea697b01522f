# Parameters of the planner node (ros2 run quad_gait_planner planner --ros-args --params-file ...).
# Units: metres, seconds, hertz.
planner:
  ros__parameters:
    robot: default            # "default" (the paper's robot), "solo12", or a DH robot .yaml file
    sequence: B               # leg swing sequence of the paper's fig. 7: A, B or C
    zmp_margin: 0.03          # required ZMP distance inside the support polygon [m] (README: Robustness)
    sample_rate: 100.0        # NLP constraint samples per second in every phase [Hz]
    output_rate: 100.0        # gait_plan, marker and path samples per second [Hz]
    recheck_rate: 1000.0      # dense re-check of every solution [Hz] (a multiple of output_rate)
    trajectory_points: adaptive # joint_trajectory points: "adaptive" (as few re-check samples as keep the
                              # quintic through them within 2.5e-5 rad of the motion) or "uniform" (output_rate)
    queue_length: 8           # commands that may wait while one is being solved
    start_delay: 0.5          # from publishing the first trajectory to its execution start [s]
    prepare_step_duration: 1.0 # build this step duration's NLP at start-up (its class: 0.84-1.27 s) [s]; 0 = none
    frame_id: odom            # world frame of markers, paths and poses
    mcap_path: ""             # record the topics this node publishes to this MCAP file; "" = off
