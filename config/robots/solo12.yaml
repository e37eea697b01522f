# Solo-12 (Open Dynamic Robot Initiative): example-robot-data's URDF and SRDF, loaded unchanged
# but for the joint limits, which that URDF only has as placeholders (+-10 rad, 1000 N*m,
# 1000 rad/s).  Units: radians, N*m, rad/s, metres.  Format: quad_gait_planner/model/robot_file.py.
kind: urdf
name: solo12
description: Solo-12 from example-robot-data (Open Dynamic Robot Initiative)
model:
  example_robot_data: solo12   # example-robot-data 5.0.0: solo_description/robots/solo12.urdf, srdf/solo.srdf
# The URDF's legs FL, FR, HL, HR; these are also the names the loader would find by itself
# (prefixes FL/FR/HL/HR, feet <prefix>_FOOT), written out so that a rename in the URDF fails here.
legs:
  lf: {hip_abduction: FL_HAA, hip_flexion: FL_HFE, knee: FL_KFE, foot: FL_FOOT}
  rf: {hip_abduction: FR_HAA, hip_flexion: FR_HFE, knee: FR_KFE, foot: FR_FOOT}
  lh: {hip_abduction: HL_HAA, hip_flexion: HL_HFE, knee: HL_KFE, foot: HL_FOOT}
  rh: {hip_abduction: HR_HAA, hip_flexion: HR_HFE, knee: HR_KFE, foot: HR_FOOT}
standing:
  reference: standing   # the SRDF's: HAA +-0.1, HFE +-0.8, KFE -+1.6 rad (its base z 0.235 m is replaced)
# Solo-12's mechanical joint range, the knees kept on their standing branch (front knees
# negative, hind knees positive) so that a plan cannot flip a knee through straight.
lower_limit: {front: [-0.9, -1.8, -2.8], hind: [-0.9, -1.8, 0.05]}
upper_limit: {front: [0.9, 1.8, -0.05], hind: [0.9, 1.8, 2.8]}
# Actuator peak torque: motor constant 0.025 N*m/A x 12 A x gear ratio 9 = 2.7 N*m.
effort_limit: [2.7, 2.7, 2.7]
# No documented source: a round joint speed bound standing in for the URDF's 1000 rad/s
# placeholder (plans depend on it, so change it only with a measured value).
velocity_limit: [30.0, 30.0, 30.0]
# The planner treats the FOOT frames as point contacts (the URDF's foot collision is a mesh).
foot_radius: 0.0
# The default step command (steps of 0.83 s); bench/bench_robots.py measures it.
command: {length: 0.1, height: 0.03, speed: 0.03}
