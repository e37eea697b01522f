# Unitree Laikago: example-robot-data's URDF, loaded unchanged (example-robot-data ships no SRDF
# for it).  Units: radians, N*m, rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: laikago
description: Unitree Laikago from example-robot-data
model:
  example_robot_data: laikago   # example-robot-data 5.0.0: laikago_description/urdf/laikago.urdf
# The URDF's legs FL, FR, RL, RR (joints <leg>_hip_joint, <leg>_thigh_joint, <leg>_calf_joint,
# feet <leg>_foot): the names the loader finds by itself, written out so that a rename in the
# URDF fails here.  <leg>_foot_fixed is the fixed joint's frame at the same place.
legs:
  lf: {hip_abduction: FL_hip_joint, hip_flexion: FL_thigh_joint, knee: FL_calf_joint, foot: FL_foot}
  rf: {hip_abduction: FR_hip_joint, hip_flexion: FR_thigh_joint, knee: FR_calf_joint, foot: FR_foot}
  lh: {hip_abduction: RL_hip_joint, hip_flexion: RL_thigh_joint, knee: RL_calf_joint, foot: RL_foot}
  rh: {hip_abduction: RR_hip_joint, hip_flexion: RR_thigh_joint, knee: RR_calf_joint, foot: RR_foot}
# No SRDF, so explicit angles: hip 0, thigh 0.67, calf -1.3 rad, the stand pose of Unitree's
# unitree_ros examples (stand() in unitree_controller/src/body.cpp, also used for Laikago).
standing:
  joints: [0.0, 0.67, -1.3]
# Limits: the URDF's (hip -0.873..1.047 left, -1.047..0.873 right; thigh -0.524..3.927; calf
# -2.775..-0.611 rad; 20 / 55 / 55 N*m; 52.4 / 28.6 / 28.6 rad/s).  The calf range keeps every
# knee on its standing side.
# The URDF's foot collision is a sphere of radius 0.0265 m centred on the foot frame.
foot_radius: 0.0265
# The default step command (steps of 1.2 s); bench/bench_robots.py measures it.
command: {length: 0.18, height: 0.05, speed: 0.0375}
