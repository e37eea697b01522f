# Parameters of the plant node (ros2 run quad_gait_planner plant --ros-args --params-file ...).
# Units: seconds, hertz, radians; see PARAMETERS in quad_gait_planner/plant_node.py for bounds.
plant:
  ros__parameters:
    robot: default            # "default", "solo12" or a DH robot .yaml file: must be the planner's
    time_step: 0.001          # physics integration step [s] (1e-4 .. 0.01)
    real_time: true           # true: each trajectory at its header.stamp on the node clock;
                              # false: as fast as possible on simulated time, publishing clock
    publish_rate: 100.0       # joint_states, odom, contact_state, measured_zmp, clock [Hz, simulated]
    marker_rate: 10.0         # measured_zmp_markers [Hz, simulated]
    feedforward: plan         # plan (trajectory efforts, else its GaitPlan's inverse dynamics), online, none
    gain_scale: 1.0           # factor on the robot-scaled PD stiffness [-]
    mu: 0.8                   # friction coefficient for slip detection [-]
    fall_height_fraction: 0.5 # fall: base below this fraction of its standing height [-]
    fall_tilt: 0.5            # fall: base tilt above this [rad]
    plan_timeout: 1.0         # wait for a trajectory's gait_plan at most this long (wall clock) [s]
    queue_length: 16          # trajectories that may wait while one is executed
    frame_id: odom            # world frame of odom, contact_state, measured_zmp, markers
    base_frame: base_link     # child_frame_id of odom
    mcap_path: ""             # record the topics this node publishes to this MCAP file; "" = off
