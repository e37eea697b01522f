# The paper's robot: an 18-DOF point-foot quadruped with SILO4-like proportions
# (Gonzalez de Santos et al., "Quadrupedal Locomotion", ch. 6; the paper's ref. [8]).
# Units: metres, kilograms, kg*m^2, radians, N*m, rad/s.  Frames: REP 103, body frame
# at the body's geometric centre (x forward, y left, z up).
#
# Why these values:
# - hips at x = +-0.25 m, y = +-0.25 m: a square 0.5 m x 0.5 m footprint with the feet straight
#   below the hips, so the lateral support edge sits at |y| = 0.25 m -- the paper's "y = 25" limit;
# - thigh = shank = 0.18 m and a standing hip angle of 0.63 rad put the hips 0.29 m above the
#   ground and the whole-robot COM at about 0.27 m;
# - body 24 kg (a 0.6 x 0.6 x 0.15 m box, uniform), each leg 1.5 kg -> 30 kg total, SILO4's mass.
# Each leg: DH rows [theta_offset, d, a, alpha] (paper eq. 1-2, Spong's convention
# A_i = Rz(q_i + theta_offset) Tz(d) Tx(a) Rx(alpha)).  The mount places DH frame 0 on the hip
# with z0 along the body x axis (the abduction axis): rpy [0, pi/2, 0] makes x0 point down.
# Joint 1 (haa) turns about body x, joints 2 and 3 (hfe, kfe) about body y.
# Link inertias are given in DH frame i (the frame after joint i), COM included.
# Format: see quad_gait_planner/model/robot_file.py.
kind: dh
name: default
description: SILO4-like 18-DOF point-foot quadruped (the paper's robot)
foot_radius: 0.0   # point feet, as in the paper: the foot is the end of the shank (DH frame 3)
# The default step command (the paper's robot: steps of 1 s); bench/bench_robots.py measures it.
command: {length: 0.2, height: 0.05, speed: 0.05}
# Every stance foot able to carry 7 % of the weight: with none, the four-feet phase before the
# right hind swing leaves each right foot 5.5 %, and a 2 cm COM error or a 0.05 m/s push tips
# it in 13 % of bench/bench_robustness_targets.py's rigid-plant runs (7 %: 7 %).
min_foot_load: 0.07
body:
  mass: 24.0
  com: [0.0, 0.0, 0.0]
  inertia: [[0.765, 0.0, 0.0], [0.0, 0.765, 0.0], [0.0, 0.0, 1.44]]
templates:   # ignored by the loader: holds the anchor the four legs merge in
  leg: &leg
    dh:
      - [0.0, 0.0, 0.0, -1.5707963267948966]   # haa: universal hip, first axis (body x)
      - [0.0, 0.0, 0.18, 0.0]                  # hfe: universal hip, second axis (body y); thigh
      - [0.0, 0.0, 0.18, 0.0]                  # kfe: knee hinge (body y); shank, foot at its end
    links:
      - {mass: 0.5, com: [0.0, 0.0, 0.0], inertia: [[0.0005, 0, 0], [0, 0.0005, 0], [0, 0, 0.0005]]}
      - {mass: 0.6, com: [-0.09, 0.0, 0.0], inertia: [[0.0002, 0, 0], [0, 0.0017, 0], [0, 0, 0.0017]]}
      - {mass: 0.4, com: [-0.09, 0.0, 0.0], inertia: [[0.0001, 0, 0], [0, 0.0011, 0], [0, 0, 0.0011]]}
    effort_limit: [120.0, 120.0, 120.0]
    velocity_limit: [10.0, 10.0, 10.0]
legs:
  lf:
    <<: *leg
    mount: {xyz: [0.25, 0.25, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
    standing: [0.0, 0.63, -1.26]     # knee behind the foot line ("knee back")
    lower_limit: &front_lower [-0.6, -1.7, -2.8]
    upper_limit: &front_upper [0.6, 1.7, -0.05]   # the knee stays on its standing branch
  rf:
    <<: *leg
    mount: {xyz: [0.25, -0.25, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
    standing: [0.0, 0.63, -1.26]
    lower_limit: *front_lower
    upper_limit: *front_upper
  lh:
    <<: *leg
    mount: {xyz: [-0.25, 0.25, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
    standing: [0.0, -0.63, 1.26]     # hind knees point forward, as on Solo-12
    lower_limit: &hind_lower [-0.6, -1.7, 0.05]
    upper_limit: &hind_upper [0.6, 1.7, 2.8]
  rh:
    <<: *leg
    mount: {xyz: [-0.25, -0.25, 0.0], rpy: [0.0, 1.5707963267948966, 0.0]}
    standing: [0.0, -0.63, 1.26]
    lower_limit: *hind_lower
    upper_limit: *hind_upper
