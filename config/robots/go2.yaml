# Unitree Go2: example-robot-data's URDF and SRDF, loaded unchanged.  Units: radians, N*m,
# rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: go2
description: Unitree Go2 from example-robot-data
model:
  example_robot_data: go2   # example-robot-data 5.0.0: go2_description/urdf/go2.urdf, srdf/go2.srdf
# The URDF's legs FL, FR, RL, RR (joints <leg>_hip_joint, <leg>_thigh_joint, <leg>_calf_joint,
# feet <leg>_foot): the names the loader finds by itself, written out so that a rename in the
# URDF fails here.  <leg>_foot_joint is the fixed joint's frame at the same place.
legs:
  lf: {hip_abduction: FL_hip_joint, hip_flexion: FL_thigh_joint, knee: FL_calf_joint, foot: FL_foot}
  rf: {hip_abduction: FR_hip_joint, hip_flexion: FR_thigh_joint, knee: FR_calf_joint, foot: FR_foot}
  lh: {hip_abduction: RL_hip_joint, hip_flexion: RL_thigh_joint, knee: RL_calf_joint, foot: RL_foot}
  rh: {hip_abduction: RR_hip_joint, hip_flexion: RR_thigh_joint, knee: RR_calf_joint, foot: RR_foot}
standing:
  reference: standing   # the SRDF's: hip +-0.068, thigh 0.785, calf -1.44 rad (its base z 0.335 m is replaced)
# Limits: the URDF's (hip +-1.047; thigh -1.571..3.491 front, -0.524..4.538 rear; calf
# -2.723..-0.838 rad; 23.7 / 23.7 / 45.43 N*m; 30.1 / 30.1 / 15.7 rad/s).  The calf range keeps
# every knee on its standing side.
# The URDF's foot collision is a convex mesh (collisions/foot_convex.stl), not a sphere: its
# lowest point is 22.7 mm below the foot frame in the standing pose (22.9 mm with the shank
# vertical), its vertices 19-26 mm from the frame.  A sphere of 22.7 mm on the frame stands in.
foot_radius: 0.0227
