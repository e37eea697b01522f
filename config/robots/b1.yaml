# Unitree B1: example-robot-data's URDF and SRDF, loaded unchanged.  Units: radians, N*m,
# rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: b1
description: Unitree B1 from example-robot-data
model:
  example_robot_data: b1   # example-robot-data 5.0.0: b1_description/urdf/b1.urdf, srdf/b1.srdf
# The URDF's legs FL, FR, RL, RR (joints <leg>_hip_joint, <leg>_thigh_joint, <leg>_calf_joint,
# feet <leg>_foot): the names the loader finds by itself, written out so that a rename in the
# URDF fails here.
legs:
  lf: {hip_abduction: FL_hip_joint, hip_flexion: FL_thigh_joint, knee: FL_calf_joint, foot: FL_foot}
  rf: {hip_abduction: FR_hip_joint, hip_flexion: FR_thigh_joint, knee: FR_calf_joint, foot: FR_foot}
  lh: {hip_abduction: RL_hip_joint, hip_flexion: RL_thigh_joint, knee: RL_calf_joint, foot: RL_foot}
  rh: {hip_abduction: RR_hip_joint, hip_flexion: RR_thigh_joint, knee: RR_calf_joint, foot: RR_foot}
standing:
  reference: standing   # the SRDF's: hip 0, thigh 0.8, calf -1.6 rad (its base z 0.55 m is replaced)
# Limits: the URDF's (hip +-0.75, thigh -1.0..3.5, calf -2.6..-0.6 rad; 91 / 93.33 / 140 N*m;
# 19.69 / 23.32 / 15.55 rad/s).  The calf range keeps every knee on its standing side.
# The URDF's foot collision is a sphere of radius 0.04 m centred on the foot frame.
foot_radius: 0.04
# The default step command (steps of 1.4 s); bench/bench_robots.py measures it.
command: {length: 0.28, height: 0.06, speed: 0.05}
