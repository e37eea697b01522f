# Unitree Go1: example-robot-data's URDF and SRDF, loaded unchanged.  Units: radians, N*m,
# rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: go1
description: Unitree Go1 from example-robot-data
model:
  example_robot_data: go1   # example-robot-data 5.0.0: go1_description/urdf/go1.urdf, srdf/go1.srdf
# The URDF's legs FL, FR, RL, RR (joints <leg>_hip_joint, <leg>_thigh_joint, <leg>_calf_joint,
# feet <leg>_foot): the names the loader finds by itself, written out so that a rename in the
# URDF fails here.  <leg>_foot_fixed is the fixed joint's frame at the same place.
legs:
  lf: {hip_abduction: FL_hip_joint, hip_flexion: FL_thigh_joint, knee: FL_calf_joint, foot: FL_foot}
  rf: {hip_abduction: FR_hip_joint, hip_flexion: FR_thigh_joint, knee: FR_calf_joint, foot: FR_foot}
  lh: {hip_abduction: RL_hip_joint, hip_flexion: RL_thigh_joint, knee: RL_calf_joint, foot: RL_foot}
  rh: {hip_abduction: RR_hip_joint, hip_flexion: RR_thigh_joint, knee: RR_calf_joint, foot: RR_foot}
standing:
  reference: standing   # the SRDF's: hip 0, thigh 0.8, calf -1.853 rad (its base z 0.26 m is replaced)
# Limits: the URDF's (hip +-0.863, thigh -0.686..4.501, calf -2.818..-0.888 rad; 23.7 / 23.7 /
# 35.55 N*m; 30.1 / 30.1 / 20.06 rad/s).  The calf range keeps every knee on its standing side.
# The URDF's foot collision is a sphere of radius 0.02 m centred on the foot frame.
foot_radius: 0.02
# The default step command (steps of 1 s); bench/bench_robots.py measures it.
command: {length: 0.15, height: 0.03, speed: 0.0375}
