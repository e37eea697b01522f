# ANYmal B (ANYbotics): example-robot-data's URDF (anymal_b_simple_description) and SRDF, loaded
# unchanged but for the joint position limits, which that URDF only has as placeholders
# (+-9.42 rad = +-3 pi on every joint).  Units: radians, N*m, rad/s, metres.
# Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: anymal
description: ANYmal B from example-robot-data (ANYbotics)
model:
  example_robot_data: anymal   # example-robot-data 5.0.0: anymal_b_simple_description/robots/anymal.urdf, srdf/anymal.srdf
# The URDF's legs LF, RF, LH, RH (joints <leg>_HAA, <leg>_HFE, <leg>_KFE, feet <leg>_FOOT): the
# names the loader finds by itself, written out so that a rename in the URDF fails here.
# The URDF orders the legs LF, LH, RF, RH in q: the loader rebuilds the model in the planner's
# order lf, rf, lh, rh.
legs:
  lf: {hip_abduction: LF_HAA, hip_flexion: LF_HFE, knee: LF_KFE, foot: LF_FOOT}
  rf: {hip_abduction: RF_HAA, hip_flexion: RF_HFE, knee: RF_KFE, foot: RF_FOOT}
  lh: {hip_abduction: LH_HAA, hip_flexion: LH_HFE, knee: LH_KFE, foot: LH_FOOT}
  rh: {hip_abduction: RH_HAA, hip_flexion: RH_HFE, knee: RH_KFE, foot: RH_FOOT}
standing:
  reference: standing   # the SRDF's: HAA -+0.1, HFE +-0.7, KFE -+1.0 rad (its base z 0.4792 m is replaced)
# Position limits: placeholders in the URDF (+-9.42 rad), set to a working range for planning
# (no vendor source): HAA as ANYmal C's URDF has it (-0.72..0.49 left, -0.49..0.72 right), HFE
# +-1.6, KFE kept on its standing side (front knees negative, hind knees positive) and 0.05 rad
# short of straight, so that a plan cannot flip a knee through straight.
lower_limit:
  lf: [-0.72, -1.6, -2.6]
  rf: [-0.49, -1.6, -2.6]
  lh: [-0.72, -1.6, 0.05]
  rh: [-0.49, -1.6, 0.05]
upper_limit:
  lf: [0.49, 1.6, -0.05]
  rf: [0.72, 1.6, -0.05]
  lh: [0.49, 1.6, 2.6]
  rh: [0.72, 1.6, 2.6]
# Effort and velocity limits: the URDF's (80 N*m, 15 rad/s).
# The FOOT frames are the contact points (the SRDF's standing pose puts them on the ground); the
# URDF's 31 mm collision sphere is centred 23 mm above the frame along the shank, not on it.
foot_radius: 0.0
# The default step command (steps of 1.5 s); bench/bench_robots.py measures it.
command: {length: 0.3, height: 0.06, speed: 0.05}
