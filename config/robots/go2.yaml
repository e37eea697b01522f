# Unitree Go2: example-robot-data's URDF, loaded unchanged, with its own standing pose (below).
# Units: radians, N*m, rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: go2
description: Unitree Go2 from example-robot-data, standing pose with the front feet forward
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
  # Not the SRDF's 'standing' (thigh 0.785 everywhere): with it the feet sit 21 mm behind the
  # thigh joints, the COM 19 mm ahead of the feet centroid, and strides over ~0.1 m fail.  Here
  # the front feet are 40 mm ahead of the front thigh joints, the hind feet 10 mm behind the hind
  # ones (COM 14 mm behind the feet centroid), hip abduction and base height (0.335 m) as in the
  # SRDF, knees on their standing side (the hind knees to 1e-13 rad: every foot on the ground
  # to 1e-12 m).  lf, rf, lh, rh: [haa, hfe, kfe] rad.
  joints:
    lf: [0.068, 0.588885, -1.426766]
    rf: [-0.068, 0.588885, -1.426766]
    lh: [0.068, 0.753002, -1.4434505251202]
    rh: [-0.068, 0.753002, -1.4434505251202]
# Limits: the URDF's (hip +-1.047; thigh -1.571..3.491 front, -0.524..4.538 rear; calf
# -2.723..-0.838 rad; 23.7 / 23.7 / 45.43 N*m; 30.1 / 30.1 / 15.7 rad/s).  The calf range keeps
# every knee on its standing side.
# The URDF's foot collision is a convex mesh (collisions/foot_convex.stl), not a sphere: its
# lowest point is 22.7 mm below the foot frame in the SRDF's standing pose (22.9 mm with the shank
# vertical), its vertices 19-26 mm from the frame.  A sphere of 22.7 mm on the frame stands in.
foot_radius: 0.0227
# The default step command (steps of 1 s); bench/bench_robots.py measures it.
command: {length: 0.15, height: 0.04, speed: 0.0375}
# Every stance foot able to carry 10 % of the weight: below it the lightly loaded stance foot
# slides 6 mm in MuJoCo over the command's 3 cycles (bench/bench_robots.py), at 10 % 4.6 mm;
# 12 % leaves the command infeasible.
min_foot_load: 0.1
